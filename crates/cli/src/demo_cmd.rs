//! `openobject-nav demo`: the main job end to end, into one folder. A house (generated, or a
//! ProcTHOR house), its RGB-D scan recorded as a dataset, the instance map fused from that
//! recording, the Carrier-Relationship Scene Graph built from the map, and a five-goal
//! sequence navigated with that graph while objects move between goals; pictures, the graph
//! as JSON and as a tree, metrics and the decision trace.

use std::path::{Path, PathBuf};

use clap::Args;
use oon_crsg::Crsg;
use oon_sim::Scene;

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

/// Runs `demo` ([`oon_pipeline::run_demo`]) and prints its summary (or `metrics.json`).
pub fn run(args: DemoArgs, ctx: &AppContext) -> anyhow::Result<()> {
    let options = oon_pipeline::DemoOptions {
        out: args.out.clone(),
        house: match &args.procthor {
            Some(file) => oon_pipeline::DemoHouse::Procthor(file.clone()),
            None => oon_pipeline::DemoHouse::Generated { rooms: args.rooms },
        },
        seed: args.seed,
        goals: args.goals,
        method: args.method.parse()?,
        move_policy: args.move_policy.clone(),
        llm: args.llm.choice(),
    };
    let bars = crate::progress::Bars::new(ctx.quiet || args.json);
    let d = oon_pipeline::run_demo(&ctx.home, &ctx.config, &options, &bars)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&d.metrics)?);
        return Ok(());
    }
    print_summary(&Summary {
        scene: &d.scene,
        graph: &d.graph,
        tree: &d.tree,
        frames: d.frames,
        map_objects: d.map_objects,
        map_eval: &d.map_eval,
        run: &d.run,
        sr: d.rates.sr,
        spl: d.rates.spl,
        seconds: d.seconds,
        out: &args.out,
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
    let table = oon_viz::tables::demo_goal_table(s.run);
    if s.quiet {
        print!("{table}");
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
    print!("{table}");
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
