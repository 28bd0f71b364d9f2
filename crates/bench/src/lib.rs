//! Evaluation for openobject-nav: how a built graph compares with a scene's ground truth.
//!
//! This crate reads the method's outputs and the simulator's ground truth; it changes
//! neither.

mod graph_eval;

pub use graph_eval::{EvalError, GraphEval, RoomMatch, evaluate_graph};
