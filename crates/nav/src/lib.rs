//! Navigation for openobject-nav.
//!
//! For now this crate holds the boundary with the robot: [`Robot`], which the simulator
//! implements and a real robot implements over its own transport, so the same episode loop
//! drives both. The target lookup, the MDP policy and the episode loop come here next.

mod robot;

pub use robot::{Observation, Robot, RobotPose, Traversal};
