//! Build and query time of the CRSG on synthetic maps of 200 and 2,000 objects, with the real
//! SBERT and the ProcTHOR prior. Run: `cargo bench -p oon-crsg` (needs
//! `scripts/fetch-assets.sh`). The 200-object rows are the baseline: the 2,000/200 ratio shows
//! how the build scales.

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use glam::{Vec2, Vec3};
use oon_config::{AssetHome, Config};
use oon_core::TextEncoder;
use oon_crsg::{Crsg, CrsgBuilder, QueryEngine};
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_geom::Obb;
use oon_llm::ProcthorPrior;
use oon_mapping::{CaptionCount, InstanceMap, MapObject, caption_feature};

const CARRIERS: [&str; 4] = [
    "wooden dining table",
    "counter top",
    "wooden dresser",
    "tv stand",
];
const ITEMS: [&str; 12] = [
    "black cup",
    "white mug",
    "red apple",
    "book",
    "laptop",
    "remote control",
    "bowl",
    "cell phone",
    "vase",
    "candle",
    "plate",
    "alarm clock",
];

struct Fixture {
    encoder: Arc<dyn TextEncoder>,
    prior: ProcthorPrior,
    cfg: Config,
    maps: HashMap<usize, InstanceMap>,
    graphs: HashMap<usize, Crsg>,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let need = |p| home.require(p).unwrap_or_else(|e| panic!("{e}"));
        need(home.sbert_dir().join("model.safetensors"));
        let cfg = Config::default();
        let encoder: Arc<dyn TextEncoder> = Arc::new(CachedEncoder::new(
            SbertEncoder::new(&home.sbert_dir(), &cfg.embed).unwrap_or_else(|e| panic!("{e}")),
        ));
        let prior = ProcthorPrior::load(
            &need(home.procthor_db("receptacles.json")),
            &need(home.procthor_db("placement-annotations.json")),
            encoder.clone(),
            &cfg.commonsense,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut maps = HashMap::new();
        let mut graphs = HashMap::new();
        for n in [200, 2000] {
            let map = synthetic_map(n, encoder.as_ref());
            let (g, _) = CrsgBuilder::new(&cfg.crsg)
                .build(&map, encoder.as_ref(), &prior)
                .unwrap_or_else(|e| panic!("{e}"));
            println!(
                "synthetic map of {} objects: {} rooms, {} carriers, {} carried",
                map.objects.len(),
                g.rooms.len(),
                g.carriers().count(),
                g.edge_count()
            );
            maps.insert(n, map);
            graphs.insert(n, g);
        }
        Fixture {
            encoder,
            prior,
            cfg,
            maps,
            graphs,
        }
    })
}

/// A square grid of 4 m rooms with a door in every inner wall; each room holds 4 carriers
/// with 19 items on them (80 objects a room, the last room cut to make `n`).
fn synthetic_map(n: usize, encoder: &dyn TextEncoder) -> InstanceMap {
    let rooms = n.div_ceil(80);
    let side = (rooms as f32).sqrt().ceil() as usize;
    let size = 4.0f32;
    let mut map = InstanceMap::new(format!("synthetic {n}"));
    let mut features: HashMap<String, Vec<f32>> = HashMap::new();
    let mut feature = |caption: &str| -> Vec<f32> {
        features
            .entry(caption.to_owned())
            .or_insert_with(|| {
                caption_feature(
                    encoder,
                    &[CaptionCount {
                        text: caption.to_owned(),
                        count: 1,
                    }],
                )
                .unwrap_or_else(|e| panic!("{e}"))
            })
            .clone()
    };
    let push = |map: &mut InstanceMap, bbox: Obb, caption: &str, f: Vec<f32>| {
        map.objects.push(MapObject {
            id: map.objects.len() as u32,
            points_in_world: bbox.surface_points(0.025, 5000),
            bbox,
            captions: vec![CaptionCount {
                text: caption.to_owned(),
                count: 3,
            }],
            text_feature: f,
            clip_feature: None,
            detections: 3,
            mean_depth_m: 2.0,
            last_seen_s: 0.0,
            source_id: None,
            colour_rgb: None,
        });
    };
    // Walls on the grid lines, with a 1 m door in the middle of every inner wall.
    let extent = side as f32 * size;
    for k in 0..=side {
        let at = k as f32 * size;
        for (a, b) in [
            (Vec2::new(0.0, at), Vec2::new(extent, at)),
            (Vec2::new(at, 0.0), Vec2::new(at, extent)),
        ] {
            let len = a.distance(b);
            let steps = (len / 0.05) as usize;
            for i in 0..=steps {
                let p = a + (b - a) * (i as f32 / steps as f32);
                let along = (p - a).length() % size;
                let inner = k > 0 && k < side;
                if inner && (along - size / 2.0).abs() < 0.5 {
                    continue;
                }
                for z in 0..=25 {
                    map.structure
                        .wall_points_in_world
                        .push(p.extend(z as f32 * 0.1));
                }
            }
            if k > 0 && k < side {
                for cell in 0..side {
                    let mid = a + (b - a).normalize() * (cell as f32 * size + size / 2.0);
                    let along = (b - a).normalize();
                    let door = Obb::upright(
                        mid.extend(1.0),
                        Vec3::new(1.0, 0.04, 2.0),
                        along.y.atan2(along.x),
                    );
                    push(&mut map, door, "door", feature("door"));
                }
            }
        }
    }
    let mut made = 0;
    'rooms: for r in 0..rooms {
        let origin = Vec2::new((r % side) as f32 * size, (r / side) as f32 * size);
        for c in 0..4 {
            let centre = origin + Vec2::new(1.0 + 2.0 * (c % 2) as f32, 1.0 + 2.0 * (c / 2) as f32);
            let caption = CARRIERS[(r + c) % CARRIERS.len()];
            let table = Obb::upright(centre.extend(0.375), Vec3::new(1.2, 0.8, 0.75), 0.0);
            push(&mut map, table, caption, feature(caption));
            made += 1;
            for i in 0..19 {
                if made >= n {
                    break 'rooms;
                }
                let offset = Vec2::new(-0.5 + 0.25 * (i % 5) as f32, -0.3 + 0.2 * (i / 5) as f32);
                let item = ITEMS[(r * 7 + c * 3 + i) % ITEMS.len()];
                let bbox = Obb::upright(
                    (centre + offset).extend(0.8),
                    Vec3::new(0.08, 0.08, 0.1),
                    0.0,
                );
                push(&mut map, bbox, item, feature(item));
                made += 1;
            }
        }
    }
    map
}

fn main() {
    fixture();
    divan::main();
}

/// Building the graph (doors, rooms, carriers, carried objects, room types).
#[divan::bench(args = [200, 2000], sample_count = 5)]
fn build(b: divan::Bencher, n: usize) {
    let f = fixture();
    let map = &f.maps[&n];
    b.bench(|| {
        CrsgBuilder::new(&f.cfg.crsg)
            .build(map, f.encoder.as_ref(), &f.prior)
            .unwrap_or_else(|e| panic!("{e}"))
    });
}

/// A relational text query, encoding included.
#[divan::bench(args = [200, 2000], sample_count = 20)]
fn query(b: divan::Bencher, n: usize) {
    let f = fixture();
    let engine = QueryEngine::new(&f.graphs[&n], f.encoder.as_ref(), &f.cfg.query);
    b.bench(|| {
        engine
            .text("the black cup on the wooden dining table")
            .unwrap_or_else(|e| panic!("{e}"))
    });
}
