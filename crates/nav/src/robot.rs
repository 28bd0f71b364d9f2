//! The robot boundary.

use std::sync::{Arc, OnceLock};

use glam::{Vec2, Vec3};
use oon_crsg::ObjectNode;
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
/// captioner made of it.
#[derive(Debug, Clone)]
pub struct Observation {
    /// The frame, with the camera's pose.
    pub frame: RgbdFrame,
    /// The detections in it (shared by the observation's clones).
    pub detections: Arc<[Detection]>,
    /// What a navigator derived from it, shared by its clones: see [`Derived`].
    pub derived: Derived,
}

impl Observation {
    /// An observation nothing has been derived from yet.
    pub fn new(frame: RgbdFrame, detections: Vec<Detection>) -> Self {
        Self {
            frame,
            detections: detections.into(),
            derived: Derived::default(),
        }
    }

    /// The objects one-frame fusion made of it, once a navigator has derived them (each with
    /// the ground-truth `source_id` its detection carried, for evaluation: what fusion kept of
    /// each detection); `None` before.
    pub fn derived_objects(&self) -> Option<&[ObjectNode]> {
        self.derived.0.get().map(|d| d.nodes.as_slice())
    }
}

/// Equal frames and detections; what was derived from them is not compared.
impl PartialEq for Observation {
    fn eq(&self, other: &Self) -> bool {
        self.frame == other.frame && self.detections == other.detections
    }
}

/// What a navigator derives from an observation before adapting its graph to it — the
/// detections with their features, and the objects one-frame fusion makes of them — kept
/// with the observation and shared by its clones. A robot that hands out the same
/// observation more than once (the simulator, running several methods through the same
/// views, hands out clones of one) saves every navigator after the first that work. Filled
/// once, by the first navigator; one with other settings or models derives its own.
#[derive(Clone, Default)]
pub struct Derived(pub(crate) Arc<OnceLock<DerivedView>>);

impl std::fmt::Debug for Derived {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = if self.0.get().is_some() {
            "filled"
        } else {
            "empty"
        };
        f.debug_tuple("Derived").field(&state).finish()
    }
}

/// The content of [`Derived`].
pub(crate) struct DerivedView {
    /// Which settings and models made it ([`crate::Navigator`]'s fingerprint).
    pub(crate) made_by: u64,
    /// The observation's time when it was made: the nodes' `last_seen_s`.
    pub(crate) time_s: f64,
    /// Per node, the index in the observation's detections of the one it came from.
    pub(crate) origins: Vec<usize>,
    /// The objects one-frame fusion made, as graph nodes.
    pub(crate) nodes: Vec<ObjectNode>,
    /// The featurised detections that made no node of their own: pooled over a visit
    /// ([`oon_mapping::Fusion::pool`]).
    pub(crate) unfused: Vec<oon_mapping::FeaturedDetection>,
    /// Per detection of `unfused`, its index in the observation's detections.
    pub(crate) unfused_origins: Vec<usize>,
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
