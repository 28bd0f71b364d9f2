//! `bench compare RESULTS --a M1 --b M2`: two methods of a results file, per house and
//! pooled ([`oon_bench::compare`]).

use std::path::PathBuf;

use oon_bench::compare::{CompareRow, Comparison, compare, read_run_records};

use crate::table::Table;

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
    print!("{}", render(&c, a.name(), b.name()));
    Ok(())
}

fn own(e: &oon_bench::Estimate) -> String {
    format!("{:.3} [{:.3}, {:.3}]", e.mean, e.lo, e.hi)
}

fn rows(c: &Comparison) -> Vec<(String, &CompareRow)> {
    std::iter::once(("all".to_owned(), &c.pooled))
        .chain(
            c.houses
                .iter()
                .map(|h| (h.house.clone().unwrap_or_default(), h)),
        )
        .collect()
}

/// The two tables: each method's numbers, and the differences B − A.
fn render(c: &Comparison, a: &str, b: &str) -> String {
    let mut own_table = Table::new(&[
        "house",
        "method",
        "sequences",
        "goals",
        "SR [95% CI]",
        "instance SR [95% CI]",
        "SPL [95% CI]",
        "Tasks_SR(all) [95% CI]",
    ])
    .right(2)
    .right(3);
    let header: Vec<&str> = std::iter::once("house")
        .chain(oon_bench::DIFFERENCE_COLUMNS)
        .collect();
    let mut diff = Table::new(&header).right(1);
    for (house, r) in rows(c) {
        for s in [&r.a, &r.b] {
            own_table.row(vec![
                house.clone(),
                s.method.name().to_owned(),
                s.sequences.to_string(),
                s.goals.to_string(),
                own(&s.sr),
                own(&s.instance_sr),
                own(&s.spl),
                own(&s.tasks_sr_all),
            ]);
        }
        diff.row(std::iter::once(house).chain(r.difference.cells()).collect());
    }
    format!(
        "Over the sequences both methods ran (same house and sequence seed) and the goals both \
         ran of each; 95% cluster-bootstrap intervals over sequences, stratified by house.\n\n\
         Each method:\n{}\nDifference {b} - {a} (paired by sequence: goal 1 goal for goal, \
         goals 2-5 by the sequence's mean):\n{}",
        own_table.render(),
        diff.render()
    )
}
