//! `[ros]`: ROS 2 recordings (rosbag2 MCAP files): topics, frames and tolerances.

use crate::declare::{Relations, any, non_negative, section};

section! {
    /// ROS 2 recordings (`map --bag`, `sim record --bag`): which topics and frames, and how
    /// close in time colour, depth and `tf` must be. An empty topic is found by its type
    /// (the `sensor_msgs/msg/Image` topic with a colour encoding, the one with a depth
    /// encoding, the `sensor_msgs/msg/CameraInfo` topic); an empty world frame is the root of
    /// the camera frame's `tf` tree.
    pub struct RosConfig in "ros" {
        /// The colour images' topic (`sensor_msgs/msg/Image`: rgb8, bgr8, rgba8, bgra8).
        rgb_topic: String = "", any();
        /// The depth images' topic (`sensor_msgs/msg/Image`: 16UC1 in millimetres or 32FC1 in
        /// metres, registered to the colour camera).
        depth_topic: String = "", any();
        /// The camera's `sensor_msgs/msg/CameraInfo` topic.
        camera_info_topic: String = "", any();
        /// The frame poses are given in (the map).
        world_frame: String = "", any();
        /// The camera's optical frame (OpenCV axes); empty: the colour image's `frame_id`.
        camera_frame: String = "", any();
        /// A depth image pairs with the colour image nearest in time within this, seconds.
        pairing_tolerance_s: f64 = 0.02, non_negative();
        /// `tf` samples are used this far outside their span, seconds; beyond, the frame has no
        /// pose and is skipped (and counted).
        pose_tolerance_s: f64 = 0.05, non_negative();
        /// `sim record --bag`: the colour topic written.
        record_rgb_topic: String = "/camera/color/image_raw", any();
        /// `sim record --bag`: the depth topic written (16UC1, mm, registered to colour).
        record_depth_topic: String = "/camera/aligned_depth_to_color/image_raw", any();
        /// `sim record --bag`: the camera-info topic written.
        record_camera_info_topic: String = "/camera/color/camera_info", any();
        /// `sim record --bag`: the world frame written.
        record_world_frame: String = "map", any();
        /// `sim record --bag`: the camera's optical frame written.
        record_camera_frame: String = "camera_color_optical_frame", any();
    }
}

impl Relations for RosConfig {}
