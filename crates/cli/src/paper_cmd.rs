//! `bench paper`: the paper's experiments (Sec. IV) as one command ([`oon_pipeline::run_paper`]:
//! the scenes scanned and mapped, Table I's object queries, the task sequences of Tables II
//! and III and Fig. 5 run by every method, resumable), and its report printed.

use std::path::PathBuf;

use crate::AppContext;
use crate::models::LlmArgs;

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

/// Runs `bench paper` and prints its tables (or the headline numbers as JSON).
pub fn paper(ctx: &AppContext, args: &PaperArgs) -> anyhow::Result<()> {
    let house_seeds = args
        .house_seeds
        .as_deref()
        .map(oon_bench::house_seeds::parse)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--house-seeds: {e}"))?;
    let options = oon_pipeline::PaperOptions {
        out: args.out.clone(),
        quick: args.quick,
        seed: args.seed,
        house_seeds,
        llm: args.llm.choice(),
        traces: args.traces.clone(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let bars = crate::progress::Bars::new(ctx.quiet || args.json);
    let outcome = oon_pipeline::run_paper(&ctx.home, &ctx.config, &options, &bars)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&outcome.results.headline())?
        );
    } else {
        print!("{}", outcome.markdown);
        println!("Report: {}", outcome.report.display());
    }
    Ok(())
}
