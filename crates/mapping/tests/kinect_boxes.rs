//! A real detector's boxes on the first real Kinect frame of
//! `../shared/data/rgbd-kinect-5frames` (NanoDet found a `dining table` and, behind it, a
//! `chair`) made into masks by [`BoxSegmenter`]: the table's mask is the table without the
//! chairs before it, its top 0.77 m above the carpet beside it; the chair's is the chair's
//! back above the table. (`kinect_fusion.rs` finds 0.70 m between the offsets of the floor
//! and table-top planes it fits to all five frames; the planes are 3.5° apart, so that is not
//! the height above the floor at the table. Along that floor normal, in this frame, the
//! carpet beside the table is level within 2 cm, and the table top's heights have their
//! median at 0.77 m: a dining table's height.)

use glam::Vec3;
use oon_config::Config;
use oon_core::BoxDetection;
use oon_geom::DepthToWorld;
use oon_mapping::{BoxSegmenter, Layout, RgbdDataset, RgbdFrame, RgbdSource};

/// The floor's normal in the sample's world frame, as `kinect_fusion.rs` fits it: about −y,
/// 15° off it (the poses' world is not level).
const UP: [f32; 3] = [-0.057, -0.966, -0.251];

/// The `q`-quantile of `values` (sorted in place).
fn quantile(values: &mut [f32], q: f32) -> f32 {
    values.sort_by(f32::total_cmp);
    values[((values.len() - 1) as f32 * q).round() as usize]
}

/// The world points of `pixels` with a depth reading.
fn points(frame: &RgbdFrame, pixels: impl IntoIterator<Item = u32>) -> Vec<Vec3> {
    let k = &frame.intrinsics;
    let to_world = DepthToWorld::new(k, &frame.world_from_camera);
    pixels
        .into_iter()
        .filter_map(|p| {
            let z = frame.depth_m[p as usize];
            (z.is_finite() && z > 0.0).then(|| to_world.point_in_world(p % k.width, p / k.width, z))
        })
        .collect()
}

fn boxed(class: &str, score: f32, box_px: [f32; 4]) -> BoxDetection {
    BoxDetection {
        class: class.to_owned(),
        score,
        box_px,
    }
}

fn area([x1, y1, x2, y2]: [f32; 4]) -> f32 {
    (x2 - x1) * (y2 - y1)
}

#[test]
fn the_table_and_the_chair_behind_it_get_their_own_masks() {
    let data =
        RgbdDataset::open(&oon_config::data_dir().join("rgbd-kinect-5frames")).expect("opens");
    assert_eq!(data.layout(), Layout::Folder);
    let frame = data.frame(0).expect("loads");
    let k = frame.intrinsics;
    assert_eq!((k.width, k.height), (640, 480));
    let mut cfg = Config::default();
    cfg.mapping.world_up = UP;
    let up = Vec3::from_array(UP).normalize();
    let table_box = [260.0, 210.0, 625.0, 470.0];
    let chair_box = [503.0, 169.0, 608.0, 254.0];
    let boxes = [
        boxed("dining table", 0.71, table_box),
        boxed("chair", 0.55, chair_box),
    ];
    let d = BoxSegmenter::new(&cfg).segment(&frame, &boxes);
    assert_eq!(d.len(), 2, "{d:?}");
    if let Some(out) = std::env::var_os("OON_DEBUG_MASKS") {
        let mut img = image::RgbImage::from_fn(640, 480, |u, v| {
            image::Rgb(frame.rgb[(v * 640 + u) as usize].map(|c| c / 2))
        });
        for (det, colour) in d.iter().zip([[255, 200, 0], [0, 200, 255]]) {
            for &p in &det.mask {
                img.put_pixel(p % 640, p / 640, image::Rgb(colour));
            }
        }
        img.save(out).expect("saves");
    }
    let (table, chair) = (&d[0], &d[1]);
    assert_eq!(table.captions[1], "dining table");
    assert_eq!(chair.captions[1], "chair");
    assert_eq!((table.confidence, chair.confidence), (0.71, 0.55));

    // The floor, measured apart from the segmenter: carpet at the bottom left of the frame.
    let carpet = (420..475).flat_map(|v| (70..220).map(move |u| v * k.width + u));
    let mut floor: Vec<f32> = points(&frame, carpet).iter().map(|p| p.dot(up)).collect();
    let floor = quantile(&mut floor, 0.5);
    let mut heights: Vec<f32> = points(&frame, table.mask.iter().copied())
        .iter()
        .map(|p| p.dot(up) - floor)
        .collect();
    let top = quantile(&mut heights, 0.9);
    let table_share = table.mask.len() as f32 / area(table_box);
    println!(
        "table: {} pixels, {:.2} of its box, top (90th percentile) {top:.3} m above the floor, \
         lowest {:.3} m",
        table.mask.len(),
        table_share,
        heights[0]
    );
    assert!(
        (top - 0.77).abs() < 0.04,
        "table top {top} m above the floor"
    );
    assert!(heights[0] > 0.0, "no floor in the table's mask");
    assert!(table_share > 0.25, "{table_share} of the box");

    // The chair: none of the table's pixels, little of the table top's height, and the size
    // of a chair's back.
    let chair_points = points(&frame, chair.mask.iter().copied());
    let shared = chair
        .mask
        .iter()
        .filter(|p| table.mask.binary_search(p).is_ok())
        .count();
    let at_top = chair_points
        .iter()
        .filter(|p| (p.dot(up) - floor - top).abs() < 0.03)
        .count() as f32
        / chair_points.len() as f32;
    let mut chair_heights: Vec<f32> = chair_points.iter().map(|p| p.dot(up) - floor).collect();
    let (low, high) = (
        quantile(&mut chair_heights, 0.02),
        quantile(&mut chair_heights, 0.98),
    );
    let across = chair_points
        .iter()
        .flat_map(|a| chair_points.iter().step_by(7).map(move |b| *a - *b))
        .map(|d| (d - up * d.dot(up)).length())
        .fold(0f32, f32::max);
    let chair_share = chair.mask.len() as f32 / area(chair_box);
    println!(
        "chair: {} pixels, {:.2} of its box, {shared} shared with the table, {:.2} at the table \
         top's height, heights {low:.2}–{high:.2} m, {across:.2} m across",
        chair.mask.len(),
        chair_share,
        at_top
    );
    assert_eq!(shared, 0);
    assert!(
        at_top < 0.25,
        "{at_top} of the chair at the table top's height"
    );
    assert!(chair_share > 0.25, "{chair_share} of the box");
    assert!(
        low > top - 0.1 && high < 1.3 && high > top + 0.15,
        "a chair back above the table: {low}–{high} m"
    );
    assert!(across < 0.8, "{across} m across");
}
