//! Pure geometry for openobject-nav.
//!
//! Frames and units: metres everywhere. The **world** frame is right-handed with **z up** and
//! the floor at z = 0. A camera frame follows the OpenCV convention: x right, y down, z along
//! the optical axis. A transform is named by the frames it maps between, target first:
//! `world_from_camera` maps a `point_in_camera` to a `point_in_world`.
//!
//! This crate does no I/O and knows nothing of models, graphs or file formats.

pub mod bbox;
pub mod camera;
pub mod dbscan;
pub mod grid;
pub mod index;
pub mod plan;
pub mod polygon;
pub mod pose;
pub mod voxel;

pub use bbox::{Aabb, Obb};
pub use camera::{DepthToWorld, PinholeIntrinsics};
pub use dbscan::Dbscan;
pub use grid::{Cell, OccupancyGrid};
pub use index::PointIndex;
pub use pose::{Pose, PoseError};
pub use voxel::VoxelSet;

pub use glam::{Quat, Vec2, Vec3};
