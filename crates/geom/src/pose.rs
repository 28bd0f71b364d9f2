//! Rigid transforms (SE(3)), named by their frames.

use glam::{Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

/// Why a pose was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// A component is NaN or infinite.
    #[error("pose has a non-finite component")]
    NonFinite,
    /// The quaternion's norm is too far from 1 to be a rotation.
    #[error("quaternion norm {norm} is not 1 (tolerance {tolerance})")]
    NonUnitQuaternion {
        /// The norm found.
        norm: f32,
        /// The tolerance allowed.
        tolerance: f32,
    },
}

/// A rigid transform `target_from_source`: rotation then translation.
///
/// Name every value by its frames: `let world_from_camera: Pose = …;
/// let point_in_world = world_from_camera.transform_point(point_in_camera);`
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Rotation part (unit quaternion).
    pub rotation: Quat,
    /// Translation part: the source frame's origin expressed in the target frame.
    pub translation: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rotation: Quat::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// Largest deviation of a quaternion's norm from 1 that [`Pose::try_new`] accepts.
    pub const QUATERNION_NORM_TOLERANCE: f32 = 1e-3;

    /// A pose from an already-normalised rotation and a translation.
    pub fn new(rotation: Quat, translation: Vec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pose from untrusted values (a file, a sensor): rejects NaN/inf and quaternions whose
    /// norm is not 1 within [`Pose::QUATERNION_NORM_TOLERANCE`]; renormalises the rest.
    pub fn try_new(rotation: Quat, translation: Vec3) -> Result<Self, PoseError> {
        if !rotation.is_finite() || !translation.is_finite() {
            return Err(PoseError::NonFinite);
        }
        let norm = rotation.length();
        if (norm - 1.0).abs() > Self::QUATERNION_NORM_TOLERANCE {
            return Err(PoseError::NonUnitQuaternion {
                norm,
                tolerance: Self::QUATERNION_NORM_TOLERANCE,
            });
        }
        Ok(Self::new(rotation / norm, translation))
    }

    /// A pose from the TUM line order `tx ty tz qx qy qz qw`.
    pub fn from_tum(v: [f32; 7]) -> Result<Self, PoseError> {
        Self::try_new(
            Quat::from_xyzw(v[3], v[4], v[5], v[6]),
            Vec3::new(v[0], v[1], v[2]),
        )
    }

    /// A pose from a rotation matrix and translation (e.g. a row of a `traj.txt`). The
    /// matrix is orthonormalised through its quaternion.
    pub fn from_rotation_matrix(rotation: Mat3, translation: Vec3) -> Result<Self, PoseError> {
        if !rotation.is_finite() {
            return Err(PoseError::NonFinite);
        }
        Self::try_new(Quat::from_mat3(&rotation).normalize(), translation)
    }

    /// A pose that only rotates about the world's z axis (yaw, radians) and translates.
    pub fn from_yaw(yaw: f32, translation: Vec3) -> Self {
        Self::new(Quat::from_rotation_z(yaw), translation)
    }

    /// Maps a point from the source frame to the target frame.
    pub fn transform_point(&self, point_in_source: Vec3) -> Vec3 {
        self.rotation * point_in_source + self.translation
    }

    /// Maps a direction (no translation) from the source frame to the target frame.
    pub fn transform_vector(&self, vector_in_source: Vec3) -> Vec3 {
        self.rotation * vector_in_source
    }

    /// The inverse transform, `source_from_target`.
    pub fn inverse(&self) -> Pose {
        let rotation = self.rotation.inverse();
        Pose::new(rotation, -(rotation * self.translation))
    }

    /// Composition: `a_from_b.then(b_from_c)` is `a_from_c`.
    pub fn then(&self, inner: &Pose) -> Pose {
        Pose::new(
            (self.rotation * inner.rotation).normalize(),
            self.transform_point(inner.translation),
        )
    }

    /// The rotation as a matrix.
    pub fn rotation_matrix(&self) -> Mat3 {
        Mat3::from_quat(self.rotation)
    }
}

impl std::ops::Mul for Pose {
    type Output = Pose;
    /// `a_from_b * b_from_c = a_from_c`.
    fn mul(self, rhs: Pose) -> Pose {
        self.then(&rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arb_pose() -> impl Strategy<Value = Pose> {
        (
            -3.2f32..3.2,
            -1.5f32..1.5,
            -3.2f32..3.2,
            prop::array::uniform3(-10f32..10.0),
        )
            .prop_map(|(a, b, c, t)| {
                Pose::new(
                    Quat::from_euler(glam::EulerRot::ZYX, a, b, c),
                    Vec3::from_array(t),
                )
            })
    }

    proptest! {
        #[test]
        fn inverse_undoes_transform(p in arb_pose(), x in prop::array::uniform3(-5f32..5.0)) {
            let point_in_source = Vec3::from_array(x);
            let back = p.inverse().transform_point(p.transform_point(point_in_source));
            prop_assert!((back - point_in_source).length() < 1e-4);
        }

        #[test]
        fn composition_is_sequential_application(a in arb_pose(), b in arb_pose(),
                                                 x in prop::array::uniform3(-5f32..5.0)) {
            let p = Vec3::from_array(x);
            let lhs = (a * b).transform_point(p);
            let rhs = a.transform_point(b.transform_point(p));
            prop_assert!((lhs - rhs).length() < 1e-3);
        }
    }

    #[test]
    fn rejects_bad_quaternions() {
        assert_eq!(
            Pose::from_tum([0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 1.0]),
            Err(PoseError::NonFinite)
        );
        assert!(matches!(
            Pose::from_tum([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]),
            Err(PoseError::NonUnitQuaternion { .. })
        ));
        assert!(Pose::from_tum([1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]).is_ok());
    }
}
