//! `openobject-nav embed …`: SBERT embeddings and cosine similarities.

use clap::Args;
use oon_core::{TextEncoder, cosine};
use oon_embed::SbertEncoder;
use serde::Serialize;

use crate::AppContext;
use oon_viz::table::Table;

/// Arguments of `embed`.
#[derive(Args)]
pub struct EmbedArgs {
    /// Texts to encode (at least one; two or more to compare).
    #[arg(required = true)]
    texts: Vec<String>,
    /// Print `{"dim": …, "pairs": [{"a", "b", "cosine"}]}` instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Pair<'a> {
    a: &'a str,
    b: &'a str,
    cosine: f32,
}

#[derive(Serialize)]
struct Report<'a> {
    dim: usize,
    pairs: Vec<Pair<'a>>,
}

/// Runs `embed`.
pub fn run(args: EmbedArgs, ctx: &AppContext) -> anyhow::Result<()> {
    let dir = ctx.home.sbert_dir();
    ctx.home.require(dir.join("model.safetensors"))?;
    let encoder = SbertEncoder::new(&dir, &ctx.config.embed)?;
    let texts: Vec<&str> = args.texts.iter().map(String::as_str).collect();
    let vectors = encoder.encode_batch(&texts)?;
    let mut pairs = Vec::new();
    for i in 0..texts.len() {
        for j in (i + 1)..texts.len() {
            pairs.push(Pair {
                a: texts[i],
                b: texts[j],
                cosine: cosine(&vectors[i], &vectors[j]),
            });
        }
    }
    let report = Report {
        dim: encoder.dim(),
        pairs,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("dim {}", report.dim);
        if !report.pairs.is_empty() {
            let mut t = Table::new(&["a", "b", "cosine"]).right(2);
            for p in &report.pairs {
                t.row(vec![
                    p.a.to_owned(),
                    p.b.to_owned(),
                    format!("{:.3}", p.cosine),
                ]);
            }
            print!("{}", t.render());
        }
    }
    Ok(())
}
