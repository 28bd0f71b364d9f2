//! The robot protocol (`oon_core::protocol`): the [`Event`]s a robot's driver sends the
//! navigator and the [`Command`]s it answers with.

pub use oon_core::protocol::{Command, EndReason, Event, Goal, GoalEnd, Visit};
