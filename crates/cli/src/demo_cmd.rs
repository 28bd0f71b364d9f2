//! `openobject-nav demo`: the main job end to end, into one folder. A house (generated, or a
//! ProcTHOR house), its RGB-D scan recorded as a dataset, the instance map fused from that
//! recording, the Carrier-Relationship Scene Graph built from the map, and a five-goal
//! sequence navigated with that graph while objects move between goals; pictures, the graph
//! as JSON and as a tree, metrics and the decision trace.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use oon_crsg::{Crsg, CrsgBuilder};
use oon_mapping::{FileSegmenter, Mapper};
use oon_nav::Method;
use oon_sim::{NavGrid, Scene, TaskGenerator};
use serde_json::json;

use crate::table::Table;
use crate::{AppContext, models};

/// `demo [--out DIR] [--procthor FILE] [--seed N]`.
#[derive(Args)]
pub struct DemoArgs {
    /// The folder to write everything into (created; the demo's files in it, `scan/` among
    /// them, are replaced).
    #[arg(long, short, default_value = "out/demo", value_name = "DIR")]
    out: PathBuf,
    /// Use this ProcTHOR house JSON instead of a generated house.
    #[arg(long, value_name = "FILE")]
    procthor: Option<PathBuf>,
    /// Seeds the generated house, the robot's start, the goals and the objects moved (the
    /// default is a 10-room house).
    #[arg(long, default_value_t = 17)]
    seed: u64,
    /// Rooms of the generated house (default: drawn from house.rooms_min..=house.rooms_max).
    #[arg(long)]
    rooms: Option<usize>,
    /// Goals in the sequence.
    #[arg(long, default_value_t = 5)]
    goals: usize,
    /// The navigation method (see `navigate --help`).
    #[arg(long, default_value = "ours")]
    method: String,
    /// Where moved objects go: `people` (by the votes of the shared data's placement
    /// study; needs the data folder), `uniform` or `prior`; default tasks.move_policy.
    #[arg(long, value_name = "POLICY")]
    move_policy: Option<String>,
    /// Print the summary as JSON (the contents of metrics.json) instead of tables.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    llm: models::LlmArgs,
}

/// A stage of the demo, for the progress line.
fn stage(bar: &indicatif::ProgressBar, what: &str) {
    bar.set_message(what.to_owned());
    tracing::info!("{what}");
}

/// Runs `demo`.
pub fn run(args: DemoArgs, ctx: &AppContext) -> anyhow::Result<()> {
    let started = Instant::now();
    anyhow::ensure!(
        (1..=10).contains(&args.goals),
        "--goals {}: give 1 to 10",
        args.goals
    );
    let method: Method = args.method.parse()?;
    let mut cfg = ctx.config.clone();
    cfg.tasks.goals_min = args.goals;
    cfg.tasks.goals_max = args.goals;
    if let Some(p) = &args.move_policy {
        cfg.tasks.move_policy.clone_from(p);
    }
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| {
        format!(
            "cannot create the output folder {} (give another with --out DIR)",
            out.display()
        )
    })?;
    let hidden = ctx.quiet || args.json;
    let encoder = models::text_encoder(ctx)?;
    let llm = models::commonsense_backend(ctx, &args.llm, encoder.clone())?;
    let prior = models::commonsense(ctx, encoder.clone())?;
    let priors = ctx.priors()?;
    // Refused before the scan, not after it.
    TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors).policy()?;

    // 1. The house.
    let scene = match &args.procthor {
        Some(file) => {
            let db = ctx
                .home
                .require(ctx.home.procthor_db("asset-database.json"))?;
            let assets = oon_sim::procthor::AssetDatabase::load(&db)?;
            oon_sim::procthor::import_house(file, &assets)?
        }
        None => {
            oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(args.seed, args.rooms)?
        }
    };
    scene.save(&out.join("scene.json"))?;
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);

    // 2. The scan, recorded as an RGB-D dataset.
    let scan_dir = out.join("scan");
    // A scan of an earlier run would leave its extra frames behind.
    if scan_dir.join("poses.txt").is_file() {
        std::fs::remove_dir_all(&scan_dir)
            .with_context(|| format!("cannot replace the earlier scan {}", scan_dir.display()))?;
    }
    let options = oon_bench::ScanOptions {
        perfect: false,
        keep_seen: true,
        record_to: Some(&scan_dir),
    };
    let recorded = crate::progress::scan_with_bar(&scene, &nav, &cfg, options, hidden)?;
    let frames = recorded.frames;
    let seen_log = recorded
        .seen
        .context("the scan kept no log of what it saw")?;

    // 3. The instance map, fused from the recording as `map --frames` does.
    let recording = oon_sim::Recording::open(&scan_dir)?;
    let mut segmenter = FileSegmenter::new(&scan_dir.join("detections"));
    let stride = cfg.mapping.frame_stride.max(1);
    let bar = crate::progress::bar(
        frames.div_ceil(stride) as u64,
        "{bar:30} {pos}/{len} frames fused {per_sec} {eta}",
        hidden,
    );
    let mapper = Mapper::new(&cfg.mapping, encoder.as_ref());
    let (map, report) = mapper.run(
        &recording,
        &mut segmenter,
        Some(stride),
        &format!("scan of {}", scene.name),
        |done| bar.set_position(done as u64),
    )?;
    bar.finish_and_clear();
    map.save(&out.join("map.json"))?;
    let map_eval = oon_bench::evaluate_map(&map, &scene, Some(&seen_log), &cfg.map_eval);

    // 4. The graph.
    let spin = crate::progress::bar(0, "{spinner} {msg} {elapsed}", hidden);
    spin.enable_steady_tick(std::time::Duration::from_millis(120));
    stage(&spin, "building the scene graph");
    let (graph, _) = CrsgBuilder::new(&cfg.crsg).build(&map, encoder.as_ref(), &prior)?;
    graph.save(&out.join("crsg.json"))?;
    let tree = graph.render_tree();
    oon_config::files::write_atomic(&out.join("crsg.txt"), tree.as_bytes())
        .with_context(|| format!("cannot write {}", out.join("crsg.txt").display()))?;
    let graph_eval = oon_bench::evaluate_graph(&scene, &graph)
        .with_context(|| format!("cannot score the graph of {}", scene.name))?;
    stage(&spin, "drawing the scene graph");
    let dropped = oon_viz::crsg_pictures::save_crsg(&graph, Some(&scene), &out.join("crsg.png"))?;
    tracing::debug!(dropped, "graph labels that did not fit");

    // 5. The goals, objects moving between them.
    stage(&spin, "making the goals");
    let seq = TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors)
        .generate(&scene, &nav, args.seed)
        .map_err(|e| match e {
            oon_sim::TaskError::TooFewTargets { .. } | oon_sim::TaskError::NoStart => {
                anyhow::anyhow!(
                    "{}: no sequence of {} goals: {e} (try another --seed, more --rooms or fewer --goals)",
                    scene.name,
                    args.goals
                )
            }
            other => anyhow::Error::new(other),
        })?;
    let tasks_doc = json!({
        "format": "openobject-nav-tasks",
        "version": 1,
        "scene": scene.name,
        "sequences": [&seq],
    });
    oon_config::files::write_json(&out.join("tasks.json"), &tasks_doc, true)?;
    let mut goal_pictures = Vec::new();
    for i in 0..seq.goals.len() {
        let picture = seq
            .goal_image(i, &cfg.robot)
            .map(|frame| oon_viz::pictures::rgb_image(&frame));
        if let Some(p) = &picture {
            oon_viz::pictures::write_png(p, &out.join(format!("goal-{}-picture.png", i + 1)))?;
        }
        goal_pictures.push(picture);
    }
    stage(
        &spin,
        &format!(
            "navigating to {} goals ({})",
            seq.goals.len(),
            method.name()
        ),
    );
    let llm_check = llm.image_check(&cfg);
    let backends = oon_bench::Backends {
        text: encoder.as_ref(),
        image: None,
        commonsense: llm.commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let run = oon_bench::run_sequence(&seq, &graph, &nav, &cfg, method, backends)?;
    oon_config::files::write_jsonl(&out.join("trace.jsonl"), run.trace.iter())?;
    run.graph.save(&out.join("crsg-after.json"))?;
    stage(&spin, "drawing the goals");
    for (i, result) in run.goals.iter().enumerate() {
        let view = oon_viz::crsg_pictures::GoalView {
            index: i,
            result,
            path: run.paths.get(i).map_or(&[], Vec::as_slice),
            accepted: run.accepted.get(i).and_then(Option::as_ref),
            picture: goal_pictures.get(i).and_then(Option::as_ref),
        };
        oon_viz::crsg_pictures::save_goal(
            &seq,
            &nav,
            &[&run.graph, &graph],
            &run.trace,
            &view,
            run.goals.len(),
            &out.join(format!("goal-{}.png", i + 1)),
        )?;
    }
    spin.finish_and_clear();

    let oon_bench::RunRates { sr, spl, .. } = run.rates();
    let seconds = started.elapsed().as_secs_f64();
    let metrics = json!({
        "house": scene.name,
        "rooms": scene.rooms.len(),
        "frames_recorded": frames,
        "frames_fused": report.fused,
        "map": {
            "objects": map.objects.len(),
            "precision": map_eval.precision,
            "recall": map_eval.recall,
            "centroid_error_median_m": map_eval.centroid_error_median_m,
        },
        "graph": {
            "rooms": graph.rooms.len(),
            "carriers": graph.carriers().count(),
            "carried_objects": graph.edge_count(),
            "edge_precision": graph_eval.edge_precision,
            "edge_recall": graph_eval.edge_recall,
            "room_iou_mean": graph_eval.room_iou_mean,
            "room_type_accuracy": graph_eval.room_type_accuracy,
        },
        "navigation": {
            "method": method.name(),
            "seed": args.seed,
            "sr": sr,
            "spl": spl,
            "goals": run.goals,
        },
        "seconds": seconds,
        "out": out,
    });
    oon_config::files::write_json(&out.join("metrics.json"), &metrics, true)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&metrics)?);
        return Ok(());
    }
    print_summary(&Summary {
        scene: &scene,
        graph: &graph,
        tree: &tree,
        frames,
        map_objects: map.objects.len(),
        map_eval: &map_eval,
        run: &run,
        sr,
        spl,
        seconds,
        out,
        quiet: ctx.quiet,
    });
    Ok(())
}

struct Summary<'a> {
    scene: &'a Scene,
    graph: &'a Crsg,
    tree: &'a str,
    frames: usize,
    map_objects: usize,
    map_eval: &'a oon_bench::MapEval,
    run: &'a oon_bench::SequenceRun,
    sr: f32,
    spl: f32,
    seconds: f64,
    out: &'a Path,
    quiet: bool,
}

fn print_summary(s: &Summary<'_>) {
    let mut t = Table::new(&[
        "goal",
        "kind",
        "found",
        "path (m)",
        "shortest (m)",
        "SPL",
        "why not (first stage that lost it)",
    ])
    .right(3)
    .right(4)
    .right(5);
    for (i, g) in s.run.goals.iter().enumerate() {
        t.row(vec![
            match g.kind {
                oon_sim::GoalKind::Image => format!("{}. (picture of) {}", i + 1, g.goal),
                _ => format!("{}. {}", i + 1, g.goal),
            },
            format!("{:?}", g.kind).to_lowercase(),
            if g.success { "yes" } else { "no" }.to_owned(),
            format!("{:.1}", g.path_length),
            format!("{:.1}", g.shortest_path),
            format!("{:.2}", g.spl),
            g.failure.as_ref().map_or(String::new(), |f| {
                format!("({}) {}: {}", f.stage.letter(), f.stage.name(), f.detail)
            }),
        ]);
    }
    if s.quiet {
        print!("{}", t.render());
        return;
    }
    let tree: Vec<&str> = s.tree.lines().collect();
    println!(
        "{}: {} rooms; scanned in {} frames; {} objects mapped (precision {:.2}, recall {:.2})",
        s.scene.name,
        s.scene.rooms.len(),
        s.frames,
        s.map_objects,
        s.map_eval.precision,
        s.map_eval.recall
    );
    println!();
    for l in tree.iter().take(16) {
        println!("  {l}");
    }
    if tree.len() > 16 {
        println!("  … {} more lines in crsg.txt", tree.len() - 16);
    }
    println!();
    print!("{}", t.render());
    println!(
        "{}: SR {:.2}, SPL {:.3} over {} goals; the graph kept up to date: {} objects at the scan, {} at the end",
        s.run.method.name(),
        s.sr,
        s.spl,
        s.run.goals.len(),
        s.graph.objects.len(),
        s.run.graph.objects.len(),
    );
    println!();
    println!(
        "done in {:.0} s; the files are in {}/:",
        s.seconds,
        s.out.display()
    );
    println!("  crsg.png           the scene graph from above (rooms, carriers, carried objects)");
    println!("  goal-N.png         each goal: path, candidates weighed, visits, target, find");
    println!("  goal-N-picture.png the picture an image goal gives");
    println!("  crsg.json, .txt    the graph as JSON and as a tree; crsg-after.json after the run");
    println!("  map.json           the instance map fused from scan/ (an RGB-D dataset)");
    println!("  metrics.json       map, graph and navigation scores");
    println!("  trace.jsonl        every decision of the navigator");
    println!("  scene.json, tasks.json  the house and the goal sequence (with what moved)");
    let d = s.out.display();
    if cfg!(feature = "rerun") {
        println!(
            "next: open crsg.png; in 3D: openobject-nav export rerun --graph {d}/crsg.json --map {d}/map.json --trace {d}/trace.jsonl --out demo.rrd"
        );
    } else {
        println!(
            "next: open crsg.png; in 3D: openobject-nav export ply --map {d}/map.json --out cloud.ply"
        );
    }
}
