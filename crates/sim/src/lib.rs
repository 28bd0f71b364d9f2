//! Household scenes for openobject-nav.
//!
//! [`Scene`] is the project's own versioned scene format (JSON): rooms with floor polygons,
//! walls, doors and windows, and objects with world-space oriented boxes and the ground-truth
//! parent → children ("carried by") relation. [`procthor`] imports ProcTHOR house JSON into
//! it, and [`generate`] makes new houses from a seed with ProcTHOR's priors. All geometry is in the world frame of [`oon_geom`]: metres, right-handed, z up.
//!
//! This crate knows nothing of the method's internals.

pub mod attributes;
pub mod dynamics;
mod error;
pub mod furniture;
pub mod generate;
mod gt_map;
pub mod lighting;
mod nav_grid;
pub mod people;
pub mod perception;
pub mod priors;
pub mod procthor;
pub mod queries;
mod raster;
pub mod recording;
pub mod render;
mod robot;
mod scene;
mod seen;
pub mod sightings;
pub mod tasks;

pub use dynamics::{Change, Dynamics, MovePolicy};
pub use error::SceneError;
pub use generate::{GenerateError, HouseGenerator};
pub use gt_map::GtMapBuilder;
pub use nav_grid::NavGrid;
pub use people::PeoplePlacements;
pub use perception::{Perception, SimSegmenter};
pub use priors::HousePriors;
pub use queries::{ObjectQuery, QueryKind, object_queries};
pub use recording::{Recording, RecordingWriter, Scan, scan, scan_start};
pub use render::{Frame, Renderer, camera_pose, look_at_pose, tilted_camera_pose};
pub use robot::{FrameCache, SimRobot, SimRobotError, view_seed};
pub use scene::{
    Opening, Room, SCENE_FORMAT, SCENE_VERSION, Scene, SceneObject, SceneSummary, Wall,
};
pub use seen::SeenLog;
pub use sightings::{Sighting, Sightings};
pub use tasks::{
    GoalKind, GoalLevel, GoalPicture, TaskError, TaskGenerator, TaskGoal, TaskSequence,
};
