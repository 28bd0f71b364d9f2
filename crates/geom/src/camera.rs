//! Pinhole camera intrinsics and depth back-projection.

use glam::{Mat3A, Vec2, Vec3, Vec3A};
use serde::{Deserialize, Serialize};

use crate::pose::Pose;

/// A pinhole camera without distortion, in pixels, with the convention of OpenCV and of the
/// TUM / Replica intrinsics files: pixel (u, v) has integer coordinates at its centre, and its
/// ray goes through `((u - cx) / fx, (v - cy) / fy, 1)` in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f32,
    /// Focal length along y, pixels.
    pub fy: f32,
    /// Principal point x, pixels.
    pub cx: f32,
    /// Principal point y, pixels.
    pub cy: f32,
}

impl PinholeIntrinsics {
    /// A camera with square pixels and the principal point at the image centre, from its
    /// horizontal field of view in degrees.
    pub fn from_hfov(width: u32, height: u32, hfov_deg: f32) -> Self {
        let fx = (width as f32 / 2.0) / (hfov_deg.to_radians() / 2.0).tan();
        Self {
            width,
            height,
            fx,
            fy: fx,
            cx: (width as f32 - 1.0) / 2.0,
            cy: (height as f32 - 1.0) / 2.0,
        }
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The direction (z = 1) of the ray through pixel `(u, v)`, in the camera frame.
    pub fn pixel_ray(&self, u: f32, v: f32) -> Vec3 {
        Vec3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }

    /// The point in the camera frame seen at pixel `(u, v)` with depth `depth` (metres along
    /// the optical axis, not along the ray).
    pub fn unproject(&self, u: f32, v: f32, depth: f32) -> Vec3 {
        self.pixel_ray(u, v) * depth
    }

    /// The pixel a camera-frame point projects to, or `None` behind the camera.
    pub fn project(&self, point_in_camera: Vec3) -> Option<Vec2> {
        if point_in_camera.z <= 0.0 {
            return None;
        }
        Some(Vec2::new(
            self.fx * point_in_camera.x / point_in_camera.z + self.cx,
            self.fy * point_in_camera.y / point_in_camera.z + self.cy,
        ))
    }
}

/// What [`backproject_depth`] did with each pixel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BackprojectStats {
    /// Pixels turned into points.
    pub kept: usize,
    /// Pixels skipped for NaN, infinite, zero or negative depth (sensor holes).
    pub invalid: usize,
    /// Pixels skipped for depth outside `[depth_min, depth_max]`.
    pub out_of_range: usize,
}

/// Pixels with depth to world points for one posed camera: the rotation as a matrix and the
/// intrinsics' divisions done once, for back-projection's inner loops. Agrees with
/// `world_from_camera.transform_point(intrinsics.unproject(u, v, depth))` up to rounding.
#[derive(Debug, Clone, Copy)]
pub struct DepthToWorld {
    world_from_camera_rot: Mat3A,
    camera_in_world: Vec3A,
    inv_fx: f32,
    inv_fy: f32,
    cx: f32,
    cy: f32,
}

impl DepthToWorld {
    /// For a camera with `intrinsics` at `world_from_camera`.
    pub fn new(intrinsics: &PinholeIntrinsics, world_from_camera: &Pose) -> Self {
        Self {
            world_from_camera_rot: Mat3A::from(world_from_camera.rotation_matrix()),
            camera_in_world: world_from_camera.translation.into(),
            inv_fx: 1.0 / intrinsics.fx,
            inv_fy: 1.0 / intrinsics.fy,
            cx: intrinsics.cx,
            cy: intrinsics.cy,
        }
    }

    /// The world point seen at pixel `(u, v)` at `depth` metres along the optical axis.
    #[inline]
    pub fn point_in_world(&self, u: u32, v: u32, depth: f32) -> Vec3 {
        let ray_in_camera = Vec3A::new(
            (u as f32 - self.cx) * self.inv_fx,
            (v as f32 - self.cy) * self.inv_fy,
            1.0,
        );
        (self.world_from_camera_rot * (ray_in_camera * depth) + self.camera_in_world).into()
    }
}

/// Back-projects a depth image (metres, row-major, `intrinsics.width × height`) into world
/// points. `mask`, when given, selects the pixels to use (same layout). Pixels with NaN,
/// non-positive or out-of-range depth are skipped and counted, never turned into points.
///
/// Returns `None` when `depth` or `mask` does not have one value per pixel.
pub fn backproject_depth(
    depth: &[f32],
    mask: Option<&[bool]>,
    intrinsics: &PinholeIntrinsics,
    world_from_camera: &Pose,
    depth_range: (f32, f32),
) -> Option<(Vec<Vec3>, BackprojectStats)> {
    let n = intrinsics.pixel_count();
    if depth.len() != n || mask.is_some_and(|m| m.len() != n) {
        return None;
    }
    let (depth_min, depth_max) = depth_range;
    let mut stats = BackprojectStats::default();
    let mut points_in_world = Vec::new();
    let w = intrinsics.width as usize;
    for (i, &z) in depth.iter().enumerate() {
        if mask.is_some_and(|m| !m[i]) {
            continue;
        }
        if !z.is_finite() || z <= 0.0 {
            stats.invalid += 1;
            continue;
        }
        if z < depth_min || z > depth_max {
            stats.out_of_range += 1;
            continue;
        }
        let (u, v) = ((i % w) as f32, (i / w) as f32);
        let point_in_camera = intrinsics.unproject(u, v, z);
        points_in_world.push(world_from_camera.transform_point(point_in_camera));
        stats.kept += 1;
    }
    Some((points_in_world, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn depth_to_world_agrees_with_unproject_then_transform(
            pixel in 0u32..(640 * 480),
            z in 0.1f32..8.0,
            yaw in -3.2f32..3.2,
            pitch in -1.0f32..1.0,
            t in proptest::array::uniform3(-20f32..20.0),
        ) {
            let k = PinholeIntrinsics { width: 640, height: 480, fx: 518.0, fy: 519.0, cx: 325.5, cy: 253.5 };
            let pose = Pose::new(
                glam::Quat::from_euler(glam::EulerRot::ZYX, yaw, pitch, 0.3),
                Vec3::from(t),
            );
            let (u, v) = (pixel % 640, pixel / 640);
            let want = pose.transform_point(k.unproject(u as f32, v as f32, z));
            let got = DepthToWorld::new(&k, &pose).point_in_world(u, v, z);
            prop_assert!((want - got).length() < 1e-5 * (1.0 + want.length()), "{want} vs {got}");
        }

        #[test]
        fn project_inverts_unproject(u in 0f32..639.0, v in 0f32..479.0, z in 0.1f32..8.0) {
            let k = PinholeIntrinsics { width: 640, height: 480, fx: 518.0, fy: 519.0, cx: 325.5, cy: 253.5 };
            let px = k.project(k.unproject(u, v, z)).expect("in front");
            prop_assert!((px.x - u).abs() < 1e-2 && (px.y - v).abs() < 1e-2);
        }
    }

    #[test]
    fn skips_holes_and_counts_them() {
        let k = PinholeIntrinsics::from_hfov(4, 1, 90.0);
        let depth = [1.0, f32::NAN, 0.0, 9.0];
        let (pts, stats) =
            backproject_depth(&depth, None, &k, &Pose::IDENTITY, (0.1, 5.0)).expect("sizes match");
        assert_eq!(pts.len(), 1);
        assert_eq!(
            stats,
            BackprojectStats {
                kept: 1,
                invalid: 2,
                out_of_range: 1
            }
        );
        assert!(pts.iter().all(|p| p.is_finite()));
    }

    #[test]
    fn hfov_gives_expected_focal_length() {
        let k = PinholeIntrinsics::from_hfov(320, 240, 90.0);
        assert!((k.fx - 160.0).abs() < 1e-3);
        assert!(backproject_depth(&[1.0; 3], None, &k, &Pose::IDENTITY, (0.1, 5.0)).is_none());
    }
}
