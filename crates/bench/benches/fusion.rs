//! Fusion speed: frames per second of the mapping back end at 640×480 with 20 detections per
//! frame, the neural encoders excluded (caption features are computed before timing).
//! Run: `cargo bench -p oon-bench --bench fusion` (needs `scripts/fetch-assets.sh`).
//!
//! The frames are 48 views of a generated 8-room house (perfect perception); frames with
//! fewer than 20 objects in view are topped up with 32×32-pixel patches of wall and floor
//! outside the objects, captioned "wall" / "floor", as a class-agnostic segmenter would also
//! return. `fuse` runs the whole sequence through a fresh `Fusion` (back-projection, voxel
//! downsampling, DBSCAN, association, periodic merging, structure points) and prints frames
//! per second (`item/s`). `backproject_all_pixels`, the baseline measured in the same run,
//! only back-projects every pixel of the same frames into the world: the floor of any fusion.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use oon_config::{AssetHome, Config};
use oon_core::TextEncoder;
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_geom::{PinholeIntrinsics, camera::backproject_depth};
use oon_mapping::{Detection, FeaturedDetection, Fusion, RgbdFrame};
use oon_sim::{HouseGenerator, HousePriors, NavGrid, Perception, Renderer, camera_pose};

const DETECTIONS: usize = 20;
const FRAMES: usize = 48;

struct Fixture {
    frames: Vec<(RgbdFrame, Vec<FeaturedDetection>)>,
}

/// Top up `dets` to [`DETECTIONS`] with square patches of pixels no detection covers.
fn top_up(dets: &mut Vec<Detection>, frame: &oon_sim::Frame) {
    let k = &frame.rgbd.intrinsics;
    let (w, h) = (k.width, k.height);
    let mut covered = vec![false; (w * h) as usize];
    for d in dets.iter() {
        for &p in &d.mask {
            covered[p as usize] = true;
        }
    }
    let side = 32;
    'tiles: for ty in 0..h / side {
        for tx in 0..w / side {
            if dets.len() >= DETECTIONS {
                break 'tiles;
            }
            let (u0, v0) = (tx * side + (ty % 2) * side / 2, ty * side);
            let mask: Vec<u32> = (v0..v0 + side)
                .flat_map(|v| (u0..(u0 + side).min(w)).map(move |u| v * w + u))
                .filter(|&p| !covered[p as usize] && frame.rgbd.depth_m[p as usize] > 0.0)
                .collect();
            if mask.len() == (side * side) as usize {
                let word = if v0 > h / 2 { "floor" } else { "wall" };
                dets.push(Detection {
                    mask,
                    captions: vec![word.to_owned()],
                    confidence: 0.5,
                    source_id: None,
                });
            }
        }
    }
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let priors = HousePriors::from_home(&home).unwrap_or_else(|e| panic!("{e}"));
        let cfg = Config::default();
        let scene = HouseGenerator::new(&cfg.house, &priors)
            .generate(1, Some(8))
            .unwrap_or_else(|e| panic!("{e}"));
        let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
        let renderer = Renderer::new(&scene, &cfg.robot);
        let perception = Perception::new(&oon_config::PerceptionConfig {
            perfect: true,
            ..cfg.perception.clone()
        });
        let k = PinholeIntrinsics::from_hfov(640, 480, cfg.robot.hfov_deg);
        let sbert =
            SbertEncoder::new(&home.sbert_dir(), &cfg.embed).unwrap_or_else(|e| panic!("{e}"));
        let encoder = CachedEncoder::new(sbert);
        // Views: from the centre of each room's free floor, eight headings.
        let mut frames = Vec::new();
        let mut per_room: BTreeMap<&str, usize> = BTreeMap::new();
        'rooms: for room in &scene.rooms {
            let centre = room.floor_polygon.iter().copied().sum::<glam::Vec2>()
                / room.floor_polygon.len() as f32;
            let Some(cell) = nav.nearest_free(centre, 2.0) else {
                continue;
            };
            let at = nav.grid.cell_center(cell);
            for step in 0..8 {
                if frames.len() == FRAMES {
                    break 'rooms;
                }
                let pose = camera_pose(
                    at,
                    step as f32 * std::f32::consts::FRAC_PI_4,
                    cfg.robot.camera_height_m,
                );
                let frame = renderer.render(&k, &pose);
                let mut dets = perception.detect(&scene, &frame, frames.len() as u64);
                dets.sort_by_key(|d| std::cmp::Reverse(d.mask.len()));
                dets.truncate(DETECTIONS);
                top_up(&mut dets, &frame);
                *per_room.entry(room.id.as_str()).or_default() += 1;
                let featured: Vec<FeaturedDetection> = dets
                    .into_iter()
                    .map(|detection| FeaturedDetection {
                        text_feature: encoder
                            .encode(&detection.captions[0])
                            .unwrap_or_else(|e| panic!("{e}")),
                        detection,
                        clip_feature: None,
                    })
                    .collect();
                frames.push((frame.rgbd, featured));
            }
        }
        let n: usize = frames.iter().map(|f| f.1.len()).sum();
        eprintln!(
            "{} frames of 640×480 from {} rooms, {:.1} detections per frame",
            frames.len(),
            per_room.len(),
            n as f32 / frames.len() as f32
        );
        Fixture { frames }
    })
}

fn main() {
    fixture();
    divan::main();
}

/// The whole sequence through a fresh fusion (one core).
#[divan::bench(sample_count = 10)]
fn fuse(b: divan::Bencher) {
    let f = fixture();
    let cfg = Config::default().mapping;
    b.counter(divan::counter::ItemsCount::new(f.frames.len()))
        .bench(|| {
            let mut fusion = Fusion::new(&cfg);
            for (frame, dets) in &f.frames {
                fusion.fuse(frame, dets).unwrap_or_else(|e| panic!("{e}"));
            }
            fusion.finish("bench")
        });
}

/// Baseline: back-project every pixel of the same frames, nothing else.
#[divan::bench(sample_count = 10)]
fn backproject_all_pixels(b: divan::Bencher) {
    let f = fixture();
    let cfg = Config::default().mapping;
    b.counter(divan::counter::ItemsCount::new(f.frames.len()))
        .bench(|| {
            f.frames
                .iter()
                .map(|(frame, _)| {
                    backproject_depth(
                        &frame.depth_m,
                        None,
                        &frame.intrinsics,
                        &frame.world_from_camera,
                        (cfg.depth_min_m, cfg.depth_max_m),
                    )
                    .map_or(0, |(p, _)| p.len())
                })
                .sum::<usize>()
        });
}
