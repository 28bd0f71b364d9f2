//! rosbag2 MCAP recordings written and read back, and the bags a mapping run must refuse or
//! partly skip: no depth topic, an unknown encoding, a frame without a pose, a truncated file.

use std::path::Path;

use oon_config::RosConfig;
use oon_config::files::FileError;
use oon_geom::{PinholeIntrinsics, Pose};
use oon_mapping::{RgbdFrame, RgbdSource};
use oon_rosbag::msgs::{CameraInfo, Header, Image, Time, TransformStamped, encode_tf, schema};
use oon_rosbag::{BagError, BagSource, write_bag};

const K: PinholeIntrinsics = PinholeIntrinsics {
    width: 4,
    height: 3,
    fx: 3.0,
    fy: 3.0,
    cx: 2.0,
    cy: 1.5,
};

/// Three synthetic frames a second apart, the camera moving along x and turning.
struct Frames;

impl RgbdSource for Frames {
    fn len(&self) -> usize {
        3
    }
    fn intrinsics(&self) -> PinholeIntrinsics {
        K
    }
    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError> {
        let n = (K.width * K.height) as usize;
        Ok(RgbdFrame {
            intrinsics: K,
            world_from_camera: Pose::new(
                glam::Quat::from_rotation_y(0.3 * i as f32),
                glam::Vec3::new(i as f32 * 0.5, 0.25, 1.1),
            ),
            rgb: (0..n)
                .map(|p| [p as u8, (10 * i) as u8, 200])
                .collect::<Vec<_>>()
                .into(),
            depth_m: (0..n)
                .map(|p| if p == 0 { 0.0 } else { 1.0 + 0.001 * p as f32 })
                .collect::<Vec<_>>()
                .into(),
            time_s: 10.0 + i as f64,
        })
    }
}

#[test]
fn frames_written_read_back_bit_for_bit() {
    let dir = tempfile::tempdir().expect("ok");
    let file = dir.path().join("run.mcap");
    let cfg = RosConfig::default();
    let w = write_bag(&Frames, &file, &cfg, |_| {}).expect("ok");
    assert_eq!((w.frames, w.skipped), (3, 0));
    assert!(!dir.path().join("run.mcap.part").exists());
    let bag = BagSource::open(&file, &cfg).expect("ok");
    assert_eq!(bag.topics[0], cfg.record_rgb_topic);
    assert_eq!(bag.len(), 3);
    assert_eq!(bag.intrinsics(), K);
    for i in 0..3 {
        let (a, b) = (Frames.frame(i).expect("ok"), bag.frame(i).expect("ok"));
        assert_eq!(a.rgb, b.rgb);
        assert_eq!(a.depth_m, b.depth_m);
        assert_eq!(a.world_from_camera, b.world_from_camera);
        assert_eq!(a.time_s, b.time_s);
    }
}

/// Writes a bag by hand: each (topic, type, stamp ns, CDR bytes).
fn write_raw(file: &Path, messages: &[(&str, &str, i64, Vec<u8>)]) {
    let f = std::fs::File::create(file).expect("ok");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(f)).expect("ok");
    let mut channels = std::collections::BTreeMap::new();
    for (seq, (topic, ty, stamp, data)) in messages.iter().enumerate() {
        let id = *channels.entry(*topic).or_insert_with(|| {
            let s = w
                .add_schema(ty, "ros2msg", schema(ty).unwrap_or_default().as_bytes())
                .expect("ok");
            w.add_channel(s, topic, "cdr", &Default::default())
                .expect("ok")
        });
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: seq as u32,
            log_time: *stamp as u64,
            publish_time: *stamp as u64,
        };
        w.write_to_known_channel(&header, data).expect("ok");
    }
    w.finish().expect("ok");
}

fn header(stamp: i64, frame: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp),
        frame_id: frame.to_owned(),
    }
}

fn image(stamp: i64, encoding: &str, bytes_per_pixel: u32) -> Vec<u8> {
    Image {
        header: header(stamp, "cam"),
        height: K.height,
        width: K.width,
        encoding: encoding.to_owned(),
        is_bigendian: false,
        step: K.width * bytes_per_pixel,
        data: vec![1; (K.width * K.height * bytes_per_pixel) as usize],
    }
    .encode()
}

fn info(stamp: i64) -> Vec<u8> {
    CameraInfo {
        header: header(stamp, "cam"),
        height: K.height,
        width: K.width,
        distortion_model: "plumb_bob".to_owned(),
        d: vec![],
        k: [3.0, 0.0, 2.0, 0.0, 3.0, 1.5, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [0.0; 12],
    }
    .encode()
}

fn tf(stamp: i64) -> Vec<u8> {
    encode_tf(&[TransformStamped {
        header: header(stamp, "map"),
        child_frame_id: "cam".to_owned(),
        translation: [1.0, 2.0, 1.0],
        rotation: [0.0, 0.0, 0.0, 1.0],
    }])
}

const IMG: &str = "sensor_msgs/msg/Image";
const INFO: &str = "sensor_msgs/msg/CameraInfo";
const TF: &str = "tf2_msgs/msg/TFMessage";

#[test]
fn a_bag_without_depth_names_what_it_has() {
    let dir = tempfile::tempdir().expect("ok");
    let file = dir.path().join("nodepth.mcap");
    write_raw(
        &file,
        &[
            ("/tf", TF, 0, tf(0)),
            ("/info", INFO, 0, info(0)),
            ("/rgb", IMG, 0, image(0, "rgb8", 3)),
        ],
    );
    let e = BagSource::open(&file, &RosConfig::default())
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("nodepth.mcap")
            && e.contains("no depth image")
            && e.contains("/rgb (sensor_msgs/msg/Image)"),
        "{e}"
    );
}

#[test]
fn an_unknown_encoding_and_a_frame_without_pose_are_skipped_and_said() {
    let dir = tempfile::tempdir().expect("ok");
    let file = dir.path().join("mixed.mcap");
    let s = 1_000_000_000;
    write_raw(
        &file,
        &[
            ("/tf", TF, 0, tf(0)),
            ("/info", INFO, 0, info(0)),
            ("/rgb", IMG, 0, image(0, "rgb8", 3)),
            ("/depth", IMG, 0, image(0, "16UC1", 2)),
            // A malformed tf message: skipped, the rest read.
            ("/tf", TF, s / 2, vec![0, 1, 0, 0, 9]),
            // A second later, the depth in an encoding not decoded, on another topic.
            ("/tf", TF, s, tf(s)),
            ("/rgb", IMG, s, image(s, "rgb8", 3)),
            ("/depth2", IMG, s, image(s, "yuv422", 2)),
            // Three seconds in: the last tf is two seconds old.
            ("/rgb", IMG, 3 * s, image(3 * s, "rgb8", 3)),
            ("/depth", IMG, 3 * s, image(3 * s, "16UC1", 2)),
        ],
    );
    let mut cfg = RosConfig::default();
    let bag = BagSource::open(&file, &cfg).expect("ok");
    assert_eq!(bag.len(), 3);
    assert_eq!(bag.frames_without_pose(), 1);
    let f0 = bag.frame(0).expect("ok");
    assert_eq!(f0.depth_m[0], 0.257); // bytes 1, 1: 257 mm
    assert_eq!(
        f0.world_from_camera.translation,
        glam::Vec3::new(1.0, 2.0, 1.0)
    );
    let e = bag.frame(2).expect_err("an error").to_string();
    assert!(
        e.contains("mixed.mcap") && e.contains("frame 2") && e.contains("no pose of \"cam\""),
        "{e}"
    );
    // The second colour image has no depth on /depth within the tolerance.
    assert!(
        bag.frame(1)
            .expect_err("an error")
            .to_string()
            .contains("no depth image on /depth")
    );
    // Named, the yuv422 topic is read and its encoding refused by name.
    cfg.depth_topic = "/depth2".to_owned();
    let bag = BagSource::open(&file, &cfg).expect("ok");
    let e = bag.frame(1).expect_err("an error").to_string();
    assert!(
        e.contains("depth encoding yuv422 is not supported (16UC1, 32FC1)"),
        "{e}"
    );
    // A topic named that the bag lacks.
    cfg.depth_topic = "/nope".to_owned();
    let e = BagSource::open(&file, &cfg)
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("no topic /nope"), "{e}");
}

#[test]
fn a_truncated_or_foreign_file_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("ok");
    let file = dir.path().join("run.mcap");
    write_bag(&Frames, &file, &RosConfig::default(), |_| {}).expect("ok");
    let bytes = std::fs::read(&file).expect("ok");
    std::fs::write(&file, &bytes[..bytes.len() / 2]).expect("ok");
    let e = BagSource::open(&file, &RosConfig::default())
        .err()
        .expect("refused");
    assert!(matches!(e, BagError::Mcap { .. }), "{e}");
    assert!(
        e.to_string().contains("run.mcap: not a readable MCAP file"),
        "{e}"
    );
    std::fs::write(&file, b"not a bag").expect("ok");
    assert!(matches!(
        BagSource::open(&file, &RosConfig::default()),
        Err(BagError::Mcap { .. })
    ));
    assert!(matches!(
        BagSource::open(&dir.path().join("missing.mcap"), &RosConfig::default()),
        Err(BagError::Io { .. })
    ));
}
