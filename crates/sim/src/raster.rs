//! A z-buffer rasteriser for box faces: what the camera sees first at every pixel centre.
//!
//! Each face is a planar quad. Faces turned away from the camera are culled (so a camera
//! inside a box sees through it, as the ray caster does); the rest are clipped against the
//! near plane in the camera frame, projected, and filled row by row as convex polygons. The
//! depth of a pixel is exact, not interpolated between vertices: along the ray `Z · r(u, v)`
//! with `r = ((u − cx)/fx, (v − cy)/fy, 1)`, a face plane `n · p = d` is met at
//! `1/Z = (n · r(u, v)) / d`, which is affine in `(u, v)`.

use glam::{Mat3A, Vec3A};
use oon_geom::PinholeIntrinsics;

/// What no face covers.
pub(crate) const NO_FACE: u32 = u32::MAX;

/// One face of a box, in the world frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Face {
    /// Corners in order around the face.
    pub corners_in_world: [Vec3A; 4],
    /// Outward unit normal.
    pub normal_in_world: Vec3A,
}

/// The six faces of the box at `center_in_world` with half extents `half` and rotation
/// `world_from_box`, normals outward.
pub(crate) fn box_faces(center_in_world: Vec3A, half: Vec3A, world_from_box: Mat3A) -> [Face; 6] {
    let corner = |sx: f32, sy: f32, sz: f32| {
        center_in_world + world_from_box * (half * Vec3A::new(sx, sy, sz))
    };
    let axis = |i: usize, s: f32| world_from_box.col(i) * s;
    let f = |c: [(f32, f32, f32); 4], n: Vec3A| Face {
        corners_in_world: c.map(|(x, y, z)| corner(x, y, z)),
        normal_in_world: n,
    };
    [
        f(
            [(1., -1., -1.), (1., 1., -1.), (1., 1., 1.), (1., -1., 1.)],
            axis(0, 1.0),
        ),
        f(
            [
                (-1., -1., -1.),
                (-1., -1., 1.),
                (-1., 1., 1.),
                (-1., 1., -1.),
            ],
            axis(0, -1.0),
        ),
        f(
            [(-1., 1., -1.), (-1., 1., 1.), (1., 1., 1.), (1., 1., -1.)],
            axis(1, 1.0),
        ),
        f(
            [
                (-1., -1., -1.),
                (1., -1., -1.),
                (1., -1., 1.),
                (-1., -1., 1.),
            ],
            axis(1, -1.0),
        ),
        f(
            [(-1., -1., 1.), (1., -1., 1.), (1., 1., 1.), (-1., 1., 1.)],
            axis(2, 1.0),
        ),
        f(
            [
                (-1., -1., -1.),
                (-1., 1., -1.),
                (1., 1., -1.),
                (1., -1., -1.),
            ],
            axis(2, -1.0),
        ),
    ]
}

/// What the z-buffer holds at one pixel: 1/depth of the nearest face (0 where none) and that
/// face's index, side by side so that a span touches one cache line per pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Texel {
    /// 1 / depth along the optical axis; 0 = nothing.
    pub inv_depth: f32,
    /// Index into the face list, or [`NO_FACE`].
    pub face: u32,
}

/// A pixel no face covers.
const EMPTY: Texel = Texel {
    inv_depth: 0.0,
    face: NO_FACE,
};

/// A depth buffer, row-major; kept between frames so that each frame only clears it.
#[derive(Debug, Clone, Default)]
pub(crate) struct DepthBuffer {
    /// One texel per pixel.
    pub texels: Vec<Texel>,
}

/// Rasterises `faces` seen by a camera at `camera_in_world` with rotation
/// `camera_from_world` into `buf` (cleared first); faces nearer than `near_m` along the axis
/// are clipped.
pub(crate) fn rasterize(
    faces: &[Face],
    intrinsics: &PinholeIntrinsics,
    camera_from_world: Mat3A,
    camera_in_world: Vec3A,
    near_m: f32,
    buf: &mut DepthBuffer,
) {
    rasterize_culled(
        faces,
        intrinsics,
        camera_from_world,
        camera_in_world,
        near_m,
        true,
        buf,
    );
}

/// [`rasterize`], with frustum culling on or off (off: the reference it is tested against).
fn rasterize_culled(
    faces: &[Face],
    intrinsics: &PinholeIntrinsics,
    camera_from_world: Mat3A,
    camera_in_world: Vec3A,
    near_m: f32,
    cull: bool,
    buf: &mut DepthBuffer,
) {
    let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
    buf.texels.clear();
    buf.texels.resize(w * h, EMPTY);
    let k = intrinsics;
    let mut clipped: Vec<Vec3A> = Vec::with_capacity(8);
    let mut screen: Vec<(f32, f32)> = Vec::with_capacity(8);
    for (fi, face) in faces.iter().enumerate() {
        // Back-face culling: the camera must be on the outer side of the face plane.
        let d_world = face
            .normal_in_world
            .dot(face.corners_in_world[0] - camera_in_world);
        if d_world >= -1e-6 {
            continue;
        }
        let corners_in_camera = face
            .corners_in_world
            .map(|p| camera_from_world * (p - camera_in_world));
        if corners_in_camera.iter().all(|p| p.z <= near_m) {
            continue;
        }
        // Frustum culling: a face in front of the camera whose corners all project beyond
        // one image border (with a pixel to spare) covers no pixel centre.
        if cull && corners_in_camera.iter().all(|p| p.z > near_m) {
            let beyond = |f: &dyn Fn(&Vec3A) -> bool| corners_in_camera.iter().all(f);
            let (u_lo, u_hi) = (-1.0 - k.cx, w as f32 - k.cx);
            let (v_lo, v_hi) = (-1.0 - k.cy, h as f32 - k.cy);
            if beyond(&|p| k.fx * p.x < u_lo * p.z)
                || beyond(&|p| k.fx * p.x > u_hi * p.z)
                || beyond(&|p| k.fy * p.y < v_lo * p.z)
                || beyond(&|p| k.fy * p.y > v_hi * p.z)
            {
                continue;
            }
        }
        clip_near(&corners_in_camera, near_m, &mut clipped);
        if clipped.len() < 3 {
            continue;
        }
        screen.clear();
        screen.extend(
            clipped
                .iter()
                .map(|p| (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy)),
        );
        // 1/Z = (n·r(u, v)) / d with n, d the face plane in the camera frame (d < 0 here,
        // as the camera is outside; both signs flip together).
        let n = camera_from_world * face.normal_in_world;
        let d = n.dot(corners_in_camera[0]);
        let (du, dv) = (n.x / (k.fx * d), n.y / (k.fy * d));
        let c0 = (n.z - n.x * k.cx / k.fx - n.y * k.cy / k.fy) / d;
        let face = fi as u32;
        fill_convex(&screen, w, h, |row, u0, u1| {
            let base = row * w;
            let mut inv_z = c0 + du * u0 as f32 + dv * row as f32;
            for texel in &mut buf.texels[base + u0..=base + u1] {
                if inv_z > texel.inv_depth {
                    *texel = Texel {
                        inv_depth: inv_z,
                        face,
                    };
                }
                inv_z += du;
            }
        });
    }
}

/// Sutherland–Hodgman against the plane `z = near_m`, keeping `z ≥ near_m`.
fn clip_near(polygon: &[Vec3A], near_m: f32, out: &mut Vec<Vec3A>) {
    out.clear();
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        let (ina, inb) = (a.z >= near_m, b.z >= near_m);
        if ina {
            out.push(a);
        }
        if ina != inb {
            let t = (near_m - a.z) / (b.z - a.z);
            out.push(a + (b - a) * t);
        }
    }
}

/// Calls `span(row, u0, u1)` for every image row crossing the convex polygon `vertices`
/// (pixel coordinates, either winding), with the inclusive range of pixel centres inside it.
fn fill_convex(
    vertices: &[(f32, f32)],
    w: usize,
    h: usize,
    mut span: impl FnMut(usize, usize, usize),
) {
    let (mut y_lo, mut y_hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &(_, y) in vertices {
        y_lo = y_lo.min(y);
        y_hi = y_hi.max(y);
    }
    if !(y_lo.is_finite() && y_hi.is_finite()) {
        return;
    }
    let v0 = y_lo.ceil().max(0.0) as usize;
    let v1 = y_hi.floor().min(h as f32 - 1.0);
    if v1 < 0.0 {
        return;
    }
    let v1 = v1 as usize;
    let n = vertices.len();
    for v in v0..=v1.min(h.saturating_sub(1)) {
        let y = v as f32;
        // The polygon's x-range on this row: where the row crosses its edges.
        let (mut x_lo, mut x_hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for i in 0..n {
            let (ax, ay) = vertices[i];
            let (bx, by) = vertices[(i + 1) % n];
            let (lo, hi) = if ay <= by { (ay, by) } else { (by, ay) };
            if y < lo || y > hi {
                continue;
            }
            let x = if (by - ay).abs() < 1e-12 {
                // A horizontal edge on the row: both ends count.
                x_lo = x_lo.min(ax.min(bx));
                x_hi = x_hi.max(ax.max(bx));
                continue;
            } else {
                ax + (bx - ax) * (y - ay) / (by - ay)
            };
            x_lo = x_lo.min(x);
            x_hi = x_hi.max(x);
        }
        if x_lo > x_hi {
            continue;
        }
        let u0 = x_lo.ceil().max(0.0);
        let u1 = x_hi.floor().min(w as f32 - 1.0);
        if u1 < u0 {
            continue;
        }
        span(v, u0 as usize, u1 as usize);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_fills_exactly_the_centres_inside() {
        let mut rows = Vec::new();
        fill_convex(
            &[(1.5, 1.5), (4.5, 1.5), (4.5, 3.5), (1.5, 3.5)],
            10,
            10,
            |v, a, b| rows.push((v, a, b)),
        );
        assert_eq!(rows, vec![(2, 2, 4), (3, 2, 4)]);
    }

    #[test]
    fn frustum_culling_changes_no_pixel() {
        // A ring of boxes around cameras looking every way: culled and unculled buffers
        // agree bit for bit.
        let mut faces = Vec::new();
        for i in 0..24 {
            let a = i as f32 * 0.26;
            let centre = Vec3A::new(4.0 * a.cos(), 4.0 * a.sin(), 0.3 * (i % 5) as f32);
            let half = Vec3A::new(0.2 + 0.05 * (i % 3) as f32, 0.3, 0.4);
            faces.extend(box_faces(centre, half, Mat3A::from_rotation_z(a)));
        }
        let k = PinholeIntrinsics::from_hfov(64, 48, 79.0);
        let mut saw_something = false;
        for step in 0..16 {
            let yaw = step as f32 * 0.4;
            // Camera looking along +x rotated by yaw (camera z forward, y down).
            let world_from_camera = Mat3A::from_rotation_z(yaw)
                * Mat3A::from_cols(
                    Vec3A::new(0.0, -1.0, 0.0),
                    Vec3A::new(0.0, 0.0, -1.0),
                    Vec3A::X,
                );
            let camera_in_world = Vec3A::new(0.1 * step as f32, -0.2, 0.5);
            let rot = world_from_camera.transpose();
            let (mut on, mut off) = (DepthBuffer::default(), DepthBuffer::default());
            rasterize_culled(&faces, &k, rot, camera_in_world, 0.05, true, &mut on);
            rasterize_culled(&faces, &k, rot, camera_in_world, 0.05, false, &mut off);
            let bits = |b: &DepthBuffer| -> Vec<(u32, u32)> {
                b.texels
                    .iter()
                    .map(|t| (t.inv_depth.to_bits(), t.face))
                    .collect()
            };
            assert_eq!(bits(&on), bits(&off), "step {step}");
            saw_something |= on.texels.iter().any(|t| t.face != NO_FACE);
        }
        assert!(saw_something, "the cameras see something");
    }

    #[test]
    fn clipping_keeps_the_part_in_front() {
        let quad = [
            Vec3A::new(0.0, 0.0, -1.0),
            Vec3A::new(1.0, 0.0, -1.0),
            Vec3A::new(1.0, 0.0, 1.0),
            Vec3A::new(0.0, 0.0, 1.0),
        ];
        let mut out = Vec::new();
        clip_near(&quad, 0.5, &mut out);
        assert_eq!(out.len(), 4);
        assert!(out.iter().all(|p| p.z >= 0.5 - 1e-6));
    }

    #[test]
    fn box_normals_point_out_of_their_faces() {
        let faces = box_faces(
            Vec3A::new(1.0, 2.0, 3.0),
            Vec3A::new(0.5, 1.0, 1.5),
            Mat3A::IDENTITY,
        );
        for f in faces {
            let centre = f.corners_in_world.iter().copied().sum::<Vec3A>() / 4.0;
            assert!(f.normal_in_world.dot(centre - Vec3A::new(1.0, 2.0, 3.0)) > 0.0);
            // Planar: every corner on the plane through the first.
            for c in f.corners_in_world {
                assert!(f.normal_in_world.dot(c - f.corners_in_world[0]).abs() < 1e-6);
            }
        }
    }
}
