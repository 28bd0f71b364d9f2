//! A ray-casting RGB-D camera: colour, depth (metres along the optical axis) and instance ids
//! from any pose, with occlusion by walls and furniture.
//!
//! The scene becomes boxes: every object's box, and each wall split into solid pieces around
//! its door and window holes; the floor and ceiling are planes inside the rooms. A bounding
//! volume hierarchy over the boxes keeps a ray's cost logarithmic in their number. Objects
//! inside a box (a closed fridge's contents) are hidden by it, as they would be.

use glam::{Mat3, Vec2, Vec3};
use oon_geom::grid::CellState;
use oon_geom::{Obb, OccupancyGrid, PinholeIntrinsics, Pose};
use oon_mapping::RgbdFrame;

use crate::Scene;

/// What a pixel sees when no object is hit.
pub const NO_INSTANCE: u32 = 0;

/// One rendered frame: the RGB-D frame a camera would give, and the ground-truth instance
/// ids only a simulator knows.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Colour, depth (metres along the optical axis; 0 where nothing is in range, as a depth
    /// sensor reports no reading), camera and pose.
    pub rgbd: RgbdFrame,
    /// 1 + the index of the scene object seen at each pixel; [`NO_INSTANCE`] for walls,
    /// floor, ceiling and nothing.
    pub instance: Vec<u32>,
}

/// A box to intersect, in its own frame.
#[derive(Debug, Clone, Copy)]
struct Prim {
    center: Vec3,
    half: Vec3,
    /// world → box rotation.
    box_from_world: Mat3,
    colour: Vec3,
    instance: u32,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first primitive and count; inner: left child index (right = left + 1), count 0.
    start: u32,
    count: u32,
}

/// The scene prepared for ray casting.
pub struct Renderer {
    prims: Vec<Prim>,
    nodes: Vec<Node>,
    /// Which floor cells lie inside a room (free) — the floor and ceiling exist only there.
    inside: OccupancyGrid,
    ceiling_m: f32,
    depth_range: (f32, f32),
}

const WALL_COLOUR: Vec3 = Vec3::new(0.86, 0.84, 0.80);
const FLOOR_COLOUR: Vec3 = Vec3::new(0.55, 0.45, 0.35);
const CEILING_COLOUR: Vec3 = Vec3::new(0.95, 0.95, 0.95);
const LIGHT: Vec3 = Vec3::new(0.35, 0.5, 0.79);

impl Renderer {
    /// Prepares `scene`; depths outside `depth_range` (metres) read as 0.
    pub fn new(scene: &Scene, depth_range: (f32, f32)) -> Self {
        let mut prims = Vec::new();
        let wall_thickness = 0.04;
        let mut ceiling_m = 0.0f32;
        let mut seen_walls: Vec<(Vec2, Vec2)> = Vec::new();
        for w in &scene.walls {
            ceiling_m = ceiling_m.max(w.height_m);
            let len = w.start.distance(w.end);
            // A wall shared by two rooms is listed once per side: one slab renders both.
            let same = |(a, b): &(Vec2, Vec2)| {
                (a.distance(w.start) < 1e-3 && b.distance(w.end) < 1e-3)
                    || (a.distance(w.end) < 1e-3 && b.distance(w.start) < 1e-3)
            };
            if len <= 1e-4 || seen_walls.iter().any(same) {
                continue;
            }
            seen_walls.push((w.start, w.end));
            let dir = (w.end - w.start) / len;
            // Holes on this wall's line, as (from, to, bottom, top) along it.
            let holes: Vec<(f32, f32, f32, f32)> = scene
                .doors
                .iter()
                .chain(&scene.windows)
                .filter(|o| {
                    let on = |p: Vec2| (p - w.start).perp_dot(dir).abs() < 0.02;
                    on(o.start) && on(o.end)
                })
                .map(|o| {
                    let a = (o.start - w.start).dot(dir).clamp(0.0, len);
                    let b = (o.end - w.start).dot(dir).clamp(0.0, len);
                    (a.min(b), a.max(b), o.bottom_m, o.top_m)
                })
                .filter(|h| h.1 > h.0)
                .collect();
            for (t0, t1, z0, z1) in wall_pieces(len, w.height_m, &holes) {
                let mid = w.start + dir * ((t0 + t1) / 2.0);
                let b = Obb::upright(
                    mid.extend((z0 + z1) / 2.0),
                    Vec3::new(t1 - t0, wall_thickness, z1 - z0),
                    dir.y.atan2(dir.x),
                );
                prims.push(prim(&b, WALL_COLOUR, NO_INSTANCE));
            }
        }
        for (i, o) in scene.objects.iter().enumerate() {
            prims.push(prim(&o.bbox, object_colour(o), i as u32 + 1));
        }
        let mut r = Self {
            prims,
            nodes: Vec::new(),
            inside: inside_grid(scene),
            ceiling_m: if ceiling_m > 0.0 { ceiling_m } else { 2.6 },
            depth_range,
        };
        r.build_bvh();
        r
    }

    /// Renders a frame from `world_from_camera` (OpenCV camera frame: x right, y down, z
    /// forward).
    pub fn forward(&self, intrinsics: &PinholeIntrinsics, world_from_camera: &Pose) -> Frame {
        let n = intrinsics.pixel_count();
        let mut frame = Frame {
            rgbd: RgbdFrame {
                intrinsics: *intrinsics,
                world_from_camera: *world_from_camera,
                rgb: vec![[0, 0, 0]; n],
                depth_m: vec![0.0; n],
                time_s: 0.0,
            },
            instance: vec![NO_INSTANCE; n],
        };
        let origin = world_from_camera.translation;
        let rot = world_from_camera.rotation_matrix();
        let mut stack = Vec::with_capacity(64);
        for v in 0..intrinsics.height {
            for u in 0..intrinsics.width {
                let i = (v * intrinsics.width + u) as usize;
                // Unnormalised: its z in the camera frame is 1, so the hit parameter is the depth.
                let dir = rot * intrinsics.pixel_ray(u as f32, v as f32);
                let (t, colour, instance) = self.cast(origin, dir, &mut stack);
                frame.rgbd.rgb[i] = to_srgb(colour);
                frame.instance[i] = instance;
                if t.is_finite() && t >= self.depth_range.0 && t <= self.depth_range.1 {
                    frame.rgbd.depth_m[i] = t;
                }
            }
        }
        frame
    }

    /// The nearest hit along `origin + t·dir`: its t, shaded colour and instance.
    fn cast(&self, origin: Vec3, dir: Vec3, stack: &mut Vec<u32>) -> (f32, Vec3, u32) {
        let mut best_t = f32::INFINITY;
        let mut best: Option<(usize, Vec3)> = None;
        let inv = dir.recip();
        stack.clear();
        if !self.nodes.is_empty() {
            stack.push(0);
        }
        while let Some(ni) = stack.pop() {
            let node = &self.nodes[ni as usize];
            if slab(origin, inv, node.min, node.max) >= best_t {
                continue;
            }
            if node.count == 0 {
                stack.push(node.start);
                stack.push(node.start + 1);
                continue;
            }
            for pi in node.start..node.start + node.count {
                let p = &self.prims[pi as usize];
                if let Some((t, normal)) = hit_box(p, origin, dir)
                    && t < best_t
                {
                    best_t = t;
                    best = Some((pi as usize, normal));
                }
            }
        }
        let mut result = best.map(|(pi, normal)| {
            let p = &self.prims[pi];
            (best_t, shade(p.colour, normal), p.instance)
        });
        // Floor and ceiling planes, inside the rooms.
        for (z, colour, normal) in [
            (0.0f32, FLOOR_COLOUR, Vec3::Z),
            (self.ceiling_m, CEILING_COLOUR, -Vec3::Z),
        ] {
            if dir.z.abs() <= 1e-9 {
                continue;
            }
            let t = (z - origin.z) / dir.z;
            let nearest = result.map_or(f32::INFINITY, |r| r.0);
            if t > 1e-4 && t < nearest {
                let p = (origin + dir * t).truncate();
                if self
                    .inside
                    .cell_at(p)
                    .is_some_and(|c| self.inside.is_free(c))
                {
                    result = Some((t, shade(colour, normal), NO_INSTANCE));
                }
            }
        }
        result.unwrap_or((f32::INFINITY, Vec3::ZERO, NO_INSTANCE))
    }

    fn build_bvh(&mut self) {
        self.nodes.clear();
        if self.prims.is_empty() {
            return;
        }
        let n = self.prims.len();
        self.nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            start: 0,
            count: n as u32,
        });
        self.split(0, 0, n);
    }

    /// The axis and centre coordinate that split `prims[start..end]` with the least
    /// surface-area cost.
    fn sah_split(&self, start: usize, end: usize, lo: Vec3, hi: Vec3) -> (usize, f32) {
        const BINS: usize = 12;
        let area = |a: Vec3, b: Vec3| {
            let d = (b - a).max(Vec3::ZERO);
            d.x * d.y + d.y * d.z + d.z * d.x
        };
        let mut best = (
            f32::INFINITY,
            (hi - lo).max_position(),
            (lo + hi)[(hi - lo).max_position()] * 0.5,
        );
        for axis in 0..3 {
            let (c0, c1) = self.prims[start..end]
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.center[axis]), b.max(p.center[axis]))
                });
            if c1 - c0 < 1e-6 {
                continue;
            }
            let mut bins = [(
                0usize,
                Vec3::splat(f32::INFINITY),
                Vec3::splat(f32::NEG_INFINITY),
            ); BINS];
            for p in &self.prims[start..end] {
                let k = (((p.center[axis] - c0) / (c1 - c0)) * BINS as f32).min(BINS as f32 - 1.0)
                    as usize;
                let (l, h) = prim_bounds(p);
                bins[k].0 += 1;
                bins[k].1 = bins[k].1.min(l);
                bins[k].2 = bins[k].2.max(h);
            }
            for cut in 1..BINS {
                let side = |r: std::ops::Range<usize>| {
                    r.fold(
                        (
                            0usize,
                            Vec3::splat(f32::INFINITY),
                            Vec3::splat(f32::NEG_INFINITY),
                        ),
                        |acc, k| {
                            (
                                acc.0 + bins[k].0,
                                acc.1.min(bins[k].1),
                                acc.2.max(bins[k].2),
                            )
                        },
                    )
                };
                let (nl, ll, lh) = side(0..cut);
                let (nr, rl, rh) = side(cut..BINS);
                if nl == 0 || nr == 0 {
                    continue;
                }
                let cost = nl as f32 * area(ll, lh) + nr as f32 * area(rl, rh);
                if cost < best.0 {
                    best = (cost, axis, c0 + (c1 - c0) * cut as f32 / BINS as f32);
                }
            }
        }
        (best.1, best.2)
    }

    fn split(&mut self, node: usize, start: usize, end: usize) {
        let (lo, hi) = self.prims[start..end].iter().map(prim_bounds).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(a, b), (l, h)| (a.min(l), b.max(h)),
        );
        self.nodes[node].min = lo;
        self.nodes[node].max = hi;
        if end - start <= 4 {
            self.nodes[node].start = start as u32;
            self.nodes[node].count = (end - start) as u32;
            return;
        }
        // Surface-area heuristic over 12 bins of primitive centres on each axis.
        let (axis, cut) = self.sah_split(start, end, lo, hi);
        let mut mid = start;
        for i in start..end {
            if self.prims[i].center[axis] < cut {
                self.prims.swap(i, mid);
                mid += 1;
            }
        }
        if mid == start || mid == end {
            self.prims[start..end].sort_by(|a, b| a.center[axis].total_cmp(&b.center[axis]));
            mid = (start + end) / 2;
        }
        let left = self.nodes.len();
        for _ in 0..2 {
            self.nodes.push(Node {
                min: Vec3::ZERO,
                max: Vec3::ZERO,
                start: 0,
                count: 0,
            });
        }
        self.nodes[node].start = left as u32;
        self.nodes[node].count = 0;
        self.split(left, start, mid);
        self.split(left + 1, mid, end);
    }
}

/// A 2 cm grid over the house: free where a room's floor is.
fn inside_grid(scene: &Scene) -> OccupancyGrid {
    let Some((lo, hi)) = scene.floor_bounds() else {
        return OccupancyGrid::new(Vec2::ZERO, 1.0, 1, 1, CellState::Occupied);
    };
    let mut g = OccupancyGrid::covering(lo, hi, 0.1, 0.02, CellState::Occupied);
    for r in &scene.rooms {
        g.mark_polygon(&r.floor_polygon, CellState::Free);
    }
    g
}

fn prim(b: &Obb, colour: Vec3, instance: u32) -> Prim {
    Prim {
        center: b.center,
        half: b.half_extents.max(Vec3::splat(1e-3)),
        box_from_world: Mat3::from_quat(b.rotation.inverse()),
        colour,
        instance,
    }
}

fn prim_bounds(p: &Prim) -> (Vec3, Vec3) {
    // |R| · half, with R = box → world.
    let r = p.box_from_world.transpose();
    let e = Vec3::new(
        r.row(0).abs().dot(p.half),
        r.row(1).abs().dot(p.half),
        r.row(2).abs().dot(p.half),
    );
    (p.center - e, p.center + e)
}

/// Entry parameter of a ray into an axis-aligned box (∞ when missed).
fn slab(origin: Vec3, inv: Vec3, min: Vec3, max: Vec3) -> f32 {
    let t0 = (min - origin) * inv;
    let t1 = (max - origin) * inv;
    let tmin = t0.min(t1).max_element().max(0.0);
    let tmax = t0.max(t1).min_element();
    if tmin <= tmax { tmin } else { f32::INFINITY }
}

/// Ray–oriented-box intersection: the entry t (> 0) and the world normal of the face hit.
fn hit_box(p: &Prim, origin: Vec3, dir: Vec3) -> Option<(f32, Vec3)> {
    let o = p.box_from_world * (origin - p.center);
    let d = p.box_from_world * dir;
    let inv = d.recip();
    let t0 = (-p.half - o) * inv;
    let t1 = (p.half - o) * inv;
    let near = t0.min(t1);
    let far = t0.max(t1);
    let tmin = near.max_element();
    let tmax = far.min_element();
    if tmax < tmin.max(1e-4) || tmin <= 1e-4 {
        return None; // missed, or the camera is inside the box
    }
    let axis = near.max_position();
    let mut n_local = Vec3::ZERO;
    n_local[axis] = -d[axis].signum();
    Some((tmin, p.box_from_world.transpose() * n_local))
}

fn shade(colour: Vec3, normal: Vec3) -> Vec3 {
    let lambert = normal.normalize_or_zero().dot(LIGHT.normalize()).abs();
    colour * (0.45 + 0.55 * lambert)
}

fn to_srgb(c: Vec3) -> [u8; 3] {
    let c = c.clamp(Vec3::ZERO, Vec3::ONE) * 255.0;
    [c.x.round() as u8, c.y.round() as u8, c.z.round() as u8]
}

/// An object's colour: its own, else a stable colour from its type (furniture in wood-ish
/// tones, everything else brighter).
fn object_colour(o: &crate::SceneObject) -> Vec3 {
    if let Some(c) = o.color_rgb {
        return Vec3::from_array(c);
    }
    let h = o.object_type.bytes().fold(2166136261u32, |h, b| {
        (h ^ u32::from(b)).wrapping_mul(16777619)
    });
    let f = |k: u32| ((h >> k) & 0xff) as f32 / 255.0;
    if o.pickupable {
        Vec3::new(0.3 + 0.7 * f(0), 0.3 + 0.7 * f(8), 0.3 + 0.7 * f(16))
    } else {
        Vec3::new(0.35 + 0.35 * f(0), 0.25 + 0.3 * f(8), 0.15 + 0.25 * f(16))
    }
}

/// The solid rectangles `(t0, t1, z0, z1)` of a wall of `len × height` with the given holes:
/// strips between holes, and below and above each hole.
fn wall_pieces(len: f32, height: f32, holes: &[(f32, f32, f32, f32)]) -> Vec<(f32, f32, f32, f32)> {
    let mut cuts: Vec<f32> = vec![0.0, len];
    for h in holes {
        cuts.push(h.0);
        cuts.push(h.1);
    }
    cuts.sort_by(f32::total_cmp);
    cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
    let mut out = Vec::new();
    for w in cuts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let mid = (t0 + t1) / 2.0;
        // Vertical intervals of the holes over this strip.
        let mut gaps: Vec<(f32, f32)> = holes
            .iter()
            .filter(|h| h.0 <= mid && mid <= h.1)
            .map(|h| (h.2.max(0.0), h.3.min(height)))
            .collect();
        gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut z = 0.0;
        for (g0, g1) in gaps {
            if g0 > z + 1e-4 {
                out.push((t0, t1, z, g0));
            }
            z = z.max(g1);
        }
        if height > z + 1e-4 {
            out.push((t0, t1, z, height));
        }
    }
    out
}

/// The camera pose of a robot standing at `position_in_world` (x–y) facing `yaw` (radians,
/// counter-clockwise from +x), its camera `height_m` above the floor, looking level.
pub fn camera_pose(position_in_world: Vec2, yaw: f32, height_m: f32) -> Pose {
    let forward = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
    let right = Vec3::new(yaw.sin(), -yaw.cos(), 0.0);
    let down = -Vec3::Z;
    Pose::new(
        glam::Quat::from_mat3(&Mat3::from_cols(right, down, forward)).normalize(),
        position_in_world.extend(height_m),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_pieces_leave_holes_open() {
        let pieces = wall_pieces(4.0, 2.5, &[(1.0, 2.0, 0.0, 2.1), (3.0, 3.5, 0.8, 2.0)]);
        let area: f32 = pieces.iter().map(|p| (p.1 - p.0) * (p.3 - p.2)).sum();
        let want = 4.0 * 2.5 - 1.0 * 2.1 - 0.5 * 1.2;
        assert!((area - want).abs() < 1e-4, "{area} vs {want}");
        let in_hole = |t: f32, z: f32| {
            pieces
                .iter()
                .any(|p| p.0 < t && t < p.1 && p.2 < z && z < p.3)
        };
        assert!(!in_hole(1.5, 1.0) && !in_hole(3.2, 1.5));
        assert!(in_hole(1.5, 2.3) && in_hole(3.2, 0.4) && in_hole(0.5, 1.0));
    }

    #[test]
    fn camera_looks_along_yaw() {
        let p = camera_pose(Vec2::new(1.0, 2.0), std::f32::consts::FRAC_PI_2, 0.88);
        let forward = p.transform_vector(Vec3::Z);
        assert!((forward - Vec3::Y).length() < 1e-5);
        let right = p.transform_vector(Vec3::X);
        assert!((right - Vec3::X).length() < 1e-5, "{right}");
        assert!((p.transform_vector(Vec3::Y) + Vec3::Z).length() < 1e-5);
    }
}
