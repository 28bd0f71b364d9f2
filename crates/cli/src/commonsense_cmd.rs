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
        /// Print `{"ranking": [{"carrier", "score"}], "backend", "latency_ms"}` (with
        /// `--explain`, each ranking entry also holds its `explanation`).
        #[arg(long)]
        json: bool,
        /// Say where each score came from: the names matched (how and how surely), the
        /// table's evidence and furniture prior, each source's vote and the rows behind it
        /// (the kb backend).
        #[arg(long)]
        explain: bool,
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
            explain,
        } => {
            let encoder = models::text_encoder(ctx)?;
            let chosen = models::commonsense_backend(ctx, &llm, encoder)?;
            let backend = chosen.commonsense;
            let explanations = match (&chosen.knowledge, explain) {
                (_, false) => None,
                (Some(kb), true) => Some(
                    carriers
                        .iter()
                        .map(|c| kb.explain(&object, std::slice::from_ref(c)))
                        .collect::<Result<Vec<_>, _>>()?,
                ),
                (None, true) => anyhow::bail!(
                    "--explain: the {} backend gives no reasons; use --llm kb",
                    backend.name()
                ),
            };
            let options: Vec<Vec<String>> = carriers.iter().map(|c| vec![c.clone()]).collect();
            let t0 = Instant::now();
            let scores = backend.rank_carriers_in_room(&object, &options, room.as_deref())?;
            let latency_ms = t0.elapsed().as_secs_f64() * 1000.0;
            let mut ranking: Vec<(usize, String, f32)> = carriers
                .into_iter()
                .zip(scores)
                .enumerate()
                .map(|(i, (c, s))| (i, c, s))
                .collect();
            ranking.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
            let why = |i: usize| explanations.as_ref().map(|e| &e[i]);
            if json {
                let doc = serde_json::json!({
                    "ranking": ranking.iter().map(|(i, c, s)| match why(*i) {
                        Some(e) => serde_json::json!({"carrier": c, "score": s, "explanation": e}),
                        None => serde_json::json!({"carrier": c, "score": s}),
                    }).collect::<Vec<_>>(),
                    "backend": backend.name(),
                    "latency_ms": latency_ms,
                });
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                let mut t = Table::new(&["rank", "carrier", "score"]).right(0).right(2);
                for (rank, (_, c, s)) in ranking.iter().enumerate() {
                    t.row(vec![(rank + 1).to_string(), c.clone(), format!("{s:.4}")]);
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
                    for (i, c, _) in &ranking {
                        let Some(e) = why(*i) else { continue };
                        let votes: Vec<String> = e
                            .votes
                            .iter()
                            .filter(|v| v.2 > 0.0)
                            .map(|(k, s, v)| format!("{k}: {s} {v:.3}"))
                            .collect();
                        println!(
                            "  {c}: read as {:?} ({}, {:.2}); P(r|o) {:.4}, prior {:.4}; votes [{}]; {} rows{}",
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
                    println!("{} in {latency_ms:.1} ms", backend.name());
                }
            }
            Ok(())
        }
        CommonsenseCommand::Sources { json } => {
            let kb = models::knowledge_base(ctx)?;
            let mut rows = Vec::new();
            let count = |source: Option<oon_kb::Source>| {
                let mine: Vec<&oon_kb::Row> = kb
                    .rows()
                    .iter()
                    .filter(|r| source.is_none_or(|s| r.source == s))
                    .collect();
                let objects: std::collections::BTreeSet<&str> =
                    mine.iter().map(|r| r.object.as_str()).collect();
                let receptacles: std::collections::BTreeSet<&str> =
                    mine.iter().map(|r| r.receptacle.as_str()).collect();
                (
                    source.map_or("all", oon_kb::Source::name),
                    mine.len(),
                    objects.len(),
                    receptacles.len(),
                )
            };
            for s in oon_kb::Source::ALL {
                rows.push(count(Some(s)));
            }
            rows.push(count(None));
            if json {
                let doc: Vec<serde_json::Value> = rows
                    .iter()
                    .map(|(s, n, o, r)| {
                        serde_json::json!({"source": s, "rows": n, "object_kinds": o, "receptacle_kinds": r})
                    })
                    .collect();
                println!("{}", serde_json::to_string_pretty(&doc)?);
            } else {
                let mut t = Table::new(&["source", "rows", "object kinds", "receptacle kinds"])
                    .right(1)
                    .right(2)
                    .right(3);
                for (s, n, o, r) in rows {
                    t.row(vec![
                        s.to_owned(),
                        n.to_string(),
                        o.to_string(),
                        r.to_string(),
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
            let held = if held_out > 0 {
                held_out_scores(ctx, &backend, &llm_model, encoder, held_out, seed)?
            } else {
                Vec::new()
            };
            if json {
                let doc = serde_json::json!({"ai2thor": scores, "held_out": held});
                println!("{}", serde_json::to_string_pretty(&doc)?);
                return Ok(());
            }
            println!("AI2-THOR scenes (which receptacle type of its scene holds each object):");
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
            if !held.is_empty() {
                println!(
                    "\nHeld-out object knowledge (per source, the objects only it knows; the kb backend built from the other sources):"
                );
                let ci =
                    |e: &oon_bench::Estimate| format!("{:.3} [{:.3}, {:.3}]", e.mean, e.lo, e.hi);
                let mut t = Table::new(&[
                    "backend",
                    "source",
                    "five-way",
                    "top-1",
                    "top-3",
                    "chance top-1",
                    "pairs",
                    "paired (chance 0.5)",
                    "latency (ms)",
                ]);
                for i in [2, 3, 4, 5, 6, 7, 8] {
                    t = t.right(i);
                }
                for h in &held {
                    t.row(vec![
                        h.five_way.backend.clone(),
                        h.source.clone(),
                        h.five_way.questions.to_string(),
                        ci(&h.five_way.top1),
                        ci(&h.five_way.top3),
                        format!("{:.3}", h.five_way.chance_top1),
                        h.paired.pairs.to_string(),
                        ci(&h.paired.accuracy),
                        format!("{:.3}", h.five_way.latency_ms_mean),
                    ]);
                }
                print!("{}", t.render());
            }
            Ok(())
        }
    }
}

/// One backend's scores on one source's held-out questions.
#[derive(serde::Serialize)]
struct HeldOutScore {
    source: String,
    five_way: oon_bench::FiveWayScore,
    paired: oon_bench::PairedScore,
}

/// Each backend on each source's held-out questions. The kb backend is built afresh without
/// the source asked about.
fn held_out_scores(
    ctx: &AppContext,
    backends: &[String],
    llm_model: &Option<String>,
    encoder: std::sync::Arc<dyn oon_core::TextEncoder>,
    limit: usize,
    seed: u64,
) -> anyhow::Result<Vec<HeldOutScore>> {
    let kb = models::knowledge_base(ctx)?;
    let sets: Vec<oon_bench::HeldOut> = oon_kb::Source::ALL
        .iter()
        .map(|s| oon_bench::held_out_questions(&kb, *s, limit, seed))
        .collect();
    let procthor = std::sync::Arc::new(models::commonsense(ctx, encoder.clone())?);
    let mut out = Vec::new();
    for b in backends {
        let shared = if b == "kb" {
            None
        } else {
            let args = LlmArgs {
                llm: Some(b.clone()),
                llm_model: llm_model.clone(),
                llm_cache: None,
            };
            Some(models::commonsense_backend(ctx, &args, encoder.clone())?.commonsense)
        };
        for set in &sets {
            let own;
            let backend: &dyn oon_core::Commonsense = match &shared {
                Some(s) => s.as_ref(),
                None => {
                    own = models::knowledge_backend(
                        ctx,
                        kb.without(set.source),
                        procthor.clone(),
                        encoder.clone(),
                    )?;
                    &own
                }
            };
            let five_way = oon_bench::score_five_way(backend, &set.five_way, seed)?;
            let paired = oon_bench::score_pairs(backend, &set.paired, seed)?;
            tracing::info!(
                backend = b,
                source = set.source.name(),
                "held-out questions asked"
            );
            out.push(HeldOutScore {
                source: set.source.name().to_owned(),
                five_way,
                paired,
            });
        }
    }
    Ok(out)
}
