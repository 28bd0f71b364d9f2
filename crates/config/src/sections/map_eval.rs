//! `[map_eval]`: comparing an instance map with the ground truth.

use crate::declare::{Relations, any, non_negative, positive, section, unit};

section! {
    /// Comparing an instance map with the ground truth.
    ///
    /// How `map eval` compares an instance map with the scene it was made of; see
    /// [mapping.md](mapping.md#evaluation).
    pub struct MapEvalConfig in "map_eval" {
        /// Only objects whose box is larger than this along some axis count, metres.
        min_size_m: f32 = 0.1, non_negative();
        /// A map object matches a scene object when its box centre is within this distance of the
        /// object's, metres …
        match_radius_m: f32 = 0.25, positive();
        /// … and at least this share of its points lies in the object's box grown by
        /// `box_margin_m`.
        min_inside_share: f32 = 0.5, unit();
        /// Margin around a scene object's box for the inside test, metres.
        box_margin_m: f32 = 0.05, non_negative();
        /// With a recording, an object counts only when it shows at least this many pixels …
        visible_min_pixels: usize = 200, any();
        /// … in at least this many frames (the default is the mapping's `min_detections`).
        visible_min_frames: usize = 3, any();
    }
}

impl Relations for MapEvalConfig {}
