//! `openobject-nav navigate …`: goals run by the navigator in the simulator, and the
//! navigation evaluation over generated houses.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use oon_bench::{GoalResult, MethodSummary, NavHouse, RunRecord, SequenceRun};
use oon_crsg::{Crsg, CrsgBuilder, QueryEngine};
use oon_nav::Method;
use oon_sim::{Goal, GoalKind, GtMapBuilder, NavGrid, Scene, TaskGenerator};

use crate::table::Table;
use crate::{AppContext, models};

/// `navigate --scene … --graph … --goal …`, or `navigate bench …`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct NavigateArgs {
    #[command(subcommand)]
    command: Option<NavigateCommand>,
    /// The house (scene JSON, as scanned).
    #[arg(long, required = true)]
    scene: Option<PathBuf>,
    /// The graph built from its scan (`graph build`).
    #[arg(long, required = true)]
    graph: Option<PathBuf>,
    /// A text goal ("the black mug", "the mug on the dining table"; "a mug" for any mug);
    /// repeat for a sequence.
    #[arg(long = "goal", value_name = "TEXT")]
    goals: Vec<String>,
    /// An image goal: a picture from `sim tasks --out`, with its detections in the folder of
    /// the same name (NNNNNN.png + NNNNNN.json, see docs/mapping.md). Runs after the text
    /// goals.
    #[arg(long = "image-goal", value_name = "PNG")]
    image_goals: Vec<PathBuf>,
    /// The method: ours, ours-text, ours-llm, only-carriers-random, only-carriers-llm,
    /// no-update, reset-each-goal, nearest-unexplored, oracle.
    #[arg(long, default_value = "ours")]
    method: String,
    /// Seeds the robot's start, the objects moved between goals and every random choice.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write every decision to this JSONL file (atomically).
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Draw the robot's path per goal over the house (PNG).
    #[arg(long = "top-down", value_name = "PNG")]
    top_down: Option<PathBuf>,
    /// Print `{"goals": [...], "sr", "spl"}`.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    llm: models::LlmArgs,
    /// Look image goals up by CLIP, with this OpenAI-CLIP folder (config.json,
    /// model.safetensors, tokenizer.json; see docs/clip.md); the graph needs CLIP features
    /// (`map --clip`). Without it, image goals go by their captions.
    #[arg(long, value_name = "DIR")]
    clip: Option<PathBuf>,
}

#[derive(Subcommand)]
enum NavigateCommand {
    /// The navigation evaluation: generated houses, each scanned and mapped with the
    /// default perception and turned into a graph; seeded sequences of goals with objects
    /// moved between goals; every method on the same sequences. Prints SR and SPL (with
    /// 95% bootstrap intervals) and SPL by goal index.
    ///
    /// Example: openobject-nav navigate bench --house-seeds 1001..1010 --sequences 5 --out runs.jsonl
    Bench(BenchArgs),
}

/// `navigate bench` options.
#[derive(Args)]
struct BenchArgs {
    /// Generated houses: seeds 1..=N (default 10; the development houses the defaults were
    /// tuned on). Report on other seeds with --house-seeds.
    #[arg(long, conflicts_with = "house_seeds")]
    houses: Option<u64>,
    /// Generated houses by seed: a range A..B (both ends included) or a comma list, e.g.
    /// 1001..1010 or 3,7,42.
    #[arg(long, value_name = "SEEDS")]
    house_seeds: Option<String>,
    /// Sequences per house.
    #[arg(long, default_value_t = 5)]
    sequences: usize,
    /// Methods to run (default: all).
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// First sequence seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where moved objects go: `people` (as people put things away or leave them out, by
    /// the Housekeep votes), `uniform` (any carrier, as the paper moves them) or `prior`
    /// (carriers by ProcTHOR's receptacle frequencies); default tasks.move_policy.
    #[arg(long, value_name = "POLICY")]
    move_policy: Option<String>,
    /// Write every goal's result as JSONL (atomically, at the end).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write each sequence run's decision trace to DIR/HOUSE-seqN-METHOD.jsonl.
    #[arg(long, value_name = "DIR")]
    traces: Option<PathBuf>,
    /// Print the summaries as JSON: `{"pooled": [...], "houses": [{"house", "methods"}],
    /// "levels": [rates by goal level and kind], "failures": [failed goals by stage]}`.
    #[arg(long)]
    json: bool,
}

impl BenchArgs {
    /// The house seeds to run.
    fn seeds(&self) -> anyhow::Result<Vec<u64>> {
        match (&self.house_seeds, self.houses) {
            (Some(text), _) => {
                crate::house_seeds::parse(text).map_err(|e| anyhow::anyhow!("--house-seeds: {e}"))
            }
            (None, n) => Ok((1..=n.unwrap_or(10)).collect()),
        }
    }
}

/// Runs `navigate`.
pub fn run(args: NavigateArgs, ctx: &AppContext) -> anyhow::Result<()> {
    if let Some(NavigateCommand::Bench(bench_args)) = args.command {
        let mut cfg = ctx.config.clone();
        if let Some(p) = &bench_args.move_policy {
            if oon_sim::MovePolicy::from_name(p).is_none() {
                bail!("--move-policy {p:?}: use people, uniform or prior");
            }
            cfg.tasks.move_policy.clone_from(p);
        }
        let ctx = AppContext {
            config: cfg,
            home: ctx.home.clone(),
            quiet: ctx.quiet,
        };
        return bench(&ctx, &bench_args);
    }
    let (Some(scene), Some(graph)) = (&args.scene, &args.graph) else {
        bail!("navigate needs --scene and --graph (or the bench subcommand)");
    };
    let method: Method = args.method.parse()?;
    if args.goals.is_empty() && args.image_goals.is_empty() {
        bail!("give at least one --goal TEXT or --image-goal PNG");
    }
    navigate(ctx, scene, graph, &args, method)
}

/// The scene object a text goal means: the best hit of the same query on the ground-truth
/// graph of the house as scanned (what the user saw when they last looked), if it scores at
/// least nav.target_min_score.
fn true_target(
    truth: &Crsg,
    ctx: &AppContext,
    text: &str,
    encoder: &dyn oon_core::TextEncoder,
) -> anyhow::Result<String> {
    let engine = QueryEngine::new(truth, encoder, &ctx.config.query);
    let hits = engine.text(text)?;
    hits.iter()
        .filter(|h| h.score >= ctx.config.nav.target_min_score)
        .filter_map(|h| truth.object(h.object_id))
        .find(|o| o.carrier.is_some())
        .and_then(|o| o.source_id.clone())
        .with_context(|| {
            format!(
                "goal {text:?}: the house holds no carried object like it (best match {:?}); \
                 name something in `scene show`",
                hits.first().map(|h| &h.caption)
            )
        })
}

/// An image goal read from `goal.png` and its detections in `goal/000000.{png,json}`: the
/// goal (its target is the scene object of the picture's target detection) and the picture.
fn image_goal(
    file: &Path,
    scene: &Scene,
    max_mask_fraction: f32,
) -> anyhow::Result<(Goal, oon_sim::GoalPicture)> {
    let img = image::open(file)
        .with_context(|| format!("{}: cannot read the goal picture", file.display()))?
        .to_rgb8();
    let dir = file.with_extension("");
    let segmenter = oon_mapping::FileSegmenter::new(&dir);
    let detections = segmenter
        .read(0, img.width(), img.height())
        .with_context(|| {
            format!(
                "{}: an image goal needs its detections in {} (written by `sim tasks --out`)",
                file.display(),
                dir.display()
            )
        })?;
    // Masks mapping would drop as too big are no target, but may be what it rests on.
    let limit = max_mask_fraction * (img.width() * img.height()) as f32;
    let (detections, background) = detections
        .into_iter()
        .partition(|d| d.mask.len() as f32 <= limit);
    let picture = oon_sim::GoalPicture {
        width: img.width(),
        height: img.height(),
        rgb: img.pixels().map(|p| p.0).collect(),
        detections,
        background,
    };
    let d = picture
        .target_detection()
        .with_context(|| format!("{}: no object detected in the goal picture", file.display()))?;
    let target_id = d
        .source_id
        .clone()
        .filter(|id| scene.object(id).is_some())
        .with_context(|| {
            format!(
                "{}: its detection names no object of {} (source_id), so success cannot be scored",
                file.display(),
                scene.name
            )
        })?;
    let goal = Goal {
        kind: GoalKind::Image,
        text: None,
        image_view: None,
        label: d.captions.first().cloned().unwrap_or_default(),
        target_id,
        distractor_ids: Vec::new(),
        changes_before: Vec::new(),
    };
    Ok((goal, picture))
}

fn navigate(
    ctx: &AppContext,
    scene_file: &Path,
    graph_file: &Path,
    args: &NavigateArgs,
    method: Method,
) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let scene = Scene::load(scene_file)?;
    let graph = Crsg::load(graph_file)?;
    let encoder = models::text_encoder(ctx)?;
    let llm = models::commonsense_backend(ctx, &args.llm, encoder.clone())?;
    let priors = ctx.priors()?;
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let truth_map = GtMapBuilder::new(&cfg.gt_map).build(&scene, encoder.as_ref())?;
    let prior = models::commonsense(ctx, encoder.clone())?;
    let (truth, _) = CrsgBuilder::new(&cfg.crsg).build(&truth_map, encoder.as_ref(), &prior)?;
    let mut goals = Vec::new();
    for text in &args.goals {
        // "a mug": any mug counts (scored against every mug in the house).
        let kind = if oon_nav::category_of(text).is_some() {
            GoalKind::Category
        } else {
            GoalKind::Text
        };
        goals.push(Goal {
            kind,
            text: Some(text.clone()),
            image_view: None,
            label: text.clone(),
            target_id: true_target(&truth, ctx, text, encoder.as_ref())?,
            distractor_ids: Vec::new(),
            changes_before: Vec::new(),
        });
    }
    let mut pictures = Vec::new();
    for file in &args.image_goals {
        let (goal, picture) = image_goal(file, &scene, cfg.mapping.max_mask_fraction)?;
        pictures.push((goals.len(), picture));
        goals.push(goal);
    }
    let seq = TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors)
        .with_goals(&scene, &nav, args.seed, goals)
        .map_err(|e| anyhow::anyhow!("{}: {e}", scene_file.display()))?
        .with_goal_pictures(pictures);
    let clip = match &args.clip {
        Some(dir) => Some(oon_embed::ClipEncoder::load(dir)?),
        None => None,
    };
    let llm_check = llm.image_check(cfg);
    let backends = oon_bench::Backends {
        text: encoder.as_ref(),
        image: clip.as_ref().map(|c| c as &dyn oon_core::ImageEncoder),
        commonsense: llm.commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let run = oon_bench::run_sequence(&seq, &graph, &nav, cfg, method, backends)?;
    if let Some(file) = &args.trace {
        oon_config::files::write_jsonl(file, run.trace.iter())?;
    }
    if let Some(file) = &args.top_down {
        oon_viz::pictures::save_paths(&scene, &nav, &seq, &run, file)?;
    }
    print_run(&run, args.json, ctx.quiet)
}

fn print_run(run: &SequenceRun, json: bool, quiet: bool) -> anyhow::Result<()> {
    let oon_bench::RunRates {
        sr,
        instance_sr,
        spl,
    } = run.rates();
    if json {
        let doc = serde_json::json!({
            "goals": run.goals, "sr": sr, "instance_sr": instance_sr, "spl": spl,
            "method": run.method,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    let mut t = Table::new(&[
        "goal",
        "kind",
        "success",
        "instance",
        "path (m)",
        "shortest (m)",
        "SPL",
        "explorations",
        "ended",
    ]);
    for i in 4..8 {
        t = t.right(i);
    }
    for g in &run.goals {
        t.row(goal_row(g));
    }
    print!("{}", t.render());
    if !quiet {
        println!(
            "{}: SR {sr:.3}, instance SR {instance_sr:.3}, SPL {spl:.3}",
            run.method.name()
        );
    }
    Ok(())
}

fn goal_row(g: &GoalResult) -> Vec<String> {
    vec![
        g.goal.clone(),
        g.kind.name().to_owned(),
        if g.success { "yes" } else { "no" }.to_owned(),
        if g.instance_success { "yes" } else { "no" }.to_owned(),
        format!("{:.2}", g.path_length),
        format!("{:.2}", g.shortest_path),
        format!("{:.3}", g.spl),
        g.explorations.to_string(),
        g.ended.map_or_else(
            || "-".to_owned(),
            |e| {
                serde_json::to_value(e)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default()
            },
        ),
    ]
}

fn bench(ctx: &AppContext, args: &BenchArgs) -> anyhow::Result<()> {
    let house_seeds = args.seeds()?;
    let BenchArgs {
        sequences,
        ref methods,
        seed,
        ref out,
        ref traces,
        json,
        ..
    } = *args;
    let cfg = &ctx.config;
    let methods: Vec<Method> = if methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        methods
            .iter()
            .map(|m| m.parse::<Method>().map_err(anyhow::Error::from))
            .collect::<anyhow::Result<_>>()?
    };
    let priors = ctx.priors()?;
    let encoder = models::text_encoder(ctx)?;
    // The configured backend (llm.backend) answers every commonsense question of the scan
    // and the navigation.
    let backend = models::commonsense_backend(ctx, &models::LlmArgs::default(), encoder.clone())?;
    let commonsense = backend.commonsense.as_ref();
    let hidden = ctx.quiet || json;
    let bar = progress(house_seeds.len() as u64, "houses scanned", hidden);
    let mut built: Vec<NavHouse> = Vec::new();
    for &h in &house_seeds {
        let scene = oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(h, None)?;
        bar.set_message(scene.name.clone());
        built.push(oon_bench::scan_house(
            scene,
            cfg,
            encoder.as_ref(),
            commonsense,
        )?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let seqs = oon_bench::make_sequences(&built, sequences, seed, cfg, &priors)?;
    let bar = progress((seqs.len() * methods.len()) as u64, "sequence runs", hidden);
    let runs = oon_bench::run_all(
        &built,
        &seqs,
        &methods,
        cfg,
        encoder.as_ref(),
        commonsense,
        &|r: &RunRecord| {
            bar.set_message(format!(
                "{} seq {} {}",
                r.house,
                r.sequence,
                r.method.name()
            ));
            bar.inc(1);
        },
    )?;
    bar.finish_and_clear();
    if let Some(dir) = traces {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("creating the trace folder {}", dir.display()))?;
        for (r, run) in &runs {
            oon_config::files::write_jsonl(&dir.join(r.trace_file_name()), run.trace.iter())?;
        }
    }
    let records: Vec<RunRecord> = runs.into_iter().map(|(r, _)| r).collect();
    if let Some(file) = out {
        oon_config::files::write_jsonl(file, records.iter())?;
    }
    let refs: Vec<&RunRecord> = records.iter().collect();
    let (pooled, per_house) = oon_bench::summaries_by_house(&methods, &refs);
    let levels: Vec<oon_bench::LevelRates> = methods
        .iter()
        .map(|m| {
            let mine: Vec<&RunRecord> = records.iter().filter(|r| r.method == *m).collect();
            oon_bench::LevelRates::new(*m, &mine)
        })
        .collect();
    let failures = oon_bench::failure::failure_counts(&refs);
    if json {
        let doc = serde_json::json!({
            "pooled": pooled, "houses": per_house, "levels": levels, "failures": failures,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "{} houses (seeds {}), {} sequences, {} goals per method; 95% cluster-bootstrap \
         intervals over sequences, stratified by house",
        built.len(),
        house_seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(","),
        seqs.len(),
        pooled.first().map_or(0, |s| s.goals)
    );
    println!("\nAll houses:");
    print!("{}", summary_table(&pooled));
    for h in &per_house {
        println!("\n{}:", h.house);
        print!("{}", summary_table(&h.methods));
    }
    println!("\nBy goal level (category: any of the category counts; instance: only the target):");
    print!("{}", level_table(&levels));
    println!(
        "\nWhy goals failed (the first stage that lost the target, from ground truth; share of \
         the goals run):"
    );
    print!("{}", failure_table(&failures));
    Ok(())
}

/// Failed goals per method by the first stage that lost the target.
pub fn failure_table(counts: &[oon_bench::failure::FailureCounts]) -> String {
    let header = oon_bench::failure::failure_header();
    let names: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&names);
    for i in 1..names.len() {
        t = t.right(i);
    }
    for row in oon_bench::failure::failure_rows(counts) {
        t.row(row);
    }
    t.render()
}

fn progress(len: u64, what: &str, hidden: bool) -> indicatif::ProgressBar {
    let template = format!("{{bar:30}} {{pos}}/{{len}} {what} {{msg}} {{elapsed}}");
    crate::progress::bar(len, &template, hidden)
}

/// SR and SPL by goal level (with 95% intervals) and by instance kind, per method.
pub fn level_table(levels: &[oon_bench::LevelRates]) -> String {
    let header = oon_bench::level_header();
    let names: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&names).right(1).right(4);
    for row in oon_bench::level_rows(levels) {
        t.row(row);
    }
    t.render()
}

/// The evaluation table: SR, instance SR and SPL with 95% intervals, SPL of goal 1 and of
/// goals 2–5, Tasks_SR.
pub fn summary_table(summaries: &[MethodSummary]) -> String {
    let ci = |e: &oon_bench::Estimate| format!("{:.3} [{:.3}, {:.3}]", e.mean, e.lo, e.hi);
    let mut t = Table::new(&[
        "method",
        "goals",
        "SR [95% CI]",
        "instance SR [95% CI]",
        "SPL [95% CI]",
        "SPL goal 1",
        "SPL goals 2-5 [95% CI]",
        "SPL by goal",
        "Tasks_SR(1..5)",
        "Tasks_SR(all) [95% CI]",
        "path (m)",
        "explorations",
    ])
    .right(1)
    .right(5)
    .right(10)
    .right(11);
    for s in summaries {
        let list = |v: &[f32]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        t.row(vec![
            s.method.name().to_owned(),
            s.goals.to_string(),
            ci(&s.sr),
            ci(&s.instance_sr),
            ci(&s.spl),
            format!("{:.3}", s.spl_by_goal.first().copied().unwrap_or(0.0)),
            ci(&s.spl_later),
            list(&s.spl_by_goal),
            list(&s.tasks_sr),
            ci(&s.tasks_sr_all),
            format!("{:.1}", s.path_length_mean),
            format!("{:.1}", s.explorations_mean),
        ]);
    }
    t.render()
}
