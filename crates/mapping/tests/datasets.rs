//! RGB-D dataset loaders: the real Kinect sample, and small TUM and Replica datasets written
//! by the test, with the broken inputs a real sensor log has.

use std::path::{Path, PathBuf};

use image::{ImageBuffer, Luma, Rgb, RgbImage};
use oon_mapping::{Layout, RgbdDataset, RgbdSource};

fn kinect() -> PathBuf {
    oon_config::data_dir().join("rgbd-kinect-5frames")
}

#[test]
fn the_real_kinect_frames_load_with_sensible_depth() {
    let d = RgbdDataset::open(&kinect()).expect("opens");
    assert_eq!(d.layout(), Layout::Folder);
    assert_eq!(d.len(), 5);
    let k = d.intrinsics();
    assert_eq!((k.width, k.height, k.fx), (640, 480, 518.0));
    for i in 0..d.len() {
        let f = d.frame(i).expect("loads");
        assert_eq!(f.rgb.len(), 640 * 480);
        let mut valid: Vec<f32> = f.depth_m.iter().copied().filter(|&x| x > 0.0).collect();
        assert!(
            valid.len() > 640 * 480 / 2,
            "frame {i}: {} valid depths",
            valid.len()
        );
        valid.sort_by(f32::total_cmp);
        let median = valid[valid.len() / 2];
        assert!(
            (0.5..6.0).contains(&median),
            "frame {i}: median depth {median} m"
        );
    }
}

fn write_png_rgb(file: &Path, w: u32, h: u32) {
    RgbImage::from_fn(w, h, |u, v| Rgb([u as u8, v as u8, 7]))
        .save(file)
        .expect("writes");
}

fn write_png_depth(file: &Path, w: u32, h: u32, value: u16) {
    ImageBuffer::<Luma<u16>, Vec<u16>>::from_fn(w, h, |u, _| {
        Luma([if u == 0 { 0 } else { value }])
    })
    .save(file)
    .expect("writes");
}

#[test]
fn tum_pairs_streams_by_time_and_reports_bad_poses_per_frame() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir_all(d.join("rgb")).expect("dir");
    std::fs::create_dir_all(d.join("depth")).expect("dir");
    std::fs::write(
        d.join("camera.toml"),
        "width = 4\nheight = 3\nfx = 5.0\nfy = 5.0\ncx = 1.5\ncy = 1.0\ndepth_scale = 5000.0\n",
    )
    .expect("writes");
    let mut rgb = String::from("# color images\n");
    let mut depth = String::from("# depth\n");
    for (i, t) in [10.0f64, 10.1, 10.2, 10.3].iter().enumerate() {
        write_png_rgb(&d.join(format!("rgb/{i}.png")), 4, 3);
        rgb += &format!("{:.4} rgb/{i}.png\n", t + 0.005);
        if i != 2 {
            write_png_depth(&d.join(format!("depth/{i}.png")), 4, 3, 10000);
        }
        depth += &format!("{t:.4} depth/{i}.png\n");
    }
    std::fs::write(d.join("rgb.txt"), rgb).expect("writes");
    std::fs::write(d.join("depth.txt"), depth).expect("writes");
    std::fs::write(
        d.join("groundtruth.txt"),
        "# timestamp tx ty tz qx qy qz qw\n\
         10.001 1 2 3 0 0 0 1\n\
         10.101 1 2 3 nan 0 0 1\n\
         10.201 1 2 3 0 0 0 1\n\
         10.301 1 2 3 0 0 0.5 0.5\n",
    )
    .expect("writes");
    let ds = RgbdDataset::open_tum(d).expect("opens");
    assert_eq!(ds.len(), 4);
    let f = ds.frame(0).expect("frame 0");
    assert_eq!(f.depth_m[0], 0.0, "no reading stays 0");
    assert!((f.depth_m[1] - 2.0).abs() < 1e-6, "10000 / 5000 = 2 m");
    assert_eq!(f.world_from_camera.translation.x, 1.0);
    let bad_pose = ds.frame(1).expect_err("NaN pose").to_string();
    assert!(
        bad_pose.contains("groundtruth.txt") && bad_pose.contains("10.1010"),
        "{bad_pose}"
    );
    let missing = ds.frame(2).expect_err("missing depth").to_string();
    assert!(missing.contains("2.png"), "{missing}");
    let non_unit = ds.frame(3).expect_err("non-unit quaternion").to_string();
    assert!(non_unit.contains("quaternion"), "{non_unit}");
}

#[test]
fn replica_reads_trajectory_matrices_and_rejects_broken_ones() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir_all(d.join("results")).expect("dir");
    std::fs::write(
        d.join("cam_params.json"),
        r#"{"camera": {"w": 4, "h": 3, "fx": 5.0, "fy": 5.0, "cx": 1.5, "cy": 1.0, "scale": 6553.5}}"#,
    )
    .expect("writes");
    for i in 0..3 {
        let rgb = RgbImage::from_fn(4, 3, |_, _| Rgb([200, 10, 10]));
        rgb.save(d.join(format!("results/frame{i:06}.jpg")))
            .expect("jpg");
        write_png_depth(&d.join(format!("results/depth{i:06}.png")), 4, 3, 6554);
    }
    std::fs::write(
        d.join("traj.txt"),
        "0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n\
         1 0 0 0 0 1 0 0 0 0 1\n\
         2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1\n",
    )
    .expect("writes");
    let ds = RgbdDataset::open_replica(d).expect("opens");
    assert_eq!(ds.len(), 3);
    let f = ds.frame(0).expect("frame 0");
    let p = f.world_from_camera;
    assert!((p.translation - glam::Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
    // Column 0 of the matrix is where the camera's x axis points: world +y.
    assert!((p.transform_vector(glam::Vec3::X) - glam::Vec3::Y).length() < 1e-5);
    assert!((f.depth_m[1] - 1.0).abs() < 1e-3);
    assert!(f.rgb[5][0] > 150, "the JPEG's red survives");
    let short = ds.frame(1).expect_err("11 numbers").to_string();
    assert!(
        short.contains("traj.txt") && short.contains("line 2") && short.contains("16"),
        "{short}"
    );
    let scaled = ds.frame(2).expect_err("not a rotation").to_string();
    assert!(scaled.contains("determinant"), "{scaled}");
}

#[test]
fn a_wrong_sized_image_and_a_bad_camera_file_are_clear_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir_all(d.join("color")).expect("dir");
    std::fs::create_dir_all(d.join("depth")).expect("dir");
    std::fs::write(
        d.join("camera.toml"),
        "width = 4\nheight = 3\nfx = 5.0\nfy = 5.0\ncx = 1.5\ncy = 1.0\ndepth_scale = 1000.0\n",
    )
    .expect("writes");
    std::fs::write(d.join("pose.txt"), "0 0 0 0 0 0 1\n").expect("writes");
    write_png_rgb(&d.join("color/1.png"), 5, 3);
    std::fs::write(d.join("depth/1.pgm"), b"P5\n4 3\n65535\n").expect("writes");
    let ds = RgbdDataset::open_folder(d).expect("opens");
    let e = ds.frame(0).expect_err("wrong size").to_string();
    assert!(e.contains("1.png") && e.contains("5×3"), "{e}");
    write_png_rgb(&d.join("color/1.png"), 4, 3);
    let e = ds.frame(0).expect_err("truncated PGM").to_string();
    assert!(e.contains("1.pgm") && e.contains("bytes"), "{e}");

    std::fs::write(
        d.join("camera.toml"),
        "width = 4\nheight = 3\nfx = -5.0\nfy = 5.0\ncx = 1.5\ncy = 1.0\ndepth_scale = 1000.0\n",
    )
    .expect("writes");
    let e = RgbdDataset::open_folder(d)
        .expect_err("negative focal length")
        .to_string();
    assert!(e.contains("camera.toml") && e.contains("fx"), "{e}");
}
