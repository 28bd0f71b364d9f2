//! Posed RGB-D frames written as a rosbag2 MCAP recording, in the form `map --bag` reads and
//! a ROS 2 camera and localisation publish: per frame a `sensor_msgs/msg/CameraInfo`, the
//! colour image (`rgb8`), the depth image registered to it (`16UC1`, millimetres, 0 = no
//! reading) and the camera's pose as a `tf2_msgs/msg/TFMessage` on `/tf` (world frame →
//! camera optical frame), all stamped with the frame's time (frames of one time 1 ns apart,
//! since `tf` holds one pose of a frame per stamp). Written under a temporary name and
//! renamed.

use std::io::BufWriter;
use std::path::Path;

use oon_config::RosConfig;
use oon_mapping::RgbdSource;

use crate::bag::BagError;
use crate::msgs::{CameraInfo, Header, Image, Time, TransformStamped, encode_tf, schema};

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    /// Frames written.
    pub frames: usize,
    /// Frames the source could not give (skipped).
    pub skipped: usize,
}

/// Writes `source`'s frames to `out` with the topics and frames of `cfg`'s `record_*`
/// fields; `progress(done)` after each frame.
pub fn write_bag(
    source: &dyn RgbdSource,
    out: &Path,
    cfg: &RosConfig,
    mut progress: impl FnMut(usize),
) -> Result<Written, BagError> {
    let io = |e: std::io::Error| BagError::Io {
        path: out.to_owned(),
        source: e,
    };
    let mc = |e: mcap::McapError| BagError::Mcap {
        path: out.to_owned(),
        reason: e.to_string(),
    };
    let part = out.with_extension("mcap.part");
    let file = std::fs::File::create(&part).map_err(io)?;
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library("openobject-nav")
        .compression(None)
        .create(BufWriter::new(file))
        .map_err(mc)?;
    let mut channel = |ty: &str, topic: &str| -> Result<u16, BagError> {
        let text = schema(ty).unwrap_or_default();
        let s = w.add_schema(ty, "ros2msg", text.as_bytes()).map_err(mc)?;
        w.add_channel(s, topic, "cdr", &Default::default())
            .map_err(mc)
    };
    let info_ch = channel("sensor_msgs/msg/CameraInfo", &cfg.record_camera_info_topic)?;
    let rgb_ch = channel("sensor_msgs/msg/Image", &cfg.record_rgb_topic)?;
    let depth_ch = channel("sensor_msgs/msg/Image", &cfg.record_depth_topic)?;
    let tf_ch = channel("tf2_msgs/msg/TFMessage", "/tf")?;
    let k = source.intrinsics();
    let (mut frames, mut skipped, mut seq) = (0usize, 0usize, 0u32);
    let mut last_stamp_ns = i64::MIN;
    for i in 0..source.len() {
        let frame = match source.frame(i) {
            Ok(f) => f,
            Err(e) => {
                tracing::warn!(frame = i, error = %e, "frame not written");
                skipped += 1;
                progress(i + 1);
                continue;
            }
        };
        // tf holds one pose of a frame per stamp: frames taken at one time (the simulator
        // looks around in no time) are stamped 1 ns apart.
        let stamp_ns = ((frame.time_s * 1e9).round() as i64).max(last_stamp_ns.saturating_add(1));
        last_stamp_ns = stamp_ns;
        let header = |frame_id: &str| Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: frame_id.to_owned(),
        };
        let camera = &cfg.record_camera_frame;
        let (fx, fy, cx, cy) = (
            f64::from(k.fx),
            f64::from(k.fy),
            f64::from(k.cx),
            f64::from(k.cy),
        );
        let info = CameraInfo {
            header: header(camera),
            height: k.height,
            width: k.width,
            distortion_model: "plumb_bob".to_owned(),
            d: vec![0.0; 5],
            k: [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        };
        let rgb = Image {
            header: header(camera),
            height: k.height,
            width: k.width,
            encoding: "rgb8".to_owned(),
            is_bigendian: false,
            step: k.width * 3,
            data: frame.rgb.iter().flatten().copied().collect(),
        };
        let depth = Image {
            header: header(camera),
            height: k.height,
            width: k.width,
            encoding: "16UC1".to_owned(),
            is_bigendian: false,
            step: k.width * 2,
            data: frame
                .depth_m
                .iter()
                .flat_map(|&d| {
                    let mm = if d.is_finite() && d > 0.0 {
                        (d * 1000.0).round().min(65535.0) as u16
                    } else {
                        0
                    };
                    mm.to_le_bytes()
                })
                .collect(),
        };
        let p = frame.world_from_camera;
        let tf = TransformStamped {
            header: header(&cfg.record_world_frame),
            child_frame_id: camera.clone(),
            translation: p.translation.as_dvec3().to_array(),
            rotation: [
                f64::from(p.rotation.x),
                f64::from(p.rotation.y),
                f64::from(p.rotation.z),
                f64::from(p.rotation.w),
            ],
        };
        let log_time = stamp_ns.max(0) as u64;
        for (ch, data) in [
            (tf_ch, encode_tf(&[tf])),
            (info_ch, info.encode()),
            (rgb_ch, rgb.encode()),
            (depth_ch, depth.encode()),
        ] {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: seq,
                    log_time,
                    publish_time: log_time,
                },
                &data,
            )
            .map_err(mc)?;
            seq += 1;
        }
        frames += 1;
        progress(i + 1);
    }
    w.finish().map_err(mc)?;
    drop(w);
    std::fs::rename(&part, out).map_err(io)?;
    Ok(Written { frames, skipped })
}
