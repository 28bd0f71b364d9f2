//! Why a goal failed: the first stage of the pipeline that lost the target, named after the
//! goal from ground truth the method never sees — what the camera showed and perception
//! detected of the objects the goal counts ([`oon_sim::Sightings`]), the navigator's graph
//! after each visit, and how the goal ended.

use std::collections::BTreeMap;

use oon_crsg::{Crsg, ObjectNode};
use oon_nav::{EndReason, Method};
use oon_sim::{NavGrid, Scene, Sighting, Sightings};
use serde::{Deserialize, Serialize};

use crate::{GoalResult, RunRecord};

/// How near (x–y, metres) a graph node's centre must be to an object's footprint, as the
/// object stands now, to count as that object's node: a node left where the scan saw an
/// object that has since moved is not one.
pub const NEAR_OBJECT_M: f32 = 0.5;

/// The stages, in pipeline order (the letters of the failure table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureStage {
    /// (a) Never in the camera's view during the goal.
    NeverInView,
    /// (b) In view, never detected by perception.
    NotDetected,
    /// (c) Detected, but no frame's one-frame fusion made an object of it where it stands,
    /// nor did the visit's pooling of small detections (too few points, merged into another
    /// object).
    LostInFusion,
    /// (d) Fused, but never a node of the graph where it stands (adaptation adds objects only
    /// on a carrier of the graph), or a node on no carrier.
    NoCarrier,
    /// (e) Every visit that explored its node's carrier ended with no node of it on that
    /// carrier: crossed off unseen.
    CrossedOffUnseen,
    /// (f) Scored below σ2 on a visit, or on the explored carrier but not in that visit's
    /// frames (never scored).
    BelowThreshold,
    /// (g) Another object was accepted first.
    OtherAccepted,
    /// (h) Out of reach, or the action budget spent.
    OutOfReach,
}

impl FailureStage {
    /// Every stage, in pipeline order.
    pub const ALL: [FailureStage; 8] = [
        FailureStage::NeverInView,
        FailureStage::NotDetected,
        FailureStage::LostInFusion,
        FailureStage::NoCarrier,
        FailureStage::CrossedOffUnseen,
        FailureStage::BelowThreshold,
        FailureStage::OtherAccepted,
        FailureStage::OutOfReach,
    ];

    /// The stage's letter, (a)–(h).
    pub fn letter(self) -> char {
        (b'a' + Self::ALL.iter().position(|s| *s == self).unwrap_or(0) as u8) as char
    }

    /// A few words for tables.
    pub fn name(self) -> &'static str {
        match self {
            FailureStage::NeverInView => "never in view",
            FailureStage::NotDetected => "not detected",
            FailureStage::LostInFusion => "lost in fusion",
            FailureStage::NoCarrier => "on no carrier",
            FailureStage::CrossedOffUnseen => "carrier crossed off unseen",
            FailureStage::BelowThreshold => "below σ2",
            FailureStage::OtherAccepted => "other accepted",
            FailureStage::OutOfReach => "out of reach / budget",
        }
    }
}

/// A failed goal's stage, with what explains it (pixels and distance for (b), the accepted
/// caption for (g), the best score for (f), …).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The first stage that lost the target.
    pub stage: FailureStage,
    /// What the stage saw, in words.
    pub detail: String,
}

/// What one visit of a goal left: recorded by the runner after the navigator concluded it.
#[derive(Debug, Clone, PartialEq)]
pub struct VisitRecord {
    /// The carrier the visit explored (crossed off), if it explored one.
    pub explored: Option<u32>,
    /// Frames of the visit whose one-frame fusion, or the visit's pooling of small
    /// detections, made an object of one of the counted objects where it stands.
    pub fused_frames: u32,
    /// The nodes of the graph (as the navigator sees it) that are an object the goal counts,
    /// where it stands now ([`NEAR_OBJECT_M`]), with their carrier.
    pub object_nodes: Vec<(u32, Option<u32>)>,
    /// The verification scores of those nodes on this visit, each with the node's caption
    /// and its carrier's, in words (`"red mug" on "table"`).
    pub scores: Vec<(f32, String)>,
}

/// The nodes of `graph` made of one of `counted` (by their ground-truth `source_id`) whose
/// centre lies within [`NEAR_OBJECT_M`] of that object's footprint in `scene` as it is now,
/// with their carrier.
pub fn object_nodes(graph: &Crsg, scene: &Scene, counted: &[&str]) -> Vec<(u32, Option<u32>)> {
    nodes_of(&graph.objects, scene, counted)
}

/// [`object_nodes`] among `nodes` (a graph's, or the objects one frame's fusion made).
pub fn nodes_of(nodes: &[ObjectNode], scene: &Scene, counted: &[&str]) -> Vec<(u32, Option<u32>)> {
    let now: BTreeMap<&str, &oon_sim::SceneObject> = scene
        .objects
        .iter()
        .filter(|o| counted.contains(&o.id.as_str()))
        .map(|o| (o.id.as_str(), o))
        .collect();
    nodes
        .iter()
        .filter(|n| {
            n.source_id
                .as_deref()
                .and_then(|s| now.get(s))
                .is_some_and(|o| {
                    NavGrid::footprint_distance(&o.bbox, n.bbox.center.truncate()) <= NEAR_OBJECT_M
                })
        })
        .map(|n| (n.id, n.carrier))
        .collect()
}

/// How a goal went, for [`diagnose`].
pub struct GoalCourse<'a> {
    /// The goal succeeded (distance success).
    pub success: bool,
    /// How it ended (`None`: it never started, as an image goal nothing was recognised in).
    pub ended: Option<EndReason>,
    /// The accepted node's caption and whether it is an object the goal counts, if one was
    /// accepted.
    pub accepted: Option<(String, bool)>,
    /// How far from the nearest counted object's footprint the robot stopped, metres.
    pub stopped_from_m: f32,
    /// Sightings of the counted objects over the goal's frames.
    pub sightings: &'a Sightings,
    /// The goal's visits, in order.
    pub visits: &'a [VisitRecord],
    /// σ2, the verification threshold.
    pub success_score: f32,
    /// The caption of the node the lookup took for the target (`O_target`), if any.
    pub looked_up: Option<String>,
    /// Where the target rests, from ground truth, in words (`on a Dresser, carrier 12 of
    /// the graph`), added to the details of the stages before a wrong accept.
    pub resting_on: Option<String>,
    /// What the scan's graph knew of the target and of the accepted object, in words
    /// (`the scan's graph: the target node 12 on carrier 3; the accepted object unknown`),
    /// added to a wrong accept's detail.
    pub scan_knew: Option<String>,
}

/// How the counted object the camera showed largest was seen ("in 37 frames, at most 22 px,
/// nearest 1.2 m"); `None` when none was ever in view.
fn largest_view(seen: &[Sighting]) -> Option<String> {
    let best = seen
        .iter()
        .filter(|s| s.frames_in_view > 0)
        .max_by_key(|s| s.max_pixels)?;
    Some(format!(
        "in {} frames, at most {} px, nearest {:.1} m",
        best.frames_in_view,
        best.max_pixels,
        best.nearest_m.unwrap_or(f32::NAN)
    ))
}

/// The first stage that lost the target of a failed goal; `None` for a success.
///
/// A goal that accepted another object is (g), whatever else happened (the wrong accept
/// ended the search); one that accepted a counted object but stopped beyond the success
/// radius is (h). Otherwise the stages are tried in pipeline order over every object the
/// goal counts: (a) none ever in view; (b) none detected; (c) no frame's one-frame fusion
/// made an object of one where it stands; (d) no graph node of one where it stands after
/// any visit, or none on a carrier; (e) every visit that explored the carrier of such a
/// node ended with no node of it on that carrier; (f) scored below σ2 on a visit, or on the
/// explored carrier but not in that visit's frames. A search stopped by the action budget or
/// by nothing reachable before anything was detected, or one that never explored the
/// object's carrier, is (h).
pub fn diagnose(c: &GoalCourse<'_>) -> Option<Failure> {
    use FailureStage::*;
    if c.success {
        return None;
    }
    let fail = |stage, detail: String| {
        let detail = match (&c.resting_on, stage) {
            (
                Some(on),
                NeverInView | NotDetected | LostInFusion | NoCarrier | CrossedOffUnseen
                | BelowThreshold,
            ) => {
                format!("{detail}; {on}")
            }
            _ => detail,
        };
        Some(Failure { stage, detail })
    };
    if let Some((caption, counted)) = &c.accepted {
        return if *counted {
            fail(
                OutOfReach,
                format!("accepted it, stopped {:.2} m from it", c.stopped_from_m),
            )
        } else {
            let known = c
                .scan_knew
                .as_deref()
                .map_or(String::new(), |k| format!("; {k}"));
            fail(OtherAccepted, format!("accepted {caption:?}{known}"))
        };
    }
    let seen: Vec<_> = c.sightings.iter().map(|(_, s)| *s).collect();
    let in_view = seen.iter().filter(|s| s.frames_in_view > 0).count();
    let detected = seen.iter().filter(|s| s.frames_detected > 0).count();
    let stopped_early = matches!(
        c.ended,
        None | Some(EndReason::ActionLimit | EndReason::NothingReachable | EndReason::OffGrid)
    );
    let ended = c.ended.map_or("no search", |e| match e {
        EndReason::Found => "found",
        EndReason::NothingLeft => "every carrier explored",
        EndReason::NothingReachable => "nothing reachable left",
        EndReason::ActionLimit => "action budget spent",
        EndReason::OffGrid => "off the grid",
    });
    if stopped_early && detected == 0 {
        // What the camera showed of it by then, and where it lay.
        let shown = largest_view(&seen).unwrap_or_else(|| "never in view".to_owned());
        let on = c
            .resting_on
            .as_deref()
            .map_or(String::new(), |on| format!("; {on}"));
        return fail(OutOfReach, format!("{ended}: {shown}{on}"));
    }
    if in_view == 0 {
        return fail(NeverInView, format!("{} frames", c.sightings.frames()));
    }
    if detected == 0 {
        return fail(NotDetected, largest_view(&seen).unwrap_or_default());
    }
    let fused: u32 = c.visits.iter().map(|v| v.fused_frames).sum();
    if fused == 0 {
        let frames: u32 = seen.iter().map(|s| s.frames_detected).max().unwrap_or(0);
        return fail(
            LostInFusion,
            format!("detected in {frames} frames, fused into no object of it"),
        );
    }
    let nodes: Vec<(u32, Option<u32>)> = c
        .visits
        .iter()
        .flat_map(|v| v.object_nodes.iter().copied())
        .collect();
    if nodes.is_empty() {
        return fail(
            NoCarrier,
            format!("fused in {fused} frames, never a node of the graph"),
        );
    }
    let carriers: Vec<u32> = nodes.iter().filter_map(|n| n.1).collect();
    if carriers.is_empty() {
        return fail(NoCarrier, format!("node {} on no carrier", nodes[0].0));
    }
    // The visits that explored a carrier a node of the object was on, and whether that node
    // was there when the visit ended (so the visit could check it).
    let exploring: Vec<(&VisitRecord, bool)> = c
        .visits
        .iter()
        .filter_map(|v| {
            let cr = v.explored?;
            carriers
                .contains(&cr)
                .then(|| (v, v.object_nodes.iter().any(|n| n.1 == Some(cr))))
        })
        .collect();
    if !exploring.is_empty() && exploring.iter().all(|(_, on)| !on) {
        return fail(
            CrossedOffUnseen,
            format!(
                "carrier {} explored with no node of the object on it",
                exploring[0].0.explored.unwrap_or_default()
            ),
        );
    }
    let best = c
        .visits
        .iter()
        .flat_map(|v| v.scores.iter())
        .reduce(|a, b| if b.0 > a.0 { b } else { a });
    let looked_up = c
        .looked_up
        .as_ref()
        .map_or_else(|| "nothing".to_owned(), |t| format!("{t:?}"));
    match best {
        Some((s, seen_as)) if *s <= c.success_score => fail(
            BelowThreshold,
            format!(
                "best score {s:.2} against σ2 {:.2}: seen as {seen_as}, looked up as {looked_up}",
                c.success_score
            ),
        ),
        None if !exploring.is_empty() => fail(
            BelowThreshold,
            "on the explored carrier, not checked (not in that visit's frames)".to_owned(),
        ),
        _ => fail(OutOfReach, format!("its carrier never explored ({ended})")),
    }
}

/// One method's failures: goals run, goals failed, and the failed goals per stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureCounts {
    /// The method.
    pub method: Method,
    /// Goals run.
    pub goals: usize,
    /// Goals failed (distance success not met).
    pub failed: usize,
    /// Failed goals per stage, in [`FailureStage::ALL`] order.
    pub stages: Vec<(FailureStage, usize)>,
    /// Failed goals with no stage (results made before stages were recorded).
    pub unknown: usize,
}

/// The failure table's counts, per method in the order the methods first appear in
/// `records` (the oracle, which never fails, is left out).
pub fn failure_counts(records: &[&RunRecord]) -> Vec<FailureCounts> {
    let mut methods: Vec<Method> = Vec::new();
    for r in records {
        if r.method != Method::Oracle && !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    methods
        .into_iter()
        .map(|method| {
            let goals: Vec<&GoalResult> = records
                .iter()
                .filter(|r| r.method == method)
                .flat_map(|r| &r.goals)
                .collect();
            let failed: Vec<&&GoalResult> = goals.iter().filter(|g| !g.success).collect();
            let stages = FailureStage::ALL
                .iter()
                .map(|&st| {
                    let n = failed
                        .iter()
                        .filter(|g| g.failure.as_ref().is_some_and(|f| f.stage == st))
                        .count();
                    (st, n)
                })
                .collect();
            FailureCounts {
                method,
                goals: goals.len(),
                failed: failed.len(),
                stages,
                unknown: failed.iter().filter(|g| g.failure.is_none()).count(),
            }
        })
        .collect()
}

/// The failure table's header: method, goals, failed, then one column per stage.
pub fn failure_header() -> Vec<String> {
    let mut h = vec!["method".to_owned(), "goals".to_owned(), "failed".to_owned()];
    h.extend(
        FailureStage::ALL
            .iter()
            .map(|s| format!("({}) {}", s.letter(), s.name())),
    );
    h
}

/// One row per method under [`failure_header`]: counts, each stage's with its share of the
/// goals run.
pub fn failure_rows(counts: &[FailureCounts]) -> Vec<Vec<String>> {
    counts
        .iter()
        .map(|c| {
            let share = |n: usize| {
                if c.goals == 0 {
                    "0".to_owned()
                } else {
                    format!("{n} ({:.0}%)", 100.0 * n as f64 / c.goals as f64)
                }
            };
            let mut row = vec![
                c.method.name().to_owned(),
                c.goals.to_string(),
                share(c.failed),
            ];
            row.extend(c.stages.iter().map(|&(_, n)| share(n)));
            row
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;
    use oon_mapping::Detection;

    fn scene() -> Scene {
        let mut s = Scene::empty("test");
        s.objects
            .push(crate::baseline_test_util::scene_mug("Mug|1", 3.0));
        s
    }

    fn detection() -> Detection {
        Detection {
            mask: (0..40).collect(),
            captions: vec!["mug".to_owned()],
            confidence: 0.9,
            source_id: Some("Mug|1".to_owned()),
        }
    }

    /// A log of `frames` frames: the mug in view in those from `in_view`, detected in
    /// those from `detected`.
    fn log(frames: u32, in_view: Option<u32>, detected: Option<u32>) -> Sightings {
        let s = scene();
        let mut log = Sightings::new(&s, &["Mug|1"]);
        for f in 0..frames {
            let visible: &[(u32, u32)] = if in_view.is_some_and(|v| f >= v) {
                &[(1, 50)]
            } else {
                &[]
            };
            let dets = if detected.is_some_and(|d| f >= d) {
                vec![detection()]
            } else {
                Vec::new()
            };
            log.add(&s, visible, &dets, Vec2::ZERO);
        }
        log
    }

    fn visit(
        explored: u32,
        fused_frames: u32,
        nodes: &[(u32, Option<u32>)],
        scores: &[f32],
    ) -> VisitRecord {
        VisitRecord {
            explored: Some(explored),
            fused_frames,
            object_nodes: nodes.to_vec(),
            scores: scores
                .iter()
                .map(|s| (*s, "\"mug\" on \"table\"".to_owned()))
                .collect(),
        }
    }

    fn stage(
        log: &Sightings,
        visits: &[VisitRecord],
        ended: EndReason,
        accepted: Option<(&str, bool)>,
    ) -> Option<FailureStage> {
        diagnose(&GoalCourse {
            success: false,
            ended: Some(ended),
            accepted: accepted.map(|(c, t)| (c.to_owned(), t)),
            stopped_from_m: 2.0,
            sightings: log,
            visits,
            success_score: 0.75,
            looked_up: Some("red mug".to_owned()),
            resting_on: None,
            scan_knew: None,
        })
        .map(|f| f.stage)
    }

    #[test]
    fn each_stage_is_named_by_the_first_thing_that_lost_the_target() {
        use FailureStage::*;
        let left = EndReason::NothingLeft;
        assert_eq!(
            stage(&log(10, None, None), &[], left, None),
            Some(NeverInView)
        );
        assert_eq!(
            stage(&log(10, Some(3), None), &[], left, None),
            Some(NotDetected)
        );
        let seen = log(10, Some(3), Some(4));
        assert_eq!(
            stage(&seen, &[visit(7, 0, &[], &[])], left, None),
            Some(LostInFusion)
        );
        let never_added = [visit(7, 3, &[], &[])];
        assert_eq!(stage(&seen, &never_added, left, None), Some(NoCarrier));
        let no_carrier = [visit(7, 3, &[(5, None)], &[])];
        assert_eq!(stage(&seen, &no_carrier, left, None), Some(NoCarrier));
        // Carrier 7 crossed off with nothing of the object on it; the node shows up on 7
        // only on a later visit to carrier 8.
        let early = [visit(7, 1, &[], &[]), visit(8, 2, &[(5, Some(7))], &[])];
        assert_eq!(stage(&seen, &early, left, None), Some(CrossedOffUnseen));
        let scored = [visit(7, 3, &[(5, Some(7))], &[0.6])];
        assert_eq!(stage(&seen, &scored, left, None), Some(BelowThreshold));
        let detail = diagnose(&GoalCourse {
            success: false,
            ended: Some(left),
            accepted: None,
            stopped_from_m: 2.0,
            sightings: &seen,
            visits: &scored,
            success_score: 0.75,
            looked_up: Some("red mug".to_owned()),
            resting_on: None,
            scan_knew: None,
        })
        .map(|f| f.detail);
        assert_eq!(
            detail.as_deref(),
            Some(
                "best score 0.60 against σ2 0.75: seen as \"mug\" on \"table\", looked up as \"red mug\""
            )
        );
        let unchecked = [visit(7, 3, &[(5, Some(7))], &[])];
        assert_eq!(stage(&seen, &unchecked, left, None), Some(BelowThreshold));
        assert_eq!(
            stage(&seen, &scored, left, Some(("white cup", false))),
            Some(OtherAccepted)
        );
        assert_eq!(
            stage(&seen, &scored, left, Some(("mug", true))),
            Some(OutOfReach),
            "accepted, but stopped beyond the radius"
        );
        let budget = EndReason::ActionLimit;
        assert_eq!(
            stage(&log(10, Some(3), None), &[], budget, None),
            Some(OutOfReach)
        );
        assert_eq!(stage(&seen, &scored, budget, None), Some(BelowThreshold));
        let elsewhere = [visit(7, 3, &[(5, Some(9))], &[])];
        assert_eq!(
            stage(&seen, &elsewhere, budget, None),
            Some(OutOfReach),
            "its carrier 9 was never explored"
        );
    }

    #[test]
    fn a_success_has_no_stage_and_the_letters_follow_the_pipeline() {
        let log = log(3, Some(0), Some(0));
        let course = GoalCourse {
            success: true,
            ended: Some(EndReason::Found),
            accepted: Some(("mug".to_owned(), true)),
            stopped_from_m: 0.3,
            sightings: &log,
            visits: &[],
            success_score: 0.75,
            looked_up: None,
            resting_on: None,
            scan_knew: None,
        };
        assert_eq!(diagnose(&course), None);
        let letters: String = FailureStage::ALL.iter().map(|s| s.letter()).collect();
        assert_eq!(letters, "abcdefgh");
    }

    #[test]
    fn a_lost_targets_detail_says_where_it_rests_a_wrong_accepts_does_not() {
        let log = log(0, None, None);
        let mut course = GoalCourse {
            success: false,
            ended: Some(EndReason::NothingLeft),
            accepted: None,
            stopped_from_m: 3.0,
            sightings: &log,
            visits: &[],
            success_score: 0.75,
            looked_up: None,
            resting_on: Some("on a Sink, carrier 4 of the graph".to_owned()),
            scan_knew: None,
        };
        let f = diagnose(&course).expect("a failure");
        assert_eq!(f.stage, FailureStage::NeverInView);
        assert!(
            f.detail.ends_with("; on a Sink, carrier 4 of the graph"),
            "{}",
            f.detail
        );
        course.accepted = Some(("vase".to_owned(), false));
        let f = diagnose(&course).expect("a failure");
        assert_eq!(f.detail, "accepted \"vase\"");
        // … and says what the scan's graph knew, when told.
        course.scan_knew = Some("the scan knew".to_owned());
        let f = diagnose(&course).expect("a failure");
        assert_eq!(f.detail, "accepted \"vase\"; the scan knew");
        course.scan_knew = None;
        // A budget spent before it was ever detected says what the camera showed of it.
        let shown = super::tests::log(10, Some(3), None);
        course.accepted = None;
        course.ended = Some(EndReason::ActionLimit);
        course.sightings = &shown;
        let f = diagnose(&course).expect("a failure");
        assert_eq!(f.stage, FailureStage::OutOfReach);
        assert!(
            f.detail
                .starts_with("action budget spent: in 7 frames, at most 50 px")
                && f.detail.ends_with("; on a Sink, carrier 4 of the graph"),
            "{}",
            f.detail
        );
    }

    #[test]
    fn the_table_counts_failed_goals_by_stage_per_method() {
        let mut failed = crate::paired::tests::goal(false, 0.0);
        failed.failure = Some(Failure {
            stage: FailureStage::NotDetected,
            detail: String::new(),
        });
        let record = |method, goals: Vec<GoalResult>| RunRecord {
            house: "h".to_owned(),
            sequence: 1,
            method,
            goals,
        };
        let ok = crate::paired::tests::goal(true, 1.0);
        let unknown = crate::paired::tests::goal(false, 0.0);
        let records = [
            record(Method::Ours, vec![ok.clone(), failed.clone(), unknown]),
            record(Method::Oracle, vec![ok.clone()]),
            record(Method::Ours, vec![failed]),
        ];
        let refs: Vec<&RunRecord> = records.iter().collect();
        let counts = failure_counts(&refs);
        assert_eq!(counts.len(), 1, "the oracle is left out");
        let c = &counts[0];
        assert_eq!((c.goals, c.failed, c.unknown), (4, 3, 1));
        assert_eq!(c.stages[1], (FailureStage::NotDetected, 2));
        assert_eq!(c.stages.iter().map(|s| s.1).sum::<usize>(), 2);
        let rows = failure_rows(&counts);
        assert_eq!(rows[0][2], "3 (75%)");
        assert_eq!(rows[0][4], "2 (50%)");
        assert_eq!(failure_header().len(), rows[0].len());
    }

    #[test]
    fn a_node_left_where_the_object_was_is_not_its_node() {
        let s = scene();
        let mut g = Crsg::new("test");
        let node = |id: u32, x: f32, source: &str| {
            let mut n = crate::baseline_test_util::node(
                id,
                "mug",
                glam::Vec3::new(x, 0.0, 0.8),
                glam::Vec3::splat(0.1),
            );
            n.source_id = Some(source.to_owned());
            n.carrier = Some(9);
            n
        };
        g.objects = vec![
            node(1, 0.5, "Mug|1"),
            node(2, 3.1, "Mug|1"),
            node(3, 3.0, "Bowl|1"),
        ];
        assert_eq!(object_nodes(&g, &s, &["Mug|1"]), vec![(2, Some(9))]);
    }
}
