//! `[perception]`: the simulated segmenter + captioner: how it fails.

use crate::declare::{Relations, above, any, non_negative, section, unit};

section! {
    /// The simulated segmenter + captioner: how it fails.
    ///
    /// Miss and caption-error chances grow with distance beyond `clear_range_m` and with the
    /// hidden share of the object (1 − visible pixels / pixels of its whole box at that
    /// distance); every draw is seeded.
    pub struct PerceptionConfig in "perception" {
        /// No noise at all: every visible object is detected with its true caption.
        perfect: bool = false, any();
        /// Seed of the noise.
        seed: u64 = 0, any();
        /// Masks smaller than this many pixels are not detected.
        min_pixels: usize = 30, any();
        /// Masks covering more than this share of the image are dropped (as ConceptGraphs does).
        max_mask_fraction: f32 = 0.5, above(0.0, 1.0);
        /// Up to this distance the detector is at its best, metres.
        clear_range_m: f32 = 1.5, non_negative();
        /// Chance of missing a fully visible object within the clear range.
        miss_base: f32 = 0.03, unit();
        /// Added miss chance per metre beyond the clear range.
        miss_per_m: f32 = 0.05, non_negative();
        /// Added miss chance for an object that is not visible at all (scaled by the hidden share).
        miss_occlusion: f32 = 0.4, unit();
        /// Chance of a wrong caption for a fully visible object within the clear range.
        caption_error_base: f32 = 0.05, unit();
        /// Added caption-error chance per metre beyond the clear range.
        caption_error_per_m: f32 = 0.06, non_negative();
        /// Added caption-error chance scaled by the hidden share.
        caption_error_occlusion: f32 = 0.3, unit();
        /// Of caption errors, the share that names a wrong colour…
        error_colour_share: f32 = 0.5, unit();
        /// …a synonym (the rest name a confusable category).
        error_synonym_share: f32 = 0.3, unit();
        /// Chance per frame of one false positive on walls or floor.
        false_positive_rate: f32 = 0.05, unit();
    }
}

impl Relations for PerceptionConfig {}
