//! Loading the models and data the commands share: SBERT and the commonsense backend.

use std::sync::Arc;

use oon_embed::{CachedEncoder, SbertEncoder, TextEncoder};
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
