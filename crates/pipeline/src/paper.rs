//! The paper's experiments (Sec. IV) as one job — the scenes scanned and mapped, Table I's
//! object queries, the task sequences of Tables II and III and Fig. 5 run by every method —
//! with raw results appended to `results.jsonl` as they are made (a run stopped part-way
//! resumes where it stopped), and a Markdown and an HTML report with the SPL plot and a
//! top-down picture of one sequence per method.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use oon_bench::paper::{PAPER_METHODS, PaperRecord, PaperResults, aggregate, query_key};
use oon_bench::paper_report::{ReportMeta, html, markdown};
use oon_bench::{NavHouse, RunRecord, SequenceRun};
use oon_config::{AssetHome, Config};
use oon_nav::Method;
use serde::{Deserialize, Serialize};

use crate::models::{self, LlmChoice};
use crate::{PipelineError, Progress, io_error, write};

/// What `bench paper` runs.
#[derive(Debug, Clone)]
pub struct PaperOptions {
    /// Folder for the report, plot, pictures, raw results and the config used.
    pub out: PathBuf,
    /// The small run: the first generated house only, with `paper.quick_house_rooms` rooms,
    /// and `paper.quick_*` sequences and queries.
    pub quick: bool,
    /// Seed of the task sequences and the queries.
    pub seed: u64,
    /// The generated houses by seed, instead of `paper.generated_houses`.
    pub house_seeds: Option<Vec<u64>>,
    /// The commonsense backend.
    pub llm: LlmChoice,
    /// Write the decision trace of each sequence run this invocation makes to
    /// `DIR/HOUSE-seqN-METHOD.jsonl` (runs resumed from the results file have none).
    pub traces: Option<PathBuf>,
    /// The command line, for the report.
    pub command: String,
}

/// What the run made (its files are in [`PaperOptions::out`]).
pub struct PaperOutcome {
    /// Every table and figure.
    pub results: PaperResults,
    /// `report.md`.
    pub markdown: String,
    /// `report.html`'s path.
    pub report: PathBuf,
}

/// What a run was made with: resuming with anything else is refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunSettings {
    quick: bool,
    seed: u64,
    backend: String,
    config: String,
}

/// The records in `file` (none when it does not exist). A last line cut short (a run
/// stopped while writing it) is dropped; any other bad line is an error naming it.
fn read_records(file: &Path) -> Result<Vec<PaperRecord>, PipelineError> {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_error("read", file, e)),
    };
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let mut out = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<PaperRecord>(line.trim_end()) {
            Ok(r) => out.push(r),
            Err(_) if i + 1 == lines.len() && !line.ends_with('\n') => {
                tracing::warn!(file = %file.display(), line = i + 1, "a cut-short last line is dropped");
            }
            Err(e) => {
                return Err(PipelineError::BadRecord {
                    path: file.to_owned(),
                    line: i + 1,
                    source: e,
                });
            }
        }
    }
    Ok(out)
}

/// Appends records to the results file, one line each, as they are made.
struct Appender {
    file: Mutex<std::fs::File>,
    path: PathBuf,
}

impl Appender {
    fn open(path: &Path) -> Result<Self, PipelineError> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| io_error("open", path, e))?;
        Ok(Self {
            file: Mutex::new(file),
            path: path.to_owned(),
        })
    }

    fn push(&self, record: &PaperRecord) -> Result<(), PipelineError> {
        let mut line = serde_json::to_vec(record).map_err(PipelineError::Json)?;
        line.push(b'\n');
        let mut f = self.file.lock().unwrap_or_else(PoisonError::into_inner);
        f.write_all(&line)
            .and_then(|()| f.flush())
            .map_err(|e| io_error("write", &self.path, e))
    }
}

/// Runs the paper's experiments with the models of `home` and the parameters of `cfg`,
/// resuming the run in `options.out` when there is one made with the same settings.
pub fn run_paper(
    home: &AssetHome,
    cfg: &Config,
    options: &PaperOptions,
    progress: &dyn Progress,
) -> Result<PaperOutcome, PipelineError> {
    let started = Instant::now();
    let args = options;
    let mut cfg = cfg.clone();
    if let Some(seeds) = &args.house_seeds {
        // In the config, so the run's settings (and a resume's check of them) carry it.
        cfg.paper.generated_houses.clone_from(seeds);
    }
    let cfg = &cfg;
    let p = &cfg.paper;
    std::fs::create_dir_all(&args.out).map_err(|e| io_error("create", &args.out, e))?;
    let encoder = models::text_encoder(home, cfg)?;
    let backend = models::commonsense_backend(home, cfg, &args.llm, encoder.clone())?;
    let commonsense = backend.commonsense.clone();
    let settings = RunSettings {
        quick: args.quick,
        seed: args.seed,
        backend: commonsense.name().to_owned(),
        config: cfg.to_toml_string(),
    };
    let settings_file = args.out.join("run.json");
    if let Ok(text) = std::fs::read_to_string(&settings_file) {
        let before: RunSettings =
            serde_json::from_str(&text).map_err(|source| PipelineError::BadRunDescription {
                path: settings_file.clone(),
                source,
            })?;
        if before != settings {
            return Err(PipelineError::OtherSettings {
                out: args.out.clone(),
            });
        }
    }
    let settings_json = serde_json::to_vec_pretty(&settings).map_err(PipelineError::Json)?;
    write(&settings_file, &settings_json)?;
    write(&args.out.join("config.toml"), settings.config.as_bytes())?;
    let results_file = args.out.join("results.jsonl");
    let mut records = read_records(&results_file)?;
    let done: BTreeSet<String> = records.iter().map(PaperRecord::key).collect();
    if !done.is_empty() {
        tracing::info!(records = done.len(), "resuming: these jobs are done");
    }

    // The scenes, scanned and mapped (deterministic: a resumed run scans again).
    let priors = models::house_priors(home)?;
    let mut scenes = Vec::new();
    let house_seeds: &[u64] = if args.quick {
        &p.generated_houses[..p.generated_houses.len().min(1)]
    } else {
        &p.generated_houses
    };
    let rooms = args.quick.then_some(p.quick_house_rooms);
    for &seed in house_seeds {
        scenes.push(oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(seed, rooms)?);
    }
    if p.procthor_house && !args.quick {
        let file = oon_config::data_dir().join("procthor-houses/procthor_train_1.json");
        scenes.push(oon_sim::procthor::import_house(&file, &priors.assets)?);
    }
    if scenes.is_empty() {
        return Err(PipelineError::NoScenes);
    }
    progress.begin("scenes scanned", scenes.len() as u64);
    let mut houses: Vec<NavHouse> = Vec::new();
    for scene in scenes {
        progress.message(&scene.name);
        houses.push(oon_bench::scan_house(
            scene,
            cfg,
            encoder.as_ref(),
            commonsense.as_ref(),
        )?);
        progress.step();
    }
    progress.end();
    let names: Vec<String> = houses.iter().map(|h| h.scene.name.clone()).collect();
    let appender = Appender::open(&results_file)?;

    // Table I: object queries of the scan's map.
    let per_kind = if args.quick {
        p.quick_queries_per_kind
    } else {
        p.queries_per_kind
    };
    for (i, house) in houses.iter().enumerate() {
        let mapped: BTreeSet<String> = house
            .graph
            .objects
            .iter()
            .filter_map(|o| o.source_id.clone())
            .collect();
        let queries =
            oon_sim::object_queries(&house.scene, &mapped, per_kind, args.seed + i as u64);
        let answered = oon_bench::run_queries(
            &house.scene,
            &house.graph,
            &queries,
            encoder.as_ref(),
            &cfg.query,
            p,
        )?;
        for r in answered {
            if !done.contains(&query_key(&r.scene, &r.query, r.method)) {
                let record = PaperRecord::Query(r);
                appender.push(&record)?;
                records.push(record);
            }
        }
    }

    // Tables II, III and Fig. 5: task sequences, every method.
    let sequences_per_scene = if args.quick {
        p.quick_sequences_per_scene
    } else {
        p.sequences_per_scene
    };
    let seqs = oon_bench::make_sequences(&houses, sequences_per_scene, args.seed, cfg, &priors)?;
    if let Some(dir) = &args.traces {
        std::fs::create_dir_all(dir).map_err(|e| io_error("create the trace folder", dir, e))?;
    }
    let jobs = oon_bench::paper::sequence_jobs(
        seqs.iter()
            .enumerate()
            .map(|(s, (h, seq))| (s, houses[*h].scene.name.as_str(), seq.seed)),
        &done,
        if args.quick {
            sequences_per_scene
        } else {
            p.ablation_sequences_per_scene
        },
    );
    progress.begin(
        "sequence runs",
        jobs.iter().map(|j| j.methods.len() as u64).sum(),
    );
    let llm_check = backend.image_check(cfg);
    let backends = oon_nav::Models {
        text: encoder.as_ref(),
        image: None,
        commonsense: commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let pictured = seqs
        .first()
        .map(|(h, s)| (houses[*h].scene.name.clone(), s.seed));
    let kept: Mutex<BTreeMap<Method, SequenceRun>> = Mutex::new(BTreeMap::new());
    let failed: Mutex<Option<PipelineError>> = Mutex::new(None);
    let made = oon_bench::run_jobs(
        &houses,
        &seqs,
        &jobs,
        cfg,
        backends,
        &|record: &RunRecord, run: &SequenceRun| {
            let traced = args.traces.as_ref().map_or(Ok(()), |dir| {
                oon_config::files::write_jsonl(
                    &dir.join(record.trace_file_name()),
                    run.trace.iter(),
                )
                .map_err(PipelineError::from)
            });
            if let Err(e) =
                traced.and_then(|()| appender.push(&PaperRecord::Sequence(record.clone())))
            {
                failed
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .get_or_insert(e);
            }
            if pictured.as_ref() == Some(&(record.house.clone(), record.sequence)) {
                kept.lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .insert(record.method, run.clone());
            }
            progress.message(&format!(
                "{} seq {} {}",
                record.house,
                record.sequence,
                record.method.name()
            ));
            progress.step();
        },
    )?;
    progress.end();
    if let Some(e) = failed.into_inner().unwrap_or_else(PoisonError::into_inner) {
        return Err(e);
    }
    records.extend(made.into_iter().map(PaperRecord::Sequence));

    // The results file, rewritten whole in job order: the same run gives the same file.
    let mut sorted: Vec<&PaperRecord> = records.iter().collect();
    sorted.sort_by_key(|r| r.key());
    sorted.dedup_by_key(|r| r.key());
    let mut bytes = Vec::new();
    for r in &sorted {
        serde_json::to_writer(&mut bytes, r).map_err(PipelineError::Json)?;
        bytes.push(b'\n');
    }
    drop(appender);
    write(&results_file, &bytes)?;

    // Pictures: the first sequence of the first scene, per method (run again, in parallel,
    // when an earlier invocation made it).
    let missing = {
        let have = kept.lock().unwrap_or_else(PoisonError::into_inner);
        oon_bench::SequenceJob {
            sequence: 0,
            methods: PAPER_METHODS
                .iter()
                .filter(|m| !have.contains_key(m))
                .map(|m| (*m, oon_bench::paper::goals_to_run(*m)))
                .collect(),
        }
    };
    if !seqs.is_empty() && !missing.methods.is_empty() {
        oon_bench::run_jobs(
            &houses,
            &seqs,
            &[missing],
            cfg,
            backends,
            &|record: &RunRecord, run: &SequenceRun| {
                kept.lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .insert(record.method, run.clone());
            },
        )?;
    }
    let kept = kept.into_inner().unwrap_or_else(PoisonError::into_inner);
    let mut pictures = Vec::new();
    if let Some((h, seq)) = seqs.first() {
        let house = &houses[*h];
        for m in PAPER_METHODS {
            if let Some(run) = kept.get(&m) {
                let file = format!("paths-{}.png", m.name());
                oon_viz::pictures::save_paths(
                    &house.scene,
                    &house.nav,
                    seq,
                    run,
                    &args.out.join(&file),
                )?;
                pictures.push((m.name().to_owned(), file));
            }
        }
    }

    let results = aggregate(&records, &names);
    let series: Vec<oon_viz::pictures::Series> = results
        .fig5
        .iter()
        .map(|s| {
            let points = s.spl.iter().map(|e| (e.mean, e.lo, e.hi)).collect();
            (s.method.name().to_owned(), points)
        })
        .collect();
    let fig5 = "fig5-spl-by-goal.png".to_owned();
    oon_viz::pictures::save_line_plot(
        "SPL by goal index (95% bootstrap intervals)",
        "goal index in the sequence",
        "SPL",
        &series,
        &args.out.join(&fig5),
    )?;
    let meta = ReportMeta {
        command: args.command.clone(),
        quick: args.quick,
        backend: settings.backend.clone(),
        elapsed_s: started.elapsed().as_secs_f64(),
        fig5: Some(fig5),
        pictures,
    };
    let md = markdown(&results, &meta);
    write(&args.out.join("report.md"), md.as_bytes())?;
    let report = args.out.join("report.html");
    write(&report, html(&results, &meta).as_bytes())?;
    Ok(PaperOutcome {
        results,
        markdown: md,
        report,
    })
}
