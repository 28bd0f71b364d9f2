//! `bench compare RESULTS --a M1 --b M2 [--b-results FILE]`: two methods of a results file
//! (or B's runs from another file), per house and pooled ([`oon_bench::compare`]).

use std::path::PathBuf;

use oon_bench::compare::{compare, compare_runs, read_run_records};

/// `bench compare` options.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// A `bench paper` results.jsonl or a `navigate bench --out` file.
    results: PathBuf,
    /// The method subtracted (A in B − A).
    #[arg(long, value_name = "METHOD")]
    a: String,
    /// The method it is subtracted from (B in B − A).
    #[arg(long, value_name = "METHOD")]
    b: String,
    /// B's runs from this results file instead (another run of the same houses and
    /// sequences, e.g. under another --config): compares one method across two runs.
    #[arg(long = "b-results", value_name = "FILE")]
    b_results: Option<PathBuf>,
    /// Print the comparison as JSON: `{"a", "b", "difference": "b - a", "pooled", "houses"}`.
    #[arg(long)]
    json: bool,
}

/// Runs `bench compare`.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let a: oon_nav::Method = args.a.parse()?;
    let b: oon_nav::Method = args.b.parse()?;
    let records = read_run_records(&args.results)?;
    let (c, b_label) = match &args.b_results {
        None => (compare(&args.results, &records, a, b)?, b.name().to_owned()),
        Some(file) => {
            let others = read_run_records(file)?;
            let c = compare_runs((&args.results, &records, a), (file, &others, b))?;
            (c, format!("{} ({})", b.name(), file.display()))
        }
    };
    if args.json {
        let doc = serde_json::json!({
            "a": a.name(), "b": b_label, "difference": "b - a",
            "pooled": c.pooled, "houses": c.houses,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    print!("{}", oon_viz::tables::comparison(&c, a.name(), &b_label));
    Ok(())
}
