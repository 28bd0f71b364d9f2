//! Pictures of openobject-nav's results, as PNG files: the house from above with the robot's
//! paths (`pictures.rs`), a frame's detections and an instance map from above
//! (`map_pictures.rs`), the scene graph and each goal's view with labels placed where they
//! overlap nothing (`crsg_pictures.rs`, `annotate.rs`), camera frames, and line plots, drawn
//! with an embedded font so a machine without fonts draws them the same.
//!
//! It turns finished results into files and computes nothing of the method.

pub mod annotate;
pub mod crsg_pictures;
pub mod map_pictures;
pub mod pictures;
pub mod table;
pub mod tables;

use std::path::PathBuf;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The embedded font did not load.
    #[error("the embedded font does not load")]
    Font,
    /// Drawing failed.
    #[error("drawing {0}")]
    Draw(String),
    /// There is nothing to draw.
    #[error("{0}")]
    Nothing(String),
    /// The file could not be written.
    #[error("cannot write {}: {cause}", file.display())]
    Write {
        /// The file.
        file: PathBuf,
        /// Why.
        cause: std::io::Error,
    },
}

impl VizError {
    /// A scene with no rooms to draw.
    pub fn no_rooms() -> Self {
        Self::Nothing("the scene has no rooms".to_owned())
    }

    /// A map with no points to draw.
    pub fn no_points() -> Self {
        Self::Nothing("the map has no points".to_owned())
    }
}
