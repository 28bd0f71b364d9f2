//! A live ROS 2 node for openobject-nav ([`node::run`]), on the pure-Rust `ros2-client`
//! (RustDDS): no ROS install is needed, and any ROS 2 peer (rclcpp on Fast DDS or Cyclone
//! DDS) talks to it.
//!
//! - [`msgs`]: the messages, field for field as their `.msg` definitions, CDR through serde.
//! - [`live`]: frames assembled from colour, depth and `tf`; a visit as poses for the base
//!   (pure).
//! - [`grid`]: `nav_msgs/OccupancyGrid` as the planning grid (pure).
//! - [`markers`]: the CRSG as an RViz `MarkerArray` (pure).
//! - [`node`]: the runtime: subscriptions, the navigator, publications.

pub mod grid;
pub mod live;
pub mod markers;
pub mod msgs;
pub mod node;

pub use node::{GoalResult, NodeError, NodeModels, NodeSummary, RunOptions, run};
