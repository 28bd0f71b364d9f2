//! An object detector: an image in, labelled boxes out. A real detector's boxes become the
//! mapping pipeline's masks by `oon-mapping`'s box segmentation (with the frame's depth);
//! `oon-detect` runs NanoDet through candle behind this trait.

use crate::RgbImageRef;
use serde::{Deserialize, Serialize};

/// One box a detector found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxDetection {
    /// The class name, as a goal names it ("chair", "dining table", "cell phone").
    pub class: String,
    /// The detector's score in [0, 1].
    pub score: f32,
    /// The box in pixels of the image it was found in: `[x1, y1, x2, y2]`, x to the right, y
    /// down, from the image's top-left corner.
    pub box_px: [f32; 4],
}

/// Why a detector gave no answer.
#[derive(Debug, thiserror::Error)]
pub enum DetectorError {
    /// The image cannot be used (empty, or its pixels do not match its size).
    #[error("detector input: {0}")]
    Image(String),
    /// The network failed while running.
    #[error("detector: {0}")]
    Model(String),
}

/// An object detector: finds the things it knows in one image.
pub trait ObjectDetector {
    /// The boxes found in `image`, best score first.
    fn detect(&self, image: RgbImageRef<'_>) -> Result<Vec<BoxDetection>, DetectorError>;
}

/// A detector lent out is a detector (one model serves mapping and goal pictures).
impl<T: ObjectDetector + ?Sized> ObjectDetector for &T {
    fn detect(&self, image: RgbImageRef<'_>) -> Result<Vec<BoxDetection>, DetectorError> {
        (**self).detect(image)
    }
}
