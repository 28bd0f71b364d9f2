//! `[box_mask]`: a detector's boxes made into per-detection masks with the frame's depth.

use crate::declare::{Relations, above, at_least, non_negative, section, unit};

section! {
    /// A detector's boxes made into per-detection masks with the frame's depth.
    ///
    /// Inside each box, the pixels near the floor are dropped, the rest are cut into surfaces
    /// continuous in depth, and the nearest surface that fills the box is the object; the
    /// world's up and the floor level come from `[mapping]` (`world_up`, `floor_tolerance_m`).
    /// See [mapping.md](mapping.md#boxes-to-masks).
    pub struct BoxMaskConfig in "box_mask" {
        /// Two 4-neighbour pixels are on one surface when their depths differ by at most this
        /// share of the nearer depth: a table top seen at a slant steps by about 1 % a pixel, the
        /// pixels Kinect blends across an edge (a chair before a table) by 2.5 % or more.
        depth_step: f32 = 0.02, above(0.0, 1.0);
        /// A surface is a candidate for the box's object when the rectangle around its pixels
        /// covers at least this share of the box; the nearest candidate (median depth) is the
        /// object. An occluder fills less of the box, the wall behind is farther.
        min_span: f32 = 0.5, unit();
        /// Box pixels whose world point is at most this high above the frame's floor level (or
        /// below it) are floor and dropped, metres.
        floor_margin_m: f32 = 0.05, non_negative();
        /// A box whose mask keeps fewer pixels gives no detection.
        min_pixels: usize = 50, at_least(1.0);
    }
}

impl Relations for BoxMaskConfig {}
