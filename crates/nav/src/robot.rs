//! The robot boundary.

use std::sync::Arc;

use glam::{Vec2, Vec3};
use oon_mapping::{Detection, RgbdFrame};

/// Where the robot stands: position on the floor and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotPose {
    /// Position in the world's x–y plane, metres.
    pub position_in_world: Vec2,
    /// Heading, radians counter-clockwise from the world's +x.
    pub yaw: f32,
}

/// What the robot perceives at one moment: the RGB-D frame and what its segmenter and
/// captioner made of it. Plain data; what a navigator derives from it is kept apart
/// ([`crate::DerivationCache`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The frame, with the camera's pose.
    pub frame: RgbdFrame,
    /// The detections in it (shared by the observation's clones).
    pub detections: Arc<[Detection]>,
}

impl Observation {
    /// An observation of `frame` with its `detections`.
    pub fn new(frame: RgbdFrame, detections: Vec<Detection>) -> Self {
        Self {
            frame,
            detections: detections.into(),
        }
    }
}

/// The result of following a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Traversal {
    /// Observations taken on the way, in order.
    pub observations: Vec<Observation>,
    /// Distance actually travelled, metres.
    pub distance_m: f32,
    /// Whether the end of the path was reached (false when the robot had to stop).
    pub reached: bool,
}

/// A robot the navigation loop can drive: the simulator implements it, and so can a real
/// robot (odometry or SLAM for `pose`, its own controller for `move_along`, its camera and
/// segmenter for `observe`).
pub trait Robot {
    /// What can go wrong talking to the robot.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Where the robot is now.
    fn pose(&self) -> RobotPose;

    /// Follows a path of world x–y waypoints, observing on the way. Stops early (and says
    /// so) when the way is blocked.
    fn move_along(&mut self, path_in_world: &[Vec2]) -> Result<Traversal, Self::Error>;

    /// One observation from where the robot stands, facing where it faces.
    fn observe(&mut self) -> Result<Observation, Self::Error>;

    /// Turns on the spot through a full circle, observing at `steps` evenly spaced headings,
    /// and ends facing as it started.
    fn look_around(&mut self, steps: usize) -> Result<Vec<Observation>, Self::Error>;

    /// Turns (and tilts the camera, if it can) to look at `point_in_world` from where the
    /// robot stands, observes once, and ends facing as it started with the camera level:
    /// how a robot looks down at a low table or into a lower shelf.
    fn look_at(&mut self, point_in_world: Vec3) -> Result<Observation, Self::Error>;
}
