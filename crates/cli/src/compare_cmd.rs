//! `bench compare RESULTS --a M1 --b M2`: two methods of a results file, per house and
//! pooled ([`oon_bench::compare`]).

use std::path::PathBuf;

use oon_bench::compare::{compare, read_run_records};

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
    /// Print the comparison as JSON: `{"a", "b", "difference": "b - a", "pooled", "houses"}`.
    #[arg(long)]
    json: bool,
}

/// Runs `bench compare`.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let a: oon_nav::Method = args.a.parse()?;
    let b: oon_nav::Method = args.b.parse()?;
    let records = read_run_records(&args.results)?;
    let c = compare(&args.results, &records, a, b)?;
    if args.json {
        let doc = serde_json::json!({
            "a": a.name(), "b": b.name(), "difference": "b - a",
            "pooled": c.pooled, "houses": c.houses,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    print!("{}", oon_viz::tables::comparison(&c, a.name(), b.name()));
    Ok(())
}
