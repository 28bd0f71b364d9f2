//! Navigation in a scanned, mapped, generated house: the methods on one task sequence
//! (scored, deterministic), and the robustness cases: a goal that matches nothing, an
//! unreachable carrier, a target removed from the house, a commonsense answer naming no
//! carrier; and the offline object queries (Table I) asked of the same house's map. Needs
//! `scripts/fetch-assets.sh`.

mod common;

use std::sync::OnceLock;

use glam::Vec3;
use oon_bench::{NavHouse, run_sequence, scan_house};
use oon_config::Config;
use oon_core::{Commonsense, CommonsenseError};
use oon_crsg::Crsg;
use oon_nav::TraceRecord;
use oon_nav::{
    ColourCheck, EndReason, Goal, GoalEnd, GoalInput, GoalLook, Method, Models, Navigator, Reason,
    RobotPose, run_goal,
};
use oon_sim::{Dynamics, HouseGenerator, Scene, SimRobot, TaskGenerator, TaskSequence};

/// House 1, scanned with the default perception, and its first task sequence.
fn house() -> &'static (NavHouse, TaskSequence) {
    static H: OnceLock<(NavHouse, TaskSequence)> = OnceLock::new();
    H.get_or_init(|| {
        let cfg = Config::default();
        let m = common::models();
        let scene = HouseGenerator::new(&cfg.house, &m.priors)
            .generate(1, None)
            .expect("generates");
        let house = scan_house(scene, &cfg, m.encoder.as_ref(), &m.prior).expect("maps");
        let seq = TaskGenerator::new(&cfg.tasks, &cfg.robot, &m.priors)
            .generate(&house.scene, &house.nav, 1)
            .expect("tasks");
        (house, seq)
    })
}

#[test]
fn methods_run_a_sequence_scored_against_the_truth_and_reproducibly() {
    let cfg = Config::default();
    let m = common::models();
    let (house, seq) = house();
    let run = |method| {
        run_sequence(seq, &house.graph, &house.nav, &cfg, method, m.backends()).expect("runs")
    };
    let oracle = run(Method::Oracle);
    for g in &oracle.goals {
        assert!(g.success, "the oracle reaches every goal: {g:?}");
        assert!((g.path_length - g.shortest_path).abs() < 0.1, "{g:?}");
        assert!(g.spl > 0.98, "{g:?}");
    }
    let ours = run(Method::Ours);
    assert_eq!(ours.goals.len(), seq.goals.len());
    // The accepted node of every goal, as it was when the goal ended, whatever later goals
    // did to the graph (the demo's goal pictures draw it; the oracle accepts nothing).
    assert_eq!(ours.accepted.len(), ours.goals.len());
    for (g, a) in ours.goals.iter().zip(&ours.accepted) {
        assert_eq!(g.target_found_id.is_some(), a.is_some(), "{g:?} {a:?}");
    }
    assert!(oracle.accepted.iter().all(Option::is_none));
    for (g, truth) in ours.goals.iter().zip(&seq.goals) {
        assert!((0.0..=1.0).contains(&g.spl), "{g:?}");
        assert_eq!(g.target_true_id, truth.target_id);
        if g.success {
            // A category goal can be met where it starts (an object of the category within
            // the radius): its shortest path is 0, and any step makes its SPL 0.
            assert!(
                g.target_found_id.is_some() && (g.spl > 0.0 || g.shortest_path == 0.0),
                "{g:?}"
            );
        } else {
            assert_eq!(g.spl, 0.0);
        }
        // Every failure has its stage; a success has none.
        assert_eq!(g.failure.is_some(), !g.success, "{g:?}");
        println!(
            "{:<40} success {:<5} path {:6.2} shortest {:6.2} SPL {:.3} explorations {} {:?}",
            g.goal, g.success, g.path_length, g.shortest_path, g.spl, g.explorations, g.failure
        );
    }
    assert!(oracle.goals.iter().all(|g| g.failure.is_none()));
    assert!(
        ours.goals.iter().any(|g| g.success),
        "ours finds at least one of the goals"
    );
    let kinds: Vec<&str> = ours
        .trace
        .iter()
        .filter_map(|t| match t {
            TraceRecord::Decision { action, .. } => Some(action.kind.name()),
            _ => None,
        })
        .collect();
    assert!(kinds.contains(&"goto"), "{kinds:?}");
    // Same seed, same everything.
    let again = run(Method::Ours);
    assert_eq!(again.goals, ours.goals);
    assert_eq!(again.trace, ours.trace);
}

#[test]
fn methods_run_together_run_as_they_do_alone() {
    let m = common::models();
    let (house, seq) = house();
    let backends = m.backends();
    let cfg = Config::default();
    let mut uncached = Config::default();
    uncached.robot.frame_cache_views = 0;
    let alone = |method, cfg: &Config| {
        run_sequence(seq, &house.graph, &house.nav, cfg, method, backends).expect("runs")
    };
    // Ours all the way, no-update for its first goal: they share the views of goal 1.
    let together = oon_bench::run_methods(
        seq,
        &house.graph,
        &house.nav,
        &cfg,
        &[(Method::Ours, usize::MAX), (Method::NoUpdate, 1)],
        backends,
    )
    .expect("runs");
    let ours = alone(Method::Ours, &uncached);
    assert_eq!(together[0].method, Method::Ours);
    assert_eq!(together[0].goals, ours.goals);
    assert_eq!(together[0].trace, ours.trace);
    assert_eq!(together[0].paths, ours.paths);
    let no_update = alone(Method::NoUpdate, &cfg);
    assert_eq!(together[1].goals, no_update.goals[..1]);
    assert_eq!(together[1].paths, no_update.paths[..1]);
}

#[test]
fn no_update_never_changes_its_graph_and_reset_each_goal_adapts_within_a_goal() {
    let m = common::models();
    let (house, seq) = house();
    let backends = m.backends();
    let cfg = Config::default();
    let runs = oon_bench::run_methods(
        seq,
        &house.graph,
        &house.nav,
        &cfg,
        &[
            (Method::NoUpdate, usize::MAX),
            (Method::ResetEachGoal, usize::MAX),
        ],
        backends,
    )
    .expect("runs");
    let outcomes = |run: &oon_bench::SequenceRun| -> Vec<(usize, usize, usize, usize)> {
        run.trace
            .iter()
            .filter_map(|t| match t {
                TraceRecord::Outcome {
                    observations,
                    added,
                    removed,
                    verified,
                    ..
                } => Some((*observations, added.len(), removed.len(), verified.len())),
                _ => None,
            })
            .collect()
    };
    // The paper's no-update: it looked (the targets were moved after the scan) and verified
    // what it saw, yet its graph is the scan's, unchanged.
    let no_update = outcomes(&runs[0]);
    assert!(
        no_update.iter().map(|o| o.0).sum::<usize>() > 0,
        "it observed"
    );
    assert!(
        no_update.iter().any(|o| o.3 > 0),
        "it verified: {no_update:?}"
    );
    assert!(
        no_update.iter().all(|o| o.1 == 0 && o.2 == 0),
        "{no_update:?}"
    );
    assert!(runs[0].graph == house.graph, "no-update changed its graph");
    // reset-each-goal adapts within a goal: objects added or removed on the way.
    let reset = outcomes(&runs[1]);
    assert!(reset.iter().any(|o| o.1 + o.2 > 0), "{reset:?}");
    assert!(
        runs[1].graph != house.graph,
        "reset-each-goal kept the scan's graph"
    );
}

/// A commonsense backend for this test that names a carrier that does not exist.
struct FakeOutOfRange<'a>(&'a dyn Commonsense);
impl Commonsense for FakeOutOfRange<'_> {
    fn name(&self) -> &str {
        "out-of-range"
    }
    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError> {
        self.0.is_carrier(captions)
    }
    fn rank_carriers_in_room(
        &self,
        t: &str,
        c: &[Vec<String>],
        room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        self.0.rank_carriers_in_room(t, c, room)
    }
    fn choose_carrier(&self, _: &str, c: &[Vec<String>]) -> Result<usize, CommonsenseError> {
        Ok(c.len() + 10)
    }
    fn room_type(&self, o: &[&str], r: &[String]) -> Result<usize, CommonsenseError> {
        self.0.room_type(o, r)
    }
}

fn text_goal(text: &str) -> Goal {
    Goal {
        input: GoalInput::Text(text.to_owned()),
        look: GoalLook::from_words(text, &[]),
        resting_on: None,
    }
}

fn decisions(trace: &[TraceRecord]) -> Vec<(&'static str, Reason, Option<String>, Vec<u32>)> {
    trace
        .iter()
        .filter_map(|t| match t {
            TraceRecord::Decision {
                action,
                reason,
                picker_failure,
                unreachable,
                ..
            } => Some((
                action.kind.name(),
                *reason,
                picker_failure.clone(),
                unreachable.clone(),
            )),
            _ => None,
        })
        .collect()
}

/// One goal with `method` from `start` in `scene`, on the house's grid: how it ended, the
/// trace, and the graph afterwards.
fn run_one(
    cfg: &Config,
    method: Method,
    commonsense: &dyn Commonsense,
    graph: Crsg,
    scene: &Scene,
    start: RobotPose,
    goal: &str,
) -> (GoalEnd, Vec<TraceRecord>, Crsg) {
    let m = common::models();
    let (house, _) = house();
    let models = Models {
        text: m.encoder.as_ref(),
        image: None,
        commonsense,
        image_check: None,
    };
    let mut nav = Navigator::new(cfg, method, models, &house.nav.grid, graph, 1);
    let mut robot =
        SimRobot::new(scene, &house.nav, &cfg.robot, &cfg.perception, start).expect("placed");
    let (end, _) = run_goal(&mut nav, &mut robot, text_goal(goal)).expect("runs");
    (end, nav.take_trace(), nav.graph().clone())
}

#[test]
fn goals_that_cannot_be_found_and_bad_answers_end_cleanly() {
    let mut cfg = Config::default();
    cfg.nav.max_actions = 3;
    let m = common::models();
    let (house, seq) = house();
    let start = RobotPose {
        position_in_world: seq.start_in_world,
        yaw: seq.start_yaw,
    };
    let prior: &dyn Commonsense = &m.prior;

    // A goal the house has nothing like: no target, no candidates, it explores and gives up.
    let (end, trace, _) = run_one(
        &cfg,
        Method::Ours,
        prior,
        house.graph.clone(),
        &house.scene,
        start,
        "the saxophone",
    );
    assert_eq!(end.found, None);
    assert_eq!(end.reason, EndReason::ActionLimit);
    assert!(
        matches!(&trace[0], TraceRecord::Goal { target: None, candidates, .. } if candidates.is_empty()),
        "{:?}",
        trace[0]
    );
    assert!(decisions(&trace).iter().all(|d| d.0 == "explore"));

    // A carrier no path reaches (outside the house): set aside, never chosen.
    let mut graph = house.graph.clone();
    let mut far = graph.carriers().next().expect("a carrier").clone();
    far.id = graph.objects.iter().map(|o| o.id).max().unwrap_or(0) + 1;
    far.bbox.center = Vec3::new(500.0, 500.0, far.bbox.center.z);
    graph.objects.push(far.clone());
    let goal = seq.goals[0]
        .text
        .clone()
        .unwrap_or_else(|| "a mug".to_owned());
    let (_, trace, _) = run_one(
        &cfg,
        Method::OnlyCarriersLlm,
        prior,
        graph,
        &house.scene,
        start,
        &goal,
    );
    let d = decisions(&trace);
    assert!(d.iter().all(|d| d.3.contains(&far.id)), "{d:?}");

    // A commonsense answer naming no carrier: the nearest carrier, with the reason kept.
    let bad = FakeOutOfRange(prior);
    let (_, trace, _) = run_one(
        &cfg,
        Method::OnlyCarriersLlm,
        &bad,
        house.graph.clone(),
        &house.scene,
        start,
        &goal,
    );
    let d = decisions(&trace);
    assert!(!d.is_empty());
    for (kind, reason, failure, _) in &d {
        assert_eq!((*kind, *reason), ("explore", Reason::NearestFallback));
        assert!(
            failure
                .as_deref()
                .is_some_and(|f| f.contains("out-of-range")),
            "{failure:?}"
        );
    }

    // A target removed from the house: the robot checks where the graph has it, sees it is
    // gone, and the graph forgets it; the goal fails rather than "finding" it.
    // (A goal's target the scan's graph holds, asked for by its node's own caption: what
    // perception made of the targets under the house's lights may not match the goals' words.)
    let (target_id, text) = seq
        .goals
        .iter()
        .find_map(|g| {
            let node = house
                .graph
                .objects
                .iter()
                .find(|o| o.source_id.as_deref() == Some(g.target_id.as_str()))?;
            let caption = &node.captions.first()?.text;
            // A caption no other object's top caption shares, so the node is the one asked for.
            let unique = house
                .graph
                .objects
                .iter()
                .filter(|o| o.captions.first().is_some_and(|c| &c.text == caption))
                .count()
                == 1;
            unique.then(|| (g.target_id.clone(), format!("the {caption}")))
        })
        .expect("a goal whose target the graph holds");
    let target_id = &target_id;
    let mut scene = house.scene.clone();
    let was = scene.object(target_id).expect("in the scan").bbox.center;
    Dynamics::new(&m.priors)
        .remove_item(&mut scene, target_id)
        .expect("removed");
    // Starting next to where it was, so that its listed place is the first thing checked.
    let near = house
        .nav
        .nearest_free(was.truncate(), 1.5)
        .expect("a free cell near it");
    let near = RobotPose {
        position_in_world: house.nav.grid.cell_center(near),
        yaw: 0.0,
    };
    let (end, trace, graph) = run_one(
        &cfg,
        Method::Ours,
        prior,
        house.graph.clone(),
        &scene,
        near,
        &text,
    );
    let TraceRecord::Goal {
        target: Some(listed),
        ..
    } = &trace[0]
    else {
        panic!("the scan's graph lists the target: {:?}", trace[0]);
    };
    let first = trace.iter().find_map(|t| match t {
        TraceRecord::Decision { action, .. } => Some(action.clone()),
        _ => None,
    });
    assert_eq!(
        first.map(|a| (a.kind.name(), a.id)),
        Some(("goto", Some(*listed)))
    );
    assert!(
        graph.object(*listed).is_none(),
        "seen gone, removed from the graph: {end:?}"
    );
    let found_source = end
        .found
        .and_then(|f| graph.object(f))
        .and_then(|o| o.source_id.clone());
    assert_ne!(found_source.as_deref(), Some(target_id.as_str()));
}

/// A fake image encoder for this test: the mean colour of the crop as a feature.
struct FakeClip;
impl oon_core::ImageEncoder for FakeClip {
    fn dim(&self) -> usize {
        3
    }
    fn encode_images(
        &self,
        images: &[oon_core::RgbImageRef<'_>],
    ) -> Result<Vec<oon_core::Embedding>, oon_core::EmbedError> {
        Ok(images
            .iter()
            .map(|im| {
                let n = im.pixels.len().max(1) as f32;
                let mut f = [0.0f32; 3];
                for p in im.pixels {
                    for c in 0..3 {
                        f[c] += f32::from(p[c]) / n;
                    }
                }
                f.to_vec()
            })
            .collect())
    }
}

#[test]
fn image_goals_go_by_clip_when_an_image_encoder_is_given_else_by_captions() {
    let cfg = Config::default();
    let (house, _) = house();
    let m = common::models();
    // The first sequence of this house with an image goal.
    let (seq, i) = (1..20)
        .find_map(|seed| {
            let s = TaskGenerator::new(&cfg.tasks, &cfg.robot, &m.priors)
                .generate(&house.scene, &house.nav, seed)
                .ok()?;
            let i = s
                .goals
                .iter()
                .position(|g| g.kind == oon_sim::GoalKind::Image)?;
            Some((s, i))
        })
        .expect("an image goal");
    let by_captions = oon_bench::goal_input(&seq, i, &cfg, None).expect("recognised");
    assert!(matches!(by_captions.input, GoalInput::ImageCaptions(ref c) if !c.is_empty()));
    let by_clip = oon_bench::goal_input(&seq, i, &cfg, Some(&FakeClip)).expect("recognised");
    assert!(matches!(by_clip.input, GoalInput::ImageClip(ref f) if f.len() == 3));
    assert_eq!(
        by_clip.look, by_captions.look,
        "the same picture either way"
    );
    assert!(by_clip.look.picture.is_some() && by_clip.look.colour_rgb.is_some());
}

/// Counts its calls and answers as the colour check does.
struct CountingCheck {
    inner: ColourCheck,
    calls: std::sync::atomic::AtomicUsize,
}

impl oon_nav::ImageCheck for CountingCheck {
    fn name(&self) -> &str {
        "counting"
    }

    fn score_view(&self, goal: &GoalLook, seen: &oon_nav::SeenView<'_>) -> Option<f32> {
        self.calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.score_view(goal, seen)
    }
}

#[test]
fn the_image_check_looks_once_per_object_and_visit() {
    let cfg = Config::default();
    let m = common::models();
    let (house, seq) = house();
    let check = CountingCheck {
        inner: ColourCheck::new(&cfg.nav),
        calls: std::sync::atomic::AtomicUsize::new(0),
    };
    let run = run_sequence(
        seq,
        &house.graph,
        &house.nav,
        &cfg,
        Method::Ours,
        oon_nav::Models {
            text: m.encoder.as_ref(),
            image: None,
            commonsense: &m.prior,
            image_check: Some(&check),
        },
    )
    .expect("runs");
    // Every object verified on an explored carrier was looked at exactly once that visit.
    let verified: usize = run
        .trace
        .iter()
        .map(|t| match t {
            TraceRecord::Outcome { verified, .. } => verified.len(),
            _ => 0,
        })
        .sum();
    let calls = check.calls.load(std::sync::atomic::Ordering::Relaxed);
    assert!(verified > 0, "something was verified");
    assert_eq!(calls, verified);
    let observations: usize = run
        .trace
        .iter()
        .map(|t| match t {
            TraceRecord::Outcome { observations, .. } => *observations,
            _ => 0,
        })
        .sum();
    assert!(
        calls < observations,
        "{calls} calls for {observations} frames"
    );
}

#[test]
fn object_queries_of_each_kind_are_answered_by_each_method_and_judged() {
    use oon_bench::{QueryAnswer, QueryMethod, judge, run_queries};
    use oon_sim::{QueryKind, object_queries};
    let (house, _) = house();
    let cfg = Config::default();
    let m = common::models();
    let mapped: std::collections::BTreeSet<String> = house
        .graph
        .objects
        .iter()
        .filter_map(|o| o.source_id.clone())
        .collect();
    let queries = object_queries(&house.scene, &mapped, 4, 7);
    assert_eq!(
        queries,
        object_queries(&house.scene, &mapped, 4, 7),
        "seeded"
    );
    for kind in QueryKind::ALL {
        let n = queries.iter().filter(|q| q.kind == kind).count();
        assert!((1..=4).contains(&n), "{kind:?}: {n} queries");
    }
    for q in &queries {
        assert!(!q.accepted.is_empty(), "{q:?}");
        for id in &q.accepted {
            let o = house.scene.object(id).expect("a scene object");
            assert!(o.pickupable && mapped.contains(id), "{q:?}");
        }
        if matches!(q.kind, QueryKind::Instance | QueryKind::Relational) {
            assert_eq!(q.accepted.len(), 1, "{q:?}");
        }
    }
    let answer_all = || {
        run_queries(
            &house.scene,
            &house.graph,
            &queries,
            m.encoder.as_ref(),
            &cfg.query,
            &oon_config::PaperConfig {
                feature_grid_cell_m: 0.05,
                place_tolerance_m: 0.1,
                ..cfg.paper.clone()
            },
        )
        .expect("answers")
    };
    let records = answer_all();
    assert_eq!(records.len(), queries.len() * QueryMethod::ALL.len());
    assert_eq!(records, answer_all(), "deterministic");
    for r in &records {
        let q = queries.iter().find(|q| q.text == r.query).expect("asked");
        assert_eq!(r.success, judge(&r.answer, q, &house.scene, 0.1));
        match (r.method, &r.answer) {
            // The VLMaps-style grid answers nothing when no cell's argmax is the category.
            (QueryMethod::Vlmap, QueryAnswer::Place(_) | QueryAnswer::Nothing)
            | (QueryMethod::Ours | QueryMethod::ConceptGraph, QueryAnswer::Object { .. }) => {}
            other => panic!("{other:?}"),
        }
    }
    // Ours answers semantic queries from the map it was built from.
    let ours_semantic: Vec<bool> = records
        .iter()
        .filter(|r| r.method == QueryMethod::Ours && r.kind == QueryKind::Semantic)
        .map(|r| r.success)
        .collect();
    assert!(
        ours_semantic.iter().filter(|s| **s).count() * 2 >= ours_semantic.len(),
        "{records:#?}"
    );
    // The judge: a place is right inside a right object's footprint, not far from it.
    let q = &queries[0];
    let o = house.scene.object(&q.accepted[0]).expect("object");
    let inside = QueryAnswer::Place(o.bbox.center.truncate().to_array());
    let far = QueryAnswer::Place([o.bbox.center.x + 50.0, o.bbox.center.y]);
    assert!(judge(&inside, q, &house.scene, 0.1));
    assert!(!judge(&far, q, &house.scene, 0.1));
    let right = QueryAnswer::Object {
        map_id: 0,
        source_id: Some(q.accepted[0].clone()),
    };
    let wrong = QueryAnswer::Object {
        map_id: 0,
        source_id: Some("not-in-the-scene".to_owned()),
    };
    assert!(judge(&right, q, &house.scene, 0.1));
    assert!(!judge(&wrong, q, &house.scene, 0.1));
    assert!(!judge(&QueryAnswer::Nothing, q, &house.scene, 0.1));
}

#[test]
fn a_category_goal_is_not_met_by_one_out_of_reach_while_others_may_be_reachable() {
    // One object of a kind the house holds several of is put in the middle of the widest
    // carrier, where no free cell is within `nav.reach_m` of it (the middle of a bed); the
    // robot starts beside that carrier and is asked for "a <kind>". Perfect perception for
    // the robot, so that what it sees is not what this test is about.
    let mut cfg = Config::default();
    cfg.perception.perfect = true;
    let m = common::models();
    let (house, _) = house();
    let mut scene = house.scene.clone();
    // The carrier top's points (on a 0.1 m lattice) no free cell is within reach of, the
    // widest such carrier's first.
    let out_of_reach = |p: glam::Vec2| house.nav.nearest_free(p, cfg.nav.reach_m + 0.25).is_none();
    let (widest, spot) = scene
        .objects
        .iter()
        .filter(|c| {
            c.parent.is_none()
                && scene
                    .objects
                    .iter()
                    .any(|o| o.parent.as_deref() == Some(c.id.as_str()))
        })
        .filter_map(|c| {
            let b = c.bbox.aabb();
            let (nx, ny) = ((b.size().x / 0.1) as i32, (b.size().y / 0.1) as i32);
            let spot = (0..=ny)
                .flat_map(|y| (0..=nx).map(move |x| (x, y)))
                .map(|(x, y)| b.min.truncate() + glam::Vec2::new(x as f32, y as f32) * 0.1)
                .find(|p| {
                    c.bbox.distance_to_point(p.extend(c.bbox.center.z)) == 0.0 && out_of_reach(*p)
                })?;
            Some((c.clone(), spot))
        })
        .max_by(|a, b| {
            let area = |o: &oon_sim::SceneObject| o.bbox.size().x * o.bbox.size().y;
            area(&a.0).total_cmp(&area(&b.0)).then(b.0.id.cmp(&a.0.id))
        })
        .expect("a carrier top no free cell reaches");
    let carried: Vec<&oon_sim::SceneObject> = scene
        .objects
        .iter()
        .filter(|o| o.parent.is_some() && o.parent.as_deref() != Some(widest.id.as_str()))
        .collect();
    let kind = carried
        .iter()
        .map(|o| o.object_type.as_str())
        .find(|t| carried.iter().filter(|o| o.object_type == *t).count() >= 3)
        .expect("a kind of three or more")
        .to_owned();
    let moved = carried
        .iter()
        .find(|o| o.object_type == kind)
        .expect("one of the kind")
        .id
        .clone();
    let o = scene
        .objects
        .iter_mut()
        .find(|o| o.id == moved)
        .expect("there");
    o.bbox.center =
        spot.extend(widest.bbox.center.z + widest.bbox.half_extents.z + o.bbox.half_extents.z);
    o.parent = Some(widest.id.clone());
    o.room = widest.room.clone();
    let beside = house
        .nav
        .nearest_free(widest.bbox.center.truncate(), 3.0)
        .expect("a free cell beside it");
    let start = RobotPose {
        position_in_world: house.nav.grid.cell_center(beside),
        yaw: 0.0,
    };
    let text = format!("a {}", oon_core::names::type_phrase(&kind));
    let prior: &dyn Commonsense = &m.prior;
    let models = Models {
        text: m.encoder.as_ref(),
        image: None,
        commonsense: prior,
        image_check: None,
    };
    let mut nav = Navigator::new(
        &cfg,
        Method::Ours,
        models,
        &house.nav.grid,
        house.graph.clone(),
        1,
    );
    let mut robot =
        SimRobot::new(&scene, &house.nav, &cfg.robot, &cfg.perception, start).expect("placed");
    let (end, _) = run_goal(&mut nav, &mut robot, text_goal(&text)).expect("runs");
    let found = end
        .found
        .and_then(|f| nav.graph().object(f))
        .unwrap_or_else(|| panic!("{text}: found nothing: {end:?}"));
    let at = oon_nav::Robot::pose(&robot).position_in_world;
    assert_ne!(found.source_id.as_deref(), Some(moved.as_str()), "{text}");
    assert!(
        found.bbox.distance_to_point(at.extend(found.bbox.center.z)) <= cfg.nav.reach_m + 0.1,
        "{text}: accepted {:?} from {at}",
        found.caption()
    );
}
