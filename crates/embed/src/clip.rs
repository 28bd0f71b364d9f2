//! OpenAI CLIP (ViT image tower and text tower) through candle, loaded from a local folder in
//! the Hugging Face layout, with the preprocessing of the original OpenAI code.
//!
//! Images: shortest side resized to `image_size` with Pillow's antialiased bicubic filter
//! (what `torchvision.transforms.Resize(n, BICUBIC)` does to a PIL image), centre crop,
//! scale to [0, 1], normalise with CLIP's mean and std, NCHW `f32`. Texts: tokenised with the
//! folder's `tokenizer.json`, truncated to the text tower's position count, padded with
//! `<|endoftext|>`; the text tower's output is pooled at the first `<|endoftext|>` token.
//! Both towers end in their projection, and every vector is scaled to unit length, so image
//! and text vectors live in one space and their dot product is CLIP's cosine similarity.

use std::path::{Path, PathBuf};

use candle_core::{DType, Device, IndexOp, Module, Tensor};
use candle_nn::{Linear, VarBuilder};
use candle_transformers::models::clip::{
    ClipConfig,
    text_model::{Activation, ClipTextConfig, ClipTextTransformer},
    vision_model::{ClipVisionConfig, ClipVisionTransformer},
};
use serde::Deserialize;
use tokenizers::{PaddingParams, PaddingStrategy, Tokenizer, TruncationParams};

use oon_core::{EmbedError, Embedding, ImageEncoder, RgbImageRef, TextEncoder, normalize};

use crate::CandleResult;

/// Per-channel mean of OpenAI CLIP's training images (RGB, in [0, 1]).
pub const CLIP_MEAN: [f32; 3] = [0.481_454_66, 0.457_827_5, 0.408_210_73];
/// Per-channel standard deviation of OpenAI CLIP's training images (RGB, in [0, 1]).
pub const CLIP_STD: [f32; 3] = [0.268_629_54, 0.261_302_6, 0.275_777_1];

/// The token CLIP's tokenizer ends every text with; also used for padding.
const EOS_TOKEN: &str = "<|endoftext|>";
/// Inputs that go through a tower in one forward pass unless set otherwise.
const DEFAULT_BATCH_SIZE: usize = 16;

// ---------------------------------------------------------------------------------------
// config.json (Hugging Face `CLIPConfig`)

/// The fields of a Hugging Face `CLIPTextConfig` / `CLIPVisionConfig` this encoder uses; the
/// rest of the file is ignored. Missing or `null` fields take ViT-B/32's values.
#[derive(Debug, Default, Clone, Deserialize)]
struct HfTowerConfig {
    hidden_size: Option<usize>,
    intermediate_size: Option<usize>,
    num_hidden_layers: Option<usize>,
    num_attention_heads: Option<usize>,
    hidden_act: Option<String>,
    // text only
    max_position_embeddings: Option<usize>,
    vocab_size: Option<usize>,
    // vision only
    image_size: Option<usize>,
    patch_size: Option<usize>,
    num_channels: Option<usize>,
    // some files repeat it per tower
    projection_dim: Option<usize>,
}

impl HfTowerConfig {
    /// `self`'s fields where set, else `base`'s.
    fn over(self, base: Self) -> Self {
        Self {
            hidden_size: self.hidden_size.or(base.hidden_size),
            intermediate_size: self.intermediate_size.or(base.intermediate_size),
            num_hidden_layers: self.num_hidden_layers.or(base.num_hidden_layers),
            num_attention_heads: self.num_attention_heads.or(base.num_attention_heads),
            hidden_act: self.hidden_act.or(base.hidden_act),
            max_position_embeddings: self
                .max_position_embeddings
                .or(base.max_position_embeddings),
            vocab_size: self.vocab_size.or(base.vocab_size),
            image_size: self.image_size.or(base.image_size),
            patch_size: self.patch_size.or(base.patch_size),
            num_channels: self.num_channels.or(base.num_channels),
            projection_dim: self.projection_dim.or(base.projection_dim),
        }
    }
}

/// The top level of a Hugging Face `CLIPConfig`. Old files carry the real values in
/// `*_config_dict` and library defaults in `*_config`; as in `transformers`, the dict wins.
#[derive(Debug, Default, Deserialize)]
struct HfClipConfig {
    text_config: Option<HfTowerConfig>,
    text_config_dict: Option<HfTowerConfig>,
    vision_config: Option<HfTowerConfig>,
    vision_config_dict: Option<HfTowerConfig>,
    projection_dim: Option<usize>,
    logit_scale_init_value: Option<f32>,
}

/// Maps a Hugging Face `config.json` onto candle's CLIP configuration; the error is a reason.
fn clip_config_from_hf(bytes: &[u8]) -> Result<ClipConfig, String> {
    let hf: HfClipConfig = serde_json::from_slice(bytes).map_err(|e| e.to_string())?;
    let text = hf
        .text_config_dict
        .unwrap_or_default()
        .over(hf.text_config.unwrap_or_default());
    let vision = hf
        .vision_config_dict
        .unwrap_or_default()
        .over(hf.vision_config.unwrap_or_default());
    let tb = ClipTextConfig::vit_base_patch32();
    let vb = ClipVisionConfig::vit_base_patch32();
    let projection_dim = hf
        .projection_dim
        .or(text.projection_dim)
        .or(vision.projection_dim)
        .unwrap_or(tb.projection_dim);

    for (tower, act) in [
        ("text_config", &text.hidden_act),
        ("vision_config", &vision.hidden_act),
    ] {
        if let Some(act) = act
            && act != "quick_gelu"
        {
            return Err(format!(
                "{tower}.hidden_act is {act:?}; only \"quick_gelu\" (OpenAI CLIP) is supported"
            ));
        }
    }
    let text_config = ClipTextConfig {
        vocab_size: text.vocab_size.unwrap_or(tb.vocab_size),
        embed_dim: text.hidden_size.unwrap_or(tb.embed_dim),
        activation: Activation::QuickGelu,
        intermediate_size: text.intermediate_size.unwrap_or(tb.intermediate_size),
        max_position_embeddings: text
            .max_position_embeddings
            .unwrap_or(tb.max_position_embeddings),
        pad_with: Some(EOS_TOKEN.to_owned()),
        num_hidden_layers: text.num_hidden_layers.unwrap_or(tb.num_hidden_layers),
        num_attention_heads: text.num_attention_heads.unwrap_or(tb.num_attention_heads),
        projection_dim,
    };
    let vision_config = ClipVisionConfig {
        embed_dim: vision.hidden_size.unwrap_or(vb.embed_dim),
        activation: Activation::QuickGelu,
        intermediate_size: vision.intermediate_size.unwrap_or(vb.intermediate_size),
        num_hidden_layers: vision.num_hidden_layers.unwrap_or(vb.num_hidden_layers),
        num_attention_heads: vision.num_attention_heads.unwrap_or(vb.num_attention_heads),
        projection_dim,
        num_channels: vision.num_channels.unwrap_or(vb.num_channels),
        image_size: vision.image_size.unwrap_or(vb.image_size),
        patch_size: vision.patch_size.unwrap_or(vb.patch_size),
    };

    let positive = [
        ("projection_dim", projection_dim),
        ("text_config.vocab_size", text_config.vocab_size),
        ("text_config.hidden_size", text_config.embed_dim),
        (
            "text_config.intermediate_size",
            text_config.intermediate_size,
        ),
        (
            "text_config.max_position_embeddings",
            text_config.max_position_embeddings,
        ),
        (
            "text_config.num_attention_heads",
            text_config.num_attention_heads,
        ),
        ("vision_config.hidden_size", vision_config.embed_dim),
        (
            "vision_config.intermediate_size",
            vision_config.intermediate_size,
        ),
        (
            "vision_config.num_attention_heads",
            vision_config.num_attention_heads,
        ),
        ("vision_config.image_size", vision_config.image_size),
        ("vision_config.patch_size", vision_config.patch_size),
    ];
    if let Some((name, _)) = positive.iter().find(|(_, v)| *v == 0) {
        return Err(format!("{name} is 0"));
    }
    if !text_config
        .embed_dim
        .is_multiple_of(text_config.num_attention_heads)
    {
        return Err("text_config.hidden_size is not a multiple of num_attention_heads".to_owned());
    }
    if !vision_config
        .embed_dim
        .is_multiple_of(vision_config.num_attention_heads)
    {
        return Err(
            "vision_config.hidden_size is not a multiple of num_attention_heads".to_owned(),
        );
    }
    if vision_config.patch_size > vision_config.image_size {
        return Err("vision_config.patch_size is larger than image_size".to_owned());
    }
    if vision_config.num_channels != 3 {
        return Err(format!(
            "vision_config.num_channels is {}; only RGB (3) is supported",
            vision_config.num_channels
        ));
    }
    Ok(ClipConfig {
        image_size: vision_config.image_size,
        text_config,
        vision_config,
        logit_scale_init_value: hf.logit_scale_init_value.unwrap_or(2.6592),
    })
}

// ---------------------------------------------------------------------------------------
// The encoder

/// An OpenAI CLIP model (image and text towers with their projections) loaded from a local
/// Hugging Face-format folder holding `config.json`, `model.safetensors` and `tokenizer.json`
/// (e.g. `openai/clip-vit-base-patch32`). Runs on the CPU in `f32`.
pub struct ClipEncoder {
    config: ClipConfig,
    text_model: ClipTextTransformer,
    vision_model: ClipVisionTransformer,
    text_projection: Linear,
    visual_projection: Linear,
    tokenizer: Tokenizer,
    eos_id: u32,
    batch_size: usize,
    device: Device,
}

fn read(path: &Path) -> Result<Vec<u8>, EmbedError> {
    std::fs::read(path).map_err(|e| EmbedError::ModelFile {
        path: path.to_owned(),
        reason: e.to_string(),
    })
}

fn file_error(path: &Path, reason: impl ToString) -> EmbedError {
    EmbedError::ModelFile {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

impl ClipEncoder {
    /// Loads the model from `dir` (`config.json`, `model.safetensors`, `tokenizer.json`).
    ///
    /// A missing or unreadable file, a config this architecture cannot run, or a checkpoint
    /// missing a tensor or holding one of the wrong shape is an [`EmbedError::ModelFile`]
    /// naming the file (and, for the checkpoint, the tensor).
    pub fn load(dir: &Path) -> Result<Self, EmbedError> {
        let file = |name: &str| -> PathBuf { dir.join(name) };

        let config_path = file("config.json");
        let config =
            clip_config_from_hf(&read(&config_path)?).map_err(|e| file_error(&config_path, e))?;

        let tokenizer_path = file("tokenizer.json");
        let mut tokenizer = Tokenizer::from_bytes(read(&tokenizer_path)?)
            .map_err(|e| file_error(&tokenizer_path, e))?;
        let eos_id = tokenizer.token_to_id(EOS_TOKEN).ok_or_else(|| {
            file_error(
                &tokenizer_path,
                format!("the vocabulary has no {EOS_TOKEN}"),
            )
        })?;
        if eos_id as usize >= config.text_config.vocab_size {
            return Err(file_error(
                &tokenizer_path,
                format!(
                    "{EOS_TOKEN} has id {eos_id}, outside the model's vocabulary of {}",
                    config.text_config.vocab_size
                ),
            ));
        }
        // Pad to the batch's longest text with EOS (as the Hugging Face CLIP tokenizer does;
        // the causal mask means nothing after the first EOS affects the pooled vector) and
        // truncate to the text tower's positions, special tokens included.
        tokenizer.with_padding(Some(PaddingParams {
            strategy: PaddingStrategy::BatchLongest,
            pad_id: eos_id,
            pad_token: EOS_TOKEN.to_owned(),
            ..PaddingParams::default()
        }));
        tokenizer
            .with_truncation(Some(TruncationParams {
                max_length: config.text_config.max_position_embeddings,
                ..TruncationParams::default()
            }))
            .map_err(|e| file_error(&tokenizer_path, e))?;

        let device = Device::Cpu;
        let weights_path = file("model.safetensors");
        let vb = VarBuilder::from_buffered_safetensors(read(&weights_path)?, DType::F32, &device)
            .map_err(|e| file_error(&weights_path, e))?;
        // candle silently substitutes random values for a missing class embedding.
        let class_embedding = "vision_model.embeddings.class_embedding";
        if !vb.contains_tensor(class_embedding) {
            return Err(file_error(
                &weights_path,
                format!("tensor `{class_embedding}` not found"),
            ));
        }
        let build = || -> candle_core::Result<_> {
            let text_model = ClipTextTransformer::new(vb.pp("text_model"), &config.text_config)?;
            let vision_model =
                ClipVisionTransformer::new(vb.pp("vision_model"), &config.vision_config)?;
            let visual_projection = candle_nn::linear_no_bias(
                config.vision_config.embed_dim,
                config.vision_config.projection_dim,
                vb.pp("visual_projection"),
            )?;
            let text_projection = candle_nn::linear_no_bias(
                config.text_config.embed_dim,
                config.text_config.projection_dim,
                vb.pp("text_projection"),
            )?;
            Ok((text_model, vision_model, text_projection, visual_projection))
        };
        let (text_model, vision_model, text_projection, visual_projection) =
            build().map_err(|e| file_error(&weights_path, e))?;
        tracing::debug!(
            dir = %dir.display(),
            dim = config.text_config.projection_dim,
            image_size = config.image_size,
            "loaded CLIP"
        );
        Ok(Self {
            config,
            text_model,
            vision_model,
            text_projection,
            visual_projection,
            tokenizer,
            eos_id,
            batch_size: DEFAULT_BATCH_SIZE,
            device,
        })
    }

    /// Sets how many images or texts go through a tower in one forward pass (at least 1;
    /// default 16).
    pub fn with_batch_size(mut self, batch_size: usize) -> Self {
        self.batch_size = batch_size.max(1);
        self
    }

    /// The candle configuration the model was built with (mapped from `config.json`).
    pub fn config(&self) -> &ClipConfig {
        &self.config
    }

    /// Side of the square images the vision tower takes, pixels.
    pub fn image_size(&self) -> usize {
        self.config.image_size
    }

    /// Turns an image into the vision tower's input: `3 * image_size * image_size` values,
    /// channel-major (R plane, G plane, B plane; each row-major), exactly as OpenAI CLIP's
    /// preprocessing (see [`preprocess_clip`]).
    pub fn preprocess(&self, image: RgbImageRef<'_>) -> Result<Vec<f32>, EmbedError> {
        preprocess_clip(image, self.config.image_size)
    }

    /// Encodes one batch of images in a single forward pass of the vision tower.
    pub fn forward_images(&self, images: &[RgbImageRef<'_>]) -> Result<Vec<Embedding>, EmbedError> {
        if images.is_empty() {
            return Ok(Vec::new());
        }
        let s = self.config.image_size;
        let mut pixels = Vec::with_capacity(images.len() * 3 * s * s);
        for image in images {
            pixels.extend(self.preprocess(*image)?);
        }
        let pixels = Tensor::from_vec(pixels, (images.len(), 3, s, s), &self.device).model()?;
        let features = self
            .visual_projection
            .forward(&self.vision_model.forward(&pixels).model()?)
            .model()?;
        unit_rows(&features).model()
    }

    /// Encodes one batch of texts in a single forward pass of the text tower.
    pub fn forward_texts(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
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
        let mut pool_at = Vec::with_capacity(n);
        for e in &encodings {
            let row = e.get_ids();
            if row.len() != len || len == 0 {
                return Err(EmbedError::Tokenizer(
                    "tokenizer returned rows of different lengths".to_owned(),
                ));
            }
            if let Some(&bad) = row
                .iter()
                .find(|&&id| id as usize >= self.config.text_config.vocab_size)
            {
                return Err(EmbedError::Tokenizer(format!(
                    "token id {bad} is outside the model's vocabulary of {}",
                    self.config.text_config.vocab_size
                )));
            }
            // Pool at the first EOS, as Hugging Face CLIP does (candle's own
            // `ClipTextTransformer::forward` takes the argmax of the ids, the same position
            // when EOS is the vocabulary's highest id, as in OpenAI's). Without an EOS (a
            // tokenizer.json with no post-processor) the last real token stands in.
            let real = e.get_attention_mask().iter().filter(|&&m| m != 0).count();
            let at = row
                .iter()
                .position(|&id| id == self.eos_id)
                .unwrap_or(real.saturating_sub(1));
            pool_at.push(at);
            ids.extend_from_slice(row);
        }
        let ids = Tensor::from_vec(ids, (n, len), &self.device).model()?;
        let hidden = self
            .text_model
            .forward_with_mask(&ids, usize::MAX)
            .model()?; // (n, len, dim)
        let pooled = pool_at
            .iter()
            .enumerate()
            .map(|(b, &at)| hidden.i((b, at))?.unsqueeze(0))
            .collect::<candle_core::Result<Vec<_>>>()
            .model()?;
        let pooled = Tensor::cat(&pooled, 0).model()?; // (n, dim)
        let features = self.text_projection.forward(&pooled).model()?;
        unit_rows(&features).model()
    }
}

/// The rows of a `(n, d)` tensor, each scaled to unit length.
fn unit_rows(features: &Tensor) -> candle_core::Result<Vec<Embedding>> {
    let mut rows = features.to_dtype(DType::F32)?.to_vec2::<f32>()?;
    rows.iter_mut().for_each(|r| normalize(r));
    Ok(rows)
}

impl ImageEncoder for ClipEncoder {
    fn dim(&self) -> usize {
        self.config.vision_config.projection_dim
    }

    fn encode_images(&self, images: &[RgbImageRef<'_>]) -> Result<Vec<Embedding>, EmbedError> {
        let mut out = Vec::with_capacity(images.len());
        for chunk in images.chunks(self.batch_size) {
            out.extend(self.forward_images(chunk)?);
        }
        Ok(out)
    }
}

impl TextEncoder for ClipEncoder {
    fn dim(&self) -> usize {
        self.config.text_config.projection_dim
    }

    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        let mut out = Vec::with_capacity(texts.len());
        for chunk in texts.chunks(self.batch_size) {
            out.extend(self.forward_texts(chunk)?);
        }
        Ok(out)
    }
}

// ---------------------------------------------------------------------------------------
// Preprocessing

/// OpenAI CLIP's image preprocessing (`Resize(size, BICUBIC)`, `CenterCrop(size)`,
/// `ToTensor()`, `Normalize(CLIP_MEAN, CLIP_STD)`), returning `3 * size * size` values,
/// channel-major (R plane, G plane, B plane; each row-major).
///
/// - Resize: the shorter side becomes `size`, the longer `floor(size * long / short)`, with
///   Pillow's antialiased bicubic filter (a = -0.5, support widened by the downscale factor;
///   horizontal pass then vertical, each rounded to 8 bits with Pillow's fixed-point
///   coefficients), which is what torchvision applies to a PIL image.
/// - Centre crop: offset `round((side - size) / 2)` with Python's round-half-to-even, as
///   torchvision (Hugging Face's `CLIPImageProcessor` floors instead: one pixel further up or
///   left when the difference is `2k + 1` with `k` odd).
/// - `value = (byte / 255 - mean[c]) / std[c]`, in `f32`.
pub fn preprocess_clip(image: RgbImageRef<'_>, size: usize) -> Result<Vec<f32>, EmbedError> {
    let (w, h) = image.checked_size()?;
    if size == 0 {
        return Err(EmbedError::Image("target size is 0".to_owned()));
    }
    let (new_w, new_h) = if w <= h {
        (size, (size as f64 * h as f64 / w as f64) as usize)
    } else {
        ((size as f64 * w as f64 / h as f64) as usize, size)
    };
    let resized = resize_bicubic(image.pixels, w, h, new_w, new_h);
    let left = crop_offset(new_w, size);
    let top = crop_offset(new_h, size);
    let plane = size * size;
    let mut out = vec![0f32; 3 * plane];
    for y in 0..size {
        let src_row = &resized[(top + y) * new_w + left..][..size];
        for (x, px) in src_row.iter().enumerate() {
            for c in 0..3 {
                out[c * plane + y * size + x] =
                    (f32::from(px[c]) / 255.0 - CLIP_MEAN[c]) / CLIP_STD[c];
            }
        }
    }
    Ok(out)
}

/// torchvision's centre-crop offset: `int(round((side - size) / 2.0))`, half to even.
fn crop_offset(side: usize, size: usize) -> usize {
    let d = side.saturating_sub(size);
    let half = d / 2;
    if d % 2 == 1 && half % 2 == 1 {
        half + 1
    } else {
        half
    }
}

/// Pillow's fixed-point precision for 8-bit resampling.
const PRECISION_BITS: u32 = 32 - 8 - 2;

/// Pillow's bicubic kernel (a = -0.5), support 2.
fn bicubic(x: f64) -> f64 {
    const A: f64 = -0.5;
    let x = x.abs();
    if x < 1.0 {
        ((A + 2.0) * x - (A + 3.0)) * x * x + 1.0
    } else if x < 2.0 {
        (((x - 5.0) * x + 8.0) * x - 4.0) * A
    } else {
        0.0
    }
}

/// For each output sample: the first input sample, and fixed-point weights for the inputs
/// from there on (Pillow's `precompute_coeffs` + `normalize_coeffs_8bpc`).
fn resample_coeffs(in_size: usize, out_size: usize) -> Vec<(usize, Vec<i64>)> {
    let scale = in_size as f64 / out_size as f64;
    let filterscale = scale.max(1.0);
    let support = 2.0 * filterscale;
    (0..out_size)
        .map(|xx| {
            let center = (xx as f64 + 0.5) * scale;
            let ss = 1.0 / filterscale;
            // C's (int) truncates toward zero, as `as` does.
            let xmin = ((center - support + 0.5) as i64).max(0) as usize;
            let xmax = ((center + support + 0.5) as i64).min(in_size as i64) as usize;
            let w: Vec<f64> = (xmin..xmax.max(xmin))
                .map(|x| bicubic((x as f64 - center + 0.5) * ss))
                .collect();
            let total: f64 = w.iter().sum();
            let fixed = w
                .iter()
                .map(|&k| {
                    let k = if total != 0.0 { k / total } else { k };
                    let k = k * f64::from(1u32 << PRECISION_BITS);
                    if k < 0.0 {
                        (k - 0.5) as i64
                    } else {
                        (k + 0.5) as i64
                    }
                })
                .collect();
            (xmin, fixed)
        })
        .collect()
}

/// Pillow's `clip8`: fixed-point sum to a byte.
fn clip8(acc: i64) -> u8 {
    (acc >> PRECISION_BITS).clamp(0, 255) as u8
}

/// Resizes like Pillow's `Image.resize(.., BICUBIC)` on an RGB image: horizontal pass (if the
/// width changes), then vertical (if the height changes).
fn resize_bicubic(src: &[[u8; 3]], w: usize, h: usize, new_w: usize, new_h: usize) -> Vec<[u8; 3]> {
    let round = 1i64 << (PRECISION_BITS - 1);
    let horizontal = if new_w == w {
        src.to_vec()
    } else {
        let coeffs = resample_coeffs(w, new_w);
        let mut out = Vec::with_capacity(new_w * h);
        for row in src.chunks_exact(w) {
            for (xmin, k) in &coeffs {
                let mut acc = [round; 3];
                for (px, &k) in row[*xmin..].iter().zip(k) {
                    for c in 0..3 {
                        acc[c] += i64::from(px[c]) * k;
                    }
                }
                out.push(acc.map(clip8));
            }
        }
        out
    };
    if new_h == h {
        return horizontal;
    }
    let coeffs = resample_coeffs(h, new_h);
    let mut out = Vec::with_capacity(new_w * new_h);
    for (ymin, k) in &coeffs {
        for x in 0..new_w {
            let mut acc = [round; 3];
            for (dy, &k) in k.iter().enumerate() {
                let px = horizontal[(ymin + dy) * new_w + x];
                for c in 0..3 {
                    acc[c] += i64::from(px[c]) * k;
                }
            }
            out.push(acc.map(clip8));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crop_offset_rounds_half_to_even() {
        // Python: round(0.5) = 0, round(1.5) = 2, round(2.5) = 2, round(3.5) = 4.
        assert_eq!(crop_offset(33, 32), 0);
        assert_eq!(crop_offset(35, 32), 2);
        assert_eq!(crop_offset(37, 32), 2);
        assert_eq!(crop_offset(39, 32), 4);
        assert_eq!(crop_offset(40, 32), 4);
        assert_eq!(crop_offset(32, 32), 0);
    }

    #[test]
    fn kernel_values() {
        assert_eq!(bicubic(0.0), 1.0);
        assert_eq!(bicubic(1.0), 0.0);
        assert_eq!(bicubic(0.25), 0.867_187_5);
        assert_eq!(bicubic(-1.25), -0.070_312_5);
        assert_eq!(bicubic(2.5), 0.0);
    }

    #[test]
    fn coefficients_sum_to_one_in_fixed_point() {
        for (i, o) in [(10, 3), (7, 32), (224, 224), (640, 224)] {
            for (_, k) in resample_coeffs(i, o) {
                let s: i64 = k.iter().sum();
                assert!(
                    (s - (1 << PRECISION_BITS)).abs() <= k.len() as i64,
                    "{i}->{o}: {s}"
                );
            }
        }
    }

    #[test]
    fn hf_config_maps_and_defaults() {
        let c = clip_config_from_hf(b"{}").expect("all defaults");
        assert_eq!(c.text_config.embed_dim, 512);
        assert_eq!(c.vision_config.embed_dim, 768);
        assert_eq!(c.vision_config.patch_size, 32);
        assert_eq!(c.image_size, 224);
        assert_eq!(c.text_config.projection_dim, 512);
        let c = clip_config_from_hf(
            br#"{"projection_dim": 16, "text_config": {"hidden_size": 32, "vocab_size": 50},
                 "text_config_dict": {"hidden_size": 64, "hidden_act": null},
                 "vision_config": {"image_size": 64, "patch_size": 8}}"#,
        )
        .expect("maps");
        assert_eq!(c.text_config.embed_dim, 64, "the dict wins");
        assert_eq!(c.text_config.vocab_size, 50);
        assert_eq!(c.vision_config.projection_dim, 16);
        assert_eq!(c.image_size, 64);
        let e = clip_config_from_hf(br#"{"vision_config": {"hidden_act": "gelu"}}"#)
            .expect_err("gelu is not CLIP's");
        assert!(e.contains("vision_config.hidden_act"), "{e}");
        let e = clip_config_from_hf(br#"{"text_config": {"num_attention_heads": 5}}"#)
            .expect_err("512 / 5");
        assert!(e.contains("text_config.hidden_size"), "{e}");
    }
}
