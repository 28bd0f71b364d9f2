//! NanoDet on a real Kinect frame (640×480), one core: the whole detection against its
//! pre-processing alone (the stretch to 416×416 and the normalisation), run in the same
//! process. Run: `cargo bench -p oon-detect` (needs `scripts/fetch-assets.sh`); the ratio of
//! the `detect` and `preprocess` rows is the figure to quote.

use std::sync::OnceLock;

use oon_config::{AssetHome, Config};
use oon_core::{ObjectDetector, RgbImageRef};
use oon_detect::NanoDet;
use oon_mapping::{RgbdDataset, RgbdSource};

struct Fixture {
    detector: NanoDet,
    pixels: Vec<[u8; 3]>,
    width: u32,
    height: u32,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let cfg = Config::default();
        let home = AssetHome::resolve(None);
        let model = home
            .require(home.root().join(&cfg.detector.model))
            .unwrap_or_else(|e| panic!("{e}"));
        let detector = NanoDet::new(&cfg.detector, &model).unwrap_or_else(|e| panic!("{e}"));
        let data = RgbdDataset::open(&oon_config::data_dir().join("rgbd-kinect-5frames"))
            .unwrap_or_else(|e| panic!("{e}"));
        let frame = data.frame(0).unwrap_or_else(|e| panic!("{e}"));
        let k = data.intrinsics();
        Fixture {
            detector,
            pixels: frame.rgb.to_vec(),
            width: k.width,
            height: k.height,
        }
    })
}

fn image(f: &Fixture) -> RgbImageRef<'_> {
    RgbImageRef {
        width: f.width,
        height: f.height,
        pixels: &f.pixels,
    }
}

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn detect() -> usize {
    let f = fixture();
    f.detector.detect(image(f)).map(|d| d.len()).unwrap_or(0)
}

#[divan::bench(sample_count = 10)]
fn preprocess() -> usize {
    let f = fixture();
    f.detector
        .input(image(f))
        .map(|t| t.elem_count())
        .unwrap_or(0)
}
