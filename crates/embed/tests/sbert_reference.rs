//! The real all-MiniLM-L6-v2 against reference similarities (sentence-transformers values).
//! Needs the model in the asset home: `scripts/fetch-assets.sh`.

use oon_config::{AssetHome, EmbedConfig};
use oon_core::{TextEncoder, cosine};
use oon_embed::{CachedEncoder, SbertEncoder};

fn encoder() -> SbertEncoder {
    let home = AssetHome::resolve(None);
    let dir = home.sbert_dir();
    if let Err(e) = home.require(dir.join("model.safetensors")) {
        panic!("{e}");
    }
    SbertEncoder::new(&dir, &EmbedConfig::default()).expect("model loads")
}

#[test]
fn reproduces_reference_similarities() {
    let enc = encoder();
    assert_eq!(enc.dim(), 384);
    let cases = [
        ("black cup", "a dark mug", 0.597),
        ("black cup", "white cup", 0.815),
        ("furniture for holding objects", "wooden table", 0.583),
        ("furniture for holding objects", "red apple", 0.085),
    ];
    for (a, b, want) in cases {
        let v = enc.encode_batch(&[a, b]).expect("encodes");
        let got = cosine(&v[0], &v[1]);
        assert!(
            (got - want).abs() < 0.01,
            "cos({a:?}, {b:?}) = {got:.3}, reference {want}"
        );
    }
}

#[test]
fn batching_and_padding_do_not_change_vectors() {
    let enc = encoder();
    let texts = [
        "cup",
        "a very long description of a small ceramic coffee cup standing on the kitchen counter",
    ];
    let batched = enc.encode_batch(&texts).expect("encodes");
    for (t, b) in texts.iter().zip(&batched) {
        let single = enc.encode(t).expect("encodes");
        assert!(cosine(&single, b) > 0.9999, "{t:?} changed when batched");
        let norm: f32 = b.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4);
    }
}

#[test]
fn long_inputs_are_truncated_not_rejected() {
    let enc = encoder();
    let long = "cup ".repeat(2000);
    let v = enc.encode(&long).expect("truncated, then encoded");
    assert_eq!(v.len(), 384);
    assert!(v.iter().all(|x| x.is_finite()));
}

#[test]
fn deterministic_and_cached() {
    let enc = CachedEncoder::new(encoder());
    let a = enc.inner().encode("the black cup").expect("encodes");
    let b = enc.inner().encode("the black cup").expect("encodes");
    assert_eq!(a, b, "same input, bit-identical output");
    let c = enc
        .encode_batch(&["the black cup", "the black cup"])
        .expect("encodes");
    assert_eq!(c[0], a);
    assert_eq!(enc.len(), 1);
}

#[test]
fn missing_model_folder_is_a_clear_error() {
    let err = SbertEncoder::new(
        std::path::Path::new("/nonexistent/model"),
        &EmbedConfig::default(),
    )
    .err()
    .expect("fails");
    assert!(
        err.to_string().contains("/nonexistent/model/config.json"),
        "{err}"
    );
}
