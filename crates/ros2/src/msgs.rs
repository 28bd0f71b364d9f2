//! The ROS 2 messages the node takes and sends, laid out field for field as their `.msg`
//! definitions (Humble and later), so that CDR (de)serialisation through serde gives the
//! bytes any ROS 2 peer sends: `sensor_msgs/Image` and `CameraInfo`, `tf2_msgs/TFMessage`,
//! `nav_msgs/OccupancyGrid`, `geometry_msgs/PoseStamped`, `visualization_msgs/MarkerArray`.
//! Byte arrays go through `serde_bytes` (one copy, not one call per byte).

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time` (and `Duration`, laid out alike) and `std_msgs/msg/Header`:
/// the recording reader's, which serialise as the wire layout.
pub use oon_rosbag::msgs::{Header, Time};

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Image {
    /// Stamp and the camera's optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `rgb8`, `bgr8`, `16UC1`, `32FC1`, …
    pub encoding: String,
    /// 1 when multi-byte pixels are big endian.
    pub is_bigendian: u8,
    /// Bytes per row.
    pub step: u32,
    /// The pixels.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

impl Image {
    /// As the recording reader's message (which the frame conversions take).
    pub fn into_bag(self) -> oon_rosbag::msgs::Image {
        oon_rosbag::msgs::Image {
            header: self.header,
            height: self.height,
            width: self.width,
            encoding: self.encoding,
            is_bigendian: self.is_bigendian != 0,
            step: self.step,
            data: self.data,
        }
    }
}

/// `sensor_msgs/msg/RegionOfInterest`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RegionOfInterest {
    /// Left column.
    pub x_offset: u32,
    /// Top row.
    pub y_offset: u32,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// Whether rectified.
    pub do_rectify: bool,
}

/// `sensor_msgs/msg/CameraInfo`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Stamp and frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `plumb_bob`, …
    pub distortion_model: String,
    /// Distortion coefficients.
    pub d: Vec<f64>,
    /// The intrinsic matrix, row-major.
    pub k: [f64; 9],
    /// The rectification rotation.
    pub r: [f64; 9],
    /// The projection matrix.
    pub p: [[f64; 4]; 3],
    /// Horizontal binning.
    pub binning_x: u32,
    /// Vertical binning.
    pub binning_y: u32,
    /// The region of interest.
    pub roi: RegionOfInterest,
}

impl CameraInfo {
    /// As the recording reader's message.
    pub fn into_bag(self) -> oon_rosbag::msgs::CameraInfo {
        let [a, b, c] = self.p;
        let mut p = [0.0; 12];
        p[..4].copy_from_slice(&a);
        p[4..8].copy_from_slice(&b);
        p[8..].copy_from_slice(&c);
        oon_rosbag::msgs::CameraInfo {
            header: self.header,
            height: self.height,
            width: self.width,
            distortion_model: self.distortion_model,
            d: self.d,
            k: self.k,
            r: self.r,
            p,
        }
    }
}

/// `geometry_msgs/msg/Vector3` (and `Point`, laid out alike).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

impl Quaternion {
    /// A turn of `yaw` radians about z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (yaw / 2.0).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`: what Nav2's `goal_pose` takes.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/Transform`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    /// The child's origin in the parent frame.
    pub translation: Vector3,
    /// The rotation from child to parent.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Child in parent.
    pub transform: Transform,
}

impl TransformStamped {
    /// As the recording reader's transform (which the `tf` buffer takes).
    pub fn into_bag(self) -> oon_rosbag::msgs::TransformStamped {
        let (t, q) = (self.transform.translation, self.transform.rotation);
        oon_rosbag::msgs::TransformStamped {
            header: self.header,
            child_frame_id: self.child_frame_id,
            translation: [t.x, t.y, t.z],
            rotation: [q.x, q.y, q.z, q.w],
        }
    }
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// `nav_msgs/msg/MapMetaData`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// Metres per cell.
    pub resolution: f32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Cell (0, 0)'s corner in the map frame.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`: what `map_server` and SLAM publish on `/map`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and the map frame.
    pub header: Header,
    /// Size, resolution and origin.
    pub info: MapMetaData,
    /// Row-major occupancy, 0–100, −1 unknown: `int8` values, kept as their bytes
    /// (`value as u8`).
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

/// `std_msgs/msg/ColorRGBA`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRgba {
    /// Red, [0, 1].
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `sensor_msgs/msg/CompressedImage` (a marker's texture).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and frame.
    pub header: Header,
    /// `jpeg`, `png`.
    pub format: String,
    /// The bytes.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MeshFile {
    /// The file's name.
    pub filename: String,
    /// Its bytes.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker` (Humble's fields, texture and mesh file included).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace: with `id`, which marker this is.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// [`Marker::CUBE`], [`Marker::SPHERE`], [`Marker::LINE_STRIP`], …
    #[serde(rename = "type")]
    pub kind: i32,
    /// [`Marker::ADD`] or [`Marker::DELETE_ALL`].
    pub action: i32,
    /// The pose.
    pub pose: Pose,
    /// Size (for lines, `x` is the width; for text, `z` the height).
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRgba,
    /// How long it lasts (0: for ever).
    pub lifetime: Time,
    /// Whether it follows its frame.
    pub frame_locked: bool,
    /// Points of lines and lists.
    pub points: Vec<Vector3>,
    /// Per-point colours.
    pub colors: Vec<ColorRgba>,
    /// Texture URI.
    pub texture_resource: String,
    /// Texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text of a text marker.
    pub text: String,
    /// Mesh URI.
    pub mesh_resource: String,
    /// Mesh file.
    pub mesh_file: MeshFile,
    /// Whether a mesh brings its own materials.
    pub mesh_use_embedded_materials: bool,
}

impl Marker {
    /// A box.
    pub const CUBE: i32 = 1;
    /// A ball.
    pub const SPHERE: i32 = 2;
    /// A polyline.
    pub const LINE_STRIP: i32 = 4;
    /// Line segments, point pairs.
    pub const LINE_LIST: i32 = 5;
    /// Text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
    /// Add or change.
    pub const ADD: i32 = 0;
    /// Remove every marker (of the namespace, or all when it is empty).
    pub const DELETE_ALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}
