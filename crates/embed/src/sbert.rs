//! Sentence-BERT (all-MiniLM-L6-v2) through candle: BERT, mean pooling over the attention
//! mask, L2 normalisation — as sentence-transformers computes it.

use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::bert::{BertModel, Config as BertConfig};
use oon_config::EmbedConfig;
use tokenizers::{PaddingParams, PaddingStrategy, Tokenizer, TruncationParams};

use oon_core::{EmbedError, Embedding, TextEncoder};

use crate::CandleResult;

/// A Sentence-BERT encoder loaded from a local Hugging Face-format folder holding
/// `config.json`, `tokenizer.json` and `model.safetensors`.
pub struct SbertEncoder {
    model: BertModel,
    tokenizer: Tokenizer,
    dim: usize,
    batch_size: usize,
    device: Device,
}

fn read(path: &Path) -> Result<Vec<u8>, EmbedError> {
    std::fs::read(path).map_err(|e| EmbedError::ModelFile {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

impl SbertEncoder {
    /// Loads the model from `dir`. Inputs are padded to the longest text of each batch and
    /// truncated at `cfg.max_tokens` tokens; `cfg.batch_size` texts go through at once.
    pub fn new(dir: &Path, cfg: &EmbedConfig) -> Result<Self, EmbedError> {
        let file = |name: &str| -> PathBuf { dir.join(name) };
        let config_path = file("config.json");
        let bert_cfg: BertConfig =
            serde_json::from_slice(&read(&config_path)?).map_err(|e| EmbedError::ModelFile {
                path: config_path.clone(),
                reason: e.to_string(),
            })?;
        let tokenizer_path = file("tokenizer.json");
        let mut tokenizer =
            Tokenizer::from_bytes(read(&tokenizer_path)?).map_err(|e| EmbedError::ModelFile {
                path: tokenizer_path.clone(),
                reason: e.to_string(),
            })?;
        // The shipped tokenizer.json pads every input to 128 tokens; pad to the batch's
        // longest instead, and truncate where the model was trained.
        let pad_id = tokenizer.token_to_id("[PAD]").unwrap_or(0);
        tokenizer.with_padding(Some(PaddingParams {
            strategy: PaddingStrategy::BatchLongest,
            pad_id,
            pad_token: "[PAD]".to_owned(),
            ..PaddingParams::default()
        }));
        tokenizer
            .with_truncation(Some(TruncationParams {
                max_length: cfg.max_tokens,
                ..TruncationParams::default()
            }))
            .map_err(|e| EmbedError::Tokenizer(e.to_string()))?;
        let device = Device::Cpu;
        let weights_path = file("model.safetensors");
        let vb = VarBuilder::from_buffered_safetensors(read(&weights_path)?, DType::F32, &device)
            .map_err(|e| EmbedError::ModelFile {
            path: weights_path.clone(),
            reason: e.to_string(),
        })?;
        let model = BertModel::load(vb, &bert_cfg).model()?;
        tracing::debug!(dir = %dir.display(), dim = bert_cfg.hidden_size, "loaded SBERT");
        Ok(Self {
            model,
            tokenizer,
            dim: bert_cfg.hidden_size,
            batch_size: cfg.batch_size.max(1),
            device,
        })
    }

    /// Encodes one batch in a single forward pass.
    pub fn forward(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        if texts.is_empty() {
            return Ok(Vec::new());
        }
        let encodings = self
            .tokenizer
            .encode_batch(texts.to_vec(), true)
            .map_err(|e| EmbedError::Tokenizer(e.to_string()))?;
        let n = encodings.len();
        let len = encodings.first().map_or(0, |e| e.get_ids().len());
        let mut ids = Vec::with_capacity(n * len);
        let mut mask = Vec::with_capacity(n * len);
        for e in &encodings {
            ids.extend_from_slice(e.get_ids());
            mask.extend_from_slice(e.get_attention_mask());
        }
        let ids = Tensor::from_vec(ids, (n, len), &self.device).model()?;
        let mask = Tensor::from_vec(mask, (n, len), &self.device).model()?;
        let token_type_ids = ids.zeros_like().model()?;
        let hidden = self
            .model
            .forward(&ids, &token_type_ids, Some(&mask))
            .model()?; // (n, len, dim)
        // Mean over the real tokens only.
        let mask_f = mask.to_dtype(DType::F32).model()?.unsqueeze(2).model()?; // (n, len, 1)
        let summed = hidden.broadcast_mul(&mask_f).model()?.sum(1).model()?; // (n, dim)
        let counts = mask_f.sum(1).model()?.clamp(1e-9, f64::MAX).model()?; // (n, 1)
        let mean = summed.broadcast_div(&counts).model()?;
        let norms = mean
            .sqr()
            .model()?
            .sum_keepdim(1)
            .model()?
            .sqrt()
            .model()?
            .clamp(1e-12, f64::MAX)
            .model()?;
        let unit = mean.broadcast_div(&norms).model()?;
        unit.to_vec2::<f32>().model()
    }
}

impl TextEncoder for SbertEncoder {
    fn dim(&self) -> usize {
        self.dim
    }

    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        let mut out = Vec::with_capacity(texts.len());
        for chunk in texts.chunks(self.batch_size) {
            out.extend(self.forward(chunk)?);
        }
        Ok(out)
    }
}
