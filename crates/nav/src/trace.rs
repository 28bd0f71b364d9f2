//! The decision trace (`oon_core::trace`): one [`TraceRecord`] per goal looked up, decision
//! made, outcome verified and goal ended (JSON lines, written and read back by the same
//! types).

pub use oon_core::trace::{ActionKind, TraceAction, TraceCandidate, TraceRecord};
