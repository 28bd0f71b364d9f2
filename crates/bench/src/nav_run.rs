//! Navigation experiments in the simulator: a task sequence run by one method, goal by goal,
//! with the house changing between goals, scored against the truth (success within the
//! success radius of the true instance — of any object of its category for a category goal
//! ([`goal_objects`]) — SPL against the geodesic shortest path to the nearest of them).

use glam::Vec2;
use oon_config::Config;
use oon_core::ImageEncoder;
use oon_crsg::{Crsg, Layer};
use oon_geom::plan::FieldCache;
use oon_nav::TraceRecord;
use oon_nav::{
    Action, DerivationCache, EndReason, Goal, GoalInput, GoalLook, GoalWatch, LookupPath, Method,
    Models, NavError, Navigator, Observation, Robot, RobotPose, RunError, Traversal,
    run_goal_watched,
};
use oon_sim::{
    FrameCache, GoalKind, NavGrid, Scene, SceneObject, SimRobot, SimRobotError, TaskSequence,
};

use crate::failure::{self, Failure, FailureStage, GoalCourse, VisitRecord};
use serde::{Deserialize, Serialize};

/// Why a run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum NavRunError {
    /// The robot could not be placed.
    #[error(transparent)]
    Robot(#[from] SimRobotError),
    /// The navigator failed.
    #[error(transparent)]
    Nav(#[from] NavError),
    /// The simulated robot failed (writing a recording it was asked to keep).
    #[error(transparent)]
    File(#[from] oon_config::files::FileError),
}

impl From<RunError<oon_config::files::FileError>> for NavRunError {
    fn from(e: RunError<oon_config::files::FileError>) -> Self {
        match e {
            RunError::Nav(e) => Self::Nav(e),
            RunError::Robot(e) => Self::File(e),
        }
    }
}

/// One goal's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalResult {
    /// The goal as given (text, or the image goal's caption; the target's label when the
    /// picture showed nothing recognisable).
    pub goal: String,
    /// Text, relational, image or category (its level: [`GoalKind::level`]).
    pub kind: GoalKind,
    /// Stopped, having found an object, within the success radius of the true target (of
    /// any object of its category in the house, for a category goal): the headline success,
    /// as Habitat's.
    pub success: bool,
    /// [`success`](Self::success) and the graph node the robot accepted was made of the true
    /// target, or of an object of its category for a category goal (its ground-truth
    /// `source_id`, read for scoring only); the oracle's is its
    /// `success`.
    pub instance_success: bool,
    /// Distance travelled, metres.
    pub path_length: f32,
    /// Geodesic shortest path from the goal's start to within the success radius, metres.
    pub shortest_path: f32,
    /// `S · l / max(p, l)`.
    pub spl: f32,
    /// Explore actions taken.
    pub explorations: usize,
    /// All actions taken.
    pub actions: usize,
    /// Where the robot stopped, world x–y.
    pub stopped_at: [f32; 2],
    /// The scene object to find.
    pub target_true_id: String,
    /// The graph node the robot declared found, if any (for `no-update`, a node of the
    /// visit's view of the scan's graph).
    pub target_found_id: Option<u32>,
    /// The scene object the robot stopped within the success radius of, among those the goal
    /// counts ([`goal_objects`]; the nearest when several), if any.
    #[serde(default)]
    pub reached_id: Option<String>,
    /// How the goal ended (`None` for the oracle, or an image goal nothing was recognised in).
    pub ended: Option<EndReason>,
    /// How the goal was looked up.
    pub lookup: Option<LookupPath>,
    /// For a failed goal, the first stage that lost the target ([`failure::diagnose`];
    /// from ground truth the method never sees); `None` for a success and the oracle.
    #[serde(default)]
    pub failure: Option<Failure>,
}

/// A sequence run by one method.
#[derive(Debug, Clone)]
pub struct SequenceRun {
    /// The method.
    pub method: Method,
    /// Per goal, in order.
    pub goals: Vec<GoalResult>,
    /// The robot's path per goal, world x–y.
    pub paths: Vec<Vec<Vec2>>,
    /// Per goal, the node the navigator accepted as it was when the goal ended: where it
    /// stood (world x–y) and its caption (later goals may move or drop it from the graph).
    pub accepted: Vec<Option<(Vec2, String)>>,
    /// The decision trace.
    pub trace: Vec<TraceRecord>,
    /// The graph at the end.
    pub graph: Crsg,
}

/// One run's rates over its goals: the share met (SR), the share met by the very instance
/// asked for, and the mean SPL; 0 for a run with no goals.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunRates {
    /// Success rate.
    pub sr: f32,
    /// Instance success rate.
    pub instance_sr: f32,
    /// Mean success weighted by path length.
    pub spl: f32,
}

impl SequenceRun {
    /// Its [`RunRates`].
    pub fn rates(&self) -> RunRates {
        let n = self.goals.len().max(1) as f32;
        let share =
            |met: fn(&GoalResult) -> bool| self.goals.iter().filter(|g| met(g)).count() as f32 / n;
        RunRates {
            sr: share(|g| g.success),
            instance_sr: share(|g| g.instance_success),
            spl: self.goals.iter().map(|g| g.spl).sum::<f32>() / n,
        }
    }
}

/// A robot that remembers where it went.
struct Tracked<'r, R> {
    inner: &'r mut R,
    path: Vec<Vec2>,
}

impl<R: Robot> Robot for Tracked<'_, R> {
    type Error = R::Error;
    fn pose(&self) -> RobotPose {
        self.inner.pose()
    }
    fn move_along(&mut self, path_in_world: &[Vec2]) -> Result<Traversal, Self::Error> {
        let t = self.inner.move_along(path_in_world)?;
        if t.reached {
            self.path.extend_from_slice(path_in_world);
        } else {
            self.path.push(self.inner.pose().position_in_world);
        }
        Ok(t)
    }
    fn observe(&mut self) -> Result<Observation, Self::Error> {
        self.inner.observe()
    }
    fn look_around(&mut self, steps: usize) -> Result<Vec<Observation>, Self::Error> {
        self.inner.look_around(steps)
    }
    fn look_at(&mut self, point_in_world: glam::Vec3) -> Result<Observation, Self::Error> {
        self.inner.look_at(point_in_world)
    }
}

/// Goal `i` of `seq` as the robot is given it: the text, or the goal picture — its CLIP
/// feature when `image` is given, else what the segmenter + captioner made of it (its
/// captions) — with the target's pixels for the colour check: the object in the middle of
/// the picture (it was aimed at), else the largest. `None` when the picture shows nothing
/// recognisable.
pub fn goal_input(
    seq: &TaskSequence,
    i: usize,
    cfg: &Config,
    image: Option<&dyn ImageEncoder>,
) -> Option<Goal> {
    let g = seq.goals.get(i)?;
    if let Some(text) = &g.text {
        return Some(Goal {
            input: GoalInput::Text(text.clone()),
            look: GoalLook::from_words(text, &[]),
            resting_on: None,
        });
    }
    let p = seq.goal_picture(i, &cfg.robot, &cfg.perception)?;
    let d = p.target_detection()?;
    let description = d.captions.first()?.clone();
    let pixels: Vec<[u8; 3]> = d
        .mask
        .iter()
        .filter_map(|&px| p.rgb.get(px as usize).copied())
        .collect();
    let picture =
        oon_mapping::crop_rgb(p.width, p.height, &p.rgb, &d.mask, cfg.mapping.crop_padding);
    let mut in_target = vec![false; p.rgb.len()];
    for &px in &d.mask {
        if let Some(x) = in_target.get_mut(px as usize) {
            *x = true;
        }
    }
    let clip = image.and_then(|enc| match enc.encode_images(&[picture.view()]) {
        Ok(mut f) => f.pop(),
        Err(e) => {
            tracing::warn!(%e, "CLIP failed on the goal picture: its captions are used");
            None
        }
    });
    let input = match clip {
        Some(f) => GoalInput::ImageClip(f),
        None => GoalInput::ImageCaptions(d.captions.clone()),
    };
    let resting_on = p
        .support_detection()
        .and_then(|s| s.captions.first().cloned());
    Some(Goal {
        input,
        resting_on,
        look: GoalLook::from_picture(
            &description,
            &pixels,
            oon_nav::verify::frame_white(&p.rgb, |px| in_target[px], cfg.nav.colour_white_quantile),
            picture,
        ),
    })
}

/// Records, for [`failure::diagnose`], what each visit of a goal left ([`VisitRecord`]): the
/// carrier it explored, how many of its frames one-frame fusion or the visit's pooling made
/// an object of `counted` of (where it stands in `scene`), the nodes of the navigator's graph
/// that are one, and their verification scores.
struct VisitWatch<'s> {
    scene: &'s Scene,
    counted: &'s [&'s str],
    visits: Vec<VisitRecord>,
    fused_frames: u32,
    /// The caption of the node the lookup took for the target.
    looked_up: Option<String>,
}

impl GoalWatch for VisitWatch<'_> {
    fn observed(&mut self, navigator: &Navigator<'_>, _observation: &Observation) {
        let made = navigator.last_fused();
        if !failure::nodes_of(made, self.scene, self.counted).is_empty()
            || !failure::nodes_of(navigator.last_pooled(), self.scene, self.counted).is_empty()
        {
            self.fused_frames += 1;
        }
    }

    fn started(&mut self, _navigator: &Navigator<'_>, trace: &[TraceRecord]) {
        self.looked_up = trace.iter().find_map(|r| match r {
            TraceRecord::Goal { target_caption, .. } => target_caption.clone(),
            _ => None,
        });
    }

    fn concluded(&mut self, navigator: &Navigator<'_>, action: Action, trace: &[TraceRecord]) {
        let graph = navigator.concluded_graph();
        let object_nodes = failure::object_nodes(graph, self.scene, self.counted);
        let scores = trace
            .iter()
            .filter_map(|r| match r {
                TraceRecord::Outcome { verified, .. } => Some(verified),
                _ => None,
            })
            .flatten()
            .filter(|(id, _)| object_nodes.iter().any(|n| n.0 == *id))
            .map(|(id, s)| {
                let node = graph.object(*id);
                let caption = node.map_or("", |o| o.caption());
                let on = node
                    .and_then(|o| graph.object(o.carrier?))
                    .map_or("", |c| c.caption());
                (*s, format!("{caption:?} on {on:?}"))
            })
            .collect();
        self.visits.push(VisitRecord {
            explored: action.explored_carrier(),
            fused_frames: std::mem::take(&mut self.fused_frames),
            object_nodes,
            scores,
        });
    }
}

/// The objects of `scene` that goal `g` counts as reached: the target alone for an instance
/// goal; the target and every other object of its category in the house when the goal is
/// given (its `distractor_ids`) for a category goal.
pub fn goal_objects<'s>(scene: &'s Scene, g: &oon_sim::TaskGoal) -> Vec<&'s SceneObject> {
    scene.objects.iter().filter(|o| g.counts(&o.id)).collect()
}

/// The one of `objects` whose footprint is nearest to `at`, if within `radius_m`.
pub fn reached_object<'s>(
    objects: &[&'s SceneObject],
    at: Vec2,
    radius_m: f32,
) -> Option<&'s SceneObject> {
    objects
        .iter()
        .map(|o| (*o, NavGrid::footprint_distance(&o.bbox, at)))
        .filter(|(_, d)| *d <= radius_m)
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.id.cmp(&b.0.id)))
        .map(|(o, _)| o)
}

/// Runs `seq` with `method` from the graph `graph` built from the scan, on the scanned
/// house's navigable grid `nav`. The house changes before each goal as the sequence says;
/// the robot starts each goal where it stopped the last one. The sequence's seed seeds the
/// method's random choices.
pub fn run_sequence(
    seq: &TaskSequence,
    graph: &Crsg,
    nav: &NavGrid,
    cfg: &Config,
    method: Method,
    models: Models<'_>,
) -> Result<SequenceRun, NavRunError> {
    let mut runs = run_methods(seq, graph, nav, cfg, &[(method, usize::MAX)], models)?;
    Ok(runs.remove(0))
}

/// Runs `seq` with several methods, each for its first `goals` goals, goal by goal: every
/// method does goal 1, then every method still going does goal 2, and so on. The robots of
/// one goal share a [`FrameCache`] (the house does not change within a goal), so a view one
/// method has seen is not rendered and perceived again for the next, and its navigators a
/// [`DerivationCache`], so it is not featurised and fused again either; all share a
/// [`FieldCache`] of the grid's geodesic fields; each run is the same as [`run_sequence`] of
/// its method alone. Runs come in the order of `methods`.
pub fn run_methods(
    seq: &TaskSequence,
    graph: &Crsg,
    nav: &NavGrid,
    cfg: &Config,
    methods: &[(Method, usize)],
    models: Models<'_>,
) -> Result<Vec<SequenceRun>, NavRunError> {
    let start = RobotPose {
        position_in_world: seq.start_in_world,
        yaw: seq.start_yaw,
    };
    let fields = FieldCache::new(&nav.grid, cfg.grid.field_cache_fields);
    let derivations = DerivationCache::new(cfg, &models);
    let mut runs: Vec<MethodRun<'_>> = methods
        .iter()
        .map(|&(method, goals)| MethodRun {
            method,
            goals_wanted: goals,
            navigator: Navigator::new(cfg, method, models, &nav.grid, graph.clone(), seq.seed)
                .with_field_cache(&fields)
                .with_derivation_cache(&derivations),
            pose: start,
            goals: Vec::new(),
            paths: Vec::new(),
            accepted: Vec::new(),
        })
        .collect();
    for (i, g) in seq.goals.iter().enumerate() {
        let Some(scene) = seq.scene_at(i) else {
            break;
        };
        if runs.iter().all(|r| r.goals_wanted <= i) {
            break;
        }
        let given = goal_input(seq, i, cfg, models.image);
        let cache = FrameCache::new(scene, cfg.robot.frame_cache_views);
        // Its views are the goal's: what was derived from the last goal's is not seen again.
        derivations.clear();
        let goal = GoalToRun {
            scene,
            given: given.as_ref(),
            goal: g,
        };
        for run in runs.iter_mut().filter(|r| r.goals_wanted > i) {
            run.goal(&goal, nav, cfg, &cache, &fields)?;
        }
    }
    Ok(runs
        .into_iter()
        .map(|mut r| SequenceRun {
            method: r.method,
            goals: r.goals,
            paths: r.paths,
            accepted: r.accepted,
            trace: r.navigator.take_trace(),
            graph: r.navigator.graph().clone(),
        })
        .collect())
}

/// One goal of a sequence, as every method is given it.
struct GoalToRun<'s> {
    scene: &'s oon_sim::Scene,
    given: Option<&'s Goal>,
    goal: &'s oon_sim::TaskGoal,
}

/// One method's run through a sequence, so far.
struct MethodRun<'a> {
    method: Method,
    goals_wanted: usize,
    navigator: Navigator<'a>,
    pose: RobotPose,
    goals: Vec<GoalResult>,
    paths: Vec<Vec<Vec2>>,
    accepted: Vec<Option<(Vec2, String)>>,
}

impl MethodRun<'_> {
    /// Runs the goal from where the robot stopped the last one, and scores it.
    fn goal(
        &mut self,
        goal: &GoalToRun<'_>,
        nav: &NavGrid,
        cfg: &Config,
        cache: &FrameCache<'_>,
        fields: &FieldCache<'_>,
    ) -> Result<(), NavRunError> {
        let (method, pose) = (self.method, self.pose);
        let g = goal.goal;
        let radius = cfg.tasks.success_radius_m;
        let counted = goal_objects(goal.scene, g);
        // The nearest of the objects the goal counts, by path.
        let shortest = nav
            .cached_field_from(pose.position_in_world, fields)
            .and_then(|field| {
                counted
                    .iter()
                    .filter_map(|o| {
                        let cell = nav.reach_cell(&o.bbox, radius, &field)?;
                        Some((cell, field.distance_m(cell) as f32))
                    })
                    .min_by(|a, b| {
                        a.1.total_cmp(&b.1)
                            .then((a.0.y, a.0.x).cmp(&(b.0.y, b.0.x)))
                    })
            });
        let mut sim = SimRobot::new(goal.scene, nav, &cfg.robot, &cfg.perception, pose)?
            .with_frame_cache(cache);
        let counted_ids: Vec<&str> = counted.iter().map(|o| o.id.as_str()).collect();
        if method == Method::Oracle {
            sim = sim.without_camera_on_the_way();
        } else {
            sim.log_sightings(&counted_ids);
        }
        let mut robot = Tracked {
            inner: &mut sim,
            path: vec![pose.position_in_world],
        };
        let description = goal
            .given
            .map_or_else(|| g.label.clone(), |g| g.look.description.clone());
        let mut watch = VisitWatch {
            scene: goal.scene,
            counted: &counted_ids,
            visits: Vec::new(),
            fused_frames: 0,
            looked_up: None,
        };
        let (found, ended, lookup, actions, explorations, travelled) = if method == Method::Oracle {
            let path = shortest
                .and_then(|(cell, _)| nav.path(pose.position_in_world, nav.grid.cell_center(cell)))
                .map(|p| p.points_in_world(&nav.grid))
                .unwrap_or_default();
            let t = robot.move_along(&path)?;
            (None, None, None, 1, 0, t.distance_m)
        } else {
            match goal.given {
                Some(given) => {
                    let (end, travelled) = run_goal_watched(
                        &mut self.navigator,
                        &mut robot,
                        given.clone(),
                        &mut watch,
                    )?;
                    (
                        end.found,
                        Some(end.reason),
                        Some(end.lookup),
                        end.actions,
                        end.explorations,
                        travelled,
                    )
                }
                None => (None, None, None, 0, 0, 0.0),
            }
        };
        self.pose = robot.pose();
        self.paths.push(std::mem::take(&mut robot.path));
        // The accepted node, in the graph the visit that accepted it was matched into.
        let accepted_node = found.and_then(|id| self.navigator.seen_graph().object(id));
        self.accepted
            .push(accepted_node.map(|o| (o.bbox.center.truncate(), o.caption().to_owned())));
        let at = self.pose.position_in_world;
        let reached = reached_object(&counted, at, radius);
        let declared = method == Method::Oracle || found.is_some();
        let success = reached.is_some() && declared;
        // The accepted node's ground truth, for scoring only: the target itself (any object
        // of its category for a category goal).
        let accepted_truth = accepted_node.and_then(|o| o.source_id.as_deref());
        let instance_success = success
            && (method == Method::Oracle
                || counted
                    .iter()
                    .any(|o| accepted_truth == Some(o.id.as_str())));
        let failure = match (method, goal.given, sim.sightings()) {
            (Method::Oracle, ..) => None,
            (_, None, _) if !success => Some(Failure {
                stage: FailureStage::NotDetected,
                detail: "the goal picture shows nothing recognisable".to_owned(),
            }),
            (_, _, Some(sightings)) => {
                let accepted = accepted_node.map(|o| {
                    let caption = o.caption().to_owned();
                    let counts = o
                        .source_id
                        .as_deref()
                        .is_some_and(|s| counted_ids.contains(&s));
                    (caption, counts)
                });
                let stopped_from_m = counted
                    .iter()
                    .map(|o| NavGrid::footprint_distance(&o.bbox, at))
                    .fold(f32::INFINITY, f32::min);
                let resting_on = counted
                    .first()
                    .map(|o| resting_on(goal.scene, o, self.navigator.seen_graph()));
                failure::diagnose(&GoalCourse {
                    success,
                    ended,
                    accepted,
                    stopped_from_m,
                    sightings,
                    visits: &watch.visits,
                    success_score: cfg.nav.success_score,
                    looked_up: watch.looked_up.clone(),
                    resting_on,
                    scan_knew: Some(scan_knew(
                        self.navigator.scanned_graph(),
                        &counted_ids,
                        accepted_truth,
                    )),
                })
            }
            _ => None,
        };
        let l = shortest.map_or(f32::INFINITY, |s| s.1);
        let spl = match (success && l.is_finite(), travelled.max(l)) {
            (false, _) => 0.0,
            (true, longest) if longest <= 0.0 => 1.0, // already there, and stayed
            (true, longest) => l / longest,
        };
        self.goals.push(GoalResult {
            goal: description,
            kind: g.kind,
            success,
            instance_success,
            path_length: travelled,
            shortest_path: l,
            spl,
            explorations,
            actions,
            stopped_at: at.to_array(),
            target_true_id: g.target_id.clone(),
            target_found_id: found,
            reached_id: reached.map(|o| o.id.clone()),
            ended,
            lookup,
            failure,
        });
        Ok(())
    }
}

/// Where `object` rests, from ground truth, in words for a failure's detail: its carrier's
/// type and whether the graph has a carrier node made of it (`on a Dresser, carrier 12 of
/// the graph`; `on a Dresser, no carrier of the graph`; `on the floor`).
/// What the scan's graph `scanned` knew of the objects a goal counts (`counted`, by id) and
/// of the accepted node's object (`accepted`, its ground-truth id), in words.
fn scan_knew(scanned: &Crsg, counted: &[&str], accepted: Option<&str>) -> String {
    let describe = |id: &str| {
        scanned
            .objects
            .iter()
            .find(|n| n.source_id.as_deref() == Some(id))
            .map(|n| match n.carrier {
                Some(c) => format!("node {} {:?} on carrier {c}", n.id, n.caption()),
                None => format!("node {} {:?} on no carrier", n.id, n.caption()),
            })
    };
    let target = counted
        .iter()
        .find_map(|id| describe(id))
        .unwrap_or_else(|| "no node".to_owned());
    let accepted = match accepted {
        Some(id) => describe(id).unwrap_or_else(|| "no node".to_owned()),
        None => "no object".to_owned(),
    };
    format!("in the scan's graph the target was {target}, the accepted object {accepted}")
}

fn resting_on(scene: &Scene, object: &oon_sim::SceneObject, graph: &Crsg) -> String {
    let Some(parent) = object.parent.as_deref().and_then(|p| scene.object(p)) else {
        return "on the floor".to_owned();
    };
    let node = graph
        .objects
        .iter()
        .find(|n| n.source_id.as_deref() == Some(parent.id.as_str()));
    match node {
        Some(n) if n.layer == Layer::Carrier => {
            format!("on a {}, carrier {} of the graph", parent.object_type, n.id)
        }
        Some(n) => format!(
            "on a {}, node {} of the graph but no carrier",
            parent.object_type, n.id
        ),
        None => format!("on a {}, no node of the graph", parent.object_type),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::baseline_test_util::scene_mug as mug;

    #[test]
    fn a_runs_rates_are_shares_of_its_goals_and_zero_without_goals() {
        use crate::paired::tests::goal;
        let mut run = SequenceRun {
            method: Method::Ours,
            goals: vec![
                goal(true, 0.5),
                goal(false, 0.0),
                goal(true, 1.0),
                goal(true, 0.3),
            ],
            paths: Vec::new(),
            accepted: Vec::new(),
            trace: Vec::new(),
            graph: Crsg::new("test"),
        };
        run.goals[2].instance_success = false;
        let r = run.rates();
        assert_eq!((r.sr, r.instance_sr), (0.75, 0.5));
        assert!((r.spl - 0.45).abs() < 1e-6, "{}", r.spl);
        run.goals.clear();
        let none = run.rates();
        assert_eq!((none.sr, none.instance_sr, none.spl), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_wrong_accepts_detail_says_what_the_scans_graph_held() {
        let mut scanned = Crsg::new("test");
        let mut mug =
            crate::baseline_test_util::node(3, "red mug", glam::Vec3::ZERO, glam::Vec3::splat(0.1));
        mug.source_id = Some("Mug|1".to_owned());
        mug.carrier = Some(1);
        scanned.objects.push(mug);
        assert_eq!(
            scan_knew(&scanned, &["Mug|1"], Some("Mug|2")),
            "in the scan's graph the target was node 3 \"red mug\" on carrier 1, \
             the accepted object no node"
        );
        assert_eq!(
            scan_knew(&scanned, &["Mug|2"], Some("Mug|1")),
            "in the scan's graph the target was no node, \
             the accepted object node 3 \"red mug\" on carrier 1"
        );
    }

    #[test]
    fn a_category_goal_counts_a_distractor_of_its_category_an_instance_goal_does_not() {
        let mut scene = Scene::empty("test");
        scene.objects = vec![mug("Mug|1", 0.0), mug("Mug|2", 5.0)];
        let mut bowl = mug("Bowl|1", 5.2);
        bowl.object_type = "Bowl".to_owned();
        scene.objects.push(bowl);
        let mut goal = oon_sim::TaskGoal {
            kind: GoalKind::Category,
            text: Some("a mug".to_owned()),
            image_view: None,
            label: "the white mug".to_owned(),
            target_id: "Mug|1".to_owned(),
            distractor_ids: vec!["Mug|2".to_owned()],
            changes_before: Vec::new(),
        };
        // Stopped by the other mug (and the bowl): the category goal is reached.
        let at = Vec2::new(5.5, 0.0);
        let counted = goal_objects(&scene, &goal);
        assert_eq!(counted.len(), 2);
        let reached = reached_object(&counted, at, 1.0).map(|o| o.id.as_str());
        assert_eq!(reached, Some("Mug|2"));
        // The same stop for "the white mug": only the target counts.
        goal.kind = GoalKind::Text;
        let counted = goal_objects(&scene, &goal);
        assert_eq!(counted.len(), 1);
        assert_eq!(
            reached_object(&counted, at, 1.0).map(|o| o.id.as_str()),
            None
        );
        assert_eq!(
            reached_object(&counted, Vec2::new(0.5, 0.0), 1.0).map(|o| o.id.as_str()),
            Some("Mug|1")
        );
    }
}
