//! `[gt_map]`: ground-truth instance maps made from scenes: how one is sampled from a scene's boxes.

use crate::declare::{Relations, at_least, positive, section};

section! {
    /// Ground-truth instance maps made from scenes: how one is sampled from a scene's boxes.
    pub struct GtMapConfig in "gt_map" {
        /// Spacing of the points sampled on each object's box surface, metres (the default is the
        /// instance map's voxel size).
        surface_spacing_m: f32 = 0.025, positive();
        /// At most this many points per object; the spacing grows to fit (the default is
        /// ConceptGraphs' cap).
        max_points_per_object: usize = 5000, at_least(8.0);
        /// Spacing of wall and floor structure points, metres.
        structure_spacing_m: f32 = 0.05, positive();
        /// The mean depth d̃ recorded for every object (it was not seen by a camera), metres.
        nominal_depth_m: f32 = 2.0, positive();
    }
}

impl Relations for GtMapConfig {}
