//! The robot boundary (`oon_core::protocol`): where the robot stands, what it perceives, and
//! the [`Robot`] the navigation loop drives.

pub use oon_core::protocol::{Observation, Robot, RobotPose, Traversal};
