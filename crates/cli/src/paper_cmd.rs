//! `bench paper`: the paper's experiments (Sec. IV) as one command — the scenes scanned and
//! mapped, Table I's object queries, the task sequences of Tables II and III and Fig. 5 run
//! by every method — with raw results appended to `results.jsonl` as they are made (a run
//! stopped part-way resumes where it stopped), and a Markdown and an HTML report with the
//! SPL plot and a top-down picture of one sequence per method.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use anyhow::{Context, bail};
use oon_bench::paper::{PAPER_METHODS, PaperRecord, aggregate, query_key};
use oon_bench::paper_report::{ReportMeta, html, markdown};
use oon_bench::{NavHouse, RunRecord, SequenceRun};
use oon_nav::Method;
use serde::{Deserialize, Serialize};

use crate::AppContext;
use crate::models::{self, LlmArgs};

/// `bench paper` options.
#[derive(clap::Args)]
pub struct PaperArgs {
    /// Folder for the report, plot, pictures, raw results and the config used.
    #[arg(long)]
    out: PathBuf,
    /// The small run: the first generated house only, with paper.quick_house_rooms rooms, and
    /// paper.quick_* sequences and queries.
    #[arg(long)]
    quick: bool,
    /// Seed of the task sequences and the queries.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The generated houses by seed, instead of paper.generated_houses (default [1, 2], the
    /// development houses): a range A..B (both ends included) or a comma list, e.g.
    /// 1001..1010 or 3,7,42. With --quick, the first of them.
    #[arg(long, value_name = "SEEDS")]
    house_seeds: Option<String>,
    #[command(flatten)]
    llm: LlmArgs,
    /// Print the headline numbers as JSON instead of the tables.
    #[arg(long)]
    json: bool,
    /// Write the decision trace of each sequence run this invocation makes to
    /// DIR/HOUSE-seqN-METHOD.jsonl (runs resumed from the results file have none).
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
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
fn read_records(file: &Path) -> anyhow::Result<Vec<PaperRecord>> {
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", file.display())),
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
            Err(e) => bail!("{}:{}: not a result record: {e}", file.display(), i + 1),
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
    fn open(path: &Path) -> anyhow::Result<Self> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok(Self {
            file: Mutex::new(file),
            path: path.to_owned(),
        })
    }

    fn push(&self, record: &PaperRecord) -> anyhow::Result<()> {
        let mut line = serde_json::to_vec(record)?;
        line.push(b'\n');
        let mut f = self.file.lock().unwrap_or_else(PoisonError::into_inner);
        f.write_all(&line)
            .and_then(|()| f.flush())
            .with_context(|| format!("cannot write {}", self.path.display()))
    }
}

pub fn paper(ctx: &AppContext, args: &PaperArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut cfg = ctx.config.clone();
    if let Some(text) = &args.house_seeds {
        // In the config, so the run's settings (and a resume's check of them) carry it.
        cfg.paper.generated_houses =
            crate::house_seeds::parse(text).map_err(|e| anyhow::anyhow!("--house-seeds: {e}"))?;
    }
    let cfg = &cfg;
    let p = &cfg.paper;
    let hidden = ctx.quiet || args.json;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let encoder = models::text_encoder(ctx)?;
    let backend = models::commonsense_backend(ctx, &args.llm, encoder.clone())?;
    let commonsense: Arc<dyn oon_core::Commonsense> = backend.commonsense.clone();
    let settings = RunSettings {
        quick: args.quick,
        seed: args.seed,
        backend: commonsense.name().to_owned(),
        config: cfg.to_toml_string(),
    };
    let settings_file = args.out.join("run.json");
    if let Ok(text) = std::fs::read_to_string(&settings_file) {
        let before: RunSettings = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a run description", settings_file.display()))?;
        if before != settings {
            bail!(
                "{} holds a run made with other settings (--quick, --seed, --llm or the config \
                 differ): resume it with the same ones, or give another --out",
                args.out.display()
            );
        }
    }
    oon_config::files::write_atomic(&settings_file, &serde_json::to_vec_pretty(&settings)?)
        .with_context(|| format!("cannot write {}", settings_file.display()))?;
    oon_config::files::write_atomic(&args.out.join("config.toml"), settings.config.as_bytes())
        .context("cannot write config.toml")?;
    let results_file = args.out.join("results.jsonl");
    let mut records = read_records(&results_file)?;
    let done: BTreeSet<String> = records.iter().map(PaperRecord::key).collect();
    if !done.is_empty() {
        tracing::info!(records = done.len(), "resuming: these jobs are done");
    }

    // The scenes, scanned and mapped (deterministic: a resumed run scans again).
    let priors = ctx.priors()?;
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
        bail!("no scenes: paper.generated_houses is empty and paper.procthor_house is off");
    }
    let bar = crate::progress::bar(
        scenes.len() as u64,
        "{bar:30} {pos}/{len} scenes scanned {msg} {elapsed}",
        hidden,
    );
    let mut houses: Vec<NavHouse> = Vec::new();
    for scene in scenes {
        bar.set_message(scene.name.clone());
        houses.push(oon_bench::scan_house(
            scene,
            cfg,
            encoder.as_ref(),
            commonsense.as_ref(),
        )?);
        bar.inc(1);
    }
    bar.finish_and_clear();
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
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the trace folder {}", dir.display()))?;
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
    let bar = crate::progress::bar(
        jobs.iter().map(|j| j.methods.len() as u64).sum(),
        "{bar:30} {pos}/{len} sequence runs {msg} {elapsed}",
        hidden,
    );
    let llm_check = backend.image_check(cfg);
    let backends = oon_bench::Backends {
        text: encoder.as_ref(),
        image: None,
        commonsense: commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let pictured = seqs
        .first()
        .map(|(h, s)| (houses[*h].scene.name.clone(), s.seed));
    let kept: Mutex<BTreeMap<Method, SequenceRun>> = Mutex::new(BTreeMap::new());
    let failed: Mutex<Option<anyhow::Error>> = Mutex::new(None);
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
                .map_err(anyhow::Error::from)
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
            bar.set_message(format!(
                "{} seq {} {}",
                record.house,
                record.sequence,
                record.method.name()
            ));
            bar.inc(1);
        },
    )?;
    bar.finish_and_clear();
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
        serde_json::to_writer(&mut bytes, r)?;
        bytes.push(b'\n');
    }
    drop(appender);
    oon_config::files::write_atomic(&results_file, &bytes)
        .with_context(|| format!("cannot write {}", results_file.display()))?;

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
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let meta = ReportMeta {
        command,
        quick: args.quick,
        backend: settings.backend.clone(),
        elapsed_s: started.elapsed().as_secs_f64(),
        fig5: Some(fig5),
        pictures,
    };
    let md = markdown(&results, &meta);
    oon_config::files::write_atomic(&args.out.join("report.md"), md.as_bytes())
        .context("cannot write report.md")?;
    oon_config::files::write_atomic(
        &args.out.join("report.html"),
        html(&results, &meta).as_bytes(),
    )
    .context("cannot write report.html")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results.headline())?);
    } else {
        print!("{md}");
        println!("Report: {}", args.out.join("report.html").display());
    }
    Ok(())
}
