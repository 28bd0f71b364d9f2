//! SBERT throughput: sentences per second, one at a time against batched.
//! Run: `cargo bench -p oon-embed` (needs `scripts/fetch-assets.sh`). Compare the
//! `single` and `batched` rows of the same run: the ratio is the figure to quote.

use std::sync::OnceLock;

use divan::counter::ItemsCount;
use oon_config::{AssetHome, EmbedConfig};
use oon_core::TextEncoder;
use oon_embed::SbertEncoder;

const CAPTIONS: [&str; 32] = [
    "black cup",
    "white ceramic mug",
    "wooden dining table",
    "red apple",
    "a book",
    "laptop",
    "kitchen counter",
    "sofa",
    "remote control",
    "pillow",
    "desk lamp",
    "alarm clock",
    "television",
    "bowl",
    "plate",
    "spoon",
    "cell phone",
    "vase",
    "statue",
    "candle",
    "tissue box",
    "key chain",
    "credit card",
    "pencil",
    "pen",
    "watch",
    "newspaper",
    "teddy bear",
    "tennis racket",
    "soap bar",
    "spray bottle",
    "toilet paper",
];

fn encoder() -> &'static SbertEncoder {
    static ENC: OnceLock<SbertEncoder> = OnceLock::new();
    ENC.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let dir = home.sbert_dir();
        if let Err(e) = home.require(dir.join("model.safetensors")) {
            panic!("{e}");
        }
        SbertEncoder::new(&dir, &EmbedConfig::default()).unwrap_or_else(|e| panic!("{e}"))
    })
}

fn main() {
    divan::main();
}

/// Baseline: one forward pass per caption.
#[divan::bench(sample_count = 10)]
fn single(b: divan::Bencher) {
    let enc = encoder();
    b.counter(ItemsCount::new(CAPTIONS.len())).bench(|| {
        for c in CAPTIONS {
            divan::black_box(enc.encode(c).unwrap_or_default());
        }
    });
}

/// All captions in one padded batch.
#[divan::bench(sample_count = 10)]
fn batched(b: divan::Bencher) {
    let enc = encoder();
    b.counter(ItemsCount::new(CAPTIONS.len()))
        .bench(|| divan::black_box(enc.encode_batch(&CAPTIONS).unwrap_or_default()));
}
