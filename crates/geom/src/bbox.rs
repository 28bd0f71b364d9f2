//! Axis-aligned and oriented bounding boxes, and their overlaps.

use glam::{Mat3, Quat, Vec2, Vec3};
use serde::{Deserialize, Serialize};

use crate::polygon;

/// An axis-aligned box in some frame (name the frame in the variable: `box_in_world`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The tightest box around the finite points, or `None` when there are none.
    pub fn from_points(points: &[Vec3]) -> Option<Self> {
        let mut it = points.iter().filter(|p| p.is_finite());
        let first = *it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        Some(Self { min, max })
    }

    /// Centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Side lengths.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Volume, m³.
    pub fn volume(&self) -> f32 {
        let s = self.size();
        s.x * s.y * s.z
    }

    /// Whether the point is inside or on the boundary.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The box as an oriented box with identity rotation.
    pub fn to_obb(&self) -> Obb {
        Obb {
            center: self.center(),
            half_extents: self.size() * 0.5,
            rotation: Quat::IDENTITY,
        }
    }
}

/// An oriented box: a centre, half side lengths along its own axes, and the rotation from the
/// box's axes to the frame it is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Obb {
    /// Centre of the box.
    pub center: Vec3,
    /// Half side lengths along the box's own x, y, z axes.
    pub half_extents: Vec3,
    /// Rotation from the box's axes to the containing frame.
    pub rotation: Quat,
}

impl Obb {
    /// A box that is only turned about the vertical (z) axis by `yaw` radians.
    pub fn upright(center: Vec3, size: Vec3, yaw: f32) -> Self {
        Self {
            center,
            half_extents: size * 0.5,
            rotation: Quat::from_rotation_z(yaw),
        }
    }

    /// Full side lengths.
    pub fn size(&self) -> Vec3 {
        self.half_extents * 2.0
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        let h = self.half_extents;
        let mut out = [Vec3::ZERO; 8];
        for (i, c) in out.iter_mut().enumerate() {
            let s = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            );
            *c = self.center + self.rotation * (s * h);
        }
        out
    }

    /// The axis-aligned box around it.
    pub fn aabb(&self) -> Aabb {
        let corners = self.corners();
        let (min, max) = corners[1..]
            .iter()
            .fold((corners[0], corners[0]), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        Aabb { min, max }
    }

    /// The x–y footprint: the convex hull of the corners projected on the floor,
    /// counter-clockwise.
    pub fn footprint(&self) -> Vec<Vec2> {
        let projected: Vec<Vec2> = self.corners().iter().map(|c| c.truncate()).collect();
        polygon::convex_hull(&projected)
    }

    /// Footprint area, m².
    pub fn footprint_area(&self) -> f32 {
        polygon::area(&self.footprint())
    }

    /// The vertical extent `(bottom, top)` of the box.
    pub fn z_interval(&self) -> (f32, f32) {
        let b = self.aabb();
        (b.min.z, b.max.z)
    }

    /// Points on the box's six faces on a regular grid of about `spacing_m`, corners and
    /// edges included, in the box's frame (world, if the box is in world). When that would be
    /// more than `max_points`, the spacing grows until it fits. Deterministic.
    pub fn surface_points(&self, spacing_m: f32, max_points: usize) -> Vec<Vec3> {
        let size = self.size().max(Vec3::splat(1e-6));
        let area = 2.0 * (size.x * size.y + size.y * size.z + size.x * size.z);
        let mut spacing = spacing_m.max(1e-4);
        let estimate = |s: f32| area / (s * s);
        if estimate(spacing) > max_points.max(8) as f32 {
            spacing *= (estimate(spacing) / max_points.max(8) as f32).sqrt() * 1.05;
        }
        let steps = |len: f32| ((len / spacing).ceil() as usize).max(1);
        let h = self.half_extents;
        let mut local = Vec::new();
        // Faces normal to each axis a, spanned by the other two axes (u, v).
        for (a, u, v) in [(0usize, 1usize, 2usize), (1, 0, 2), (2, 0, 1)] {
            let (nu, nv) = (steps(size[u]), steps(size[v]));
            for side in [-1.0f32, 1.0] {
                for i in 0..=nu {
                    for j in 0..=nv {
                        let mut p = Vec3::ZERO;
                        p[a] = side * h[a];
                        p[u] = -h[u] + size[u] * i as f32 / nu as f32;
                        p[v] = -h[v] + size[v] * j as f32 / nv as f32;
                        local.push(p);
                    }
                }
            }
        }
        let mut pts: Vec<Vec3> = local
            .into_iter()
            .map(|p| self.center + self.rotation * p)
            .collect();
        // Edges are shared by two faces: drop exact repeats, keeping the order.
        let mut seen = std::collections::HashSet::new();
        pts.retain(|p| seen.insert([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]));
        if pts.len() > max_points {
            let stride = pts.len().div_ceil(max_points);
            pts = pts.into_iter().step_by(stride).collect();
        }
        pts
    }

    /// Euclidean distance from a point to the box (0 inside).
    pub fn distance_to_point(&self, p: Vec3) -> f32 {
        let local = self.rotation.inverse() * (p - self.center);
        (local.abs() - self.half_extents).max(Vec3::ZERO).length()
    }

    /// Whether a point lies inside the box.
    pub fn contains(&self, p: Vec3) -> bool {
        let local = self.rotation.inverse() * (p - self.center);
        local
            .abs()
            .cmple(self.half_extents + Vec3::splat(1e-6))
            .all()
    }

    /// The tightest box along the principal axes of the points (PCA of their covariance), or
    /// `None` for no finite point. Axes are sorted by decreasing variance.
    pub fn from_points_pca(points: &[Vec3]) -> Option<Self> {
        let pts: Vec<Vec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
        if pts.is_empty() {
            return None;
        }
        let mean = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
        let mut cov = [[0f64; 3]; 3];
        for p in &pts {
            let d = (*p - mean).to_array();
            for (r, row) in cov.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v += f64::from(d[r]) * f64::from(d[c]);
                }
            }
        }
        let axes = symmetric_eigenvectors(cov);
        Some(Self::fit_along_axes(&pts, axes))
    }

    /// The tightest upright box (turned only about z) along the principal axes of the points'
    /// x–y spread, or `None` for no finite point. This is the box furniture wants.
    pub fn upright_from_points_pca(points: &[Vec3]) -> Option<Self> {
        let pts: Vec<Vec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
        if pts.is_empty() {
            return None;
        }
        let mean = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
        let (mut sxx, mut sxy, mut syy) = (0f64, 0f64, 0f64);
        for p in &pts {
            let d = *p - mean;
            sxx += f64::from(d.x * d.x);
            sxy += f64::from(d.x * d.y);
            syy += f64::from(d.y * d.y);
        }
        let yaw = (0.5 * (2.0 * sxy).atan2(sxx - syy)) as f32;
        let r = Mat3::from_rotation_z(yaw);
        Some(Self::fit_along_axes(&pts, r))
    }

    /// Fits the box to the points in the frame whose columns are `axes` (orthonormal).
    fn fit_along_axes(pts: &[Vec3], axes: Mat3) -> Self {
        let axes = if axes.determinant() < 0.0 {
            Mat3::from_cols(axes.x_axis, axes.y_axis, -axes.z_axis)
        } else {
            axes
        };
        let to_local = axes.transpose();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in pts {
            let l = to_local * *p;
            lo = lo.min(l);
            hi = hi.max(l);
        }
        Self {
            center: axes * ((lo + hi) * 0.5),
            half_extents: (hi - lo) * 0.5,
            rotation: Quat::from_mat3(&axes).normalize(),
        }
    }
}

/// Eigenvectors (as matrix columns, by decreasing eigenvalue) of a symmetric 3×3 matrix by
/// cyclic Jacobi rotations.
fn symmetric_eigenvectors(mut a: [[f64; 3]; 3]) -> Mat3 {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-24 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for (k, (apk, aqk)) in row_p.iter().zip(&row_q).enumerate() {
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in v.iter_mut() {
                let (vkp, vkq) = (row[p], row[q]);
                row[p] = c * vkp - s * vkq;
                row[q] = s * vkp + c * vkq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let col = |i: usize| Vec3::new(v[0][i] as f32, v[1][i] as f32, v[2][i] as f32);
    Mat3::from_cols(col(order[0]), col(order[1]), col(order[2]))
}

/// Area of the intersection of the x–y footprints of `a` and `b`, divided by the area of
/// `a`'s footprint: "how much of A stands over or under B". 0 when A has no footprint.
pub fn xy_overlap_ratio(a: &Obb, b: &Obb) -> f32 {
    let fa = a.footprint();
    let area_a = polygon::area(&fa);
    if area_a <= 0.0 {
        return 0.0;
    }
    let inter = polygon::clip_convex(&fa, &b.footprint());
    (polygon::area(&inter) / area_a).clamp(0.0, 1.0)
}

/// Length of the overlap of the vertical extents of `a` and `b`, metres; negative values are
/// the size of the gap between them.
pub fn z_overlap_m(a: &Obb, b: &Obb) -> f32 {
    let (a0, a1) = a.z_interval();
    let (b0, b1) = b.z_interval();
    a1.min(b1) - a0.max(b0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn distance_to_a_box() {
        let b = Obb::upright(Vec3::ZERO, Vec3::new(2.0, 2.0, 2.0), 0.7);
        assert_eq!(b.distance_to_point(Vec3::new(0.2, 0.1, 0.0)), 0.0);
        assert!((b.distance_to_point(Vec3::new(0.0, 0.0, 3.0)) - 2.0).abs() < 1e-5);
    }

    #[test]
    fn footprint_overlap_of_shifted_boxes() {
        let a = Obb::upright(Vec3::new(0.0, 0.0, 0.5), Vec3::ONE, 0.0);
        let b = Obb::upright(Vec3::new(0.5, 0.0, 1.25), Vec3::ONE, 0.0);
        assert!((xy_overlap_ratio(&a, &b) - 0.5).abs() < 1e-5);
        assert!((z_overlap_m(&a, &b) - 0.25).abs() < 1e-5);
        let rotated = Obb::upright(
            Vec3::ZERO,
            Vec3::new(2.0, 1.0, 1.0),
            std::f32::consts::FRAC_PI_2,
        );
        assert!((rotated.aabb().size() - Vec3::new(1.0, 2.0, 1.0)).length() < 1e-5);
    }

    proptest! {
        #[test]
        fn surface_points_lie_on_the_surface(sx in 0.02f32..3.0, sy in 0.02f32..3.0, sz in 0.02f32..3.0,
                                             yaw in -3.0f32..3.0, cap in 50usize..3000) {
            let b = Obb::upright(Vec3::new(1.0, -2.0, sz / 2.0), Vec3::new(sx, sy, sz), yaw);
            let pts = b.surface_points(0.025, cap);
            prop_assert!(!pts.is_empty() && pts.len() <= cap);
            for p in &pts {
                let l = (b.rotation.inverse() * (*p - b.center)).abs();
                let on_face = (l - b.half_extents).abs().min_element() < 1e-3;
                prop_assert!(on_face && l.cmple(b.half_extents + Vec3::splat(1e-3)).all());
            }
        }

        #[test]
        fn pca_box_contains_its_points(points in prop::collection::vec(prop::array::uniform3(-3f32..3.0), 1..100)) {
            let pts: Vec<Vec3> = points.into_iter().map(Vec3::from_array).collect();
            for b in [Obb::from_points_pca(&pts).expect("points"), Obb::upright_from_points_pca(&pts).expect("points")] {
                for p in &pts {
                    let local = b.rotation.inverse() * (*p - b.center);
                    prop_assert!(local.abs().cmple(b.half_extents + Vec3::splat(1e-3)).all());
                }
            }
        }

        #[test]
        fn pca_recovers_a_rotated_box(yaw in -1.5f32..1.5) {
            let truth = Obb::upright(Vec3::new(1.0, 2.0, 0.5), Vec3::new(2.0, 0.6, 1.0), yaw);
            let mut pts = Vec::new();
            for i in 0..=20 { for j in 0..=20 { for k in 0..=4 {
                let s = Vec3::new(i as f32 / 10.0 - 1.0, j as f32 / 10.0 - 1.0, k as f32 / 2.0 - 1.0);
                pts.push(truth.center + truth.rotation * (s * truth.half_extents));
            }}}
            let fit = Obb::upright_from_points_pca(&pts).expect("points");
            prop_assert!((fit.size().x - 2.0).abs() < 1e-2 && (fit.size().y - 0.6).abs() < 1e-2);
            let aabb = Aabb::from_points(&pts).expect("points");
            prop_assert!((fit.footprint_area() - 1.2).abs() < 1e-2, "{}", fit.footprint_area());
            prop_assert!(aabb.volume() >= 1.2 - 1e-3);
        }
    }
}
