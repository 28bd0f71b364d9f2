//! The robot protocol: the [`Event`]s a robot's driver sends the navigator and the
//! [`Command`]s it answers with.

use glam::{Vec2, Vec3};
use serde::Serialize;

use crate::policy::Action;
use crate::robot::{Observation, RobotPose};
use crate::target::{GoalInput, LookupPath};
use crate::verify::GoalLook;

/// A goal as the navigator gets it.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    /// What to look up.
    pub input: GoalInput,
    /// What it looks like, for the image check (its description is also what the
    /// commonsense backend is asked about when the graph holds nothing like the goal).
    pub look: GoalLook,
    /// For an image goal: the caption of what the picture shows the object resting on. The
    /// picture was taken when the house was scanned, so this names the target by where the
    /// scan saw it, as a relational goal does ("the black pillow on the bed" among two
    /// black pillows).
    pub resting_on: Option<String>,
}

/// What the driver tells the navigator.
#[derive(Debug, Clone)]
pub enum Event {
    /// A new goal: look it up, start the MDP.
    Goal(Goal),
    /// A frame the robot took (on the way or looking around).
    Observation(Observation),
    /// The robot is ready for the next command (the last one is done); it stands here.
    Step(RobotPose),
}

/// Go somewhere and look.
#[derive(Debug, Clone, PartialEq)]
pub struct Visit {
    /// The planned path, world x–y, from where the robot stands.
    pub path_in_world: Vec<Vec2>,
    /// Headings of the look-around at the end (0: none).
    pub look_steps: usize,
    /// Points to look at after the look-around, one frame each ([`Robot::look_at`]): the
    /// explored carrier's surfaces below a level camera's view from the path's end.
    pub look_at_in_world: Vec<Vec3>,
    /// What the visit is for: the Explore or Goto it carries out, or `Stop` for the final
    /// approach to a found object.
    pub action: Action,
}

/// How a goal ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// An object passed verification.
    Found,
    /// Every carrier was explored.
    NothingLeft,
    /// The carriers left are out of reach.
    NothingReachable,
    /// `max_actions` ran out.
    ActionLimit,
    /// The robot is not on the navigable grid.
    OffGrid,
}

/// The end of a goal.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GoalEnd {
    /// The object found (graph id), if any.
    pub found: Option<u32>,
    /// Why it ended.
    pub reason: EndReason,
    /// Actions (visits) taken, the final approach to a found object not counted.
    pub actions: usize,
    /// Of which Explore actions.
    pub explorations: usize,
    /// How the goal was looked up.
    pub lookup: LookupPath,
}

/// The navigator's answer to a `Step`.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Carry this out, sending every frame as an observation, then `Step`.
    Visit(Visit),
    /// The goal is over.
    Finish(GoalEnd),
}
