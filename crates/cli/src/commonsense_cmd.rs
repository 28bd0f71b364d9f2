//! `openobject-nav commonsense …`: ask the commonsense backend one carrier-choice question,
//! or measure it on AI2-THOR's hand-made scenes.

use std::time::Instant;

use clap::Subcommand;

use crate::AppContext;
use crate::models::{self, LlmArgs};
use crate::table::Table;

/// The `commonsense` subcommands.
#[derive(Subcommand)]
pub enum CommonsenseCommand {
    /// Rank carriers for an object: which most likely holds it, best first.
    ///
    /// Example: openobject-nav commonsense rank --object "a dirty plate" --carrier sink --carrier bed --carrier "dining table" --json
    Rank {
        /// The object, in words.
        #[arg(long)]
        object: String,
        /// A carrier, in words (repeat for each).
        #[arg(long = "carrier", required = true)]
        carriers: Vec<String>,
        /// The room the carriers are in (told to LLM backends; the prior ranks without it).
        #[arg(long)]
        room: Option<String>,
        #[command(flatten)]
        llm: LlmArgs,
        /// Print `{"ranking": [{"carrier", "score"}], "backend", "latency_ms"}`.
        #[arg(long)]
        json: bool,
    },
    /// The carrier-choice job on the 195 hand-made AI2-THOR scenes of ProcTHOR's
    /// ai2thor-object-metadata.json (each pickupable object's parentReceptacles; the options
    /// are the receptacle types of its scene): top-1 and top-3 accuracy beside chance, and the
    /// latency per question, for each backend.
    ///
    /// Example: openobject-nav commonsense eval --backend prior,openai --limit 300
    Eval {
        /// Backends to measure, comma-separated (prior, local, openai).
        #[arg(long, value_delimiter = ',', default_value = "prior")]
        backend: Vec<String>,
        /// Only the first N questions (all by default).
        #[arg(long)]
        limit: Option<usize>,
        /// The model for openai (default llm.model).
        #[arg(long = "llm-model", value_name = "NAME")]
        llm_model: Option<String>,
        /// Print the scores as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `commonsense`.
pub fn run(cmd: CommonsenseCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        CommonsenseCommand::Rank {
            object,
            carriers,
            room,
            llm,
            json,
        } => {
            let encoder = models::text_encoder(ctx)?;
            let backend = models::commonsense_backend(ctx, &llm, encoder)?.commonsense;
            let options: Vec<Vec<String>> = carriers.iter().map(|c| vec![c.clone()]).collect();
            let t0 = Instant::now();
            let scores = backend.rank_carriers_in_room(&object, &options, room.as_deref())?;
            let latency_ms = t0.elapsed().as_secs_f64() * 1000.0;
            let mut ranking: Vec<(String, f32)> = carriers.into_iter().zip(scores).collect();
            ranking.sort_by(|a, b| b.1.total_cmp(&a.1));
            if json {
                let doc = serde_json::json!({
                    "ranking": ranking.iter().map(|(c, s)| serde_json::json!({"carrier": c, "score": s})).collect::<Vec<_>>(),
                    "backend": backend.name(),
                    "latency_ms": latency_ms,
                });
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                let mut t = Table::new(&["rank", "carrier", "score"]).right(0).right(2);
                for (i, (c, s)) in ranking.iter().enumerate() {
                    t.row(vec![(i + 1).to_string(), c.clone(), format!("{s:.4}")]);
                }
                print!("{}", t.render());
                if !ctx.quiet {
                    println!("{} in {latency_ms:.1} ms", backend.name());
                }
            }
            Ok(())
        }
        CommonsenseCommand::Eval {
            backend,
            limit,
            llm_model,
            json,
        } => {
            let file = ctx
                .home
                .require(ctx.home.procthor_db("ai2thor-object-metadata.json"))?;
            let mut questions = oon_bench::load_questions(&file)?;
            if let Some(n) = limit {
                questions.truncate(n);
            }
            let encoder = models::text_encoder(ctx)?;
            let mut scores = Vec::new();
            for b in &backend {
                let args = LlmArgs {
                    llm: Some(b.clone()),
                    llm_model: llm_model.clone(),
                    llm_cache: None,
                };
                let backend = models::commonsense_backend(ctx, &args, encoder.clone())?.commonsense;
                let bar = crate::progress::bar(
                    questions.len() as u64,
                    "{wide_bar} {pos}/{len}",
                    ctx.quiet || json,
                );
                let s = oon_bench::score_backend(backend.as_ref(), &questions, &|k| {
                    bar.set_position(k as u64);
                })?;
                bar.finish_and_clear();
                scores.push(s);
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&scores)?);
                return Ok(());
            }
            let mut t = Table::new(&[
                "backend",
                "questions",
                "top-1",
                "chance top-1",
                "top-3",
                "chance top-3",
                "latency mean (ms)",
                "latency median (ms)",
            ]);
            for i in 1..8 {
                t = t.right(i);
            }
            for s in &scores {
                t.row(vec![
                    s.backend.clone(),
                    s.questions.to_string(),
                    format!("{:.3}", s.top1),
                    format!("{:.3}", s.chance_top1),
                    format!("{:.3}", s.top3),
                    format!("{:.3}", s.chance_top3),
                    format!("{:.3}", s.latency_ms_mean),
                    format!("{:.3}", s.latency_ms_median),
                ]);
            }
            print!("{}", t.render());
            Ok(())
        }
    }
}
