//! Navigation for openobject-nav.
//!
//! The boundary with the robot: [`Robot`], which the simulator implements and a real robot
//! implements over its own transport, so the same episode loop drives both; and the paper's
//! fixed-policy MDP ([`policy`]: state, actions, π with the priority of Eq. 6, the
//! transitions of Eq. 7–8), the target lookup ([`target`]), what a step tells the
//! transition ([`observe`]), verification ([`verify`]), the methods ([`method`]), the
//! robot protocol's events and commands ([`protocol`]), the decision trace ([`trace`]), and
//! the event-driven episode loop ([`episode`]).

mod derivation;
pub mod episode;
pub mod inspect;
pub mod method;
pub mod observe;
pub mod picker;
pub mod place;
pub mod planner;
pub mod policy;
pub mod protocol;
mod robot;
pub mod target;
#[cfg(test)]
mod test_nodes;
pub mod trace;
pub mod verify;

pub use derivation::DerivationCache;
pub use episode::{GoalWatch, Models, NavError, Navigator, RunError, run_goal, run_goal_watched};
pub use method::{Method, UnknownMethod};
pub use observe::StepJudge;
pub use picker::{CommonsensePicker, NearestPicker, RandomPicker};
pub use planner::GridPlanner;
pub use policy::{Action, Candidate, Decision, MdpState, Policy, Reason};
pub use protocol::{Command, EndReason, Event, Goal, GoalEnd, Visit};
pub use robot::{Observation, Robot, RobotPose, Traversal};
pub use target::{GoalInput, LookupPath, Target, TargetLookup, category_of};
pub use trace::{ActionKind, TraceAction, TraceCandidate, TraceRecord};
pub use verify::{ColourCheck, GoalLook, ImageCheck, SeenView, Verification};
