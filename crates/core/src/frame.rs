//! What a camera and its segmenter + captioner give for one moment: the RGB-D frame with its
//! pose, and the detections in it.

use serde::{Deserialize, Serialize};

/// One detected instance in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The mask: row-major indices of the pixels that belong to it, ascending.
    pub mask: Vec<u32>,
    /// Captions, most likely first.
    pub captions: Vec<String>,
    /// The detector's confidence in [0, 1].
    pub confidence: f32,
    /// The ground-truth object it shows, for simulated detections only (`None` for a false
    /// positive or real data). For evaluation: the method never reads it.
    #[serde(default)]
    pub source_id: Option<String>,
}

/// One RGB-D frame with its pose: what a camera gives the mapping pipeline. Its pixels are
/// shared by its clones (a clone costs no copy; the simulator hands one view to several
/// robots, each with its own time).
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdFrame {
    /// The camera.
    pub intrinsics: oon_geom::PinholeIntrinsics,
    /// Where the camera was (OpenCV camera frame).
    pub world_from_camera: oon_geom::Pose,
    /// Colour, row-major, sRGB.
    pub rgb: std::sync::Arc<Vec<[u8; 3]>>,
    /// Depth along the optical axis, metres; 0 (or NaN) where there is no reading.
    pub depth_m: std::sync::Arc<Vec<f32>>,
    /// When it was taken, seconds since the start.
    pub time_s: f64,
}
