//! `openobject-nav commonsense …`: ask the commonsense backend one carrier-choice question,
//! or measure it on AI2-THOR's hand-made scenes.

use clap::Subcommand;

use crate::AppContext;
use crate::models::LlmArgs;
use oon_viz::table::Table;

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
        /// The room the carriers are in (told to the kb and LLM backends; the prior ranks without it).
        #[arg(long)]
        room: Option<String>,
        #[command(flatten)]
        llm: LlmArgs,
        /// Print `{"ranking": [{"carrier", "score"}], "backend", "latency_ms"}` (with
        /// `--explain`, each ranking entry also holds its `explanation`).
        #[arg(long)]
        json: bool,
        /// Say where each score came from: the names matched (how and how surely), the
        /// table's evidence and furniture prior, each source's vote and the rows behind it
        /// (the kb backend).
        #[arg(long)]
        explain: bool,
        /// With `--llm kb`: build the table without this source (behavior-1k, behavior-100,
        /// twc, procthor), as `commonsense eval` does to ask what only that source knows.
        #[arg(long, value_name = "SOURCE", value_parser = parse_source)]
        kb_without: Option<oon_pipeline::KbSource>,
    },
    /// The knowledge base's sources: rows, object kinds and receptacle kinds of each, and of
    /// the table they make together.
    ///
    /// Example: openobject-nav commonsense sources --json
    Sources {
        /// Print the counts as JSON.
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
        /// Backends to measure, comma-separated (kb, prior, local, openai).
        #[arg(long, value_delimiter = ',', default_value = "kb,prior")]
        backend: Vec<String>,
        /// Held-out object knowledge: per source of the knowledge base, up to N five-way
        /// questions and N pairs on the objects only that source knows, asked of the kb
        /// backend built from the other sources (0: skip).
        #[arg(long, default_value_t = 200)]
        held_out: usize,
        /// Seeds the held-out questions and the bootstrap.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Which held-out objects to ask about: all, or one of two fixed halves by a hash
        /// of the name (dev to choose parameters on, test to report on).
        #[arg(long, default_value = "all", value_parser = ["all", "dev", "test"])]
        objects: String,
        /// Only the first N questions (all by default).
        #[arg(long)]
        limit: Option<usize>,
        /// Ask the AI2-THOR questions a second time telling each backend the scene's room
        /// type (kitchen, living room, bedroom, bathroom; RoboTHOR's apartments none): rows
        /// named NAME+rooms.
        #[arg(long)]
        rooms: bool,
        /// Also measure how far the sources agree, on questions of the same kinds: per
        /// source, `half` (built from half its activities by a hash of the name, asked of a
        /// table of the other half: the object known) and, with the kb backend, `kb` (the
        /// objects it shares with another source, asked of the kb built from the others).
        #[arg(long)]
        agreement: bool,
        /// The model for openai (default llm.model).
        #[arg(long = "llm-model", value_name = "NAME")]
        llm_model: Option<String>,
        /// Print the scores as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// A knowledge-base source by its name.
fn parse_source(name: &str) -> Result<oon_pipeline::KbSource, String> {
    oon_pipeline::KbSource::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = oon_pipeline::KbSource::ALL
            .iter()
            .map(|s| s.name())
            .collect();
        format!("no source {name:?}; the sources are {}", names.join(", "))
    })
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
            explain,
            kb_without,
        } => {
            let choice = oon_pipeline::LlmChoice {
                kb_without,
                ..llm.choice()
            };
            let r = oon_pipeline::commonsense::rank(
                &ctx.home,
                &ctx.config,
                &choice,
                &object,
                &carriers,
                room.as_deref(),
                explain,
            )?;
            let (ranking, explanations, latency_ms) = (&r.ranked, &r.explanations, r.latency_ms);
            let why = |i: usize| explanations.as_ref().map(|e| &e[i]);
            if json {
                let doc = serde_json::json!({
                    "ranking": ranking.iter().map(|r| match why(r.index) {
                        Some(e) => serde_json::json!({"carrier": r.carrier, "score": r.score, "explanation": e}),
                        None => serde_json::json!({"carrier": r.carrier, "score": r.score}),
                    }).collect::<Vec<_>>(),
                    "backend": r.backend,
                    "latency_ms": latency_ms,
                });
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                let mut t = Table::new(&["rank", "carrier", "score"]).right(0).right(2);
                for (rank, r) in ranking.iter().enumerate() {
                    t.row(vec![
                        (rank + 1).to_string(),
                        r.carrier.clone(),
                        format!("{:.4}", r.score),
                    ]);
                }
                print!("{}", t.render());
                if let Some(first) = explanations.as_ref().and_then(|e| e.first()) {
                    let t = &first.target;
                    let pooled: Vec<String> = first
                        .neighbours
                        .iter()
                        .map(|(k, c)| format!("{k} {c:.2}"))
                        .collect();
                    println!(
                        "target {:?} read as {:?} ({}, confidence {:.2}; evidence of [{}])",
                        t.caption,
                        t.kind,
                        t.how,
                        t.confidence,
                        pooled.join(", ")
                    );
                    for r in ranking {
                        let c = &r.carrier;
                        let Some(e) = why(r.index) else { continue };
                        let votes: Vec<String> = e
                            .votes
                            .iter()
                            .filter(|v| v.2 > 0.0)
                            .map(|(k, s, v)| format!("{k}: {s} {v:.3}"))
                            .collect();
                        let p = if room.is_some() { "P(r|o,m)" } else { "P(r|o)" };
                        let state = e
                            .state
                            .map(|s| format!(", {s} ×{:.2}", e.state_lift))
                            .unwrap_or_default();
                        let related = e
                            .relatedness
                            .as_ref()
                            .map(|r| {
                                format!(
                                    ", related {:.4} ({}, weight {:.2})",
                                    r.share, r.by, r.weight
                                )
                            })
                            .unwrap_or_default();
                        println!(
                            "  {c}: read as {:?} ({}, {:.2}); {p} {:.4}, prior {:.4}{state}{related}; votes [{}]; {} rows{}",
                            e.carrier.kind,
                            e.carrier.how,
                            e.carrier.confidence,
                            e.evidence,
                            e.prior,
                            votes.join(", "),
                            e.row_count,
                            if e.rows.is_empty() {
                                String::new()
                            } else {
                                format!(": {}", e.rows.join("; "))
                            }
                        );
                    }
                }
                if !ctx.quiet {
                    println!("{} in {latency_ms:.1} ms", r.backend);
                }
            }
            Ok(())
        }
        CommonsenseCommand::Sources { json } => {
            let rows = oon_pipeline::commonsense::kb_sources(&ctx.home, &ctx.config)?;
            if json {
                // Through a Value: keys print sorted, as the json! documents do.
                let doc = serde_json::to_value(&rows)?;
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                let mut t = Table::new(&[
                    "source",
                    "rows",
                    "object kinds",
                    "receptacle kinds",
                    "rows with a room",
                    "room kinds",
                    "rows with a state",
                ])
                .right(1)
                .right(2)
                .right(3)
                .right(4)
                .right(5)
                .right(6);
                for r in rows {
                    t.row(vec![
                        r.source.to_owned(),
                        r.rows.to_string(),
                        r.object_kinds.to_string(),
                        r.receptacle_kinds.to_string(),
                        r.rows_with_room.to_string(),
                        r.room_kinds.to_string(),
                        r.rows_with_state.to_string(),
                    ]);
                }
                print!("{}", t.render());
            }
            Ok(())
        }
        CommonsenseCommand::Eval {
            backend,
            held_out,
            seed,
            objects,
            limit,
            rooms,
            agreement,
            llm_model,
            json,
        } => {
            let split = match objects.as_str() {
                "dev" => oon_bench::ObjectSplit::Dev,
                "test" => oon_bench::ObjectSplit::Test,
                _ => oon_bench::ObjectSplit::All,
            };
            let options = oon_pipeline::commonsense::CommonsenseEvalOptions {
                backends: backend,
                held_out,
                seed,
                split,
                limit,
                llm_model,
                rooms,
                agreement,
            };
            let bars = crate::progress::Bars::new(ctx.quiet || json);
            let eval = oon_pipeline::commonsense::run_commonsense_eval(
                &ctx.home,
                &ctx.config,
                &options,
                &bars,
            )?;
            let (scores, held) = (&eval.ai2thor, &eval.held_out);
            if json {
                let doc = serde_json::to_value(&eval)?;
                println!("{}", serde_json::to_string_pretty(&doc)?);
                return Ok(());
            }
            println!("AI2-THOR scenes (which receptacle type of its scene holds each object):");
            print!("{}", oon_viz::tables::ai2thor_table(scores));
            if !held.is_empty() {
                println!(
                    "\nHeld-out object knowledge (per source, the objects only it knows; the kb backend built from the other sources):"
                );
                print!("{}", oon_viz::tables::held_out_table(held));
            }
            if !eval.agreement.is_empty() {
                println!(
                    "\nHow far the sources agree (half: questions from half of a source's activities, asked of a table of the other half; kb: the objects a source shares with another, asked of the kb built from the others):"
                );
                print!("{}", oon_viz::tables::held_out_table(&eval.agreement));
            }
            Ok(())
        }
    }
}
