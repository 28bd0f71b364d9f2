//! Hand-built graph nodes for this crate's unit tests.

use glam::Vec3;
use oon_crsg::{Layer, ObjectNode};
use oon_geom::Obb;
use oon_mapping::CaptionCount;

/// A node: a carrier when `carrier` is `None`, else an object on it; an upright box at
/// `center` of `size`, the SBERT `feature`, seen three times from 1.5 m.
pub fn node(
    id: u32,
    center: Vec3,
    size: Vec3,
    feature: Vec<f32>,
    carrier: Option<u32>,
) -> ObjectNode {
    ObjectNode {
        id,
        layer: if carrier.is_some() {
            Layer::Object
        } else {
            Layer::Carrier
        },
        captions: vec![CaptionCount {
            text: format!("object {id}"),
            count: 3,
        }],
        text_feature: feature,
        clip_feature: None,
        bbox: Obb::upright(center, size, 0.0),
        points_in_world: Vec::new(),
        room: None,
        carrier,
        support: None,
        detections: 3,
        mean_depth_m: 1.5,
        last_seen_s: 0.0,
        source_id: None,
    }
}
