//! Instance maps for openobject-nav.
//!
//! An [`InstanceMap`] is what the RGB-D mapping pipeline produces and the scene graph is
//! built from: 3D object instances, each with a point cloud in the world frame, a box, a
//! list of captions with counts, an SBERT feature of those captions, an optional CLIP
//! feature, how often and from how far it was seen; plus the structure points (walls, floor)
//! that the room layer is segmented from.
//!
//! A real detector's boxes become masks by [`BoxSegmenter`] ([`box_mask`]).
//!
//! This crate knows nothing of navigation.

pub mod box_mask;
pub mod datasets;
mod detection;
pub mod fusion;
mod map;
pub mod pipeline;
pub mod segment;

pub use box_mask::{BoxSegmenter, DetectorSegmenter};
pub use datasets::{Layout, Levelled, RgbdDataset, RgbdSource};
pub use detection::{Detection, RgbdFrame};
pub use fusion::{FeaturedDetection, FrameStats, Fusion, FusionError};
pub use pipeline::{MapReport, Mapper, SkippedFrame, crop, crop_rgb};
pub use segment::{FileSegmenter, SegmentError, Segmenter};

pub use map::{
    CaptionCount, InstanceMap, MAP_FORMAT, MAP_VERSION, MapError, MapObject, Structure,
    caption_feature,
};
