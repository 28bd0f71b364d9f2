//! Per-frame detections: what a segmenter + captioner reports for one RGB-D frame (plain
//! data of the interface crate, `oon_core::frame`).

pub use oon_core::frame::{Detection, RgbdFrame};
