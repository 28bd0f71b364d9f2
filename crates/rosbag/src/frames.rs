//! ROS 2 camera messages made into a posed RGB-D frame: the pinhole camera of a
//! `CameraInfo`, the colour and depth pixels of `Image`s, the pose of a `tf` lookup. Pure:
//! shared by the recording reader ([`crate::BagSource`]) and a live node.

use glam::Quat;
use oon_geom::{PinholeIntrinsics, Pose};
use oon_mapping::RgbdFrame;

use crate::msgs::{CameraInfo, Image};
use crate::tf::Rigid;

/// The colour encodings read (REP 118 names).
pub const COLOUR_ENCODINGS: [&str; 4] = ["rgb8", "bgr8", "rgba8", "bgra8"];
/// The depth encodings read: millimetres as `16UC1` (or `mono16`), metres as `32FC1`.
pub const DEPTH_ENCODINGS: [&str; 2] = ["16UC1", "32FC1"];

/// The pinhole camera of a `CameraInfo` (`k`'s fx, fy, cx, cy and the size).
pub fn intrinsics_of(info: &CameraInfo) -> Result<PinholeIntrinsics, String> {
    let [fx, _, cx, _, fy, cy, ..] = info.k;
    if !(fx > 0.0 && fy > 0.0 && info.width > 0 && info.height > 0) {
        return Err(format!(
            "camera info k = {:?}, {} × {} is not a pinhole camera",
            info.k, info.width, info.height
        ));
    }
    Ok(PinholeIntrinsics {
        width: info.width,
        height: info.height,
        fx: fx as f32,
        fy: fy as f32,
        cx: cx as f32,
        cy: cy as f32,
    })
}

/// A `tf` lookup as a pose (single precision): a rotation already unit within `f32`'s
/// precision is kept as it is (renormalising would only move its last bits).
pub fn pose_of(r: &Rigid) -> Result<Pose, String> {
    let q = Quat::from_xyzw(
        r.rotation.x as f32,
        r.rotation.y as f32,
        r.rotation.z as f32,
        r.rotation.w as f32,
    );
    let t = r.translation.as_vec3();
    if q.is_finite() && t.is_finite() && (q.length() - 1.0).abs() <= 4.0 * f32::EPSILON {
        Ok(Pose::new(q, t))
    } else {
        Pose::try_new(q, t).map_err(|e| format!("pose: {e}"))
    }
}

/// Whether `img` holds `bpp` bytes for each of its pixels.
fn check_rows(img: &Image, bpp: usize) -> Result<(), String> {
    let rows_fit = (img.step as usize) >= img.width as usize * bpp;
    if !rows_fit || img.data.len() < img.step as usize * img.height as usize {
        Err(format!(
            "{} image: {} bytes for {} rows of step {}",
            img.encoding,
            img.data.len(),
            img.height,
            img.step
        ))
    } else {
        Ok(())
    }
}

/// A colour image's pixels, row-major RGB.
pub fn colour_pixels(img: &Image) -> Result<Vec<[u8; 3]>, String> {
    let bpp = match img.encoding.as_str() {
        "rgb8" | "bgr8" => 3,
        "rgba8" | "bgra8" => 4,
        other => {
            return Err(format!(
                "colour encoding {other} is not supported ({})",
                COLOUR_ENCODINGS.join(", ")
            ));
        }
    };
    check_rows(img, bpp)?;
    let bgr = img.encoding.starts_with('b');
    let (w, step) = (img.width as usize, img.step as usize);
    Ok((0..w * img.height as usize)
        .map(|p| {
            let o = (p / w) * step + (p % w) * bpp;
            let px = &img.data[o..o + 3];
            if bgr {
                [px[2], px[1], px[0]]
            } else {
                [px[0], px[1], px[2]]
            }
        })
        .collect())
}

/// A depth image in metres (0: no reading; NaN, infinities and negatives read as none).
pub fn depth_metres(img: &Image) -> Result<Vec<f32>, String> {
    let (w, step) = (img.width as usize, img.step as usize);
    let n = w * img.height as usize;
    match img.encoding.as_str() {
        "16UC1" | "mono16" => {
            check_rows(img, 2)?;
            Ok((0..n)
                .map(|p| {
                    let o = (p / w) * step + (p % w) * 2;
                    let b = [img.data[o], img.data[o + 1]];
                    let v = if img.is_bigendian {
                        u16::from_be_bytes(b)
                    } else {
                        u16::from_le_bytes(b)
                    };
                    f32::from(v) / 1000.0
                })
                .collect())
        }
        "32FC1" => {
            check_rows(img, 4)?;
            Ok((0..n)
                .map(|p| {
                    let o = (p / w) * step + (p % w) * 4;
                    let b = [
                        img.data[o],
                        img.data[o + 1],
                        img.data[o + 2],
                        img.data[o + 3],
                    ];
                    let v = if img.is_bigendian {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    };
                    if v.is_finite() && v > 0.0 { v } else { 0.0 }
                })
                .collect())
        }
        other => Err(format!(
            "depth encoding {other} is not supported ({})",
            DEPTH_ENCODINGS.join(", ")
        )),
    }
}

/// The frame of a colour image and the depth image registered to it, seen by camera `k` from
/// `world_from_camera` at `time_s`. Both images must be the camera's size.
pub fn frame_of(
    colour: &Image,
    depth: &Image,
    k: PinholeIntrinsics,
    world_from_camera: Pose,
    time_s: f64,
) -> Result<RgbdFrame, String> {
    for (what, img) in [("colour", colour), ("depth", depth)] {
        if (img.width, img.height) != (k.width, k.height) {
            return Err(format!(
                "{what} image is {} × {}, the camera {} × {} (depth must be registered to colour)",
                img.width, img.height, k.width, k.height
            ));
        }
    }
    Ok(RgbdFrame {
        intrinsics: k,
        world_from_camera,
        rgb: colour_pixels(colour)?.into(),
        depth_m: depth_metres(depth)?.into(),
        time_s,
    })
}
