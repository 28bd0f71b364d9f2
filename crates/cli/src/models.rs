//! The models the commands share, loaded by [`oon_pipeline::models`] from the context's
//! asset home and config, and the command-line options choosing the commonsense backend.

use std::sync::Arc;

use oon_core::TextEncoder;

use crate::AppContext;

/// The SBERT encoder from the asset home, behind an embedding cache.
pub fn text_encoder(ctx: &AppContext) -> anyhow::Result<Arc<dyn TextEncoder>> {
    Ok(oon_pipeline::models::text_encoder(&ctx.home, &ctx.config)?)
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

impl LlmArgs {
    /// The choice these options make, over the config.
    pub fn choice(&self) -> oon_pipeline::LlmChoice {
        oon_pipeline::LlmChoice {
            backend: self.llm.clone(),
            model: self.llm_model.clone(),
            cache: self.llm_cache.clone(),
            kb_without: None,
        }
    }
}
