//! The navigation evaluation: houses scanned and mapped with the default (noisy) perception,
//! graphs built from those maps, seeded task sequences in each house, every method on the
//! same sequences; SR and SPL per method, per goal index, with cluster-bootstrap confidence
//! intervals over sequences. Runs are independent and seeded, so results do not depend on the number of
//! threads.

use oon_config::Config;
use oon_core::{Commonsense, TextEncoder};
use oon_crsg::{Crsg, CrsgBuilder};
use oon_nav::Method;
use oon_sim::{NavGrid, Scene, TaskGenerator, TaskSequence};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cluster_bootstrap::{Cluster, cluster_estimate};
use crate::{GoalResult, MappingRunError, NavRunError, SequenceRun, map_scene, run_methods};

/// A house ready for navigation: the scene, its navigable grid, the graph from its scan.
pub struct NavHouse {
    /// The house as scanned.
    pub scene: Scene,
    /// Its navigable grid.
    pub nav: NavGrid,
    /// The graph built from the scan's instance map.
    pub graph: Crsg,
}

/// Scans `scene` with the default perception, maps it and builds the graph.
pub fn scan_house(
    scene: Scene,
    cfg: &Config,
    text: &dyn TextEncoder,
    commonsense: &dyn Commonsense,
) -> Result<NavHouse, MappingRunError> {
    let run = map_scene(&scene, cfg, false, text, commonsense)?;
    let (graph, _) = CrsgBuilder::new(&cfg.crsg).build(&run.map, text, commonsense)?;
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
    Ok(NavHouse { scene, nav, graph })
}

/// One sequence run: which house, which sequence, which method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The house's name.
    pub house: String,
    /// The sequence's seed.
    pub sequence: u64,
    /// The method.
    pub method: Method,
    /// Per goal.
    pub goals: Vec<GoalResult>,
}

impl RunRecord {
    /// The file name its decision trace goes to in a `--traces` folder:
    /// `HOUSE-seqN-METHOD.jsonl`.
    pub fn trace_file_name(&self) -> String {
        format!(
            "{}-seq{}-{}.jsonl",
            self.house,
            self.sequence,
            self.method.name()
        )
    }
}

/// Runs every method on `sequences` (house index, sequence), the sequences in parallel and
/// the methods of one together ([`crate::run_methods`]); `progress` is called after each
/// sequence run. Records come in the order of `sequences`, then `methods`.
pub fn run_all(
    houses: &[NavHouse],
    sequences: &[(usize, TaskSequence)],
    methods: &[Method],
    cfg: &Config,
    text: &dyn TextEncoder,
    commonsense: &dyn Commonsense,
    progress: &(dyn Fn(&RunRecord) + Sync),
) -> Result<Vec<(RunRecord, SequenceRun)>, NavRunError> {
    let every: Vec<(Method, usize)> = methods.iter().map(|m| (*m, usize::MAX)).collect();
    let jobs: Vec<SequenceJob> = (0..sequences.len())
        .map(|s| SequenceJob {
            sequence: s,
            methods: every.clone(),
        })
        .collect();
    let backends = oon_nav::Models {
        text,
        image: None,
        commonsense,
        image_check: None,
    };
    run_parallel(houses, sequences, &jobs, cfg, backends, &|record, run| {
        progress(&record);
        (record, run)
    })
}

/// The methods to run on one sequence, each for its first `goals` goals (`usize::MAX`: all).
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceJob {
    /// Index into the sequences.
    pub sequence: usize,
    /// (method, goals to run).
    pub methods: Vec<(Method, usize)>,
}

/// Runs `jobs` in parallel with `backends` (the methods of a job together), handing each
/// finished run to `done` (which keeps what it needs of it: runs are not kept). Records come
/// in job order, then the job's method order.
pub fn run_jobs(
    houses: &[NavHouse],
    sequences: &[(usize, TaskSequence)],
    jobs: &[SequenceJob],
    cfg: &Config,
    backends: oon_nav::Models<'_>,
    done: &(dyn Fn(&RunRecord, &SequenceRun) + Sync),
) -> Result<Vec<RunRecord>, NavRunError> {
    run_parallel(houses, sequences, jobs, cfg, backends, &|record, run| {
        done(&record, &run);
        record
    })
}

/// Runs `jobs` in parallel, each finished run through `keep`, in job order, then the job's
/// method order.
fn run_parallel<T: Send>(
    houses: &[NavHouse],
    sequences: &[(usize, TaskSequence)],
    jobs: &[SequenceJob],
    cfg: &Config,
    backends: oon_nav::Models<'_>,
    keep: &(dyn Fn(RunRecord, SequenceRun) -> T + Sync),
) -> Result<Vec<T>, NavRunError> {
    let made: Vec<Vec<T>> = jobs
        .par_iter()
        .map(|job| {
            let runs = run_job(houses, sequences, job, cfg, backends)?;
            Ok(runs
                .into_iter()
                .map(|(record, run)| keep(record, run))
                .collect())
        })
        .collect::<Result<_, NavRunError>>()?;
    Ok(made.into_iter().flatten().collect())
}

fn run_job(
    houses: &[NavHouse],
    sequences: &[(usize, TaskSequence)],
    job: &SequenceJob,
    cfg: &Config,
    backends: oon_nav::Models<'_>,
) -> Result<Vec<(RunRecord, SequenceRun)>, NavRunError> {
    let (h, seq) = &sequences[job.sequence];
    let house = &houses[*h];
    let runs = run_methods(seq, &house.graph, &house.nav, cfg, &job.methods, backends)?;
    Ok(runs
        .into_iter()
        .map(|run| {
            let record = RunRecord {
                house: house.scene.name.clone(),
                sequence: seq.seed,
                method: run.method,
                goals: run.goals.clone(),
            };
            (record, run)
        })
        .collect())
}

/// `count` sequences per house, seeded `seed`, `seed + 1`, … (houses too small for a
/// sequence are skipped, with a warning; a move policy that cannot be used is an error).
pub fn make_sequences(
    houses: &[NavHouse],
    count: usize,
    seed: u64,
    cfg: &Config,
    priors: &oon_sim::HousePriors,
) -> Result<Vec<(usize, TaskSequence)>, oon_sim::TaskError> {
    let generator = TaskGenerator::new(&cfg.tasks, &cfg.robot, priors);
    generator.policy()?;
    let mut out = Vec::new();
    for (h, house) in houses.iter().enumerate() {
        for k in 0..count as u64 {
            match generator.generate(&house.scene, &house.nav, seed + k) {
                Ok(s) => out.push((h, s)),
                Err(e) => {
                    tracing::warn!(house = %house.scene.name, seed = seed + k, %e, "no sequence")
                }
            }
        }
    }
    Ok(out)
}

/// A mean with its 95% bootstrap confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The mean.
    pub mean: f32,
    /// 2.5th percentile of the bootstrap means.
    pub lo: f32,
    /// 97.5th percentile.
    pub hi: f32,
}

impl Estimate {
    /// The estimate as a table cell, `mean [lo, hi]` with `digits` decimals.
    pub fn cell(&self, digits: usize) -> String {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            self.mean,
            self.lo,
            self.hi,
            d = digits
        )
    }
}

/// The mean of `values` with a 95% percentile-bootstrap interval (1000 resamples, seeded),
/// the values taken as independent (Table I's queries; navigation numbers are clustered by
/// sequence, [`crate::cluster_estimate`]).
pub fn estimate(values: &[f32], seed: u64) -> Estimate {
    if values.is_empty() {
        return Estimate {
            mean: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
    }
    let mean = |v: &mut dyn Iterator<Item = f32>| {
        let (s, n) = v.fold((0f64, 0usize), |(s, n), x| (s + f64::from(x), n + 1));
        (s / n.max(1) as f64) as f32
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut means: Vec<f32> = (0..1000)
        .map(|_| {
            let mut draw = (0..values.len()).map(|_| values[rng.random_range(0..values.len())]);
            mean(&mut draw)
        })
        .collect();
    means.sort_by(f32::total_cmp);
    Estimate {
        mean: mean(&mut values.iter().copied()),
        lo: means[25],
        hi: means[974],
    }
}

/// One method's numbers. Intervals are 95% stratified cluster-bootstrap intervals over
/// sequences ([`crate::cluster_estimate`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodSummary {
    /// The method.
    pub method: Method,
    /// Sequences run.
    pub sequences: usize,
    /// Goals run.
    pub goals: usize,
    /// Success rate over all goals (stopped within the success radius of the target).
    pub sr: Estimate,
    /// Instance success rate over all goals (that, and the accepted node is the target).
    pub instance_sr: Estimate,
    /// SPL over all goals.
    pub spl: Estimate,
    /// SPL of goals 2–5 of each sequence.
    pub spl_later: Estimate,
    /// Mean SPL by goal index (goal 1 first).
    pub spl_by_goal: Vec<f32>,
    /// Success rate by goal index.
    pub sr_by_goal: Vec<f32>,
    /// Tasks_SR(i): share of sequences whose first i goals all succeeded.
    pub tasks_sr: Vec<f32>,
    /// Tasks_SR over all goals: share of sequences every goal of which succeeded.
    pub tasks_sr_all: Estimate,
    /// Mean distance travelled per goal, metres.
    pub path_length_mean: f32,
    /// Mean Explore actions per goal.
    pub explorations_mean: f32,
}

/// 1 for a success, else 0.
pub(crate) fn ok(g: &GoalResult) -> f32 {
    f32::from(u8::from(g.success))
}

/// 1 for an instance success, else 0.
pub(crate) fn instance_ok(g: &GoalResult) -> f32 {
    f32::from(u8::from(g.instance_success))
}

/// Summarises the records of one method (intervals stratified by the records' houses).
pub fn summarize(method: Method, records: &[&RunRecord]) -> MethodSummary {
    let all: Vec<&GoalResult> = records.iter().flat_map(|r| r.goals.iter()).collect();
    let longest = records.iter().map(|r| r.goals.len()).max().unwrap_or(0);
    let by_goal = |f: &dyn Fn(&GoalResult) -> f32| -> Vec<f32> {
        (0..longest)
            .map(|i| {
                let v: Vec<f32> = records
                    .iter()
                    .filter_map(|r| r.goals.get(i))
                    .map(f)
                    .collect();
                v.iter().sum::<f32>() / v.len().max(1) as f32
            })
            .collect()
    };
    let tasks_sr = (1..=longest)
        .map(|i| {
            let with: Vec<&&RunRecord> = records.iter().filter(|r| r.goals.len() >= i).collect();
            let all_ok = with
                .iter()
                .filter(|r| r.goals[..i].iter().all(|g| g.success))
                .count();
            all_ok as f32 / with.len().max(1) as f32
        })
        .collect();
    let seed = method as u64;
    let clusters = |skip: usize, f: &dyn Fn(&GoalResult) -> f32| -> Vec<Cluster> {
        records
            .iter()
            .map(|r| Cluster::of(&r.house, r.goals.iter().skip(skip).map(f)))
            .collect()
    };
    let every: Vec<Cluster> = records
        .iter()
        .filter(|r| !r.goals.is_empty())
        .map(|r| {
            let done = r.goals.iter().all(|g| g.success);
            Cluster::of(&r.house, [f32::from(u8::from(done))])
        })
        .collect();
    let n = all.len().max(1) as f32;
    MethodSummary {
        method,
        sequences: records.len(),
        goals: all.len(),
        sr: cluster_estimate(&clusters(0, &ok), seed),
        instance_sr: cluster_estimate(&clusters(0, &instance_ok), seed + 300),
        spl: cluster_estimate(&clusters(0, &|g| g.spl), seed + 100),
        spl_later: cluster_estimate(&clusters(1, &|g| g.spl), seed + 200),
        spl_by_goal: by_goal(&|g| g.spl),
        sr_by_goal: by_goal(&ok),
        tasks_sr,
        tasks_sr_all: cluster_estimate(&every, seed + 400),
        path_length_mean: all.iter().map(|g| g.path_length).sum::<f32>() / n,
        explorations_mean: all.iter().map(|g| g.explorations as f32).sum::<f32>() / n,
    }
}

/// The houses of `records`, in the order they first appear.
pub fn houses_of<'r>(records: impl IntoIterator<Item = &'r RunRecord>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in records {
        if !out.contains(&r.house) {
            out.push(r.house.clone());
        }
    }
    out
}

/// Per method (in `methods`' order, those that ran), its summary over `records`.
pub fn summaries(methods: &[Method], records: &[&RunRecord]) -> Vec<MethodSummary> {
    methods
        .iter()
        .filter_map(|m| {
            let mine: Vec<&RunRecord> =
                records.iter().filter(|r| r.method == *m).copied().collect();
            (!mine.is_empty()).then(|| summarize(*m, &mine))
        })
        .collect()
}

/// The summaries of one house.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HouseSummaries {
    /// The house.
    pub house: String,
    /// Per method that ran in it.
    pub methods: Vec<MethodSummary>,
}

/// Every method's summary over all houses, and per house (houses in first-appearance order).
pub fn summaries_by_house(
    methods: &[Method],
    records: &[&RunRecord],
) -> (Vec<MethodSummary>, Vec<HouseSummaries>) {
    let pooled = summaries(methods, records);
    let houses = houses_of(records.iter().copied())
        .into_iter()
        .map(|house| {
            let here: Vec<&RunRecord> = records
                .iter()
                .filter(|r| r.house == house)
                .copied()
                .collect();
            HouseSummaries {
                methods: summaries(methods, &here),
                house,
            }
        })
        .collect();
    (pooled, houses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bootstrap_interval_brackets_the_mean_and_is_seeded() {
        let v: Vec<f32> = (0..200).map(|i| (i % 2) as f32).collect();
        let e = estimate(&v, 3);
        assert!((e.mean - 0.5).abs() < 1e-6);
        assert!(e.lo < 0.5 && e.hi > 0.5 && e.hi - e.lo < 0.2, "{e:?}");
        assert_eq!(e, estimate(&v, 3));
        assert_eq!(estimate(&[], 1).mean, 0.0);
        let one = estimate(&[0.25; 10], 1);
        assert_eq!((one.lo, one.mean, one.hi), (0.25, 0.25, 0.25));
    }
}
