//! NanoDet through candle on the real Kinect frames (`../shared/data/rgbd-kinect-5frames`),
//! against what the same model gave when run outside the project (the detector issue): frame
//! 1 shows a chair at [503, 169, 608, 254] (0.59) and the dining table at [260, 210, 625, 470]
//! (0.48), plus four more chairs (three of them above our 0.35 threshold); frames 4–5 the armchair (as a chair) and the couch (0.57).

use oon_config::{AssetHome, Config};
use oon_core::{BoxDetection, ObjectDetector, RgbImageRef};
use oon_detect::NanoDet;
use oon_mapping::{RgbdDataset, RgbdSource};

fn detector() -> NanoDet {
    let cfg = Config::default();
    let home = AssetHome::resolve(None);
    let model = home
        .require(home.root().join(&cfg.detector.model))
        .unwrap_or_else(|e| panic!("{e}"));
    NanoDet::new(&cfg.detector, &model).expect("NanoDet loads")
}

fn frames() -> (RgbdDataset, Vec<Vec<BoxDetection>>) {
    let data =
        RgbdDataset::open(&oon_config::data_dir().join("rgbd-kinect-5frames")).expect("opens");
    let det = detector();
    let k = data.intrinsics();
    let found = (0..data.len())
        .map(|i| {
            let frame = data.frame(i).expect("a frame");
            let image = RgbImageRef {
                width: k.width,
                height: k.height,
                pixels: &frame.rgb,
            };
            det.detect(image).expect("detects")
        })
        .collect();
    (data, found)
}

/// The best box of `class` within `px` pixels (each side) of `want`, if any.
fn near<'a>(
    found: &'a [BoxDetection],
    class: &str,
    want: [f32; 4],
    px: f32,
) -> Option<&'a BoxDetection> {
    found
        .iter()
        .find(|d| d.class == class && d.box_px.iter().zip(want).all(|(a, b)| (a - b).abs() <= px))
}

#[test]
fn nanodet_finds_the_dining_room_as_it_does_outside_the_project() {
    let (_, found) = frames();
    for (i, f) in found.iter().enumerate() {
        for d in f {
            eprintln!(
                "frame {}: {} {:.3} {:?}",
                i + 1,
                d.class,
                d.score,
                d.box_px.map(|v| v.round())
            );
        }
    }
    let first = &found[0];
    let chair = near(first, "chair", [503., 169., 608., 254.], 4.0).expect("frame 1's chair");
    assert!(
        (chair.score - 0.59).abs() <= 0.02,
        "chair score {}",
        chair.score
    );
    let table =
        near(first, "dining table", [260., 210., 625., 470.], 4.0).expect("frame 1's table");
    assert!(
        (table.score - 0.48).abs() <= 0.02,
        "table score {}",
        table.score
    );
    let chairs = first.iter().filter(|d| d.class == "chair").count();
    assert!(
        chairs >= 4,
        "frame 1 shows four chairs or more, found {chairs}"
    );
    let couch = found[3..]
        .iter()
        .flatten()
        .find(|d| d.class == "couch")
        .expect("the couch in frame 4 or 5");
    assert!(
        (couch.score - 0.57).abs() <= 0.02,
        "couch score {}",
        couch.score
    );
    // Deterministic: the same frames give the same boxes, bit for bit.
    let (_, again) = frames();
    assert_eq!(found, again);
}
