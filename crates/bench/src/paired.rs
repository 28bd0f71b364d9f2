//! Paired differences between two methods run on the same sequences. Goal 1 of a sequence is
//! the same episode for every method (same start, same house, same graph), so it is paired
//! goal for goal; goals 2–5 are not (each method starts from where it stopped its previous
//! goal), so they are paired by the sequence's mean over them. Intervals come from the same
//! stratified cluster bootstrap over sequences as the methods' own numbers
//! ([`crate::cluster_estimate`]) of the per-sequence differences.

use std::collections::BTreeMap;

use oon_nav::Method;
use serde::Serialize;

use crate::cluster_bootstrap::{Cluster, cluster_estimate};
use crate::nav_eval::{instance_ok, ok};
use crate::{Estimate, GoalResult, RunRecord};

/// A paired difference `b − a` of one per-goal measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedMetric {
    /// Over every goal both ran: Σ over sequences of (Σ b − Σ a) / goals.
    pub all: Estimate,
    /// Goal 1, the same episode for both: the mean of b − a.
    pub first: Estimate,
    /// Goals 2–5: the mean over sequences of (b's mean − a's mean) over them; `None` when no
    /// sequence has a second goal both ran.
    pub later: Option<Estimate>,
}

/// Method `b` minus method `a` on the sequences both ran (and the goals both ran of each).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedDifference {
    /// The method subtracted.
    pub a: Method,
    /// The method it is subtracted from.
    pub b: Method,
    /// Sequences both ran.
    pub sequences: usize,
    /// Goals both ran.
    pub goals: usize,
    /// Success.
    pub sr: PairedMetric,
    /// Instance success.
    pub instance_sr: PairedMetric,
    /// SPL.
    pub spl: PairedMetric,
    /// Tasks_SR over all goals both ran (every one of them succeeded: 1, else 0).
    pub tasks_sr_all: Estimate,
}

/// The columns of a table of paired differences, after the row's labels: what
/// [`PairedDifference::cells`] fills.
pub const DIFFERENCE_COLUMNS: [&str; 8] = [
    "sequences",
    "SR goal 1",
    "instance SR goal 1",
    "SPL goal 1",
    "SR goals 2–5",
    "SPL goals 2–5",
    "SR all goals",
    "Tasks_SR(all)",
];

impl PairedDifference {
    /// The row's cells under [`DIFFERENCE_COLUMNS`]: each difference signed, with its 95%
    /// interval, to three decimals ("–" where no sequence had a second goal both ran).
    pub fn cells(&self) -> Vec<String> {
        let ci = |e: &Estimate| format!("{:+.3} [{:+.3}, {:+.3}]", e.mean, e.lo, e.hi);
        let later = |e: &Option<Estimate>| e.as_ref().map_or("–".to_owned(), ci);
        vec![
            self.sequences.to_string(),
            ci(&self.sr.first),
            ci(&self.instance_sr.first),
            ci(&self.spl.first),
            later(&self.sr.later),
            later(&self.spl.later),
            ci(&self.sr.all),
            ci(&self.tasks_sr_all),
        ]
    }
}

/// The sequences both `a` and `b` ran in `records` (the first record of a job when there are
/// duplicates), as (a's, b's) with their goals cut to those both ran, in the order of a's
/// records.
pub fn common_runs(a: Method, b: Method, records: &[&RunRecord]) -> Vec<(RunRecord, RunRecord)> {
    let of = |m: Method| -> Vec<&RunRecord> {
        records.iter().filter(|r| r.method == m).copied().collect()
    };
    pair_runs(&of(a), &of(b))
}

/// The runs of `a_runs` and `b_runs` of one sequence (house and sequence number; each
/// side's first record of it), in `a_runs`' order, each cut to the goals both ran (runs
/// with none left out). The two sides may be one method's runs from two results files.
pub fn pair_runs(a_runs: &[&RunRecord], b_runs: &[&RunRecord]) -> Vec<(RunRecord, RunRecord)> {
    let mut of_b: BTreeMap<(&str, u64), &RunRecord> = BTreeMap::new();
    for r in b_runs {
        of_b.entry((r.house.as_str(), r.sequence)).or_insert(*r);
    }
    let mut seen = std::collections::BTreeSet::new();
    a_runs
        .iter()
        .filter(|r| seen.insert((r.house.as_str(), r.sequence)))
        .filter_map(|ra| {
            let rb = of_b.get(&(ra.house.as_str(), ra.sequence))?;
            let n = ra.goals.len().min(rb.goals.len());
            let cut = |r: &RunRecord| RunRecord {
                goals: r.goals[..n].to_vec(),
                ..r.clone()
            };
            (n > 0).then(|| (cut(ra), cut(rb)))
        })
        .collect()
}

/// `b − a` over the sequences both ran; `None` when there are none. `seed` seeds the
/// bootstrap.
pub fn paired(a: Method, b: Method, records: &[&RunRecord], seed: u64) -> Option<PairedDifference> {
    difference(a, b, &common_runs(a, b, records), seed)
}

/// `b − a` over `pairs` (runs of one sequence, cut to the goals both ran: [`pair_runs`]);
/// `None` when there are none. `seed` seeds the bootstrap.
pub fn difference(
    a: Method,
    b: Method,
    pairs: &[(RunRecord, RunRecord)],
    seed: u64,
) -> Option<PairedDifference> {
    if pairs.is_empty() {
        return None;
    }
    let mean = |v: &[GoalResult], f: &dyn Fn(&GoalResult) -> f32| {
        v.iter().map(|g| f64::from(f(g))).sum::<f64>() / v.len() as f64
    };
    let metric = |f: &dyn Fn(&GoalResult) -> f32, seed: u64| {
        let all: Vec<Cluster> = pairs
            .iter()
            .map(|(ra, rb)| Cluster {
                house: ra.house.clone(),
                sum: ra
                    .goals
                    .iter()
                    .zip(&rb.goals)
                    .map(|(ga, gb)| f64::from(f(gb)) - f64::from(f(ga)))
                    .sum(),
                count: ra.goals.len() as f64,
            })
            .collect();
        let first: Vec<Cluster> = pairs
            .iter()
            .map(|(ra, rb)| Cluster {
                house: ra.house.clone(),
                sum: f64::from(f(&rb.goals[0])) - f64::from(f(&ra.goals[0])),
                count: 1.0,
            })
            .collect();
        let later: Vec<Cluster> = pairs
            .iter()
            .filter(|(ra, _)| ra.goals.len() > 1)
            .map(|(ra, rb)| Cluster {
                house: ra.house.clone(),
                sum: mean(&rb.goals[1..], f) - mean(&ra.goals[1..], f),
                count: 1.0,
            })
            .collect();
        PairedMetric {
            all: cluster_estimate(&all, seed),
            first: cluster_estimate(&first, seed + 1),
            later: (!later.is_empty()).then(|| cluster_estimate(&later, seed + 2)),
        }
    };
    let done = |r: &RunRecord| f64::from(u8::from(r.goals.iter().all(|g| g.success)));
    let tasks: Vec<Cluster> = pairs
        .iter()
        .map(|(ra, rb)| Cluster {
            house: ra.house.clone(),
            sum: done(rb) - done(ra),
            count: 1.0,
        })
        .collect();
    Some(PairedDifference {
        a,
        b,
        sequences: pairs.len(),
        goals: pairs.iter().map(|(ra, _)| ra.goals.len()).sum(),
        sr: metric(&ok, seed),
        instance_sr: metric(&instance_ok, seed + 10),
        spl: metric(&|g| g.spl, seed + 20),
        tasks_sr_all: cluster_estimate(&tasks, seed + 30),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use oon_sim::GoalKind;

    /// A goal with this success and SPL (instance success when it succeeded).
    pub(crate) fn goal(success: bool, spl: f32) -> GoalResult {
        GoalResult {
            goal: "the mug".to_owned(),
            kind: GoalKind::Text,
            success,
            instance_success: success,
            path_length: 1.0,
            shortest_path: 1.0,
            spl,
            explorations: 0,
            actions: 1,
            stopped_at: [0.0, 0.0],
            target_true_id: "mug".to_owned(),
            target_found_id: None,
            reached_id: None,
            ended: None,
            lookup: None,
            failure: None,
        }
    }

    /// 12 sequences in two houses, 5 goals each, varied.
    fn records(method: Method, shift: f32) -> Vec<RunRecord> {
        (0..12u64)
            .map(|s| RunRecord {
                house: if s < 6 { "a" } else { "b" }.to_owned(),
                sequence: s,
                method,
                goals: (0..5u64)
                    .map(|g| {
                        let spl = ((s * 7 + g * 3) % 10) as f32 / 20.0;
                        goal((s + g) % 3 != 0, spl + shift)
                    })
                    .collect(),
            })
            .collect()
    }

    #[test]
    fn identical_methods_differ_by_zero_with_a_zero_width_interval() {
        let mut all = records(Method::Ours, 0.0);
        all.extend(records(Method::NoUpdate, 0.0));
        let refs: Vec<&RunRecord> = all.iter().collect();
        let d = paired(Method::NoUpdate, Method::Ours, &refs, 1).expect("common sequences");
        assert_eq!((d.sequences, d.goals), (12, 60));
        let zero = Estimate {
            mean: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
        for m in [&d.sr, &d.instance_sr, &d.spl] {
            assert_eq!(m.all, zero);
            assert_eq!(m.first, zero);
            assert_eq!(m.later, Some(zero));
        }
        assert_eq!(d.tasks_sr_all, zero);
    }

    #[test]
    fn a_constant_shift_comes_out_as_that_shift() {
        let mut all = records(Method::NoUpdate, 0.0);
        all.extend(records(Method::Ours, 0.25));
        let refs: Vec<&RunRecord> = all.iter().collect();
        let d = paired(Method::NoUpdate, Method::Ours, &refs, 1).expect("common sequences");
        for e in [d.spl.all, d.spl.first, d.spl.later.expect("later goals")] {
            assert!((e.mean - 0.25).abs() < 1e-6, "{e:?}");
            assert!(
                (e.lo - 0.25).abs() < 1e-6 && (e.hi - 0.25).abs() < 1e-6,
                "{e:?}"
            );
        }
        assert_eq!(d.sr.all.mean, 0.0);
        // The other way round, the sign turns.
        let back = paired(Method::Ours, Method::NoUpdate, &refs, 1).expect("common");
        assert!((back.spl.all.mean + 0.25).abs() < 1e-6);
    }

    #[test]
    fn only_common_sequences_and_goals_are_paired() {
        let mut all = records(Method::Ours, 0.0);
        let mut first_only = records(Method::Oracle, 0.0);
        first_only.truncate(5);
        for r in &mut first_only {
            r.goals.truncate(1);
        }
        all.extend(first_only);
        let refs: Vec<&RunRecord> = all.iter().collect();
        let d = paired(Method::Ours, Method::Oracle, &refs, 1).expect("common");
        assert_eq!((d.sequences, d.goals), (5, 5));
        assert_eq!(d.spl.later, None);
        assert!(paired(Method::Ours, Method::NoUpdate, &refs, 1).is_none());
    }
}
