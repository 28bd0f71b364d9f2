//! `[ros]`: ROS 2: recordings (rosbag2 MCAP files) and the live node: topics, frames,
//! tolerances and rates.

use crate::declare::{Relations, any, closed, non_negative, positive, section};

section! {
    /// ROS 2 recordings (`map --bag`, `sim record --bag`) and the live node (`ros2`): which
    /// topics and frames, how close in time colour, depth and `tf` must be, and the node's
    /// rates. In a recording an empty topic is found by its type (the
    /// `sensor_msgs/msg/Image` topic with a colour encoding, the one with a depth encoding,
    /// the `sensor_msgs/msg/CameraInfo` topic); the live node subscribes to the `record_*`
    /// topic of each left empty. An empty world frame is the root of the camera frame's `tf`
    /// tree in a recording, `map` in the live node.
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
        /// `ros2`: the node's name.
        node_name: String = "openobject_nav", any();
        /// `ros2`: the DDS domain (`ROS_DOMAIN_ID`).
        domain_id: u32 = 0, closed(0.0, 232.0);
        /// `ros2`: the robot's base frame (its pose is `tf` from the world frame to this).
        base_frame: String = "base_link", any();
        /// `ros2`: the occupancy grid planned on (`nav_msgs/msg/OccupancyGrid`, reliable,
        /// transient local, as `map_server` and SLAM publish it).
        map_topic: String = "/map", any();
        /// `ros2`: a map value at least this is an obstacle (Nav2's `occupied_thresh` 0.65).
        occupied_threshold: u32 = 65, closed(1.0, 100.0);
        /// `ros2`: goals as text (`std_msgs/msg/String`: "the black mug").
        goal_topic: String = "/openobject_nav/goal", any();
        /// `ros2`: goals as a picture of the object (`sensor_msgs/msg/Image`, a colour
        /// encoding).
        goal_image_topic: String = "/openobject_nav/goal_image", any();
        /// `ros2`: the next place to go (`geometry_msgs/msg/PoseStamped`, Nav2's
        /// `goal_pose`).
        goal_pose_topic: String = "/goal_pose", any();
        /// `ros2`: the search's state and each goal's result as JSON (`std_msgs/msg/String`).
        state_topic: String = "/openobject_nav/state", any();
        /// `ros2`: the graph for RViz (`visualization_msgs/msg/MarkerArray`).
        markers_topic: String = "/openobject_nav/graph", any();
        /// `ros2`: the graph's markers are sent at most this often, seconds (and at once when
        /// a goal starts or ends).
        markers_period_s: f64 = 1.0, positive();
        /// `ros2`: the state is sent at least this often, seconds (and at every change).
        state_period_s: f64 = 1.0, positive();
        /// `ros2`: at most one camera frame is mapped per this, seconds (the newest; frames
        /// that arrive meanwhile are dropped, as a best-effort camera topic drops them).
        frame_period_s: f64 = 0.5, non_negative();
        /// `ros2`: a place is reached when the robot is this close to it, metres.
        arrive_distance_m: f64 = 0.35, closed(0.01, 5.0);
        /// `ros2`: … and faces within this of its heading, radians.
        arrive_yaw_rad: f64 = 0.4, positive();
        /// `ros2`: a place not reached in this long is given up (the robot stopped short: what
        /// it saw on the way counts), seconds.
        place_timeout_s: f64 = 60.0, positive();
        /// `ros2`: `tf` samples older than this behind the newest are forgotten, seconds.
        tf_buffer_s: f64 = 10.0, positive();
    }
}

impl Relations for RosConfig {}
