//! Hand-made map objects, scene objects and a fake text encoder for unit tests only.

use glam::Vec3;
use oon_core::{EmbedError, Embedding, TextEncoder};
use oon_crsg::{Layer, ObjectNode};
use oon_geom::Obb;
use oon_mapping::CaptionCount;

/// The fake encoder's axes.
const AXES: [&str; 13] = [
    "mug", "book", "table", "fridge", "stove", "sink", "bed", "black", "red", "kitchen", "bedroom",
    "box", "other",
];

/// A fake text encoder for unit tests only: a bag of words, one axis per known word, summed.
/// "a", "an", "the" count for nothing; "cup" and "drink" land on the mug axis; a fridge, a
/// stove and a sink also on the kitchen axis, a bed on the bedroom axis; any other word on
/// the "other" axis.
pub struct FakeBagOfWordsEncoder;

impl TextEncoder for FakeBagOfWordsEncoder {
    fn dim(&self) -> usize {
        AXES.len()
    }

    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        let axis = |w: &str| AXES.iter().position(|a| *a == w).unwrap_or(AXES.len() - 1);
        Ok(texts
            .iter()
            .map(|t| {
                let mut v = vec![0.0f32; AXES.len()];
                for w in t.to_lowercase().split_whitespace() {
                    match w {
                        "a" | "an" | "the" => {}
                        "cup" | "drink" => v[axis("mug")] += 1.0,
                        "fridge" | "stove" | "sink" => {
                            v[axis(w)] += 1.0;
                            v[axis("kitchen")] += 1.0;
                        }
                        "bed" => {
                            v[axis("bed")] += 1.0;
                            v[axis("bedroom")] += 1.0;
                        }
                        _ => v[axis(w)] += 1.0,
                    }
                }
                v
            })
            .collect())
    }
}

/// An object-layer node: an upright box at `center` of `size` with its surface points, the
/// captions a captioner gives ("black mug" twice, "mug" once), the fake encoder's feature of
/// `caption`; no carrier, no room.
pub fn node(id: u32, caption: &str, center: Vec3, size: Vec3) -> ObjectNode {
    let bbox = Obb::upright(center, size, 0.0);
    let mut captions = vec![CaptionCount {
        text: caption.to_owned(),
        count: 2,
    }];
    if let Some((_, noun)) = caption.rsplit_once(' ') {
        captions.push(CaptionCount {
            text: noun.to_owned(),
            count: 1,
        });
    }
    ObjectNode {
        id,
        layer: Layer::Object,
        captions,
        text_feature: FakeBagOfWordsEncoder
            .encode(caption)
            .expect("the fake encoder does not fail"),
        clip_feature: None,
        bbox,
        points_in_world: bbox.surface_points(0.02, 5000),
        room: None,
        carrier: None,
        support: None,
        detections: 3,
        mean_depth_m: 1.5,
        last_seen_s: 0.0,
        source_id: None,
        colour_rgb: None,
    }
}

/// A carried 10 cm mug of the scene at `x` on the x axis, 0.8 m up, with no carrier.
pub fn scene_mug(id: &str, x: f32) -> oon_sim::SceneObject {
    oon_sim::SceneObject {
        id: id.to_owned(),
        object_type: "Mug".to_owned(),
        asset_id: None,
        bbox: Obb::upright(Vec3::new(x, 0.0, 0.8), Vec3::splat(0.1), 0.0),
        parent: None,
        room: None,
        pickupable: true,
        color_rgb: None,
        materials: Vec::new(),
        openness: None,
    }
}
