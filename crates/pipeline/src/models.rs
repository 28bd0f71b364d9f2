//! Loading the models and data the jobs share from the asset home: SBERT, the commonsense
//! backends (ProcTHOR's prior, the knowledge base, a local GGUF model, an OpenAI-compatible
//! server) and the simulator's house priors.

use std::sync::Arc;

use oon_config::{AssetHome, Config};
use oon_core::TextEncoder;
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_llm::ProcthorPrior;

use crate::PipelineError;

/// The SBERT encoder from the asset home, behind an embedding cache.
pub fn text_encoder(home: &AssetHome, cfg: &Config) -> Result<Arc<dyn TextEncoder>, PipelineError> {
    let dir = home.sbert_dir();
    for f in ["config.json", "tokenizer.json", "model.safetensors"] {
        home.require(dir.join(f))?;
    }
    let enc = SbertEncoder::new(&dir, &cfg.embed)?;
    Ok(Arc::new(CachedEncoder::new(enc)))
}

/// The real object detector the config names (`detector.model`, relative to the asset home
/// unless absolute): NanoDet-g through candle.
pub fn detector(home: &AssetHome, cfg: &Config) -> Result<oon_detect::NanoDet, PipelineError> {
    let path = std::path::Path::new(&cfg.detector.model);
    let path = if path.is_absolute() {
        path.to_owned()
    } else {
        home.root().join(path)
    };
    let model = home.require(path)?;
    Ok(oon_detect::NanoDet::new(&cfg.detector, &model)?)
}

/// The offline commonsense backend (ProcTHOR's receptacle and placement data).
pub fn procthor_prior(
    home: &AssetHome,
    cfg: &Config,
    encoder: Arc<dyn TextEncoder>,
) -> Result<ProcthorPrior, PipelineError> {
    let receptacles = home.require(home.procthor_db("receptacles.json"))?;
    let placement = home.require(home.procthor_db("placement-annotations.json"))?;
    Ok(ProcthorPrior::load(
        &receptacles,
        &placement,
        encoder,
        &cfg.commonsense,
    )?)
}

/// The knowledge base of where things are kept, from the sources in the asset home.
pub fn knowledge_base(
    home: &AssetHome,
    cfg: &Config,
) -> Result<oon_kb::KnowledgeBase, PipelineError> {
    Ok(
        oon_kb::KnowledgeBase::load(home.root(), f64::from(cfg.commonsense.kb_prior_weight))?
            .with_room_weight(f64::from(cfg.commonsense.kb_room_weight))
            .with_state_weight(f64::from(cfg.commonsense.kb_state_weight)),
    )
}

/// The knowledge-base backend over `kb`, the ProcTHOR prior answering carrier and room
/// questions.
///
/// The SBERT vectors of the table's ~1,700 kind names are kept between runs in
/// `kb-vectors/` in the asset home, one file per table and model (computing them takes
/// seconds of CPU; reading them, milliseconds), and so is the learned compatibility fitted
/// on them ([`FileFitStore`]): a run with the files gives the same numbers as the run that
/// wrote them.
pub fn knowledge_backend(
    home: &AssetHome,
    cfg: &Config,
    kb: oon_kb::KnowledgeBase,
    prior: Arc<ProcthorPrior>,
    encoder: Arc<dyn TextEncoder>,
) -> Result<oon_llm::KnowledgeBackend, PipelineError> {
    let dir = home.sbert_dir();
    let model = std::fs::read_to_string(dir.join("config.json")).unwrap_or_default();
    let sizes: Vec<String> = ["model.safetensors", "tokenizer.json"]
        .iter()
        .map(|f| {
            std::fs::metadata(dir.join(f))
                .map_or(0, |m| m.len())
                .to_string()
        })
        .collect();
    let (batch, tokens) = (
        cfg.embed.batch_size.to_string(),
        cfg.embed.max_tokens.to_string(),
    );
    let mut parts: Vec<&str> = vec![
        "kb-vocabulary-1",
        &model,
        &sizes[0],
        &sizes[1],
        &batch,
        &tokens,
    ];
    let (objects, receptacles) = (kb.objects(), kb.receptacles());
    parts.push("receptacles");
    parts.extend(receptacles.iter().copied());
    parts.push("objects");
    parts.extend(objects.iter().copied());
    let key = oon_embed::key_of(&parts);
    let path = home
        .root()
        .join("kb-vectors")
        .join(format!("{key:016x}.bin"));
    let stored = Arc::new(oon_embed::StoredEncoder::open(encoder, &path, key));
    tracing::debug!(file = %path.display(), vectors = stored.stored_len(), "kb vocabulary vectors");
    let fits = FileFitStore::new(home.root().join("kb-vectors"));
    let backend = oon_llm::KnowledgeBackend::with_fit_store(
        kb,
        prior,
        stored.clone(),
        &cfg.commonsense,
        Some(&fits),
    )?;
    match stored.finish() {
        Ok(true) => tracing::info!(file = %path.display(), "stored the kb vocabulary's vectors"),
        Ok(false) => {}
        Err(e) => tracing::warn!("{e}; they are computed again next time"),
    }
    Ok(backend)
}

/// Learned compatibilities kept in a folder, `compat-<key>.bin` each
/// ([`oon_llm::compatibility::Compatibility::to_bytes`]): written to a temporary file, then
/// renamed; a file that is not a sound fit of its key is ignored with a warning (and written
/// anew after the fit).
pub struct FileFitStore {
    dir: std::path::PathBuf,
}

impl FileFitStore {
    /// The store in `dir` (created when a fit is first saved).
    pub fn new(dir: std::path::PathBuf) -> Self {
        Self { dir }
    }

    /// The file of `key`.
    pub fn path(&self, key: u64) -> std::path::PathBuf {
        self.dir.join(format!("compat-{key:016x}.bin"))
    }
}

impl oon_llm::compatibility::FitStore for FileFitStore {
    fn load(&self, key: u64) -> Option<oon_llm::compatibility::Compatibility> {
        let path = self.path(key);
        match std::fs::read(&path) {
            Ok(bytes) => match oon_llm::compatibility::Compatibility::from_bytes(&bytes, key) {
                Ok(fit) => Some(fit),
                Err(reason) => {
                    tracing::warn!(
                        "ignoring the stored compatibility {}: {reason}; fitting it again",
                        path.display()
                    );
                    None
                }
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => {
                tracing::warn!(
                    "cannot read the stored compatibility {}: {e}",
                    path.display()
                );
                None
            }
        }
    }

    fn save(&self, key: u64, fit: &oon_llm::compatibility::Compatibility) {
        let path = self.path(key);
        match oon_config::files::write_atomic(&path, &fit.to_bytes(key)) {
            Ok(()) => tracing::info!(file = %path.display(), "stored the learned compatibility"),
            Err(e) => tracing::warn!(
                "cannot write the learned compatibility {}: {e}; it is fitted again next time",
                path.display()
            ),
        }
    }
}

/// The simulator's house priors (ProcTHOR's asset database and receptacles).
pub fn house_priors(home: &AssetHome) -> Result<oon_sim::HousePriors, PipelineError> {
    Ok(oon_sim::HousePriors::from_home(home)?)
}

/// Which commonsense backend to use, over the config's `[llm]` (the CLI's `--llm`,
/// `--llm-model` and `--llm-cache`); `None` keeps the config's.
#[derive(Debug, Clone, Default)]
pub struct LlmChoice {
    /// `kb`, `prior`, `local` or `openai`.
    pub backend: Option<String>,
    /// For openai the model's name, for local a GGUF file.
    pub model: Option<String>,
    /// The response cache: `off`, `read` or `write`.
    pub cache: Option<String>,
    /// For `kb`, the table built without this source (to ask it what only that source knows).
    pub kb_without: Option<oon_kb::Source>,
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
    /// when one is configured (`openai`); `None`: the offline colour check does it.
    pub fn image_check(&self, cfg: &Config) -> Option<oon_bench::LlmImageCheck<'_>> {
        self.images
            .as_deref()
            .map(|b| oon_bench::LlmImageCheck::new(b, cfg.mapping.crop_padding))
    }
}

/// The backend `choice` (over the config) asks for.
pub fn commonsense_backend(
    home: &AssetHome,
    config: &Config,
    choice: &LlmChoice,
    encoder: Arc<dyn TextEncoder>,
) -> Result<LlmBackend, PipelineError> {
    let mut cfg = config.llm.clone();
    if let Some(b) = &choice.backend {
        cfg.backend.clone_from(b);
    }
    if let Some(m) = &choice.model {
        cfg.model.clone_from(m);
    }
    if let Some(c) = &choice.cache {
        cfg.cache.clone_from(c);
    }
    if let Some(s) = choice.kb_without
        && cfg.backend != "kb"
    {
        return Err(PipelineError::Option(format!(
            "--kb-without {}: only the kb backend is built from sources, not {}",
            s.name(),
            cfg.backend
        )));
    }
    let mode = oon_llm::CacheMode::parse(&cfg.cache).map_err(PipelineError::Option)?;
    let dir = if cfg.cache_dir.is_empty() {
        home.root().join("llm-cache")
    } else {
        std::path::PathBuf::from(&cfg.cache_dir)
    };
    let cache = mode.map(|m| oon_llm::ResponseCache::new(&dir, m));
    if cfg.backend == "local" {
        if let Some(m) = &choice.model {
            cfg.local_model.clone_from(m);
        }
        let file = oon_llm::LocalLlm::model_path(&cfg, home.root());
        let file = home.require(file)?;
        return Ok(LlmBackend {
            commonsense: Arc::new(
                oon_llm::LocalLlm::new(&file, cache)?.with_pmi(cfg.local_scoring == "pmi"),
            ),
            images: None,
            knowledge: None,
        });
    }
    let procthor = Arc::new(procthor_prior(home, config, encoder.clone())?);
    let prior: Arc<dyn oon_core::Commonsense> = procthor.clone();
    match cfg.backend.as_str() {
        "prior" => Ok(LlmBackend {
            commonsense: prior,
            images: None,
            knowledge: None,
        }),
        "kb" => {
            let mut table = knowledge_base(home, config)?;
            if let Some(s) = choice.kb_without {
                table = table.without(s);
            }
            let kb = Arc::new(knowledge_backend(home, config, table, procthor, encoder)?);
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
        other => Err(PipelineError::Option(format!(
            "--llm {other:?}: use kb, prior, local or openai"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_llm::compatibility::{Compatibility, CompatibilityConfig, FitStore};

    fn fit() -> Compatibility {
        let objects = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let targets = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        let receptacles = vec![vec![0.6, 0.8], vec![0.8, 0.6]];
        let cfg = CompatibilityConfig {
            rank: 2,
            steps: 20,
            learning_rate: 0.05,
            l2: 0.0,
            temperature: 0.1,
            seed: 3,
        };
        Compatibility::fit(&objects, &targets, &receptacles, &cfg)
    }

    #[test]
    fn a_stored_fit_reads_back_and_a_damaged_file_is_ignored_then_written_anew() {
        let dir = tempfile::tempdir().expect("tempdir");
        let store = FileFitStore::new(dir.path().join("kb-vectors"));
        assert_eq!(store.load(7), None, "nothing stored yet");
        let f = fit();
        store.save(7, &f);
        assert_eq!(store.load(7), Some(f.clone()));
        assert_eq!(store.load(8), None, "another key has its own file");
        std::fs::write(store.path(7), b"OONFIT1\ntruncated").expect("damage it");
        assert_eq!(store.load(7), None, "a damaged file is ignored");
        store.save(7, &f);
        assert_eq!(store.load(7), Some(f));
        let left: Vec<_> = std::fs::read_dir(dir.path().join("kb-vectors"))
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(left.len(), 1, "no temporary file left: {left:?}");
    }

    #[test]
    fn a_store_where_nothing_can_be_written_fits_again_without_failing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("a-file");
        std::fs::write(&file, b"x").expect("write");
        let store = FileFitStore::new(file.join("kb-vectors"));
        store.save(1, &fit());
        assert_eq!(store.load(1), None);
    }
}
