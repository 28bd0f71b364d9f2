//! The ROS 2 messages a recording carries, decoded from and encoded to CDR:
//! `sensor_msgs/msg/Image`, `sensor_msgs/msg/CameraInfo`, `tf2_msgs/msg/TFMessage`; and their
//! `ros2msg` definitions, which an MCAP file keeps as each channel's schema.

use crate::cdr::{CdrError, CdrReader, CdrWriter};

/// `builtin_interfaces/msg/Time` (serde: its CDR layout, for DDS clients).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Default,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, [0, 1e9).
    pub nanosec: u32,
}

impl Time {
    /// Nanoseconds since the epoch.
    pub fn nanos(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// The time `nanos` nanoseconds after the epoch.
    pub fn from_nanos(nanos: i64) -> Self {
        Self {
            sec: nanos.div_euclid(1_000_000_000) as i32,
            nanosec: nanos.rem_euclid(1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/msg/Header` (serde: its CDR layout, for DDS clients).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// In which frame.
    pub frame_id: String,
}

/// `sensor_msgs/msg/Image`.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Stamp and the camera's optical frame.
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Columns.
    pub width: u32,
    /// `rgb8`, `bgr8`, `16UC1`, `32FC1`, …
    pub encoding: String,
    /// Whether multi-byte pixels are big endian.
    pub is_bigendian: bool,
    /// Bytes per row.
    pub step: u32,
    /// The pixels.
    pub data: Vec<u8>,
}

/// `sensor_msgs/msg/CameraInfo`, the fields a pinhole camera needs.
#[derive(Debug, Clone, PartialEq)]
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
    pub p: [f64; 12],
}

/// `geometry_msgs/msg/TransformStamped`: `child_frame_id` in `header.frame_id`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformStamped {
    /// Stamp and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// The child's origin in the parent frame.
    pub translation: [f64; 3],
    /// The rotation from child to parent, `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

fn read_header(r: &mut CdrReader<'_>) -> Result<Header, CdrError> {
    let sec = r.i32()?;
    let nanosec = r.u32()?;
    Ok(Header {
        stamp: Time { sec, nanosec },
        frame_id: r.string()?,
    })
}

/// The header of a message that starts with one (`Image`, `CameraInfo`), without reading the
/// rest of it.
pub fn decode_header(bytes: &[u8]) -> Result<Header, CdrError> {
    read_header(&mut CdrReader::new(bytes)?)
}

fn write_header(w: &mut CdrWriter, h: &Header) {
    w.i32(h.stamp.sec);
    w.u32(h.stamp.nanosec);
    w.string(&h.frame_id);
}

impl Image {
    /// Decodes a CDR message.
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(bytes)?;
        Ok(Self {
            header: read_header(&mut r)?,
            height: r.u32()?,
            width: r.u32()?,
            encoding: r.string()?,
            is_bigendian: r.u8()? != 0,
            step: r.u32()?,
            data: r.bytes()?.to_vec(),
        })
    }

    /// Encodes as CDR.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        write_header(&mut w, &self.header);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.encoding);
        w.u8(u8::from(self.is_bigendian));
        w.u32(self.step);
        w.bytes(&self.data);
        w.finish()
    }
}

impl CameraInfo {
    /// Decodes a CDR message (binning and region of interest are read and not kept).
    pub fn decode(bytes: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(bytes)?;
        let header = read_header(&mut r)?;
        let height = r.u32()?;
        let width = r.u32()?;
        let distortion_model = r.string()?;
        let n = r.seq_len()?;
        let mut d = Vec::with_capacity(n.min(64));
        for _ in 0..n {
            d.push(r.f64()?);
        }
        let k = r.f64s::<9>()?;
        let rr = r.f64s::<9>()?;
        let p = r.f64s::<12>()?;
        Ok(Self {
            header,
            height,
            width,
            distortion_model,
            d,
            k,
            r: rr,
            p,
        })
    }

    /// Encodes as CDR (binning 0, an empty region of interest).
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        write_header(&mut w, &self.header);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.distortion_model);
        w.u32(self.d.len() as u32);
        for v in self.d.iter().chain(&self.k).chain(&self.r).chain(&self.p) {
            w.f64(*v);
        }
        for _ in 0..2 {
            w.u32(0); // binning_x, binning_y
        }
        for _ in 0..4 {
            w.u32(0); // roi: x_offset, y_offset, height, width
        }
        w.u8(0); // roi.do_rectify
        w.finish()
    }
}

/// Decodes a `tf2_msgs/msg/TFMessage`.
pub fn decode_tf(bytes: &[u8]) -> Result<Vec<TransformStamped>, CdrError> {
    let mut r = CdrReader::new(bytes)?;
    let n = r.seq_len()?;
    let mut out = Vec::with_capacity(n.min(1024));
    for _ in 0..n {
        let header = read_header(&mut r)?;
        let child_frame_id = r.string()?;
        let translation = r.f64s::<3>()?;
        let rotation = r.f64s::<4>()?;
        out.push(TransformStamped {
            header,
            child_frame_id,
            translation,
            rotation,
        });
    }
    Ok(out)
}

/// Encodes a `tf2_msgs/msg/TFMessage`.
pub fn encode_tf(transforms: &[TransformStamped]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.u32(transforms.len() as u32);
    for t in transforms {
        write_header(&mut w, &t.header);
        w.string(&t.child_frame_id);
        for v in t.translation.iter().chain(&t.rotation) {
            w.f64(*v);
        }
    }
    w.finish()
}

const SEPARATOR: &str =
    "================================================================================\n";

const HEADER_MSG: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_MSG: &str = "int32 sec\nuint32 nanosec\n";

/// The `ros2msg` schema of a type the recordings use, as rosbag2 writes it (the type's
/// definition, then each type it uses after a separator line).
pub fn schema(type_name: &str) -> Option<String> {
    let dep = |name: &str, body: &str| format!("{SEPARATOR}MSG: {name}\n{body}");
    let header = dep("std_msgs/Header", HEADER_MSG) + &dep("builtin_interfaces/Time", TIME_MSG);
    Some(match type_name {
        "sensor_msgs/msg/Image" => {
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"
                .to_owned()
                + &header
        }
        "sensor_msgs/msg/CameraInfo" => {
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\nsensor_msgs/RegionOfInterest roi\n"
                .to_owned()
                + &header
                + &dep(
                    "sensor_msgs/RegionOfInterest",
                    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
                )
        }
        "tf2_msgs/msg/TFMessage" => {
            "geometry_msgs/TransformStamped[] transforms\n".to_owned()
                + &dep(
                    "geometry_msgs/TransformStamped",
                    "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
                )
                + &header
                + &dep("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n")
                + &dep("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n")
                + &dep(
                    "geometry_msgs/Quaternion",
                    "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
                )
        }
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header() -> Header {
        Header {
            stamp: Time {
                sec: 12,
                nanosec: 500_000_000,
            },
            frame_id: "camera_color_optical_frame".to_owned(),
        }
    }

    #[test]
    fn messages_round_trip() {
        let image = Image {
            header: header(),
            height: 2,
            width: 3,
            encoding: "rgb8".to_owned(),
            is_bigendian: false,
            step: 9,
            data: (0..18).collect(),
        };
        assert_eq!(Image::decode(&image.encode()).unwrap(), image);
        let info = CameraInfo {
            header: header(),
            height: 480,
            width: 640,
            distortion_model: "plumb_bob".to_owned(),
            d: vec![0.0; 5],
            k: [518.0, 0.0, 325.5, 0.0, 519.0, 253.5, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                518.0, 0.0, 325.5, 0.0, 0.0, 519.0, 253.5, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
        };
        assert_eq!(CameraInfo::decode(&info.encode()).unwrap(), info);
        let tf = vec![TransformStamped {
            header: header(),
            child_frame_id: "base_link".to_owned(),
            translation: [1.0, 2.0, 3.0],
            rotation: [
                0.0,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
            ],
        }];
        assert_eq!(decode_tf(&encode_tf(&tf)).unwrap(), tf);
    }

    /// The layout of an Image by hand: after the 4-byte encapsulation, sec, nanosec, the
    /// frame id's length and bytes, then height at the next multiple of 4.
    #[test]
    fn an_image_header_byte_for_byte() {
        let image = Image {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: "c".to_owned(),
            },
            height: 1,
            width: 1,
            encoding: "mono8".to_owned(),
            is_bigendian: false,
            step: 1,
            data: vec![42],
        };
        let b = image.encode();
        assert_eq!(&b[..4], &[0, 1, 0, 0]);
        assert_eq!(&b[4..12], &[1, 0, 0, 0, 2, 0, 0, 0]);
        assert_eq!(&b[12..18], &[2, 0, 0, 0, b'c', 0]);
        assert_eq!(&b[20..24], &[1, 0, 0, 0]); // height, after 2 bytes of padding
        assert_eq!(*b.last().unwrap(), 42);
    }

    #[test]
    fn time_in_nanoseconds() {
        let t = Time::from_nanos(-1);
        assert_eq!((t.sec, t.nanosec), (-1, 999_999_999));
        assert_eq!(Time::from_nanos(12_500_000_000).nanos(), 12_500_000_000);
    }

    #[test]
    fn schemas_name_their_dependencies() {
        let s = schema("tf2_msgs/msg/TFMessage").unwrap();
        assert!(s.starts_with("geometry_msgs/TransformStamped[] transforms\n"));
        assert!(
            s.contains("MSG: geometry_msgs/Quaternion\n")
                && s.contains("MSG: builtin_interfaces/Time\n")
        );
        assert!(schema("std_msgs/msg/Bool").is_none());
    }
}
