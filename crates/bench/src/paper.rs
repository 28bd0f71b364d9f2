//! The paper's experiments (Sec. IV) as one set of results: the raw records a run produces
//! (object queries and task-sequence runs), which of them are still to do when a run
//! resumes, and the tables and figure they make.
//!
//! - **Table I** — object queries on the offline map: success per scene and method.
//! - **Table II** — long sequences: SR by goal index and Tasks_SR(i) per scene for ours-text,
//!   ours-llm and ours.
//! - **Fig. 5** — SPL by goal index for ours, the paper's no-update (the scan's graph
//!   throughout, never adapted) and the oracle (point-to-point).
//! - **Table III** — single-object navigation: SPL of only-carriers-random,
//!   only-carriers-llm and ours, with nearest-unexplored (GOAT-style) and the oracle, over
//!   the first goal of every sequence (a single object, on the scan's outdated map). The
//!   methods only Table III has run that goal alone ([`goals_to_run`]).
//! - **Goal levels** — SR and SPL of category goals ("a mug") and instance goals ("the white
//!   mug", relational, image), and by goal kind, per method over every goal it ran.
//!
//! Every rate comes with a 95% interval; navigation intervals are cluster-bootstrap intervals
//! over sequences, stratified by scene ([`crate::cluster_bootstrap`]), and differences between
//! methods are paired by sequence ([`mod@crate::paired`]). The tables depend only on the records,
//! not on the order they were produced in.

use std::collections::{BTreeMap, BTreeSet};

use oon_nav::Method;
use serde::{Deserialize, Serialize};

use crate::cluster_bootstrap::{Cluster, cluster_estimate};
use crate::{
    Estimate, HouseSummaries, LevelRates, MethodSummary, PairedDifference, QueryMethod,
    QueryRecord, RunRecord, estimate, paired, summarize,
};

/// The navigation methods a full run runs, in table order: every method but
/// `reset-each-goal` (no table of the paper has it; `navigate bench` runs it).
pub const PAPER_METHODS: [Method; 8] = [
    Method::Ours,
    Method::OursText,
    Method::OursLlm,
    Method::OnlyCarriersRandom,
    Method::OnlyCarriersLlm,
    Method::NoUpdate,
    Method::NearestUnexplored,
    Method::Oracle,
];

/// Table II's methods.
pub const TABLE2_METHODS: [Method; 3] = [Method::OursText, Method::OursLlm, Method::Ours];

/// Table III's methods.
pub const TABLE3_METHODS: [Method; 5] = [
    Method::OnlyCarriersRandom,
    Method::OnlyCarriersLlm,
    Method::Ours,
    Method::NearestUnexplored,
    Method::Oracle,
];

/// Fig. 5's methods.
pub const FIG5_METHODS: [Method; 3] = [Method::Ours, Method::NoUpdate, Method::Oracle];

/// How many goals of each sequence `method` runs: all for the methods of Table II and
/// Fig. 5, the first alone for the others (Table III reads only the first goal).
pub fn goals_to_run(method: Method) -> usize {
    if TABLE2_METHODS.contains(&method) || FIG5_METHODS.contains(&method) {
        usize::MAX
    } else {
        1
    }
}

/// The sequence jobs of a run: per sequence (index, scene name, seed), the methods whose
/// records are not in `done` (keys), with [`goals_to_run`]; the ablation (no-update) only on
/// the first `ablation_sequences` sequences of each scene, in the order given. Sequences with
/// nothing left are left out.
pub fn sequence_jobs<'s>(
    sequences: impl IntoIterator<Item = (usize, &'s str, u64)>,
    done: &BTreeSet<String>,
    ablation_sequences: usize,
) -> Vec<crate::SequenceJob> {
    let mut per_scene: BTreeMap<&str, usize> = BTreeMap::new();
    sequences
        .into_iter()
        .filter_map(|(sequence, scene, seed)| {
            let rank = per_scene.entry(scene).or_default();
            let ablated = *rank < ablation_sequences;
            *rank += 1;
            let methods: Vec<(Method, usize)> = PAPER_METHODS
                .iter()
                .filter(|m| **m != Method::NoUpdate || ablated)
                .filter(|m| !done.contains(&sequence_key(scene, seed, **m)))
                .map(|m| (*m, goals_to_run(*m)))
                .collect();
            (!methods.is_empty()).then_some(crate::SequenceJob { sequence, methods })
        })
        .collect()
}

/// One raw result, as a line of the run's JSONL file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "experiment", rename_all = "snake_case")]
pub enum PaperRecord {
    /// An object query answered by one method (Table I).
    Query(QueryRecord),
    /// A task sequence run by one method (Tables II, III, Fig. 5).
    Sequence(RunRecord),
}

impl PaperRecord {
    /// What identifies the job that made it: a resumed run skips the jobs it has.
    pub fn key(&self) -> String {
        match self {
            PaperRecord::Query(q) => query_key(&q.scene, &q.query, q.method),
            PaperRecord::Sequence(r) => sequence_key(&r.house, r.sequence, r.method),
        }
    }
}

/// The key of a query job.
pub fn query_key(scene: &str, query: &str, method: QueryMethod) -> String {
    format!("query\u{1f}{scene}\u{1f}{query}\u{1f}{}", method.name())
}

/// The key of a sequence job.
pub fn sequence_key(scene: &str, sequence: u64, method: Method) -> String {
    format!(
        "sequence\u{1f}{scene}\u{1f}{sequence}\u{1f}{}",
        method.name()
    )
}

/// One method's row of Table I.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QueryRow {
    /// The method.
    pub method: QueryMethod,
    /// Per scene: (right answers, queries).
    pub per_scene: Vec<(usize, usize)>,
    /// The success rate over all queries.
    pub sr: Estimate,
    /// Per query kind (semantic, instance, relational, requirement): success rate.
    pub by_kind: Vec<f32>,
}

/// One scene's Table II.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceTable {
    /// The scene.
    pub scene: String,
    /// Sequences run per method.
    pub sequences: usize,
    /// Per method (Table II's), by goal index: SR and Tasks_SR(i) with their 95% intervals.
    pub rates: Vec<GoalRates>,
}

/// A method's rates by goal index, each with its 95% cluster-bootstrap interval over
/// sequences (stratified by scene).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalRates {
    /// The method.
    pub method: Method,
    /// SR of the i-th goal.
    pub sr: Vec<Estimate>,
    /// Instance SR of the i-th goal.
    pub instance_sr: Vec<Estimate>,
    /// Tasks_SR(i): the first i goals all found.
    pub tasks_sr: Vec<Estimate>,
    /// SPL of the i-th goal.
    pub spl: Vec<Estimate>,
}

impl GoalRates {
    /// The rates of `method` over `runs` (its sequence runs), by goal index.
    pub fn new(method: Method, runs: &[&RunRecord]) -> Self {
        let longest = runs.iter().map(|r| r.goals.len()).max().unwrap_or(0);
        let seed = 1000 + 10 * method as u64;
        let at = |i: usize, f: &dyn Fn(&crate::GoalResult) -> f32, seed: u64| {
            let c: Vec<Cluster> = runs
                .iter()
                .filter_map(|r| r.goals.get(i).map(|g| Cluster::of(&r.house, [f(g)])))
                .collect();
            cluster_estimate(&c, seed + i as u64)
        };
        let ok = |g: &crate::GoalResult| f32::from(u8::from(g.success));
        let instance = |g: &crate::GoalResult| f32::from(u8::from(g.instance_success));
        Self {
            method,
            sr: (0..longest).map(|i| at(i, &ok, seed)).collect(),
            instance_sr: (0..longest).map(|i| at(i, &instance, seed + 300)).collect(),
            tasks_sr: (1..=longest)
                .map(|i| {
                    let c: Vec<Cluster> = runs
                        .iter()
                        .filter(|r| r.goals.len() >= i)
                        .map(|r| {
                            let done = r.goals[..i].iter().all(|g| g.success);
                            Cluster::of(&r.house, [f32::from(u8::from(done))])
                        })
                        .collect();
                    cluster_estimate(&c, seed + 100 + i as u64)
                })
                .collect(),
            spl: (0..longest)
                .map(|i| at(i, &|g| g.spl, seed + 200))
                .collect(),
        }
    }
}

/// A paired difference of the report: `ours − other` over all scenes, or one scene's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedRow {
    /// The scene; `None`: all scenes together (stratified by scene).
    pub scene: Option<String>,
    /// `b` is ours, `a` the other method.
    pub difference: PairedDifference,
}

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperResults {
    /// The scenes, in order.
    pub scenes: Vec<String>,
    /// Table I.
    pub table1: Vec<QueryRow>,
    /// Table II, per scene.
    pub table2: Vec<SequenceTable>,
    /// Every navigation method over all the goals it ran, all scenes together.
    pub pooled: Vec<MethodSummary>,
    /// The same, per scene.
    pub per_scene: Vec<HouseSummaries>,
    /// Table III: its methods over the first goal of every sequence, all scenes together.
    pub table3: Vec<MethodSummary>,
    /// Table III per scene.
    pub table3_per_scene: Vec<HouseSummaries>,
    /// Ours minus every other method that ran, paired by sequence: all scenes, then per scene.
    pub paired: Vec<PairedRow>,
    /// Fig. 5's methods over all scenes, by goal index with intervals.
    pub fig5: Vec<GoalRates>,
    /// Every navigation method over all the goals it ran, by goal level and kind.
    pub levels: Vec<LevelRates>,
    /// Every navigation method's failed goals by the first stage that lost the target.
    pub failures: Vec<crate::failure::FailureCounts>,
}

impl PaperResults {
    /// The pooled summary of `method`, if it ran.
    pub fn pooled(&self, method: Method) -> Option<&MethodSummary> {
        self.pooled.iter().find(|s| s.method == method)
    }

    /// Ours minus `other` over all scenes, paired by sequence, if both ran.
    pub fn paired(&self, other: Method) -> Option<&PairedDifference> {
        self.paired
            .iter()
            .find(|p| p.scene.is_none() && p.difference.a == other)
            .map(|p| &p.difference)
    }

    /// The Table III row of `method`, if it ran.
    pub fn table3(&self, method: Method) -> Option<&MethodSummary> {
        self.table3.iter().find(|s| s.method == method)
    }

    /// The headline numbers as JSON: `{"table2": {scene: {method: {"sr": [..], "tasks_sr":
    /// [..]}}}, "table3": {method: {"spl", "ci95"}}, "spl_by_goal": {method: [..]},
    /// "by_level": {method: {level or kind: {"goals", "sr", "spl"}}},
    /// "table1": {method: {"sr"}}}`.
    pub fn headline(&self) -> serde_json::Value {
        let table2: serde_json::Map<String, serde_json::Value> = self
            .table2
            .iter()
            .map(|t| {
                let rows: serde_json::Map<String, serde_json::Value> = t
                    .rates
                    .iter()
                    .map(|s| {
                        (
                            s.method.name().to_owned(),
                            serde_json::json!({"sr": means(&s.sr), "tasks_sr": means(&s.tasks_sr)}),
                        )
                    })
                    .collect();
                (t.scene.clone(), rows.into())
            })
            .collect();
        let table3: serde_json::Map<String, serde_json::Value> = self
            .table3
            .iter()
            .map(|s| {
                (
                    s.method.name().to_owned(),
                    serde_json::json!({"spl": s.spl.mean, "ci95": [s.spl.lo, s.spl.hi]}),
                )
            })
            .collect();
        let spl_by_goal: serde_json::Map<String, serde_json::Value> = self
            .fig5
            .iter()
            .map(|s| (s.method.name().to_owned(), serde_json::json!(means(&s.spl))))
            .collect();
        let table1: serde_json::Map<String, serde_json::Value> = self
            .table1
            .iter()
            .map(|r| {
                (
                    r.method.name().to_owned(),
                    serde_json::json!({"sr": r.sr.mean, "ci95": [r.sr.lo, r.sr.hi]}),
                )
            })
            .collect();
        let by_level: serde_json::Map<String, serde_json::Value> = self
            .levels
            .iter()
            .map(|l| {
                let groups: serde_json::Map<String, serde_json::Value> = l
                    .levels
                    .iter()
                    .chain(&l.kinds)
                    .map(|g| {
                        (
                            g.group.to_owned(),
                            serde_json::json!({"goals": g.goals, "sr": g.sr.mean, "spl": g.spl.mean}),
                        )
                    })
                    .collect();
                (l.method.name().to_owned(), groups.into())
            })
            .collect();
        serde_json::json!({
            "table1": table1,
            "table2": table2,
            "table3": table3,
            "spl_by_goal": spl_by_goal,
            "by_level": by_level,
        })
    }
}

/// The tables from `records` (in any order; duplicates of a job count once), over `scenes`.
pub fn aggregate(records: &[PaperRecord], scenes: &[String]) -> PaperResults {
    let mut seen = BTreeSet::new();
    let mut queries: Vec<&QueryRecord> = Vec::new();
    let mut runs: Vec<&RunRecord> = Vec::new();
    let mut sorted: Vec<&PaperRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.key());
    for r in sorted {
        if !seen.insert(r.key()) {
            continue;
        }
        match r {
            PaperRecord::Query(q) => queries.push(q),
            PaperRecord::Sequence(s) => runs.push(s),
        }
    }
    // Sequences in scene order, then by seed: the order summaries and bootstraps see.
    let scene_index = |name: &str| scenes.iter().position(|s| s == name).unwrap_or(usize::MAX);
    runs.sort_by_key(|r| (scene_index(&r.house), r.sequence, r.method));
    queries.sort_by(|a, b| {
        (scene_index(&a.scene), &a.kind, &a.query, a.method).cmp(&(
            scene_index(&b.scene),
            &b.kind,
            &b.query,
            b.method,
        ))
    });
    let table1 = QueryMethod::ALL
        .iter()
        .filter(|m| queries.iter().any(|q| q.method == **m))
        .map(|&method| {
            let mine: Vec<&&QueryRecord> = queries.iter().filter(|q| q.method == method).collect();
            let per_scene = scenes
                .iter()
                .map(|s| {
                    let here: Vec<_> = mine.iter().filter(|q| &q.scene == s).collect();
                    (here.iter().filter(|q| q.success).count(), here.len())
                })
                .collect();
            let ok: Vec<f32> = mine
                .iter()
                .map(|q| f32::from(u8::from(q.success)))
                .collect();
            let by_kind = oon_sim::QueryKind::ALL
                .iter()
                .map(|k| {
                    let of: Vec<_> = mine.iter().filter(|q| q.kind == *k).collect();
                    of.iter().filter(|q| q.success).count() as f32 / of.len().max(1) as f32
                })
                .collect();
            QueryRow {
                method,
                per_scene,
                sr: estimate(&ok, 7 + method as u64),
                by_kind,
            }
        })
        .collect();
    let of = |method: Method, scene: Option<&str>| -> Vec<&RunRecord> {
        runs.iter()
            .filter(|r| r.method == method && scene.is_none_or(|s| r.house == s))
            .copied()
            .collect()
    };
    let summary = |method: Method, scene: Option<&str>| {
        let mine = of(method, scene);
        (!mine.is_empty()).then(|| summarize(method, &mine))
    };
    let rates = |method: Method, scene: Option<&str>| {
        let mine = of(method, scene);
        (!mine.is_empty()).then(|| GoalRates::new(method, &mine))
    };
    let table2 = scenes
        .iter()
        .map(|scene| {
            let sequences = runs
                .iter()
                .filter(|r| &r.house == scene && r.method == Method::Ours)
                .count();
            SequenceTable {
                scene: scene.clone(),
                sequences,
                rates: TABLE2_METHODS
                    .iter()
                    .filter_map(|m| rates(*m, Some(scene)))
                    .collect(),
            }
        })
        .collect();
    let pooled = PAPER_METHODS
        .iter()
        .filter_map(|m| summary(*m, None))
        .collect();
    let per_scene = scenes
        .iter()
        .map(|scene| HouseSummaries {
            house: scene.clone(),
            methods: PAPER_METHODS
                .iter()
                .filter_map(|m| summary(*m, Some(scene)))
                .collect(),
        })
        .collect();
    let levels = PAPER_METHODS
        .iter()
        .filter_map(|&m| {
            let mine = of(m, None);
            (!mine.is_empty()).then(|| LevelRates::new(m, &mine))
        })
        .collect();
    let table3_of = |scene: Option<&str>| -> Vec<MethodSummary> {
        TABLE3_METHODS
            .iter()
            .filter_map(|&m| {
                let first: Vec<RunRecord> = of(m, scene)
                    .into_iter()
                    .filter(|r| !r.goals.is_empty())
                    .map(|r| RunRecord {
                        goals: r.goals[..1].to_vec(),
                        ..r.clone()
                    })
                    .collect();
                let first: Vec<&RunRecord> = first.iter().collect();
                (!first.is_empty()).then(|| summarize(m, &first))
            })
            .collect()
    };
    let table3 = table3_of(None);
    let table3_per_scene = scenes
        .iter()
        .map(|scene| HouseSummaries {
            house: scene.clone(),
            methods: table3_of(Some(scene)),
        })
        .collect();
    let mut paired_rows = Vec::new();
    for scene in std::iter::once(None).chain(scenes.iter().map(|s| Some(s.as_str()))) {
        let here: Vec<&RunRecord> = runs
            .iter()
            .filter(|r| scene.is_none_or(|s| r.house == s))
            .copied()
            .collect();
        for &other in PAPER_METHODS.iter().filter(|m| **m != Method::Ours) {
            if let Some(difference) = paired(other, Method::Ours, &here, 3000 + 40 * other as u64) {
                paired_rows.push(PairedRow {
                    scene: scene.map(str::to_owned),
                    difference,
                });
            }
        }
    }
    PaperResults {
        scenes: scenes.to_vec(),
        table1,
        table2,
        pooled,
        per_scene,
        table3,
        table3_per_scene,
        paired: paired_rows,
        fig5: FIG5_METHODS
            .iter()
            .filter_map(|m| rates(*m, None))
            .collect(),
        levels,
        failures: crate::failure::failure_counts(&runs),
    }
}

/// The means of `estimates`.
fn means(estimates: &[Estimate]) -> Vec<f32> {
    estimates.iter().map(|e| e.mean).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::QueryAnswer;
    use crate::paired::tests::goal;
    use oon_sim::QueryKind;

    fn run(scene: &str, seq: u64, method: Method, goals: &[(bool, f32)]) -> PaperRecord {
        PaperRecord::Sequence(RunRecord {
            house: scene.to_owned(),
            sequence: seq,
            method,
            goals: goals.iter().map(|&(s, p)| goal(s, p)).collect(),
        })
    }

    fn query(scene: &str, text: &str, method: QueryMethod, success: bool) -> PaperRecord {
        PaperRecord::Query(QueryRecord {
            scene: scene.to_owned(),
            query: text.to_owned(),
            kind: QueryKind::Relational,
            method,
            answer: QueryAnswer::Nothing,
            success,
        })
    }

    #[test]
    fn tables_do_not_depend_on_record_order_and_count_a_job_once() {
        let scenes = vec!["a".to_owned(), "b".to_owned()];
        let mut records = vec![
            run("a", 1, Method::Ours, &[(true, 0.5), (true, 1.0)]),
            run("a", 2, Method::Ours, &[(false, 0.0), (true, 0.8)]),
            run("b", 1, Method::Ours, &[(true, 0.2), (false, 0.0)]),
            run("a", 1, Method::Oracle, &[(true, 1.0), (true, 1.0)]),
            query("a", "the mug on the table", QueryMethod::Ours, true),
            query("b", "the mug on the table", QueryMethod::Ours, false),
            query("a", "the mug on the table", QueryMethod::Vlmap, false),
        ];
        let forward = aggregate(&records, &scenes);
        records.reverse();
        records.push(records[0].clone()); // a job recorded twice
        let backward = aggregate(&records, &scenes);
        assert_eq!(forward, backward);
        let ours = forward.pooled(Method::Ours).expect("ours ran");
        assert_eq!(ours.goals, 6);
        assert_eq!(ours.tasks_sr, vec![2.0 / 3.0, 1.0 / 3.0]);
        // Table III: the first goals only (SPL 0.5, 0, 0.2).
        let first = forward.table3(Method::Ours).expect("ours ran");
        assert_eq!(first.goals, 3);
        assert!((first.spl.mean - 0.7 / 3.0).abs() < 1e-6, "{first:?}");
        let t2a = &forward.table2[0];
        assert_eq!((t2a.scene.as_str(), t2a.sequences), ("a", 2));
        let rates = &t2a.rates[0];
        assert_eq!(rates.method, Method::Ours);
        assert_eq!(rates.sr[1].mean, 1.0);
        assert_eq!(rates.tasks_sr[1].mean, 0.5);
        assert!(rates.tasks_sr[1].lo <= 0.5 && rates.tasks_sr[1].hi >= 0.5);
        let fig5 = &forward.fig5;
        assert_eq!(
            fig5.iter().map(|r| r.method).collect::<Vec<_>>(),
            [Method::Ours, Method::Oracle]
        );
        assert_eq!(fig5[1].spl[0].mean, 1.0);
        assert_eq!(forward.table1[0].method, QueryMethod::Ours);
        assert_eq!(forward.table1[0].per_scene, vec![(1, 1), (0, 1)]);
        assert_eq!(forward.table1[1].per_scene, vec![(0, 1), (0, 0)]);
        let h = forward.headline();
        assert_eq!(
            h["table2"]["a"]["ours"]["sr"],
            serde_json::json!([0.5, 1.0])
        );
        assert!(h["table3"]["oracle"]["spl"].as_f64() == Some(1.0), "{h}");
        assert!(h["table1"]["vlmap"]["sr"].as_f64() == Some(0.0), "{h}");
        // Every goal of these records is a text goal: an instance goal.
        let levels = &forward.levels[0];
        assert_eq!(levels.method, Method::Ours);
        assert_eq!(levels.group("instance").map(|g| g.goals), Some(6));
        assert_eq!(levels.group("category").map(|g| g.goals), Some(0));
        assert_eq!(h["by_level"]["ours"]["text"]["goals"], 6);
    }

    #[test]
    fn table3_only_methods_run_the_first_goal_and_done_jobs_are_skipped() {
        assert_eq!(goals_to_run(Method::Ours), usize::MAX);
        assert_eq!(goals_to_run(Method::Oracle), usize::MAX);
        assert_eq!(goals_to_run(Method::OnlyCarriersRandom), 1);
        assert_eq!(goals_to_run(Method::NearestUnexplored), 1);
        // Fig. 5 runs the paper's no-update over whole sequences; the reset variant is no
        // paper method.
        assert_eq!(goals_to_run(Method::NoUpdate), usize::MAX);
        assert!(!PAPER_METHODS.contains(&Method::ResetEachGoal));
        let done: BTreeSet<String> = PAPER_METHODS
            .iter()
            .map(|m| sequence_key("a", 1, *m))
            .chain([sequence_key("a", 2, Method::Ours)])
            .collect();
        let jobs = sequence_jobs([(0, "a", 1), (1, "a", 2)], &done, usize::MAX);
        assert_eq!(jobs.len(), 1, "sequence 1 is done");
        assert_eq!(jobs[0].sequence, 1);
        assert_eq!(jobs[0].methods.len(), PAPER_METHODS.len() - 1);
        assert!(!jobs[0].methods.iter().any(|(m, _)| *m == Method::Ours));
        assert!(jobs[0].methods.contains(&(Method::OnlyCarriersLlm, 1)));
        // The ablation runs on each scene's first sequences only.
        let jobs = sequence_jobs(
            [(0, "a", 1), (1, "a", 2), (2, "b", 1), (3, "b", 2)],
            &BTreeSet::new(),
            1,
        );
        let ablated: Vec<usize> = jobs
            .iter()
            .filter(|j| j.methods.iter().any(|(m, _)| *m == Method::NoUpdate))
            .map(|j| j.sequence)
            .collect();
        assert_eq!(ablated, [0, 2]);
        assert!(
            jobs.iter()
                .all(|j| j.methods.len() >= PAPER_METHODS.len() - 1)
        );
    }

    #[test]
    fn records_round_trip_and_keys_name_the_job() {
        let r = run("a", 3, Method::NoUpdate, &[(true, 0.5)]);
        let line = serde_json::to_string(&r).expect("serialises");
        assert!(line.contains("\"experiment\":\"sequence\""), "{line}");
        let back: PaperRecord = serde_json::from_str(&line).expect("parses");
        assert_eq!(back, r);
        assert_eq!(back.key(), sequence_key("a", 3, Method::NoUpdate));
        let q = query("a", "a mug", QueryMethod::ConceptGraph, true);
        let back: PaperRecord =
            serde_json::from_str(&serde_json::to_string(&q).expect("serialises")).expect("parses");
        assert_eq!(
            back.key(),
            query_key("a", "a mug", QueryMethod::ConceptGraph)
        );
    }
}
