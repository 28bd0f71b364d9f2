//! The decoder of `oon_llm::llama` on small GGUF files this test writes (seeded random
//! weights, a byte-level vocabulary): llama and qwen2 architectures load, score options (all
//! in one pass over their token trie) as candle's own quantized decoders do one token at a
//! time, and repeat bit for bit; files missing a field are refused naming it. Needs no
//! downloaded model.

mod common;

use std::path::{Path, PathBuf};

use candle_core::quantized::gguf_file::{self, Value};
use candle_core::quantized::{GgmlDType, QTensor};
use candle_core::{Device, Tensor};
use oon_core::Commonsense;
use oon_llm::{CacheMode, LocalLlm, ResponseCache};

const DIM: usize = 64;
const HEADS: u32 = 4;
const KV_HEADS: u32 = 2;
const FFN: usize = 128;
const LAYERS: usize = 2;

/// A seeded generator of weights in [−scale, scale) (SplitMix64).
struct Weights(u64);

impl Weights {
    fn next(&mut self, scale: f32) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0) * scale
    }

    fn tensor(&mut self, shape: &[usize], scale: f32, dtype: GgmlDType) -> QTensor {
        let n: usize = shape.iter().product();
        let data: Vec<f32> = (0..n).map(|_| self.next(scale)).collect();
        let t = Tensor::from_vec(data, shape, &Device::Cpu).expect("tensor");
        QTensor::quantize(&t, dtype).expect("quantize")
    }
}

/// GPT-2's byte-to-character map: the vocabulary of a byte-level BPE.
fn byte_chars() -> Vec<char> {
    let printable = |b: u32| (33..=126).contains(&b) || (161..=172).contains(&b) || b >= 174;
    let mut extra = 0;
    (0u32..256)
        .map(|b| {
            if printable(b) {
                char::from_u32(b).expect("a char")
            } else {
                extra += 1;
                char::from_u32(255 + extra).expect("a char")
            }
        })
        .collect()
}

/// Writes a small decoder of architecture `arch` ("llama" or "qwen2") to `dir`, with
/// `drop` metadata keys left out.
fn write_model(dir: &Path, arch: &str, drop: &[&str]) -> PathBuf {
    write_model_with(dir, arch, drop, None)
}

/// [`write_model`], with a `rope_freqs.weight` tensor of these factors when given.
fn write_model_with(dir: &Path, arch: &str, drop: &[&str], rope_freqs: Option<&[f32]>) -> PathBuf {
    let chars = byte_chars();
    let mut tokens: Vec<String> = chars.iter().map(char::to_string).collect();
    let space = chars[b' ' as usize];
    let merges: Vec<String> = vec![
        format!("{space} t"),
        "h e".to_owned(),
        format!("{space}t he"),
        "b e".to_owned(),
        "be d".to_owned(),
    ];
    tokens.extend(
        [
            format!("{space}t"),
            "he".to_owned(),
            format!("{space}the"),
            "be".to_owned(),
            "bed".to_owned(),
        ]
        .into_iter()
        .chain(["<|im_start|>".to_owned(), "<|im_end|>".to_owned()]),
    );
    let vocab = tokens.len();
    let mut types = vec![1i32; vocab];
    types[vocab - 2] = 3;
    types[vocab - 1] = 3;
    let strings = |v: &[String]| Value::Array(v.iter().cloned().map(Value::String).collect());
    let key = |k: &str| format!("{arch}.{k}");
    let pre = if arch == "qwen2" { "qwen2" } else { "smollm" };
    let metadata: Vec<(String, Value)> = vec![
        (
            "general.architecture".to_owned(),
            Value::String(arch.to_owned()),
        ),
        (key("attention.head_count"), Value::U32(HEADS)),
        (key("attention.head_count_kv"), Value::U32(KV_HEADS)),
        (key("embedding_length"), Value::U32(DIM as u32)),
        (key("block_count"), Value::U32(LAYERS as u32)),
        (key("context_length"), Value::U32(512)),
        (key("rope.dimension_count"), Value::U32(DIM as u32 / HEADS)),
        (key("attention.layer_norm_rms_epsilon"), Value::F32(1e-5)),
        (key("rope.freq_base"), Value::F32(10_000.0)),
        (
            "tokenizer.ggml.model".to_owned(),
            Value::String("gpt2".to_owned()),
        ),
        (
            "tokenizer.ggml.pre".to_owned(),
            Value::String(pre.to_owned()),
        ),
        ("tokenizer.ggml.tokens".to_owned(), strings(&tokens)),
        ("tokenizer.ggml.merges".to_owned(), strings(&merges)),
        (
            "tokenizer.ggml.token_type".to_owned(),
            Value::Array(types.into_iter().map(Value::I32).collect()),
        ),
    ]
    .into_iter()
    .filter(|(k, _)| !drop.contains(&k.as_str()))
    .collect();
    let mut w = Weights(if arch == "qwen2" { 7 } else { 11 });
    let kv = DIM / HEADS as usize * KV_HEADS as usize;
    let q8 = GgmlDType::Q8_0;
    let f32 = GgmlDType::F32;
    let mut tensors: Vec<(String, QTensor)> = vec![
        (
            "token_embd.weight".to_owned(),
            w.tensor(&[vocab, DIM], 1.0, f32),
        ),
        ("output_norm.weight".to_owned(), w.tensor(&[DIM], 1.0, f32)),
    ];
    if arch == "llama" {
        // qwen2 ties the output to the embeddings here; llama has its own.
        tensors.push((
            "output.weight".to_owned(),
            w.tensor(&[vocab, DIM], 0.3, f32),
        ));
    }
    for i in 0..LAYERS {
        let mut add = |part: &str, t: QTensor| tensors.push((format!("blk.{i}.{part}"), t));
        add("attn_norm.weight", w.tensor(&[DIM], 1.0, f32));
        add("attn_q.weight", w.tensor(&[DIM, DIM], 0.3, q8));
        add("attn_k.weight", w.tensor(&[kv, DIM], 0.3, q8));
        add("attn_v.weight", w.tensor(&[kv, DIM], 0.3, q8));
        add("attn_output.weight", w.tensor(&[DIM, DIM], 0.2, q8));
        add("ffn_norm.weight", w.tensor(&[DIM], 1.0, f32));
        add("ffn_gate.weight", w.tensor(&[FFN, DIM], 0.2, q8));
        add("ffn_up.weight", w.tensor(&[FFN, DIM], 0.2, q8));
        add("ffn_down.weight", w.tensor(&[DIM, FFN], 0.2, q8));
        if arch == "qwen2" {
            add("attn_q.bias", w.tensor(&[DIM], 0.5, f32));
            add("attn_k.bias", w.tensor(&[kv], 0.5, f32));
            add("attn_v.bias", w.tensor(&[kv], 0.5, f32));
        }
    }
    if let Some(f) = rope_freqs {
        let t = Tensor::new(f, &Device::Cpu).expect("tensor");
        tensors.push((
            "rope_freqs.weight".to_owned(),
            QTensor::quantize(&t, f32).expect("quantize"),
        ));
    }
    let path = dir.join(format!("tiny-{arch}.gguf"));
    let mut file = std::fs::File::create(&path).expect("create");
    let md: Vec<(&str, &Value)> = metadata.iter().map(|(k, v)| (k.as_str(), v)).collect();
    let ts: Vec<(&str, &QTensor)> = tensors.iter().map(|(k, v)| (k.as_str(), v)).collect();
    gguf_file::write(&mut file, &md, &ts).expect("write gguf");
    path
}

/// The next-token logits of candle's own decoder for `arch`, one feed at a time.
fn candle_step(path: &Path, arch: &str) -> impl FnMut(&[u32], usize) -> Vec<f32> {
    use candle_transformers::models::{quantized_llama, quantized_qwen2};
    let mut file = std::fs::File::open(path).expect("open");
    let content = gguf_file::Content::read(&mut file).expect("read");
    let mut llama = None;
    let mut qwen2 = None;
    if arch == "qwen2" {
        qwen2 = Some(
            quantized_qwen2::ModelWeights::from_gguf(content, &mut file, &Device::Cpu)
                .expect("candle qwen2"),
        );
    } else {
        llama = Some(
            quantized_llama::ModelWeights::from_gguf(content, &mut file, &Device::Cpu)
                .expect("candle llama"),
        );
    }
    move |ids: &[u32], pos: usize| {
        let x = Tensor::new(ids, &Device::Cpu)
            .and_then(|t| t.unsqueeze(0))
            .expect("ids");
        let logits = match (&mut llama, &mut qwen2) {
            (Some(m), _) => m.forward(&x, pos),
            (_, Some(m)) => m.forward(&x, pos),
            _ => unreachable!("one model is loaded"),
        };
        logits
            .and_then(|l| l.squeeze(0))
            .and_then(|l| l.to_vec1())
            .expect("logits")
    }
}

fn agrees_with_candle(arch: &str) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_model(dir.path(), arch, &[]);
    let llm = LocalLlm::new(&path, None).expect("the small GGUF loads");
    // Options of different lengths (padded rows), sharing prefixes, and one token long.
    let options: Vec<String> = [" the bed.", " bed", " the table by the bed.", " a", " the"]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    for prompt in [
        "Where is the pillow? On",
        &llm.prompt("Where is it?", "It is on"),
    ] {
        let batched = llm.score_options(prompt, &options).expect("scores");
        let prompt_ids = if prompt.starts_with("<|im_start|>") {
            // The backend encodes the chat header and the rest apart, as here.
            let cut = prompt.find("user\n").expect("a user turn") + "user\n".len();
            let mut ids = llm.encode(&prompt[..cut]).expect("ids");
            ids.extend(llm.encode(&prompt[cut..]).expect("ids"));
            ids
        } else {
            llm.encode(prompt).expect("ids")
        };
        for (o, score) in options.iter().zip(&batched) {
            let option_ids = llm.encode(o).expect("ids");
            let reference =
                common::reference_score(candle_step(&path, arch), &prompt_ids, &option_ids);
            assert!(
                (score - reference).abs() <= 1e-4 * reference.max(1e-3),
                "{arch} {prompt:?} {o:?}: batched {score} vs candle {reference}"
            );
        }
        // Again, from a fresh load: bit for bit.
        let again = LocalLlm::new(&path, None)
            .expect("loads")
            .score_options(prompt, &options)
            .expect("scores");
        assert_eq!(batched, again, "{arch}: deterministic");
    }
    // The trait answers through the same scorer.
    let ranking = llm
        .rank_carriers(
            "pillow",
            &[vec!["bed".to_owned()], vec!["table".to_owned()]],
        )
        .expect("ranks");
    assert_eq!(ranking.len(), 2);
    assert!(ranking.iter().all(|s| *s > 0.0 && *s <= 1.0), "{ranking:?}");
}

#[test]
fn a_llama_gguf_scores_options_as_candles_decoder_does() {
    agrees_with_candle("llama");
}

#[test]
fn a_qwen2_gguf_with_biases_and_neox_rotation_scores_as_candles_decoder_does() {
    agrees_with_candle("qwen2");
}

#[test]
fn many_options_in_one_trie_score_as_if_alone() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_model(dir.path(), "qwen2", &[]);
    let llm = LocalLlm::new(&path, None).expect("loads");
    let prompt = llm.prompt("Where is the cup?", "On the");
    // 40 options sharing leading tokens: one pass over their trie, the output projection in
    // several chunks of rows; each score must not depend on its company.
    let options: Vec<String> = (0..40)
        .map(|i| format!(" shelf {i} by the bed{}", ".".repeat(i % 4)))
        .collect();
    let all = llm.score_options(&prompt, &options).expect("scores");
    for (i, o) in options.iter().enumerate().step_by(7) {
        let alone = llm
            .score_options(&prompt, std::slice::from_ref(o))
            .expect("scores");
        assert!(
            (all[i] - alone[0]).abs() <= 1e-5 * alone[0],
            "{o:?}: {} in company vs {} alone",
            all[i],
            alone[0]
        );
    }
    // Cached on disk like the llama model's.
    let cache_dir = tempfile::tempdir().expect("temp dir");
    let cached = LocalLlm::new(
        &path,
        Some(ResponseCache::new(cache_dir.path(), CacheMode::Write)),
    )
    .expect("loads");
    assert_eq!(
        cached.score_options(&prompt, &options).expect("scores"),
        all
    );
}

#[test]
fn the_qwen2_tokenizer_splits_digits_one_by_one() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_model(dir.path(), "qwen2", &[]);
    let llm = LocalLlm::new(&path, None).expect("loads");
    // "the" is one merged token after a space; each digit its own.
    let ids = llm.encode(" the 2024").expect("ids");
    assert_eq!(ids.len(), 1 + 1 + 4, "{ids:?}");
    let im_start = llm.encode("<|im_start|>").expect("ids");
    assert_eq!(im_start.len(), 1, "chat markers are whole tokens");
}

#[test]
fn a_file_missing_a_hyperparameter_is_refused_naming_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write_model(dir.path(), "qwen2", &["qwen2.attention.head_count_kv"]);
    let e = LocalLlm::new(&path, None).err().expect("refused");
    let text = e.to_string();
    assert!(
        text.contains("tiny-qwen2.gguf") && text.contains("qwen2.attention.head_count_kv"),
        "{text}"
    );
}

#[test]
fn rotary_frequency_factors_are_applied_and_checked() {
    let dir = tempfile::tempdir().expect("temp dir");
    let options: Vec<String> = [" the bed.", " the table by the bed."]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let prompt = "Where is the pillow? It is on";
    let score = |rope_freqs: Option<&[f32]>| {
        let sub = dir.path().join(format!("{:?}", rope_freqs.map(|f| f[0])));
        std::fs::create_dir_all(&sub).expect("dir");
        let path = write_model_with(&sub, "llama", &[], rope_freqs);
        LocalLlm::new(&path, None)
            .expect("loads")
            .score_options(prompt, &options)
            .expect("scores")
    };
    let half = (DIM / HEADS as usize) / 2;
    let plain = score(None);
    assert_eq!(
        score(Some(&vec![1.0; half])),
        plain,
        "factors of 1 change nothing"
    );
    assert_ne!(
        score(Some(&vec![8.0; half])),
        plain,
        "factors of 8 slow the rotation"
    );
    let path = write_model_with(dir.path(), "llama", &[], Some(&[1.0, 2.0]));
    let e = LocalLlm::new(&path, None).err().expect("refused");
    assert!(e.to_string().contains("rope_freqs.weight"), "{e}");
}
