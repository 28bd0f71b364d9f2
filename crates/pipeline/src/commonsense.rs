//! The commonsense jobs: one carrier-choice question asked of a backend ([`rank`]), the
//! knowledge base's sources counted ([`kb_sources`]), and the backends measured on
//! AI2-THOR's scenes and on each source's held-out objects ([`run_commonsense_eval`]).

use std::sync::Arc;
use std::time::Instant;

use oon_config::{AssetHome, Config};
use oon_core::{Commonsense, TextEncoder};

use oon_bench::HeldOutScore;

use crate::models::{self, LlmChoice};
use crate::{PipelineError, Progress};

/// One carrier of a ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct RankedCarrier {
    /// Its index among the carriers asked about.
    pub index: usize,
    /// The carrier as given.
    pub carrier: String,
    /// The backend's score (higher is likelier).
    pub score: f32,
}

/// A ranking of carriers for an object.
pub struct Ranking {
    /// The backend's name.
    pub backend: String,
    /// The carriers, best first (ties in question order).
    pub ranked: Vec<RankedCarrier>,
    /// The knowledge base's reasons per carrier, in question order, when asked for.
    pub explanations: Option<Vec<oon_llm::Explanation>>,
    /// The question's latency, milliseconds.
    pub latency_ms: f64,
}

/// Asks the backend of `choice` where `object` is likeliest among `carriers` (in `room`,
/// when given); with `explain`, the knowledge base says why (only the `kb` backend can).
pub fn rank(
    home: &AssetHome,
    cfg: &Config,
    choice: &LlmChoice,
    object: &str,
    carriers: &[String],
    room: Option<&str>,
    explain: bool,
) -> Result<Ranking, PipelineError> {
    let encoder = models::text_encoder(home, cfg)?;
    let chosen = models::commonsense_backend(home, cfg, choice, encoder)?;
    let backend = chosen.commonsense;
    if explain && chosen.knowledge.is_none() {
        return Err(PipelineError::Option(format!(
            "--explain: the {} backend gives no reasons; use --llm kb",
            backend.name()
        )));
    }
    // The ranking first, so that its latency is that of a question not asked before.
    let options: Vec<Vec<String>> = carriers.iter().map(|c| vec![c.clone()]).collect();
    let t0 = Instant::now();
    let scores = backend.rank_carriers_in_room(object, &options, room)?;
    let latency_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let explanations = match (&chosen.knowledge, explain) {
        (Some(kb), true) => Some(
            carriers
                .iter()
                .map(|c| kb.explain(object, std::slice::from_ref(c), room))
                .collect::<Result<Vec<_>, _>>()?,
        ),
        _ => None,
    };
    let mut ranked: Vec<RankedCarrier> = carriers
        .iter()
        .cloned()
        .zip(scores)
        .enumerate()
        .map(|(index, (carrier, score))| RankedCarrier {
            index,
            carrier,
            score,
        })
        .collect();
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.index.cmp(&b.index)));
    Ok(Ranking {
        backend: backend.name().to_owned(),
        ranked,
        explanations,
        latency_ms,
    })
}

/// How much one source of the knowledge base holds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SourceCount {
    /// The source's name, or `all`.
    pub source: &'static str,
    /// Its rows.
    pub rows: usize,
    /// Object kinds among them.
    pub object_kinds: usize,
    /// Receptacle kinds among them.
    pub receptacle_kinds: usize,
    /// Rows that say the receptacle's room.
    pub rows_with_room: usize,
    /// Room kinds among them.
    pub room_kinds: usize,
    /// Rows that say the object's state (dirty, wet, clean, rotten).
    pub rows_with_state: usize,
}

/// Rows, object kinds, receptacle kinds, rows with a room, room kinds and rows with a state
/// of each source of the knowledge base, then of all.
pub fn kb_sources(home: &AssetHome, cfg: &Config) -> Result<Vec<SourceCount>, PipelineError> {
    let kb = models::knowledge_base(home, cfg)?;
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
        let rooms: std::collections::BTreeSet<String> = mine
            .iter()
            .filter_map(|r| r.room.as_deref().map(oon_kb::words::room_kind))
            .collect();
        SourceCount {
            source: source.map_or("all", oon_kb::Source::name),
            rows: mine.len(),
            object_kinds: objects.len(),
            receptacle_kinds: receptacles.len(),
            rows_with_room: mine.iter().filter(|r| r.room.is_some()).count(),
            room_kinds: rooms.len(),
            rows_with_state: mine.iter().filter(|r| r.state.is_some()).count(),
        }
    };
    let mut rows: Vec<SourceCount> = oon_kb::Source::ALL
        .iter()
        .map(|s| count(Some(*s)))
        .collect();
    rows.push(count(None));
    Ok(rows)
}

/// What [`run_commonsense_eval`] measures.
#[derive(Debug, Clone)]
pub struct CommonsenseEvalOptions {
    /// The backends (`kb`, `prior`, `local`, `openai`).
    pub backends: Vec<String>,
    /// Held-out questions per source and kind (0: none).
    pub held_out: usize,
    /// Seed of the held-out questions and the options' order.
    pub seed: u64,
    /// Which held-out objects to ask about.
    pub split: oon_bench::ObjectSplit,
    /// Ask only the first this many AI2-THOR questions.
    pub limit: Option<usize>,
    /// The model of the `local` or `openai` backend.
    pub llm_model: Option<String>,
    /// Also ask every AI2-THOR question with its scene's room type (a second row per
    /// backend, named `NAME+rooms`).
    pub rooms: bool,
    /// Also measure how far the sources agree ([`CommonsenseEval::agreement`]).
    pub agreement: bool,
}

/// The commonsense evaluation's scores.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CommonsenseEval {
    /// Per backend, on AI2-THOR's scenes.
    pub ai2thor: Vec<oon_bench::CommonsenseScore>,
    /// Per backend and source, on the held-out objects; after each backend's sources, the
    /// same on all of them together (source `all`: [`oon_bench::pooled_score`]).
    pub held_out: Vec<HeldOutScore>,
    /// How far the sources agree, on questions of the same kinds (with `agreement`, and
    /// held-out questions asked): per source, `half` — built from half its activities, asked
    /// of a table of the other half (the object known; BEHAVIOR's sources) — and `kb` — on
    /// the objects it shares with another source, asked of the kb built from the others.
    pub agreement: Vec<HeldOutScore>,
}

/// Measures each backend on AI2-THOR's scenes (which receptacle type of its scene holds each
/// object) and on each source's held-out objects.
pub fn run_commonsense_eval(
    home: &AssetHome,
    cfg: &Config,
    options: &CommonsenseEvalOptions,
    progress: &dyn Progress,
) -> Result<CommonsenseEval, PipelineError> {
    let file = home.require(home.procthor_db("ai2thor-object-metadata.json"))?;
    let mut questions = oon_bench::load_questions(&file)?;
    if let Some(n) = options.limit {
        questions.truncate(n);
    }
    let encoder = models::text_encoder(home, cfg)?;
    let mut ai2thor = Vec::new();
    for b in &options.backends {
        let backend = backend_named(home, cfg, b, options, encoder.clone())?;
        let asks: &[bool] = if options.rooms {
            &[false, true]
        } else {
            &[false]
        };
        for &rooms in asks {
            progress.begin("questions", questions.len() as u64);
            let s = oon_bench::score_backend(backend.as_ref(), &questions, rooms, &|k| {
                progress.set_position(k as u64);
            })?;
            progress.end();
            ai2thor.push(s);
        }
    }
    let (held_out, agreement) = if options.held_out > 0 {
        held_out_scores(home, cfg, options, encoder)?
    } else {
        Default::default()
    };
    Ok(CommonsenseEval {
        ai2thor,
        held_out,
        agreement,
    })
}

fn backend_named(
    home: &AssetHome,
    cfg: &Config,
    name: &str,
    options: &CommonsenseEvalOptions,
    encoder: Arc<dyn TextEncoder>,
) -> Result<Arc<dyn Commonsense>, PipelineError> {
    let choice = LlmChoice {
        backend: Some(name.to_owned()),
        model: options.llm_model.clone(),
        cache: None,
        kb_without: None,
    };
    Ok(models::commonsense_backend(home, cfg, &choice, encoder)?.commonsense)
}

/// Each backend on each source's held-out questions (the kb backend built afresh without
/// the source asked about) and on all of them together (source `all`), and with
/// `options.agreement` how far the sources agree ([`CommonsenseEval::agreement`]).
fn held_out_scores(
    home: &AssetHome,
    cfg: &Config,
    options: &CommonsenseEvalOptions,
    encoder: Arc<dyn TextEncoder>,
) -> Result<(Vec<HeldOutScore>, Vec<HeldOutScore>), PipelineError> {
    let kb = models::knowledge_base(home, cfg)?;
    let questions = |source, objects| {
        oon_bench::source_questions(
            &kb,
            source,
            objects,
            options.split,
            options.held_out,
            options.seed,
        )
    };
    let sets: Vec<oon_bench::HeldOut> = oon_kb::Source::ALL
        .iter()
        .map(|s| questions(*s, oon_bench::Objects::OnlyHere))
        .collect();
    let mut agreement = Vec::new();
    if options.agreement {
        for s in oon_kb::Source::ALL {
            let Some((half, set)) = oon_bench::agreement_questions(
                &kb,
                s,
                options.split,
                options.held_out,
                options.seed,
            ) else {
                continue;
            };
            let rank = oon_bench::table_ranking(&half);
            agreement.push(ask(&set, "half", &rank, options.seed)?);
        }
    }
    let procthor = Arc::new(models::procthor_prior(home, cfg, encoder.clone())?);
    let mut out = Vec::new();
    for b in &options.backends {
        let first = out.len();
        let shared = if b == "kb" {
            None
        } else {
            Some(backend_named(home, cfg, b, options, encoder.clone())?)
        };
        for set in &sets {
            let own;
            let backend: &dyn Commonsense = match &shared {
                Some(s) => s.as_ref(),
                None => {
                    own = models::knowledge_backend(
                        home,
                        cfg,
                        kb.without(set.source),
                        procthor.clone(),
                        encoder.clone(),
                    )?;
                    &own
                }
            };
            let rank = oon_bench::ranking_of(backend);
            out.push(ask(set, backend.name(), &rank, options.seed)?);
            tracing::info!(
                backend = b,
                source = set.source.name(),
                "held-out questions asked"
            );
            if options.agreement && b == "kb" {
                let shared = questions(set.source, oon_bench::Objects::Shared);
                agreement.push(ask(&shared, backend.name(), &rank, options.seed)?);
            }
        }
        out.extend(oon_bench::pooled_score(&out[first..], options.seed));
    }
    agreement.sort_by_key(|a| oon_kb::Source::from_name(&a.source).map(|s| s as u8));
    Ok((out, agreement))
}

/// `set`'s five-way and paired questions asked of `rank`, a ranking called `name`.
fn ask(
    set: &oon_bench::HeldOut,
    name: &str,
    rank: oon_bench::Ranking<'_>,
    seed: u64,
) -> Result<HeldOutScore, PipelineError> {
    Ok(HeldOutScore {
        source: set.source.name().to_owned(),
        five_way: oon_bench::score_five_way(name, rank, &set.five_way, seed)?,
        paired: oon_bench::score_pairs(name, rank, &set.paired, seed)?,
    })
}
