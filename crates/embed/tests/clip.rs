//! ClipEncoder against a tiny, randomly initialised checkpoint in the exact OpenAI-CLIP
//! Hugging Face layout, written to a temporary folder (no real weights are available here).
//! These tests check loading, preprocessing, shapes, pooling and error reporting; they say
//! nothing about the accuracy of real CLIP weights.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use candle_transformers::models::clip::ClipModel;
use oon_core::{EmbedError, ImageEncoder, RgbImage, RgbImageRef, TextEncoder, cosine};
use oon_embed::{CLIP_MEAN, CLIP_STD, ClipEncoder};

const V_HIDDEN: usize = 32;
const T_HIDDEN: usize = 32;
const INTER: usize = 64;
const LAYERS: usize = 2;
const IMAGE: usize = 32;
const PATCH: usize = 8;
const VOCAB: usize = 50;
const MAX_POS: usize = 16;
const PROJ: usize = 16;
const SOT: u32 = 48;
const EOT: u32 = 49;
const WORDS: [&str; 20] = [
    "a", "red", "blue", "green", "cup", "chair", "table", "mug", "on", "the", "of", "black",
    "white", "small", "big", "plant", "sofa", "bed", "lamp", "book",
];

/// Deterministic values in [-1, 1) from a 64-bit LCG (Knuth's MMIX constants).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
}

/// Every tensor of an OpenAI-CLIP checkpoint, with its shape, for the tiny config.
fn tensor_shapes() -> Vec<(String, Vec<usize>)> {
    let mut t: Vec<(String, Vec<usize>)> = Vec::new();
    let mut push = |name: String, shape: &[usize]| t.push((name, shape.to_vec()));
    let layers = |push: &mut dyn FnMut(String, &[usize]), prefix: &str, d: usize| {
        for l in 0..LAYERS {
            let p = format!("{prefix}.encoder.layers.{l}");
            for proj in ["q_proj", "k_proj", "v_proj", "out_proj"] {
                push(format!("{p}.self_attn.{proj}.weight"), &[d, d]);
                push(format!("{p}.self_attn.{proj}.bias"), &[d]);
            }
            for ln in ["layer_norm1", "layer_norm2"] {
                push(format!("{p}.{ln}.weight"), &[d]);
                push(format!("{p}.{ln}.bias"), &[d]);
            }
            push(format!("{p}.mlp.fc1.weight"), &[INTER, d]);
            push(format!("{p}.mlp.fc1.bias"), &[INTER]);
            push(format!("{p}.mlp.fc2.weight"), &[d, INTER]);
            push(format!("{p}.mlp.fc2.bias"), &[d]);
        }
    };
    push(
        "text_model.embeddings.token_embedding.weight".into(),
        &[VOCAB, T_HIDDEN],
    );
    push(
        "text_model.embeddings.position_embedding.weight".into(),
        &[MAX_POS, T_HIDDEN],
    );
    layers(&mut push, "text_model", T_HIDDEN);
    push("text_model.final_layer_norm.weight".into(), &[T_HIDDEN]);
    push("text_model.final_layer_norm.bias".into(), &[T_HIDDEN]);
    let positions = (IMAGE / PATCH) * (IMAGE / PATCH) + 1;
    push(
        "vision_model.embeddings.class_embedding".into(),
        &[V_HIDDEN],
    );
    push(
        "vision_model.embeddings.patch_embedding.weight".into(),
        &[V_HIDDEN, 3, PATCH, PATCH],
    );
    push(
        "vision_model.embeddings.position_embedding.weight".into(),
        &[positions, V_HIDDEN],
    );
    push("vision_model.pre_layrnorm.weight".into(), &[V_HIDDEN]);
    push("vision_model.pre_layrnorm.bias".into(), &[V_HIDDEN]);
    layers(&mut push, "vision_model", V_HIDDEN);
    push("vision_model.post_layernorm.weight".into(), &[V_HIDDEN]);
    push("vision_model.post_layernorm.bias".into(), &[V_HIDDEN]);
    push("visual_projection.weight".into(), &[PROJ, V_HIDDEN]);
    push("text_projection.weight".into(), &[PROJ, T_HIDDEN]);
    push("logit_scale".into(), &[]);
    t
}

/// How to spoil the checkpoint.
#[derive(Default)]
struct Spoil<'a> {
    drop: Option<&'a str>,
    reshape: Option<(&'a str, Vec<usize>)>,
}

fn write_checkpoint(dir: &Path, spoil: &Spoil<'_>) {
    let mut rng = Lcg(0x5eed);
    let mut tensors = HashMap::new();
    for (name, mut shape) in tensor_shapes() {
        if spoil.drop == Some(name.as_str()) {
            continue;
        }
        if let Some((n, s)) = &spoil.reshape
            && *n == name
        {
            shape = s.clone();
        }
        let count: usize = shape.iter().product();
        let layer_norm_weight =
            name.ends_with(".weight") && (name.contains("layer_norm") || name.contains("layrnorm"));
        let values: Vec<f32> = (0..count)
            .map(|_| {
                let r = rng.next();
                if layer_norm_weight {
                    1.0 + 0.1 * r
                } else {
                    0.3 * r
                }
            })
            .collect();
        let t = Tensor::from_vec(values, shape, &Device::Cpu).expect("tensor");
        tensors.insert(name, t);
    }
    candle_core::safetensors::save(&tensors, dir.join("model.safetensors")).expect("save");

    let config = serde_json::json!({
        "architectures": ["CLIPModel"],
        "model_type": "clip",
        "projection_dim": PROJ,
        "logit_scale_init_value": 2.6592,
        "text_config": {
            "hidden_size": T_HIDDEN,
            "intermediate_size": INTER,
            "num_hidden_layers": LAYERS,
            "num_attention_heads": 2,
            "max_position_embeddings": MAX_POS,
            "vocab_size": VOCAB,
            "hidden_act": "quick_gelu",
            "layer_norm_eps": 1e-5,
            "bos_token_id": 0,
            "eos_token_id": 2,
            "pad_token_id": 1,
            "model_type": "clip_text_model"
        },
        "text_config_dict": null,
        "vision_config": {
            "hidden_size": V_HIDDEN,
            "intermediate_size": INTER,
            "num_hidden_layers": LAYERS,
            "num_attention_heads": 2,
            "image_size": IMAGE,
            "patch_size": PATCH,
            "hidden_act": "quick_gelu",
            "layer_norm_eps": 1e-5,
            "model_type": "clip_vision_model"
        },
        "vision_config_dict": null
    });
    std::fs::write(dir.join("config.json"), config.to_string()).expect("config");

    let mut vocab = serde_json::Map::new();
    vocab.insert("<unk>".into(), 0.into());
    for (i, w) in WORDS.iter().enumerate() {
        vocab.insert((*w).into(), (i + 1).into());
    }
    vocab.insert("<|startoftext|>".into(), SOT.into());
    vocab.insert("<|endoftext|>".into(), EOT.into());
    let special = |id: u32, content: &str| {
        serde_json::json!({"id": id, "content": content, "single_word": false, "lstrip": false,
                           "rstrip": false, "normalized": false, "special": true})
    };
    let tokenizer = serde_json::json!({
        "version": "1.0",
        "truncation": null,
        "padding": null,
        "added_tokens": [special(SOT, "<|startoftext|>"), special(EOT, "<|endoftext|>")],
        "normalizer": {"type": "Lowercase"},
        "pre_tokenizer": {"type": "Whitespace"},
        "post_processor": {
            "type": "TemplateProcessing",
            "single": [
                {"SpecialToken": {"id": "<|startoftext|>", "type_id": 0}},
                {"Sequence": {"id": "A", "type_id": 0}},
                {"SpecialToken": {"id": "<|endoftext|>", "type_id": 0}}
            ],
            "pair": [
                {"SpecialToken": {"id": "<|startoftext|>", "type_id": 0}},
                {"Sequence": {"id": "A", "type_id": 0}},
                {"SpecialToken": {"id": "<|endoftext|>", "type_id": 0}},
                {"Sequence": {"id": "B", "type_id": 0}},
                {"SpecialToken": {"id": "<|endoftext|>", "type_id": 0}}
            ],
            "special_tokens": {
                "<|startoftext|>": {"id": "<|startoftext|>", "ids": [SOT], "tokens": ["<|startoftext|>"]},
                "<|endoftext|>": {"id": "<|endoftext|>", "ids": [EOT], "tokens": ["<|endoftext|>"]}
            }
        },
        "decoder": null,
        "model": {"type": "WordLevel", "vocab": vocab, "unk_token": "<unk>"}
    });
    std::fs::write(dir.join("tokenizer.json"), tokenizer.to_string()).expect("tokenizer");
}

fn tiny_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    write_checkpoint(dir.path(), &Spoil::default());
    dir
}

fn tiny() -> (tempfile::TempDir, ClipEncoder) {
    let dir = tiny_dir();
    let enc = ClipEncoder::load(dir.path()).expect("tiny checkpoint loads");
    (dir, enc)
}

fn load_err(spoil: &Spoil<'_>) -> String {
    let dir = tempfile::tempdir().expect("tempdir");
    write_checkpoint(dir.path(), spoil);
    match ClipEncoder::load(dir.path()) {
        Ok(_) => panic!("a spoilt checkpoint loaded"),
        Err(e) => e.to_string(),
    }
}

/// The normalised value preprocessing must give a byte `v` of channel `c`.
fn norm(v: u8, c: usize) -> f32 {
    (f32::from(v) / 255.0 - CLIP_MEAN[c]) / CLIP_STD[c]
}

/// The byte a normalised value came from.
fn byte(x: f32, c: usize) -> u8 {
    ((x * CLIP_STD[c] + CLIP_MEAN[c]) * 255.0).round() as u8
}

/// Value of channel `c` at (`x`, `y`) in a preprocessed NCHW image.
fn at(p: &[f32], c: usize, x: usize, y: usize) -> f32 {
    p[c * IMAGE * IMAGE + y * IMAGE + x]
}

fn image_from_fn(w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) -> RgbImage {
    let pixels = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| f(x, y));
    RgbImage {
        width: w,
        height: h,
        pixels: pixels.collect(),
    }
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn assert_unit(v: &[f32]) {
    assert_eq!(v.len(), PROJ);
    assert!(v.iter().all(|x| x.is_finite()));
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    assert!((n - 1.0).abs() < 1e-5, "norm {n}");
}

#[test]
fn loads_with_the_projection_dim() {
    let (_dir, enc) = tiny();
    assert_eq!(ImageEncoder::dim(&enc), PROJ);
    assert_eq!(TextEncoder::dim(&enc), PROJ);
    assert_eq!(enc.image_size(), IMAGE);
    let c = enc.config();
    assert_eq!(c.vision_config.embed_dim, V_HIDDEN);
    assert_eq!(c.vision_config.patch_size, PATCH);
    assert_eq!(c.text_config.vocab_size, VOCAB);
    assert_eq!(c.text_config.max_position_embeddings, MAX_POS);
}

#[test]
fn uniform_image_maps_to_the_normalised_colour() {
    let (_dir, enc) = tiny();
    let rgb = [10u8, 128, 250];
    // 48x40: resized to 38x32 (so the bicubic path runs), then cropped.
    let p = enc
        .preprocess(RgbImage::filled(48, 40, rgb).view())
        .expect("preprocesses");
    assert_eq!(p.len(), 3 * IMAGE * IMAGE);
    for c in 0..3 {
        let want = norm(rgb[c], c);
        let plane = &p[c * IMAGE * IMAGE..(c + 1) * IMAGE * IMAGE];
        assert!(
            plane.iter().all(|&x| x == want),
            "channel {c}: want {want} everywhere"
        );
    }
    // Spelled out for one pixel, so the formula itself is checked.
    assert!((at(&p, 0, 0, 0) - (10.0 / 255.0 - 0.481_454_66) / 0.268_629_54).abs() < 1e-6);
    assert!((at(&p, 2, 31, 31) - (250.0 / 255.0 - 0.408_210_73) / 0.275_777_1).abs() < 1e-6);
}

#[test]
fn wide_and_tall_images_are_centre_cropped() {
    let (_dir, enc) = tiny();
    let red = [255, 0, 0];
    let blue = [0, 0, 255];
    // 64x32 needs no resize; the crop is columns 16..48, so red then blue, 16 columns each.
    let wide = image_from_fn(64, 32, |x, _| if x < 32 { red } else { blue });
    let p = enc.preprocess(wide.view()).expect("preprocesses");
    for y in [0, 7, 31] {
        for x in 0..IMAGE {
            let want = if x < 16 { red } else { blue };
            for (c, &v) in want.iter().enumerate() {
                assert_eq!(at(&p, c, x, y), norm(v, c), "x {x} y {y} c {c}");
            }
        }
    }
    // 32x64: rows 16..48, green above white.
    let (green, white) = ([0, 255, 0], [255, 255, 255]);
    let tall = image_from_fn(32, 64, |_, y| if y < 32 { green } else { white });
    let p = enc.preprocess(tall.view()).expect("preprocesses");
    for y in 0..IMAGE {
        let want = if y < 16 { green } else { white };
        for (c, &v) in want.iter().enumerate() {
            assert_eq!(at(&p, c, 5, y), norm(v, c), "y {y} c {c}");
        }
    }
    // 35x32: the offset is round(1.5) = 2 (torchvision, half to even), so column 0 of the
    // crop is column 2 of the image.
    let ramp = image_from_fn(35, 32, |x, _| [(x * 7) as u8, 100, 0]);
    let p = enc.preprocess(ramp.view()).expect("preprocesses");
    for x in 0..IMAGE {
        assert_eq!(byte(at(&p, 0, x, 3), 0), ((x + 2) * 7) as u8, "column {x}");
    }
}

#[test]
fn bicubic_upscale_matches_the_kernel_by_hand() {
    let (_dir, enc) = tiny();
    // 16x16 -> 32x32 (x2, no crop); rows are identical, so only the horizontal pass matters.
    let cols = [
        100u8, 200, 40, 100, 220, 30, 60, 90, 120, 150, 180, 210, 240, 10, 50, 70,
    ];
    let img = image_from_fn(16, 16, |x, _| [cols[x as usize], 0, 255]);
    let p = enc.preprocess(img.view()).expect("preprocesses");
    // Output column 0: centre 0.25 in input pixels; taps 0 and 1 at distances 0.25 and 1.25
    // (tap -1 is off the edge). Kernel (a = -0.5): k(0.25) = 0.8671875, k(1.25) = -0.0703125,
    // normalised by their sum: (0.8671875*100 - 0.0703125*200) / 0.796875 = 91.18 -> 91.
    // Output column 5: centre 2.75; taps 1..=4 at -1.25, -0.25, 0.75, 1.75 with weights
    // -0.0703125, 0.8671875, 0.2265625, -0.0234375 (sum 1):
    // -14.0625 + 34.6875 + 22.65625 - 5.15625 = 38.125 -> 38.
    for y in [0, 13, 31] {
        assert_eq!(byte(at(&p, 0, 0, y), 0), 91, "row {y}");
        assert_eq!(byte(at(&p, 0, 5, y), 0), 38, "row {y}");
        // Constant channels stay constant through the resize.
        assert_eq!(at(&p, 1, 7, y), norm(0, 1));
        assert_eq!(at(&p, 2, 7, y), norm(255, 2));
    }
}

#[test]
fn bad_images_are_errors() {
    let (_dir, enc) = tiny();
    let short = RgbImageRef {
        width: 4,
        height: 4,
        pixels: &[[0, 0, 0]; 15],
    };
    let e = enc.encode_images(&[short]).expect_err("15 pixels for 4x4");
    assert!(matches!(e, EmbedError::Image(_)), "{e}");
    assert!(e.to_string().contains("16 pixels"), "{e}");
    let empty = RgbImageRef {
        width: 0,
        height: 4,
        pixels: &[],
    };
    assert!(matches!(enc.preprocess(empty), Err(EmbedError::Image(_))));
}

#[test]
fn image_vectors_are_unit_deterministic_and_distinct() {
    let (_dir, enc) = tiny();
    let mut rng = Lcg(7);
    let mut byte = || ((rng.next() * 0.5 + 0.5) * 255.0) as u8;
    let noise = RgbImage {
        width: 50,
        height: 40,
        pixels: (0..50 * 40).map(|_| [byte(), byte(), byte()]).collect(),
    };
    let red = RgbImage::filled(32, 32, [200, 30, 30]);
    let blue = RgbImage::filled(40, 32, [30, 30, 200]);
    let images = [red.view(), blue.view(), noise.view()];
    let a = enc.encode_images(&images).expect("encodes");
    let b = enc.encode_images(&images).expect("encodes");
    assert_eq!(a.len(), 3);
    assert_eq!(a, b, "same input, bit-identical output");
    for v in &a {
        assert_unit(v);
    }
    for i in 0..3 {
        for j in i + 1..3 {
            assert!(
                max_abs_diff(&a[i], &a[j]) > 1e-3,
                "images {i} and {j} gave the same vector"
            );
        }
    }
    // Batching does not change the vectors.
    let enc = enc.with_batch_size(2);
    let c = enc.encode_images(&images).expect("encodes");
    for (x, y) in a.iter().zip(&c) {
        assert!(max_abs_diff(x, y) < 1e-5);
    }
    assert!(enc.encode_images(&[]).expect("nothing").is_empty());
}

#[test]
fn text_vectors_are_unit_deterministic_distinct_and_padding_free() {
    let (_dir, enc) = tiny();
    let texts = [
        "red cup",
        "a small black chair on the table",
        "blue cup",
        "red mug",
    ];
    let a = enc.encode_batch(&texts).expect("encodes");
    assert_eq!(
        a,
        enc.encode_batch(&texts).expect("encodes"),
        "bit-identical"
    );
    for v in &a {
        assert_unit(v);
    }
    for i in 0..texts.len() {
        for j in i + 1..texts.len() {
            assert!(
                max_abs_diff(&a[i], &a[j]) > 1e-3,
                "{:?} = {:?}",
                texts[i],
                texts[j]
            );
        }
    }
    // "red cup" was padded to the long text's length in the batch; pooled at its EOS under a
    // causal mask, the padding must not matter.
    let alone = enc.encode("red cup").expect("encodes");
    assert!(
        max_abs_diff(&alone, &a[0]) < 1e-5,
        "padding changed the vector"
    );
}

#[test]
fn long_texts_are_truncated_to_the_positions() {
    let (_dir, enc) = tiny();
    let words: Vec<&str> = WORDS.iter().cycle().take(40).copied().collect();
    let long = words.join(" ");
    let v = enc.encode(&long).expect("truncated, then encoded");
    assert_unit(&v);
    // 16 positions = start + 14 words + end.
    let first = words[..MAX_POS - 2].join(" ");
    let w = enc.encode(&first).expect("encodes");
    assert!(max_abs_diff(&v, &w) < 1e-6, "truncation kept other tokens");
    let shorter = words[..MAX_POS - 3].join(" ");
    let s = enc.encode(&shorter).expect("encodes");
    assert!(max_abs_diff(&v, &s) > 1e-3);
}

/// Both towers agree with candle's own `ClipModel` on the same checkpoint: the image path
/// with our preprocessing, the text path on an unpadded text, where candle's argmax-of-ids
/// pooling lands on the EOS (the highest id, as in OpenAI's vocabulary).
#[test]
fn matches_candle_clip_model() {
    let (dir, enc) = tiny();
    let bytes = std::fs::read(dir.path().join("model.safetensors")).expect("read");
    let vb = VarBuilder::from_buffered_safetensors(bytes, DType::F32, &Device::Cpu).expect("vb");
    let model = ClipModel::new(vb, enc.config()).expect("candle model");

    let img = image_from_fn(45, 37, |x, y| {
        [(x * 5) as u8, (y * 6) as u8, ((x + y) * 3) as u8]
    });
    let pixels = enc.preprocess(img.view()).expect("preprocesses");
    let pixels = Tensor::from_vec(pixels, (1, 3, IMAGE, IMAGE), &Device::Cpu).expect("tensor");
    let mut want = model
        .get_image_features(&pixels)
        .and_then(|t| t.to_vec2::<f32>())
        .expect("candle image features")
        .remove(0);
    oon_core::normalize(&mut want);
    let got = enc.encode_images(&[img.view()]).expect("encodes").remove(0);
    assert!(
        max_abs_diff(&got, &want) < 1e-5,
        "image tower differs from candle's"
    );

    // "red cup on the table": ids from the tokenizer.json written above.
    let ids: Vec<u32> = vec![SOT, 2, 5, 9, 10, 7, EOT];
    let ids = Tensor::from_vec(ids, (1, 7), &Device::Cpu).expect("tensor");
    let mut want = model
        .get_text_features(&ids)
        .and_then(|t| t.to_vec2::<f32>())
        .expect("candle text features")
        .remove(0);
    oon_core::normalize(&mut want);
    let got = enc.encode("red cup on the table").expect("encodes");
    assert!(
        max_abs_diff(&got, &want) < 1e-5,
        "text tower differs from candle's"
    );
    assert!(cosine(&got, &want) > 0.9999);
}

#[test]
fn missing_files_are_named() {
    for name in ["model.safetensors", "config.json", "tokenizer.json"] {
        let dir = tiny_dir();
        std::fs::remove_file(dir.path().join(name)).expect("remove");
        let e = match ClipEncoder::load(dir.path()) {
            Ok(_) => panic!("loaded without {name}"),
            Err(e) => e,
        };
        match &e {
            EmbedError::ModelFile { path, .. } => assert!(path.ends_with(name), "{e}"),
            other => panic!("not a ModelFile error: {other}"),
        }
        assert!(e.to_string().contains(name), "{e}");
    }
}

#[test]
fn missing_tensors_are_named() {
    for tensor in [
        "text_model.encoder.layers.1.mlp.fc2.weight",
        "vision_model.embeddings.class_embedding",
        "text_projection.weight",
    ] {
        let msg = load_err(&Spoil {
            drop: Some(tensor),
            ..Spoil::default()
        });
        assert!(msg.contains("model.safetensors"), "{msg}");
        assert!(msg.contains(tensor), "{msg}");
    }
}

#[test]
fn wrong_shapes_are_named() {
    let msg = load_err(&Spoil {
        reshape: Some(("visual_projection.weight", vec![PROJ, V_HIDDEN + 1])),
        ..Spoil::default()
    });
    assert!(msg.contains("model.safetensors"), "{msg}");
    assert!(msg.contains("visual_projection.weight"), "{msg}");
    assert!(msg.contains("shape"), "{msg}");
}

#[test]
fn unsupported_configs_are_named() {
    let dir = tiny_dir();
    let path = dir.path().join("config.json");
    let text = std::fs::read_to_string(&path).expect("read");
    std::fs::write(&path, text.replacen("quick_gelu", "gelu", 1)).expect("write");
    let e = ClipEncoder::load(dir.path())
        .err()
        .expect("gelu is not OpenAI CLIP's activation")
        .to_string();
    assert!(e.contains("config.json") && e.contains("hidden_act"), "{e}");
}
