//! A llama- or qwen2-architecture decoder read from a GGUF file, written for scoring rather
//! than generating: [`Llama::forward`] runs text after a [`Prefix`] (the attention keys and
//! values of what came before) and returns the final hidden state of every position, and
//! [`Llama::forward_tree`] runs a whole tree of continuations of a prefix in one pass — the
//! options of a question, their shared leading tokens computed once — each token attending
//! to the prefix and its own ancestors only. [`Llama::log_probs`] turns hidden states into
//! next-token log-probabilities.
//!
//! The two architectures differ only in what the file holds and one convention: qwen2 adds
//! biases to the query, key and value projections (used when present) and rotates halves of
//! each head (NeoX RoPE) where llama rotates interleaved pairs.

use std::io::{Read, Seek};
use std::path::Path;

use candle_core::quantized::{GgmlDType, QMatMul, QTensor, gguf_file};
use candle_core::{D, DType, Device, Module, Tensor};

use crate::local::{LocalModelError, format_error};

/// The longest context the rotary tables are built for (capped by the model's own).
const MAX_CONTEXT: usize = 4096;

/// One decoder block's weights.
struct Layer {
    attn_norm: Tensor,
    wq: QMatMul,
    wk: QMatMul,
    wv: QMatMul,
    bq: Option<Tensor>,
    bk: Option<Tensor>,
    bv: Option<Tensor>,
    wo: QMatMul,
    ffn_norm: Tensor,
    gate: QMatMul,
    up: QMatMul,
    down: QMatMul,
}

/// The attention keys and values of a prefix, per layer `(keys, values)`, each
/// `[batch, kv_heads, len, head_dim]`. Cheap to clone (the tensors are shared).
#[derive(Clone)]
pub struct Prefix {
    kv: Vec<(Tensor, Tensor)>,
    len: usize,
}

impl Prefix {
    /// How many positions the prefix holds.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the prefix holds no position.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// The decoder: embeddings, blocks, final norm and output projection.
pub struct Llama {
    embed: Tensor,
    layers: Vec<Layer>,
    norm: Tensor,
    output: QMatMul,
    eps: f32,
    n_head: usize,
    n_kv_head: usize,
    head_dim: usize,
    neox: bool,
    cos: Tensor,
    sin: Tensor,
}

fn run_error(e: candle_core::Error) -> oon_core::CommonsenseError {
    oon_core::CommonsenseError::Model(e.to_string())
}

impl Llama {
    /// Reads the decoder in `content` (from `reader`, the file at `path`). The architecture
    /// is `general.architecture`: `llama` or `qwen2`.
    pub fn from_gguf<R: Read + Seek>(
        path: &Path,
        content: &gguf_file::Content,
        reader: &mut R,
    ) -> Result<Self, LocalModelError> {
        let arch = content
            .metadata
            .get("general.architecture")
            .and_then(|v| v.to_string().ok())
            .cloned()
            .unwrap_or_default();
        let neox = match arch.as_str() {
            "llama" => false,
            "qwen2" => true,
            other => {
                return Err(format_error(
                    path,
                    "general.architecture",
                    format!("{other:?}: only llama and qwen2 architectures are supported"),
                ));
            }
        };
        let uint = |key: &str| -> Result<usize, LocalModelError> {
            let key = format!("{arch}.{key}");
            let v = content
                .metadata
                .get(&key)
                .ok_or_else(|| format_error(path, &key, "missing"))?;
            v.to_u32()
                .map(|n| n as usize)
                .or_else(|_| v.to_u64().map(|n| n as usize))
                .map_err(|e| format_error(path, &key, e))
        };
        let float = |key: &str, default: Option<f32>| -> Result<f32, LocalModelError> {
            let key = format!("{arch}.{key}");
            match (content.metadata.get(&key), default) {
                (Some(v), _) => v.to_f32().map_err(|e| format_error(path, &key, e)),
                (None, Some(d)) => Ok(d),
                (None, None) => Err(format_error(path, &key, "missing")),
            }
        };
        let n_head = uint("attention.head_count")?;
        let n_kv_head = uint("attention.head_count_kv")?;
        let dim = uint("embedding_length")?;
        let n_layer = uint("block_count")?;
        let eps = float("attention.layer_norm_rms_epsilon", None)?;
        let rope_base = float("rope.freq_base", Some(10_000.0))?;
        if n_head == 0 || n_kv_head == 0 || n_head % n_kv_head != 0 || dim % n_head != 0 {
            return Err(format_error(
                path,
                &format!("{arch}.attention.head_count"),
                format!(
                    "{n_head} heads, {n_kv_head} key/value heads and width {dim} do not divide"
                ),
            ));
        }
        let head_dim = dim / n_head;
        let rope_dim = uint("rope.dimension_count").unwrap_or(head_dim);
        if rope_dim != head_dim {
            return Err(format_error(
                path,
                &format!("{arch}.rope.dimension_count"),
                format!(
                    "{rope_dim}: partial rotary embeddings (head width {head_dim}) are not supported"
                ),
            ));
        }
        let context = uint("context_length")
            .unwrap_or(MAX_CONTEXT)
            .min(MAX_CONTEXT);
        let device = Device::Cpu;
        let mut tensor = |name: &str| {
            content
                .tensor(reader, name, &device)
                .map_err(|e| format_error(path, name, e))
        };
        let dense = |q: QTensor, name: &str| {
            q.dequantize(&device)
                .map_err(|e| format_error(path, name, e))
        };
        let matmul = |q: QTensor, name: &str| {
            // candle has no vectorised CPU kernel for these 32-wide block types: run them as
            // Q8_0 (same blocks, 8-bit values; each 4- or 5-bit level is kept to within
            // 1/254 of its block's range), about twice as fast.
            let q = if matches!(
                q.dtype(),
                GgmlDType::Q4_1 | GgmlDType::Q5_0 | GgmlDType::Q5_1
            ) {
                q.dequantize(&device)
                    .and_then(|d| QTensor::quantize(&d, GgmlDType::Q8_0))
                    .map_err(|e| format_error(path, name, e))?
            } else {
                q
            };
            QMatMul::from_qtensor(q).map_err(|e| format_error(path, name, e))
        };
        let embed_q = tensor("token_embd.weight")?;
        let embed = dense(embed_q, "token_embd.weight")?;
        let output = if content.tensor_infos.contains_key("output.weight") {
            matmul(tensor("output.weight")?, "output.weight")?
        } else {
            // Tied embeddings.
            matmul(tensor("token_embd.weight")?, "token_embd.weight")?
        };
        let norm = dense(tensor("output_norm.weight")?, "output_norm.weight")?;
        let mut layers = Vec::with_capacity(n_layer);
        for i in 0..n_layer {
            let name = |part: &str| format!("blk.{i}.{part}");
            let mut weight = |part: &str| -> Result<QMatMul, LocalModelError> {
                let n = name(part);
                matmul(tensor(&n)?, &n)
            };
            let (wq, wk, wv, wo) = (
                weight("attn_q.weight")?,
                weight("attn_k.weight")?,
                weight("attn_v.weight")?,
                weight("attn_output.weight")?,
            );
            let (gate, up, down) = (
                weight("ffn_gate.weight")?,
                weight("ffn_up.weight")?,
                weight("ffn_down.weight")?,
            );
            let mut vector = |part: &str| -> Result<Tensor, LocalModelError> {
                let n = name(part);
                dense(tensor(&n)?, &n)
            };
            let (attn_norm, ffn_norm) = (vector("attn_norm.weight")?, vector("ffn_norm.weight")?);
            let mut bias = |part: &str| -> Result<Option<Tensor>, LocalModelError> {
                if content.tensor_infos.contains_key(&name(part)) {
                    vector(part).map(Some)
                } else {
                    Ok(None)
                }
            };
            let (bq, bk, bv) = (
                bias("attn_q.bias")?,
                bias("attn_k.bias")?,
                bias("attn_v.bias")?,
            );
            layers.push(Layer {
                attn_norm,
                wq,
                wk,
                wv,
                bq,
                bk,
                bv,
                wo,
                ffn_norm,
                gate,
                up,
                down,
            });
        }
        // Llama 3.1 and later scale the rotary frequencies: θᵢ / rope_freqs[i] (as llama.cpp).
        let factors: Option<Vec<f32>> = if content.tensor_infos.contains_key("rope_freqs.weight") {
            let t = dense(tensor("rope_freqs.weight")?, "rope_freqs.weight")?;
            let f: Vec<f32> = t
                .flatten_all()
                .and_then(|t| t.to_vec1())
                .map_err(|e| format_error(path, "rope_freqs.weight", e))?;
            if f.len() != head_dim / 2 || f.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(format_error(
                    path,
                    "rope_freqs.weight",
                    format!(
                        "{} factors: needs {} positive ones (half the head width)",
                        f.len(),
                        head_dim / 2
                    ),
                ));
            }
            Some(f)
        } else {
            None
        };
        let (cos, sin) = rotary_tables(head_dim, rope_base, factors.as_deref(), context)
            .map_err(|e| format_error(path, &format!("{arch}.rope.freq_base"), e))?;
        Ok(Self {
            embed,
            layers,
            norm,
            output,
            eps,
            n_head,
            n_kv_head,
            head_dim,
            neox,
            cos,
            sin,
        })
    }

    /// The prefix of nothing: what the first tokens of a text run after.
    pub fn empty_prefix(&self) -> Prefix {
        Prefix {
            kv: Vec::new(),
            len: 0,
        }
    }

    /// Runs the text `tokens` after `prefix`: the final-norm hidden state of each token,
    /// `[tokens, width]`, and the prefix extended by them.
    pub fn forward(
        &self,
        prefix: &Prefix,
        tokens: &[u32],
    ) -> Result<(Tensor, Prefix), oon_core::CommonsenseError> {
        let parents: Vec<Option<usize>> = (0..tokens.len()).map(|i| i.checked_sub(1)).collect();
        let (hidden, kv) = self.run(prefix, tokens, &parents).map_err(run_error)?;
        Ok((
            hidden,
            Prefix {
                kv,
                len: prefix.len + tokens.len(),
            },
        ))
    }

    /// Runs a tree of continuations of `prefix` in one pass: token `i` follows token
    /// `parents[i]` (which comes before it), or the prefix itself when `None`. Each token
    /// attends to the prefix and to its own ancestors only, at the position its depth
    /// gives, so its hidden state (`[tokens, width]`, in order) is what running its branch
    /// alone would give, and branches sharing leading tokens share their computation.
    pub fn forward_tree(
        &self,
        prefix: &Prefix,
        tokens: &[u32],
        parents: &[Option<usize>],
    ) -> Result<Tensor, oon_core::CommonsenseError> {
        self.run(prefix, tokens, parents)
            .map(|(hidden, _)| hidden)
            .map_err(run_error)
    }

    fn run(
        &self,
        prefix: &Prefix,
        tokens: &[u32],
        parents: &[Option<usize>],
    ) -> candle_core::Result<(Tensor, Vec<(Tensor, Tensor)>)> {
        let t = tokens.len();
        if t == 0
            || parents.len() != t
            || parents
                .iter()
                .enumerate()
                .any(|(i, p)| p.is_some_and(|p| p >= i))
        {
            candle_core::bail!("a tree of tokens needs each parent before its child");
        }
        let start = prefix.len;
        // Depth in the tree gives the position; ancestry gives what a token may see.
        let mut depth = vec![0usize; t];
        let mut sees = vec![false; t * t];
        for i in 0..t {
            sees[i * t + i] = true;
            if let Some(p) = parents[i] {
                depth[i] = depth[p] + 1;
                for j in 0..t {
                    sees[i * t + j] |= sees[p * t + j];
                }
            }
        }
        let context = self.cos.dim(0)?;
        if let Some(deepest) = depth.iter().max().filter(|&&d| start + d >= context) {
            candle_core::bail!(
                "{} positions: longer than the {context} this model is run for",
                start + deepest + 1
            );
        }
        let device = Device::Cpu;
        let ids = Tensor::new(tokens, &device)?;
        let mut x = self.embed.index_select(&ids, 0)?.unsqueeze(0)?;
        // Additive mask over [prefix | tokens].
        let mask: Vec<f32> = (0..t)
            .flat_map(|i| {
                let sees = &sees;
                (0..start + t).map(move |j| {
                    if j < start || sees[i * t + (j - start)] {
                        0.0
                    } else {
                        f32::NEG_INFINITY
                    }
                })
            })
            .collect();
        let mask = Tensor::from_vec(mask, (t, start + t), &device)?;
        let positions: Vec<u32> = depth.iter().map(|d| (start + d) as u32).collect();
        let positions = Tensor::new(positions.as_slice(), &device)?;
        let cos = self.cos.index_select(&positions, 0)?;
        let sin = self.sin.index_select(&positions, 0)?;
        let (h, kvh, hd) = (self.n_head, self.n_kv_head, self.head_dim);
        let rep = h / kvh;
        let s = start + t;
        let mut kv = Vec::with_capacity(self.layers.len());
        for (li, layer) in self.layers.iter().enumerate() {
            let normed = candle_nn::ops::rms_norm(&x, &layer.attn_norm, self.eps)?;
            let project = |w: &QMatMul, bias: &Option<Tensor>, heads: usize| {
                let y = w.forward(&normed)?;
                let y = match bias {
                    Some(bias) => y.broadcast_add(bias)?,
                    None => y,
                };
                y.reshape((1, t, heads, hd))?.transpose(1, 2)?.contiguous()
            };
            let q = self.rotate(&project(&layer.wq, &layer.bq, h)?, &cos, &sin)?;
            let k = self.rotate(&project(&layer.wk, &layer.bk, kvh)?, &cos, &sin)?;
            let v = project(&layer.wv, &layer.bv, kvh)?;
            let (k, v) = match prefix.kv.get(li) {
                Some((pk, pv)) => (Tensor::cat(&[pk, &k], 2)?, Tensor::cat(&[pv, &v], 2)?),
                None => (k, v),
            };
            // Grouped-query attention without copying keys: the `rep` query heads of one
            // key/value head are stacked along the position axis.
            let att = q
                .reshape((1, kvh, rep * t, hd))?
                .matmul(&k.t()?)?
                .affine(1.0 / (hd as f64).sqrt(), 0.0)?
                .reshape((1, h, t, s))?
                .broadcast_add(&mask)?;
            let att = candle_nn::ops::softmax_last_dim(&att)?.reshape((1, kvh, rep * t, s))?;
            let y = att
                .matmul(&v)?
                .reshape((1, h, t, hd))?
                .transpose(1, 2)?
                .reshape((1, t, h * hd))?;
            x = (x + layer.wo.forward(&y)?)?;
            let normed = candle_nn::ops::rms_norm(&x, &layer.ffn_norm, self.eps)?;
            let gate = layer.gate.forward(&normed)?;
            let gated = (gate.silu()? * layer.up.forward(&normed)?)?;
            x = (x + layer.down.forward(&gated)?)?;
            kv.push((k, v));
        }
        let hidden = candle_nn::ops::rms_norm(&x, &self.norm, self.eps)?.squeeze(0)?;
        Ok((hidden, kv))
    }

    /// Next-token log-probabilities for hidden states `[.., width]`: `[.., vocab]`, f32.
    pub fn log_probs(&self, hidden: &Tensor) -> Result<Tensor, oon_core::CommonsenseError> {
        let logits = self
            .output
            .forward(hidden)
            .and_then(|l| l.to_dtype(DType::F32))
            .map_err(run_error)?;
        let max = logits.max_keepdim(D::Minus1).map_err(run_error)?;
        let shifted = logits.broadcast_sub(&max).map_err(run_error)?;
        let lse = shifted
            .exp()
            .and_then(|e| e.sum_keepdim(D::Minus1))
            .and_then(|s| s.log())
            .map_err(run_error)?;
        shifted.broadcast_sub(&lse).map_err(run_error)
    }

    fn rotate(&self, x: &Tensor, cos: &Tensor, sin: &Tensor) -> candle_core::Result<Tensor> {
        if self.neox {
            candle_nn::rotary_emb::rope(x, cos, sin)
        } else {
            candle_nn::rotary_emb::rope_i(x, cos, sin)
        }
    }
}

/// The rotary tables `[positions, head_dim / 2]`: cosines and sines of position × θᵢ,
/// θᵢ = base^(−2i / head_dim), divided by `factors[i]` when given.
fn rotary_tables(
    head_dim: usize,
    base: f32,
    factors: Option<&[f32]>,
    positions: usize,
) -> candle_core::Result<(Tensor, Tensor)> {
    let theta: Vec<f32> = (0..head_dim)
        .step_by(2)
        .enumerate()
        .map(|(k, i)| {
            let f = factors.and_then(|f| f.get(k)).copied().unwrap_or(1.0);
            1.0 / base.powf(i as f32 / head_dim as f32) / f
        })
        .collect();
    let device = Device::Cpu;
    let theta = Tensor::from_vec(theta, (1, head_dim / 2), &device)?;
    let angles = Tensor::arange(0u32, positions as u32, &device)?
        .to_dtype(DType::F32)?
        .reshape((positions, 1))?
        .matmul(&theta)?;
    Ok((angles.cos()?, angles.sin()?))
}
