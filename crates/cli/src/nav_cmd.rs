//! `openobject-nav navigate …`: goals run by the navigator in the simulator, and the
//! navigation evaluation over generated houses.

use std::path::PathBuf;

use anyhow::bail;
use clap::{Args, Subcommand};
use oon_bench::SequenceRun;
use oon_nav::Method;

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
            (Some(text), _) => oon_bench::house_seeds::parse(text)
                .map_err(|e| anyhow::anyhow!("--house-seeds: {e}")),
            (None, n) => Ok((1..=n.unwrap_or(10)).collect()),
        }
    }
}

/// Runs `navigate` (or `navigate bench`).
pub fn run(args: NavigateArgs, ctx: &AppContext) -> anyhow::Result<()> {
    if let Some(NavigateCommand::Bench(bench_args)) = args.command {
        return bench(ctx, &bench_args);
    }
    let (Some(scene), Some(graph)) = (&args.scene, &args.graph) else {
        bail!("navigate needs --scene and --graph (or the bench subcommand)");
    };
    let options = oon_pipeline::NavigateOptions {
        scene: scene.clone(),
        graph: graph.clone(),
        goals: args.goals.clone(),
        image_goals: args.image_goals.clone(),
        method: args.method.parse()?,
        seed: args.seed,
        trace: args.trace.clone(),
        top_down: args.top_down.clone(),
        clip: args.clip.clone(),
        llm: args.llm.choice(),
    };
    let run = oon_pipeline::run_navigate(&ctx.home, &ctx.config, &options)?;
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
    print!("{}", oon_viz::tables::run_table(run));
    if !quiet {
        println!(
            "{}: SR {sr:.3}, instance SR {instance_sr:.3}, SPL {spl:.3}",
            run.method.name()
        );
    }
    Ok(())
}

fn bench(ctx: &AppContext, args: &BenchArgs) -> anyhow::Result<()> {
    let options = oon_pipeline::NavBenchOptions {
        house_seeds: args.seeds()?,
        sequences: args.sequences,
        methods: args
            .methods
            .iter()
            .map(|m| m.parse::<Method>())
            .collect::<Result<_, _>>()?,
        seed: args.seed,
        move_policy: args.move_policy.clone(),
        out: args.out.clone(),
        traces: args.traces.clone(),
    };
    let bars = crate::progress::Bars::new(ctx.quiet || args.json);
    let b = oon_pipeline::run_nav_bench(&ctx.home, &ctx.config, &options, &bars)?;
    let (pooled, per_house, levels, failures) = (&b.pooled, &b.per_house, &b.levels, &b.failures);
    let json = args.json;
    let house_seeds = &options.house_seeds;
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
        b.houses,
        house_seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(","),
        b.sequences,
        pooled.first().map_or(0, |s| s.goals)
    );
    println!("\nAll houses:");
    print!("{}", oon_viz::tables::summary_table(pooled));
    for h in per_house {
        println!("\n{}:", h.house);
        print!("{}", oon_viz::tables::summary_table(&h.methods));
    }
    println!("\nBy goal level (category: any of the category counts; instance: only the target):");
    print!("{}", oon_viz::tables::level_table(levels));
    println!(
        "\nWhy goals failed (the first stage that lost the target, from ground truth; share of \
         the goals run):"
    );
    print!("{}", oon_viz::tables::failure_table(failures));
    Ok(())
}
