//! Loading the models and data the commands share: SBERT and the commonsense backend.

use std::sync::Arc;

use oon_core::TextEncoder;
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_llm::ProcthorPrior;

use crate::AppContext;

/// The SBERT encoder from the asset home, behind an embedding cache.
pub fn text_encoder(ctx: &AppContext) -> anyhow::Result<Arc<dyn TextEncoder>> {
    let dir = ctx.home.sbert_dir();
    for f in ["config.json", "tokenizer.json", "model.safetensors"] {
        ctx.home.require(dir.join(f))?;
    }
    let enc = SbertEncoder::new(&dir, &ctx.config.embed)?;
    Ok(Arc::new(CachedEncoder::new(enc)))
}

/// The offline commonsense backend (ProcTHOR's receptacle and placement data).
pub fn commonsense(
    ctx: &AppContext,
    encoder: Arc<dyn TextEncoder>,
) -> anyhow::Result<ProcthorPrior> {
    let receptacles = ctx.home.require(ctx.home.procthor_db("receptacles.json"))?;
    let placement = ctx
        .home
        .require(ctx.home.procthor_db("placement-annotations.json"))?;
    Ok(ProcthorPrior::load(
        &receptacles,
        &placement,
        encoder,
        &ctx.config.commonsense,
    )?)
}

/// The knowledge base of where things are kept, from the sources in the asset home.
pub fn knowledge_base(ctx: &AppContext) -> anyhow::Result<oon_kb::KnowledgeBase> {
    Ok(oon_kb::KnowledgeBase::load(
        ctx.home.root(),
        f64::from(ctx.config.commonsense.kb_prior_weight),
    )?)
}

/// The knowledge-base backend over `kb`, the ProcTHOR prior answering carrier and room
/// questions.
pub fn knowledge_backend(
    ctx: &AppContext,
    kb: oon_kb::KnowledgeBase,
    prior: Arc<ProcthorPrior>,
    encoder: Arc<dyn TextEncoder>,
) -> anyhow::Result<oon_llm::KnowledgeBackend> {
    Ok(oon_llm::KnowledgeBackend::new(
        kb,
        prior,
        encoder,
        &ctx.config.commonsense,
    )?)
}

/// The commonsense backend options shared by the commands that ask it.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct LlmArgs {
    /// Which backend answers the commonsense questions: prior (offline, ProcTHOR's
    /// statistics), kb (offline, the knowledge base of BEHAVIOR, TextWorld Commonsense and
    /// ProcTHOR), local (a GGUF model on the CPU, llm.local_model) or openai (an
    /// OpenAI-compatible server at llm.base_url or $OPENAI_BASE_URL, key from
    /// $OPENAI_API_KEY); default llm.backend.
    #[arg(long, value_name = "BACKEND")]
    pub llm: Option<String>,
    /// The model to ask: for openai its name (default llm.model), for local a GGUF file
    /// (default llm.local_model).
    #[arg(long = "llm-model", value_name = "NAME")]
    pub llm_model: Option<String>,
    /// The response cache: off, read or write (default llm.cache).
    #[arg(long = "llm-cache", value_name = "MODE")]
    pub llm_cache: Option<String>,
}

/// The LLM backend chosen: what answers the commonsense questions, and the vision chat
/// model of the image check when there is one (the OpenAI-compatible backend).
pub struct LlmBackend {
    /// The commonsense questions.
    pub commonsense: Arc<dyn oon_core::Commonsense>,
    /// The image comparisons of verification.
    pub images: Option<Arc<oon_llm::OpenAiBackend>>,
    /// The knowledge-base backend, when it is the one chosen (for `--explain`).
    pub knowledge: Option<Arc<oon_llm::KnowledgeBackend>>,
}

impl LlmBackend {
    /// Verification's image check by the vision chat model (the paper's GPT-4o comparison),
    /// when one is configured (`--llm openai`); `None`: the offline colour check does it.
    pub fn image_check(&self, cfg: &oon_config::Config) -> Option<oon_bench::LlmImageCheck<'_>> {
        self.images
            .as_deref()
            .map(|b| oon_bench::LlmImageCheck::new(b, cfg.mapping.crop_padding))
    }
}

/// The backend `args` (over the config) asks for, falling back on the prior.
pub fn commonsense_backend(
    ctx: &AppContext,
    args: &LlmArgs,
    encoder: Arc<dyn TextEncoder>,
) -> anyhow::Result<LlmBackend> {
    let mut cfg = ctx.config.llm.clone();
    if let Some(b) = &args.llm {
        cfg.backend = b.clone();
    }
    if let Some(m) = &args.llm_model {
        cfg.model = m.clone();
    }
    if let Some(c) = &args.llm_cache {
        cfg.cache = c.clone();
    }
    let mode = oon_llm::CacheMode::parse(&cfg.cache).map_err(anyhow::Error::msg)?;
    let dir = if cfg.cache_dir.is_empty() {
        ctx.home.root().join("llm-cache")
    } else {
        std::path::PathBuf::from(&cfg.cache_dir)
    };
    let cache = mode.map(|m| oon_llm::ResponseCache::new(&dir, m));
    if cfg.backend == "local" {
        if let Some(m) = &args.llm_model {
            cfg.local_model = m.clone();
        }
        let file = oon_llm::LocalLlm::model_path(&cfg, ctx.home.root());
        let file = ctx.home.require(file)?;
        return Ok(LlmBackend {
            commonsense: Arc::new(
                oon_llm::LocalLlm::new(&file, cache)?.with_pmi(cfg.local_scoring == "pmi"),
            ),
            images: None,
            knowledge: None,
        });
    }
    let procthor = Arc::new(commonsense(ctx, encoder.clone())?);
    let prior: Arc<dyn oon_core::Commonsense> = procthor.clone();
    match cfg.backend.as_str() {
        "prior" => Ok(LlmBackend {
            commonsense: prior,
            images: None,
            knowledge: None,
        }),
        "kb" => {
            let kb = Arc::new(knowledge_backend(
                ctx,
                knowledge_base(ctx)?,
                procthor,
                encoder,
            )?);
            Ok(LlmBackend {
                commonsense: kb.clone(),
                images: None,
                knowledge: Some(kb),
            })
        }
        "openai" => {
            let base_url =
                std::env::var("OPENAI_BASE_URL").unwrap_or_else(|_| cfg.base_url.clone());
            let key = std::env::var(&cfg.api_key_env)
                .ok()
                .filter(|k| !k.is_empty());
            let backend = Arc::new(oon_llm::OpenAiBackend::new(
                &cfg, &base_url, key, prior, cache,
            ));
            Ok(LlmBackend {
                commonsense: backend.clone(),
                images: Some(backend),
                knowledge: None,
            })
        }
        other => anyhow::bail!("--llm {other:?}: use kb, prior, local or openai"),
    }
}
