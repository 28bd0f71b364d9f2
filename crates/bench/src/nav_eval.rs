//! The navigation evaluation: houses scanned and mapped with the default (noisy) perception,
//! graphs built from those maps, seeded task sequences in each house, every method on the
//! same sequences; SR and SPL per method, per goal index, with bootstrap confidence
//! intervals. Runs are independent and seeded, so results do not depend on the number of
//! threads.

use oon_config::Config;
use oon_crsg::{Crsg, CrsgBuilder};
use oon_embed::TextEncoder;
use oon_llm::Commonsense;
use oon_nav::Method;
use oon_sim::{NavGrid, Scene, TaskGenerator, TaskSequence};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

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
    let (graph, _) = CrsgBuilder::new(&cfg.crsg).forward(&run.map, text, commonsense)?;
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
    let backends = crate::Backends {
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
    backends: crate::Backends<'_>,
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
    backends: crate::Backends<'_>,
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
    backends: crate::Backends<'_>,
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
            match generator.forward(&house.scene, &house.nav, seed + k) {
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

/// The mean of `values` with a 95% percentile-bootstrap interval (1000 resamples, seeded).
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

/// One method's numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodSummary {
    /// The method.
    pub method: Method,
    /// Goals run.
    pub goals: usize,
    /// Success rate over all goals.
    pub sr: Estimate,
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
    /// Mean distance travelled per goal, metres.
    pub path_length_mean: f32,
    /// Mean Explore actions per goal.
    pub explorations_mean: f32,
}

/// Summarises the records of one method.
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
    let ok = |g: &GoalResult| if g.success { 1.0 } else { 0.0 };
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
    let later: Vec<f32> = records
        .iter()
        .flat_map(|r| r.goals.iter().skip(1).map(|g| g.spl))
        .collect();
    let n = all.len().max(1) as f32;
    MethodSummary {
        method,
        goals: all.len(),
        sr: estimate(&all.iter().map(|g| ok(g)).collect::<Vec<_>>(), seed),
        spl: estimate(&all.iter().map(|g| g.spl).collect::<Vec<_>>(), seed + 100),
        spl_later: estimate(&later, seed + 200),
        spl_by_goal: by_goal(&|g| g.spl),
        sr_by_goal: by_goal(&ok),
        tasks_sr,
        path_length_mean: all.iter().map(|g| g.path_length).sum::<f32>() / n,
        explorations_mean: all.iter().map(|g| g.explorations as f32).sum::<f32>() / n,
    }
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
