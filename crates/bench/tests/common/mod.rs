//! What the evaluation tests load once: SBERT, the commonsense prior and ProcTHOR's priors.
//! Needs `scripts/fetch-assets.sh`.

use std::sync::{Arc, OnceLock};

use oon_config::{AssetHome, Config};
use oon_core::TextEncoder;
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_llm::ProcthorPrior;
use oon_sim::HousePriors;

/// The shared models.
pub struct Models {
    /// SBERT behind a cache.
    pub encoder: Arc<dyn TextEncoder>,
    /// The offline commonsense backend.
    pub prior: ProcthorPrior,
    /// ProcTHOR's asset sizes and placement / receptacle statistics.
    pub priors: HousePriors,
}

impl Models {
    /// The backends of a run with these models: SBERT, no image encoder, the prior, and the
    /// offline colour check (`image_check: None`).
    #[allow(dead_code)] // not every test binary runs sequences
    pub fn backends(&self) -> oon_nav::Models<'_> {
        oon_nav::Models {
            text: self.encoder.as_ref(),
            image: None,
            commonsense: &self.prior,
            image_check: None,
        }
    }
}

/// Loads them on first use.
pub fn models() -> &'static Models {
    static M: OnceLock<Models> = OnceLock::new();
    M.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let need = |p| home.require(p).unwrap_or_else(|e| panic!("{e}"));
        need(home.sbert_dir().join("model.safetensors"));
        let cfg = Config::default();
        let encoder: Arc<dyn TextEncoder> = Arc::new(CachedEncoder::new(
            SbertEncoder::new(&home.sbert_dir(), &cfg.embed).expect("model loads"),
        ));
        let prior = ProcthorPrior::load(
            &need(home.procthor_db("receptacles.json")),
            &need(home.procthor_db("placement-annotations.json")),
            encoder.clone(),
            &cfg.commonsense,
        )
        .expect("prior loads");
        let priors = HousePriors::from_home(&home).unwrap_or_else(|e| panic!("{e}"));
        Models {
            encoder,
            prior,
            priors,
        }
    })
}
