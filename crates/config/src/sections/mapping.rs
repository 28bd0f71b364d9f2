//! `[mapping]`: rGB-D mapping: fusing detections into an instance map.

use crate::declare::{
    FieldError, Relations, above, any, at_least, closed, non_negative, positive, section, unit,
};

section! {
    /// RGB-D mapping: fusing detections into an instance map.
    ///
    /// Back-projection, per-detection denoising, association with the map's objects and
    /// merging; the defaults are ConceptGraphs', the system the paper extends. See
    /// [mapping.md](mapping.md#fusion).
    pub struct MappingConfig in "mapping" {
        /// Use every n-th frame.
        frame_stride: usize = 1, at_least(1.0);
        /// Depth readings nearer than this are ignored, metres.
        depth_min_m: f32 = 0.1, non_negative();
        /// Depth readings farther than this are ignored, metres.
        depth_max_m: f32 = 5.0, positive();
        /// Voxel side for downsampling every point cloud, metres.
        voxel_m: f32 = 0.025, positive(), source "ConceptGraphs";
        /// DBSCAN neighbourhood radius for denoising a detection or an object, metres.
        dbscan_eps_m: f32 = 0.1, positive(), source "ConceptGraphs";
        /// DBSCAN density (neighbours including the point).
        dbscan_min_points: usize = 10, any(), source "ConceptGraphs";
        /// A detection with fewer points after denoising does not start an object alone.
        min_points: usize = 16, any(), source "ConceptGraphs";
        /// Evidence over frames: a detection too small to start an object alone is pooled with the
        /// small detections like it (overlapping, alike) of other frames — over the scan, and over
        /// each visit of a navigation — and they become an object once their points, summed, reach
        /// `min_points` (a pen seen in five frames); false drops them.
        pool_small: bool = true, any(), source "not in the paper";
        /// Detections whose mask covers more of the image are dropped.
        max_mask_fraction: f32 = 0.5, above(0.0, 1.0), source "ConceptGraphs";
        /// A detection joins the object with the highest `spatial + appearance` similarity when it
        /// exceeds this; otherwise it starts a new object. Spatial = share of its points within one
        /// voxel of the object's; appearance = CLIP cosine when both have CLIP features, else the
        /// SBERT cosine of the captions.
        association_threshold: f32 = 1.2, any(), source "ConceptGraphs";
        /// An object keeps at most this many points (re-downsampled beyond).
        max_points_per_object: usize = 5000, at_least(8.0), source "ConceptGraphs";
        /// Every this many processed frames, objects are denoised and near-duplicates merged.
        merge_every_frames: usize = 20, at_least(1.0), source "ConceptGraphs";
        /// Two objects merge when the share of the smaller one's points within one voxel of the
        /// other's exceeds this …
        merge_overlap: f32 = 0.7, unit(), source "ConceptGraphs";
        /// … and their CLIP cosine (when both have one) exceeds this …
        merge_visual_similarity: f32 = 0.7, closed(-1.0, 1.0), source "ConceptGraphs";
        /// … and their caption (SBERT) cosine exceeds this.
        merge_text_similarity: f32 = 0.7, closed(-1.0, 1.0), source "ConceptGraphs";
        /// Objects made of fewer detections are dropped at the end.
        min_detections: usize = 3, any(), source "ConceptGraphs";
        /// An object keeps its colour, the median over its views of each view's: the median of
        /// its pixels divided by the frame's white, this quantile per channel of the frame's
        /// other pixels (as the colour check reads a seen object, `nav.colour_white_quantile`).
        colour_white_quantile: f32 = 0.8, unit(), source "not in the paper";
        /// A view's colour counts only when no channel of it is brighter than this (relative
        /// to the frame's white): a surface brighter than the frame's white was lit by another
        /// light than the one that white shows (a frame across two rooms), so its balance is
        /// no reading of its colour (the colour check's brightest shading,
        /// `nav.colour_shading_max`).
        colour_brightest: f32 = 1.6, positive(), source "not in the paper";
        /// Structure (floor and wall) points are taken from every n-th pixel, in both directions,
        /// outside the detections.
        structure_pixel_stride: u32 = 4, at_least(1.0);
        /// Voxel side of the structure points, metres.
        structure_voxel_m: f32 = 0.05, positive();
        /// A structure pixel's normal comes from its neighbours a stride away; when their depth
        /// differs by more than this share, they are on another surface and it gets none (a floor
        /// seen at a grazing angle changes as fast as the default).
        structure_max_depth_jump: f32 = 0.15, non_negative();
        /// The world frame's up direction (the default is the simulator's and imported houses'
        /// frame); it is normalised.
        world_up: [f32; 3] = [0.0, 0.0, 1.0], any();
        /// A structure point whose surface normal is this close to up (cosine) is horizontal.
        horizontal_min_cos: f32 = 0.9, closed(-1.0, 1.0);
        /// … and one whose normal is at most this close to up (|cosine|) is vertical: a wall.
        vertical_max_cos: f32 = 0.25, closed(-1.0, 1.0);
        /// Horizontal points this close to the floor level (the lowest well-populated level) are
        /// floor, metres.
        floor_tolerance_m: f32 = 0.05, positive();
        /// Furniture seen from one side only is extended back to a wall behind it: only objects at
        /// least this tall, metres …
        extrude_min_height_m: f32 = 0.3, non_negative();
        /// … at most this deep along the direction they were seen from, metres …
        extrude_max_thickness_m: f32 = 0.3, non_negative();
        /// … by at most this much, metres …
        extrude_max_m: f32 = 1.0, non_negative();
        /// … when at least this many wall points lie behind them.
        extrude_wall_min_points: usize = 5, at_least(1.0);
        /// A detection's image crop for CLIP is its mask's box grown by this share of its size on
        /// each side.
        crop_padding: f32 = 0.1, closed(0.0, 2.0);
    }
}

impl Relations for MappingConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.depth_min_m >= self.depth_max_m {
            return Err(FieldError::new(
                "mapping.depth_min_m",
                "must be below mapping.depth_max_m",
            ));
        }
        let up = self.world_up;
        if !(up.iter().all(|x| x.is_finite()) && up.iter().map(|x| x * x).sum::<f32>() > 0.25) {
            return Err(FieldError::new(
                "mapping.world_up",
                "must be a finite direction (it is normalised)",
            ));
        }
        Ok(())
    }
}
