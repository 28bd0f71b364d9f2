//! The carrier layer (paper Eq. 2–4): which objects are furniture that holds things.
//!
//! Three filters in turn: SBERT similarity of the object's caption feature to
//! T̃ = "furniture for holding objects" above σ (Eq. 2–3); the commonsense backend, shown
//! the object's most frequent captions, agrees it is a carrier; and `f` (Eq. 4): the box is
//! large enough and stands on the floor — or, when the camera missed its legs (a coffee
//! table seen as its top, floating 0.2 m up), holds something that rests on it
//! ([`CarrierDetector::big_enough`], decided by the graph builder with Eq. 5).

use oon_config::CrsgConfig;
use oon_core::{Commonsense, TextEncoder, cosine};
use serde::Serialize;

use crate::{CrsgError, ObjectNode};

/// Why an object is or is not a carrier: each filter's verdict, in order (later filters are
/// `None` when an earlier one already rejected it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierDecision {
    /// The object's id.
    pub id: u32,
    /// sim(T_F, T̃) of Eq. 2.
    pub similarity: f32,
    /// Eq. 3: similarity above σ.
    pub passes_similarity: bool,
    /// The commonsense filter's answer on the top captions.
    pub commonsense: Option<bool>,
    /// `f` of Eq. 4: size and floor contact.
    pub size_and_floor: Option<bool>,
    /// For one big enough that failed only the floor contact: whether an object of the
    /// layer rests on it (Eq. 5), which stands in for the legs the camera missed.
    pub holds_objects: Option<bool>,
    /// For one that failed `f`: whether it is a furniture top seen without its legs (a thin
    /// box floating with its top at furniture height; `crsg.carrier_top_without_legs`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub top_without_legs: Option<bool>,
    /// All three passed (the third by `holds_objects` when not by the floor).
    pub is_carrier: bool,
}

/// Decides the carrier layer.
pub struct CarrierDetector {
    cfg: CrsgConfig,
}

impl CarrierDetector {
    /// A detector with the carrier-layer parameters of `cfg`.
    pub fn new(cfg: &CrsgConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// `f` of Eq. 4: footprint and height above their minimums, bottom on the floor.
    pub fn size_and_floor(&self, object: &ObjectNode, floor_z: f32) -> bool {
        let (bottom, _) = object.bbox.z_interval();
        self.big_enough(object) && bottom - floor_z <= self.cfg.carrier_max_floor_gap_m
    }

    /// A furniture top seen without its legs: Eq. 4's footprint, a box thinner than Eq. 4's
    /// height that does not reach the floor, its top at least that height above the floor.
    pub fn top_without_legs(&self, object: &ObjectNode, floor_z: f32) -> bool {
        let (bottom, top) = object.bbox.z_interval();
        object.bbox.footprint_area() >= self.cfg.carrier_min_footprint_m2
            && top - bottom < self.cfg.carrier_min_height_m
            && bottom - floor_z > self.cfg.carrier_max_floor_gap_m
            && top - floor_z >= self.cfg.carrier_min_height_m
    }

    /// Eq. 4's footprint and height alone.
    pub fn big_enough(&self, object: &ObjectNode) -> bool {
        let (bottom, top) = object.bbox.z_interval();
        object.bbox.footprint_area() >= self.cfg.carrier_min_footprint_m2
            && top - bottom >= self.cfg.carrier_min_height_m
    }

    /// One decision per object, in input order.
    pub fn detect(
        &self,
        objects: &[&ObjectNode],
        floor_z: f32,
        encoder: &dyn TextEncoder,
        commonsense: &dyn Commonsense,
    ) -> Result<Vec<CarrierDecision>, CrsgError> {
        let query = encoder.encode(&self.cfg.carrier_query)?;
        let mut out = Vec::with_capacity(objects.len());
        for o in objects {
            let similarity = cosine(&o.text_feature, &query);
            let passes_similarity = similarity > self.cfg.carrier_sim_threshold;
            let commonsense = if passes_similarity {
                Some(commonsense.is_carrier(&o.top_captions(self.cfg.carrier_top_captions))?)
            } else {
                None
            };
            let size_and_floor = match commonsense {
                Some(true) => Some(self.size_and_floor(o, floor_z)),
                _ => None,
            };
            let top_without_legs = (size_and_floor == Some(false)
                && self.cfg.carrier_top_without_legs)
                .then(|| self.top_without_legs(o, floor_z));
            out.push(CarrierDecision {
                id: o.id,
                similarity,
                passes_similarity,
                commonsense,
                size_and_floor,
                holds_objects: None,
                top_without_legs,
                is_carrier: size_and_floor == Some(true) || top_without_legs == Some(true),
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn node(center: Vec3, size: Vec3) -> ObjectNode {
        crate::graph::test_node(0, center, size)
    }

    #[test]
    fn size_and_floor_filter() {
        let d = CarrierDetector::new(&CrsgConfig::default());
        assert!(d.size_and_floor(
            &node(Vec3::new(0.0, 0.0, 0.4), Vec3::new(1.0, 0.6, 0.8)),
            0.0
        ));
        // A bowl: too small.
        assert!(!d.size_and_floor(
            &node(Vec3::new(0.0, 0.0, 0.8), Vec3::new(0.2, 0.2, 0.1)),
            0.0
        ));
        // A shelf on the wall: does not touch the floor.
        assert!(!d.size_and_floor(
            &node(Vec3::new(0.0, 0.0, 1.5), Vec3::new(1.0, 0.3, 0.4)),
            0.0
        ));
        // A dining table's top alone (its legs hidden): fails f, but is a top without legs;
        // the wall shelf above is not (its box is as tall as a carrier), nor a rug (on the
        // floor) or a tray on a table (too small).
        let top = node(Vec3::new(0.0, 0.0, 0.68), Vec3::new(2.0, 1.0, 0.15));
        assert!(!d.size_and_floor(&top, 0.0) && d.top_without_legs(&top, 0.0));
        assert!(!d.top_without_legs(
            &node(Vec3::new(0.0, 0.0, 1.5), Vec3::new(1.0, 0.3, 0.4)),
            0.0
        ));
        assert!(!d.top_without_legs(
            &node(Vec3::new(0.0, 0.0, 0.01), Vec3::new(2.0, 1.5, 0.02)),
            0.0
        ));
        assert!(!d.top_without_legs(
            &node(Vec3::new(0.0, 0.0, 0.75), Vec3::new(0.2, 0.3, 0.03)),
            0.0
        ));
        // The same table in a map whose floor is at z = 0.3.
        assert!(d.size_and_floor(
            &node(Vec3::new(0.0, 0.0, 0.7), Vec3::new(1.0, 0.6, 0.8)),
            0.3
        ));
    }
}
