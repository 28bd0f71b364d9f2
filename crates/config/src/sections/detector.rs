//! `[detector]`: the real object detector (NanoDet through candle) for real frames.

use crate::declare::{FieldError, Relations, any, at_least, section, unit};

section! {
    /// The real object detector for real frames (`map --detector nanodet`): NanoDet-g, COCO's
    /// 80 classes, a TensorFlow.js graph run through candle.
    ///
    /// The image is stretched to `input_size` × `input_size`, its channels taken in the
    /// network's order (BGR) and normalised as `(x − mean) / std` per channel; each cell of
    /// the three output grids gives 80 class scores (already through a sigmoid) and four box
    /// sides as distributions over bins (softmax, expectation, × the grid's stride) around the
    /// cell's centre; classes are kept above `score_threshold` and suppressed per class above
    /// `nms_iou`. The network's strides and bins are read from its outputs, not configured.
    pub struct DetectorConfig in "detector" {
        /// The TF.js graph model (`model.json` layout) under the asset home, or an absolute path.
        model: String = "models/nanodet/nanodet.json", any();
        /// Side of the square the image is stretched to, pixels (the network's input).
        input_size: usize = 416, at_least(32.0);
        /// Per-channel mean subtracted, in the network's channel order (B, G, R), 0–255 scale.
        mean: [f32; 3] = [103.53, 116.28, 123.675], any();
        /// Per-channel divisor after the mean, same order.
        std: [f32; 3] = [57.375, 57.12, 58.395], any();
        /// Take the image's channels as B, G, R (NanoDet's training order) rather than R, G, B.
        bgr: bool = true, any();
        /// A class is kept at a cell when its score exceeds this (NanoDet's demo draws at 0.35).
        score_threshold: f32 = 0.35, unit();
        /// Boxes of one class overlapping a better one by more than this IoU are suppressed.
        nms_iou: f32 = 0.5, unit();
        /// At most this many boxes a frame, best first.
        max_detections: usize = 100, at_least(1.0);
    }
}

impl Relations for DetectorConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if !self.std.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(FieldError::new(
                "detector.std",
                "must be three positive numbers",
            ));
        }
        if !self.mean.iter().all(|m| m.is_finite()) {
            return Err(FieldError::new(
                "detector.mean",
                "must be three finite numbers",
            ));
        }
        Ok(())
    }
}
