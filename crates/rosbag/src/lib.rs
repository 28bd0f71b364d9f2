//! ROS 2 recordings for openobject-nav: rosbag2 MCAP files read as posed RGB-D frames
//! ([`BagSource`], an `oon_mapping::RgbdSource`) and written from any such source
//! ([`write_bag`], what `sim record --bag` does).
//!
//! - [`cdr`]: OMG CDR as ROS 2 serialises messages; [`msgs`]: `sensor_msgs/msg/Image`,
//!   `CameraInfo`, `tf2_msgs/msg/TFMessage` and their `ros2msg` schemas.
//! - [`tf`]: a `tf` buffer and the camera's pose at a stamp (pure); [`frames`]: camera
//!   messages made into a posed RGB-D frame (pure).
//! - [`bag`]: reading; [`record`]: writing (through the `mcap` crate).

pub mod bag;
pub mod cdr;
pub mod frames;
pub mod msgs;
pub mod record;
pub mod tf;

pub use bag::{BagError, BagSource};
pub use record::{Written, write_bag};
