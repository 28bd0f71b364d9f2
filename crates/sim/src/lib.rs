//! Household scenes for openobject-nav.
//!
//! [`Scene`] is the project's own versioned scene format (JSON): rooms with floor polygons,
//! walls, doors and windows, and objects with world-space oriented boxes and the ground-truth
//! parent → children ("carried by") relation. [`procthor`] imports ProcTHOR house JSON into
//! it. All geometry is in the world frame of [`oon_geom`]: metres, right-handed, z up.
//!
//! This crate knows nothing of the method's internals.

pub mod attributes;
mod error;
mod gt_map;
pub mod procthor;
mod scene;

pub use error::SceneError;
pub use gt_map::GtMapBuilder;
pub use scene::{
    Opening, Room, SCENE_FORMAT, SCENE_VERSION, Scene, SceneObject, SceneSummary, Wall,
};
