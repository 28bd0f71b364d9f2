//! The RGB-D camera: colour, depth (metres along the optical axis) and instance ids from any
//! pose, with occlusion by walls and furniture.
//!
//! The scene becomes boxes: small objects' boxes, furniture as the parts of its
//! [`crate::furniture`] form, and each wall split into solid pieces around its door and window
//! holes; the floor and ceiling are planes inside the rooms. [`Renderer::render`] rasterises
//! the boxes' faces into a z-buffer; [`Renderer::ray_cast`] casts a ray per pixel through a
//! bounding volume hierarchy instead, slower, and kept as the independent reference the
//! rasteriser is tested against. Objects inside a solid box (a closed fridge's contents) are
//! hidden by it, as they would be.
//!
//! Light varies ([`crate::lighting`]): each face is lit by the light of the room it faces,
//! and each frame has its own exposure gain, seeded by the camera pose. A face is still
//! flat-shaded: its colour is decided once per face per frame, not per pixel.

use glam::{Mat3, Mat3A, Vec2, Vec3, Vec3A};
use oon_config::RobotConfig;
use oon_geom::{Obb, PinholeIntrinsics, Pose};
use oon_mapping::RgbdFrame;

use crate::lighting::Lighting;
use crate::raster::{DepthBuffer, Face, NO_FACE, box_faces, rasterize};
use crate::{Scene, furniture};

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

/// A frame being written row by row from what each pixel's ray (z = 1 in the camera frame,
/// so a hit's parameter is its depth) met: its t, colour and instance.
struct FrameWriter {
    rgb: Vec<[u8; 3]>,
    depth_m: Vec<f32>,
    instance: Vec<u32>,
    depth_range: (f32, f32),
}

impl FrameWriter {
    fn new(pixels: usize, depth_range: (f32, f32)) -> Self {
        Self {
            rgb: Vec::with_capacity(pixels),
            depth_m: Vec::with_capacity(pixels),
            instance: Vec::with_capacity(pixels),
            depth_range,
        }
    }

    /// Appends one row of pixels (whole rows extend each buffer in one go).
    fn push_row(&mut self, row: &[(f32, [u8; 3], u32)]) {
        let (lo, hi) = self.depth_range;
        self.rgb.extend(row.iter().map(|p| p.1));
        self.instance.extend(row.iter().map(|p| p.2));
        self.depth_m.extend(
            row.iter()
                .map(|&(t, ..)| if t >= lo && t <= hi { t } else { 0.0 }),
        );
    }

    fn finish(self, intrinsics: &PinholeIntrinsics, world_from_camera: &Pose) -> Frame {
        Frame {
            rgbd: RgbdFrame {
                intrinsics: *intrinsics,
                world_from_camera: *world_from_camera,
                rgb: self.rgb.into(),
                depth_m: self.depth_m.into(),
                time_s: 0.0,
            },
            instance: self.instance,
        }
    }
}

/// A box to intersect, in its own frame.
#[derive(Debug, Clone, Copy)]
struct Prim {
    center: Vec3A,
    half: Vec3A,
    /// world → box rotation.
    box_from_world: Mat3A,
    colour: Vec3,
    instance: u32,
}

/// What no room's floor covers.
const NO_ROOM: u16 = u16::MAX;

/// A 2 cm grid over the house: which room's floor each cell lies on (row-major).
struct FloorCells {
    origin: Vec2,
    per_m: f32,
    width: usize,
    height: usize,
    room: Vec<u16>,
}

impl FloorCells {
    fn new(scene: &Scene) -> Self {
        const CELL_M: f32 = 0.02;
        let Some((lo, hi)) = scene.floor_bounds() else {
            return Self {
                origin: Vec2::ZERO,
                per_m: 1.0,
                width: 1,
                height: 1,
                room: vec![NO_ROOM],
            };
        };
        let origin = lo - Vec2::splat(0.1);
        let size = ((hi + Vec2::splat(0.1) - origin) / CELL_M).ceil();
        let (width, height) = ((size.x as usize).max(1), (size.y as usize).max(1));
        let mut room = vec![NO_ROOM; width * height];
        for (ri, r) in scene.rooms.iter().enumerate().take(usize::from(NO_ROOM)) {
            let poly = &r.floor_polygon;
            if poly.len() < 3 {
                continue;
            }
            let (plo, phi) = poly.iter().fold(
                (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                |(a, b), &p| (a.min(p), b.max(p)),
            );
            let cell = |p: Vec2, n: usize, axis: usize| {
                (((p - origin)[axis] / CELL_M).floor().max(0.0) as usize).min(n - 1)
            };
            for y in cell(plo, height, 1)..=cell(phi, height, 1) {
                for x in cell(plo, width, 0)..=cell(phi, width, 0) {
                    let centre = origin + (Vec2::new(x as f32, y as f32) + 0.5) * CELL_M;
                    if oon_geom::polygon::contains(poly, centre) {
                        room[y * width + x] = ri as u16;
                    }
                }
            }
        }
        Self {
            origin,
            per_m: 1.0 / CELL_M,
            width,
            height,
            room,
        }
    }

    /// The room whose floor is under `p` (x–y), or [`NO_ROOM`].
    #[inline(always)]
    fn room_at(&self, x: f32, y: f32) -> u16 {
        let x = (x - self.origin.x) * self.per_m;
        let y = (y - self.origin.y) * self.per_m;
        // Also false for NaN.
        let on_grid = x >= 0.0 && y >= 0.0 && x < self.width as f32 && y < self.height as f32;
        if on_grid {
            self.room[y as usize * self.width + x as usize]
        } else {
            NO_ROOM
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3A,
    max: Vec3A,
    /// Leaf: first primitive and count; inner: left child index (right = left + 1), count 0.
    start: u32,
    count: u32,
}

/// The scene prepared for ray casting.
pub struct Renderer {
    prims: Vec<Prim>,
    nodes: Vec<Node>,
    /// Every box face, for the rasteriser (six per primitive, in [`box_faces`] order, so
    /// face `6·p + k` is face `k` of primitive `p`).
    faces: Vec<Face>,
    /// Each face's shaded linear colour under its room's light, before exposure (a face is
    /// flat-shaded: decided once, not per pixel), and instance id.
    face_lit: Vec<(Vec3, u32)>,
    /// Which room's floor each cell lies on — the floor and ceiling exist only there.
    floor_cells: FloorCells,
    ceiling_m: f32,
    /// Each room's shaded floor and ceiling colours, linear, before exposure.
    floor_lit: Vec<Vec3>,
    ceiling_lit: Vec<Vec3>,
    lighting: Lighting,
    depth_range: (f32, f32),
    /// The z-buffer and the exposed sRGB colours of the faces, floors and ceilings, kept
    /// between frames (one renderer draws one frame at a time; another thread drawing with
    /// it waits).
    scratch: std::sync::Mutex<Scratch>,
}

/// A frame's working memory.
#[derive(Default)]
struct Scratch {
    depth: DepthBuffer,
    /// This frame's colour and instance of every face.
    face_look: Vec<([u8; 3], u32)>,
    /// This frame's floor and ceiling colours by room.
    floor_srgb: Vec<[u8; 3]>,
    ceiling_srgb: Vec<[u8; 3]>,
}

/// One frame's colours: exposed faces, floors and ceilings.
struct Looks<'a> {
    faces: &'a [([u8; 3], u32)],
    floors: &'a [[u8; 3]],
    ceilings: &'a [[u8; 3]],
}

const WALL_COLOUR: Vec3 = Vec3::new(0.86, 0.84, 0.80);
const FLOOR_COLOUR: Vec3 = Vec3::new(0.55, 0.45, 0.35);
const CEILING_COLOUR: Vec3 = Vec3::new(0.95, 0.95, 0.95);
const LIGHT: Vec3 = Vec3::new(0.35, 0.5, 0.79);
/// What a ray that hits no box sees, before the floor and ceiling: nothing, at infinity.
const NOTHING: (f32, [u8; 3], u32) = (f32::INFINITY, [0; 3], NO_INSTANCE);
/// Nothing nearer than this (metres along the ray's axis) is seen.
const NEAR_M: f32 = 1e-3;

impl Renderer {
    /// Prepares `scene` for the camera of `robot`: depths outside its depth range read as 0,
    /// and its `light_*` and `exposure_spread` ranges light the rooms and expose the frames.
    pub fn new(scene: &Scene, robot: &RobotConfig) -> Self {
        let depth_range = (robot.depth_min_m, robot.depth_max_m);
        let lighting = Lighting::new(robot);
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
            let instance = i as u32 + 1;
            if o.pickupable {
                prims.push(prim(&o.bbox, object_colour(o), instance));
                continue;
            }
            let carried = crate::dynamics::carried_bottoms(scene, i, None);
            for part in furniture::parts(o, &carried, &scene.walls) {
                prims.push(prim(&part, object_colour(o), instance));
            }
        }
        let lights: Vec<Vec3> = scene
            .rooms
            .iter()
            .map(|room| lighting.room_light(&scene.name, &room.id).rgb())
            .collect();
        let mut r = Self {
            prims,
            nodes: Vec::new(),
            faces: Vec::new(),
            face_lit: Vec::new(),
            floor_cells: FloorCells::new(scene),
            ceiling_m: if ceiling_m > 0.0 { ceiling_m } else { 2.6 },
            floor_lit: lights
                .iter()
                .map(|l| shade(FLOOR_COLOUR, Vec3::Z) * *l)
                .collect(),
            ceiling_lit: lights
                .iter()
                .map(|l| shade(CEILING_COLOUR, -Vec3::Z) * *l)
                .collect(),
            lighting,
            depth_range,
            scratch: std::sync::Mutex::default(),
        };
        r.build_bvh();
        // A face is lit by the room it faces: the one under a point just in front of it
        // (else, for a wall's outer side, the first room's light).
        let fallback = lights.first().copied().unwrap_or(Vec3::ONE);
        for p in &r.prims {
            for f in box_faces(p.center, p.half, p.box_from_world.transpose()) {
                let centre = f.corners_in_world.iter().copied().sum::<Vec3A>() * 0.25;
                let front = centre + f.normal_in_world * 0.05;
                let room = r.floor_cells.room_at(front.x, front.y);
                let light = lights.get(usize::from(room)).copied().unwrap_or(fallback);
                r.face_lit
                    .push((shade(p.colour, f.normal_in_world) * light, p.instance));
                r.faces.push(f);
            }
        }
        r
    }

    /// The exposure gain of a frame from `world_from_camera` (seeded by [`crate::view_seed`]).
    pub fn exposure(&self, world_from_camera: &Pose) -> f32 {
        self.lighting.exposure(crate::view_seed(world_from_camera))
    }

    /// Fills `scratch`'s colours for a frame of exposure `gain`.
    fn expose(&self, gain: f32, scratch: &mut Scratch) {
        scratch.face_look.clear();
        scratch
            .face_look
            .extend(self.face_lit.iter().map(|&(c, id)| (to_srgb(c * gain), id)));
        scratch.floor_srgb.clear();
        scratch
            .floor_srgb
            .extend(self.floor_lit.iter().map(|&c| to_srgb(c * gain)));
        scratch.ceiling_srgb.clear();
        scratch
            .ceiling_srgb
            .extend(self.ceiling_lit.iter().map(|&c| to_srgb(c * gain)));
    }

    /// Renders a frame from `world_from_camera` (OpenCV camera frame: x right, y down, z
    /// forward) by rasterising the boxes into a z-buffer, then the floor and ceiling per pixel.
    pub fn render(&self, intrinsics: &PinholeIntrinsics, world_from_camera: &Pose) -> Frame {
        let k = intrinsics;
        let camera_in_world = Vec3A::from(world_from_camera.translation);
        let world_from_camera_rot = Mat3A::from(world_from_camera.rotation_matrix());
        // A panic elsewhere while holding the z-buffer leaves nothing that clearing it does
        // not repair.
        let mut scratch = self
            .scratch
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let scratch = &mut *scratch;
        self.expose(self.exposure(world_from_camera), scratch);
        let Scratch {
            depth,
            face_look,
            floor_srgb,
            ceiling_srgb,
        } = scratch;
        let looks = Looks {
            faces: face_look,
            floors: floor_srgb,
            ceilings: ceiling_srgb,
        };
        rasterize(
            &self.faces,
            k,
            world_from_camera_rot.transpose(),
            camera_in_world,
            NEAR_M,
            depth,
        );
        let w = k.width as usize;
        let mut frame = FrameWriter::new(k.pixel_count(), self.depth_range);
        // The ray of pixel (u, v), z = 1 in the camera frame, is row(v) + u · step.
        let step = world_from_camera_rot.x_axis / k.fx;
        let mut row_hits = vec![NOTHING; w];
        for (v, texels) in depth.texels.chunks_exact(w).enumerate() {
            let row =
                world_from_camera_rot * Vec3A::new(-k.cx / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
            for (u, (texel, out)) in texels.iter().zip(&mut row_hits).enumerate() {
                let dir = row + step * u as f32;
                let hit = if texel.face == NO_FACE {
                    NOTHING
                } else {
                    let (colour, id) = looks.faces[texel.face as usize];
                    (1.0 / texel.inv_depth, colour, id)
                };
                *out = self.with_floor(&looks, camera_in_world, dir, hit);
            }
            frame.push_row(&row_hits);
        }
        frame.finish(k, world_from_camera)
    }

    /// The parameter at which `origin + t·dir` meets the floor (going down) or the ceiling
    /// (going up) inside a room, if that is nearer than `nearest`, and that room.
    fn floor_or_ceiling(&self, origin: Vec3A, dir: Vec3A, nearest: f32) -> Option<(f32, u16)> {
        if dir.z.abs() <= 1e-9 {
            return None;
        }
        // A hit clearly between the floor and the ceiling is nearer than either plane (the
        // ray crosses neither before it): no division. The margin dwarfs any rounding.
        const CLEARLY_M: f32 = 1e-3;
        let hit_z = origin.z + dir.z * nearest;
        if hit_z > CLEARLY_M && hit_z < self.ceiling_m - CLEARLY_M {
            return None;
        }
        let z = if dir.z < 0.0 { 0.0 } else { self.ceiling_m };
        let t = (z - origin.z) / dir.z;
        if !(t > NEAR_M && t < nearest) {
            return None;
        }
        let room = self
            .floor_cells
            .room_at(origin.x + dir.x * t, origin.y + dir.y * t);
        (room != NO_ROOM).then_some((t, room))
    }

    /// The same frame by casting one ray per pixel through a bounding volume hierarchy: slower
    /// than [`Self::render`], and the independent reference it is tested against.
    pub fn ray_cast(&self, intrinsics: &PinholeIntrinsics, world_from_camera: &Pose) -> Frame {
        let mut stack = Vec::with_capacity(64);
        let mut scratch = Scratch::default();
        self.expose(self.exposure(world_from_camera), &mut scratch);
        let looks = Looks {
            faces: &scratch.face_look,
            floors: &scratch.floor_srgb,
            ceilings: &scratch.ceiling_srgb,
        };
        let camera_in_world = Vec3A::from(world_from_camera.translation);
        let world_from_camera_rot = Mat3A::from(world_from_camera.rotation_matrix());
        let mut frame = FrameWriter::new(intrinsics.pixel_count(), self.depth_range);
        for v in 0..intrinsics.height {
            let row_hits: Vec<_> = (0..intrinsics.width)
                .map(|u| {
                    let ray_in_camera = Vec3A::from(intrinsics.pixel_ray(u as f32, v as f32));
                    let ray_in_world = world_from_camera_rot * ray_in_camera;
                    let hit = self.cast(&looks, camera_in_world, ray_in_world, &mut stack);
                    self.with_floor(
                        &looks,
                        camera_in_world,
                        ray_in_world,
                        hit.unwrap_or(NOTHING),
                    )
                })
                .collect();
            frame.push_row(&row_hits);
        }
        frame.finish(intrinsics, world_from_camera)
    }

    /// `hit` (its t, colour and instance; [`NOTHING`] for none), or the floor or ceiling
    /// where it is nearer and inside a room.
    #[inline(always)]
    fn with_floor(
        &self,
        looks: &Looks<'_>,
        origin: Vec3A,
        dir: Vec3A,
        hit: (f32, [u8; 3], u32),
    ) -> (f32, [u8; 3], u32) {
        match self.floor_or_ceiling(origin, dir, hit.0) {
            Some((t, room)) if dir.z < 0.0 => (t, looks.floors[usize::from(room)], NO_INSTANCE),
            Some((t, room)) => (t, looks.ceilings[usize::from(room)], NO_INSTANCE),
            None => hit,
        }
    }

    /// The nearest box hit along `origin + t·dir`: its t, shaded sRGB colour and instance.
    /// Children are visited near first, so the bound tightens early.
    fn cast(
        &self,
        looks: &Looks<'_>,
        origin: Vec3A,
        dir: Vec3A,
        stack: &mut Vec<(u32, f32)>,
    ) -> Option<(f32, [u8; 3], u32)> {
        let mut best_t = f32::INFINITY;
        let mut best: Option<usize> = None;
        let inv = dir.recip();
        stack.clear();
        if let Some(root) = self.nodes.first() {
            stack.push((0, slab(origin, inv, root.min, root.max)));
        }
        while let Some((ni, t_entry)) = stack.pop() {
            // A node pushed earlier may lie beyond a hit found since.
            if t_entry >= best_t {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count == 0 {
                // Both children at once: skip the missed, descend into the nearer first.
                let (l, r) = (node.start, node.start + 1);
                let (nl, nr) = (&self.nodes[l as usize], &self.nodes[r as usize]);
                let tl = slab(origin, inv, nl.min, nl.max);
                let tr = slab(origin, inv, nr.min, nr.max);
                let (near, t_near, far, t_far) = if tl <= tr {
                    (l, tl, r, tr)
                } else {
                    (r, tr, l, tl)
                };
                if t_far < best_t {
                    stack.push((far, t_far));
                }
                if t_near < best_t {
                    stack.push((near, t_near));
                }
                continue;
            }
            for pi in node.start..node.start + node.count {
                let p = &self.prims[pi as usize];
                if let Some(t) = hit_box(p, origin, dir)
                    && t < best_t
                {
                    best_t = t;
                    best = Some(pi as usize);
                }
            }
        }
        best.map(|pi| {
            let p = &self.prims[pi];
            let face = 6 * pi + box_face(p, origin + dir * best_t);
            let (colour, id) = looks.faces[face];
            (best_t, colour, id)
        })
    }

    fn build_bvh(&mut self) {
        self.nodes.clear();
        if self.prims.is_empty() {
            return;
        }
        let n = self.prims.len();
        self.nodes.push(Node {
            min: Vec3A::ZERO,
            max: Vec3A::ZERO,
            start: 0,
            count: n as u32,
        });
        self.split(0, 0, n);
    }

    /// The axis and centre coordinate that split `prims[start..end]` with the least
    /// surface-area cost.
    fn sah_split(&self, start: usize, end: usize, lo: Vec3A, hi: Vec3A) -> (usize, f32) {
        const BINS: usize = 12;
        let area = |a: Vec3A, b: Vec3A| {
            let d = (b - a).max(Vec3A::ZERO);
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
                Vec3A::splat(f32::INFINITY),
                Vec3A::splat(f32::NEG_INFINITY),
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
                            Vec3A::splat(f32::INFINITY),
                            Vec3A::splat(f32::NEG_INFINITY),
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
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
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
                min: Vec3A::ZERO,
                max: Vec3A::ZERO,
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

fn prim(b: &Obb, colour: Vec3, instance: u32) -> Prim {
    Prim {
        center: b.center.into(),
        half: b.half_extents.max(Vec3::splat(1e-3)).into(),
        box_from_world: Mat3A::from_quat(b.rotation.inverse()),
        colour,
        instance,
    }
}

fn prim_bounds(p: &Prim) -> (Vec3A, Vec3A) {
    // |R| · half, with R = box → world.
    let r = p.box_from_world.transpose();
    let e = Vec3A::new(
        r.row(0).abs().dot(p.half),
        r.row(1).abs().dot(p.half),
        r.row(2).abs().dot(p.half),
    );
    (p.center - e, p.center + e)
}

/// Entry parameter of a ray into an axis-aligned box (∞ when missed).
fn slab(origin: Vec3A, inv: Vec3A, min: Vec3A, max: Vec3A) -> f32 {
    let t0 = (min - origin) * inv;
    let t1 = (max - origin) * inv;
    let tmin = t0.min(t1).max_element().max(0.0);
    let tmax = t0.max(t1).min_element();
    if tmin <= tmax { tmin } else { f32::INFINITY }
}

/// Ray–oriented-box entry parameter t (> 0); `None` when missed or the camera is inside.
fn hit_box(p: &Prim, origin: Vec3A, dir: Vec3A) -> Option<f32> {
    let o = p.box_from_world * (origin - p.center);
    let inv = (p.box_from_world * dir).recip();
    let t0 = (-p.half - o) * inv;
    let t1 = (p.half - o) * inv;
    let tmin = t0.min(t1).max_element();
    let tmax = t0.max(t1).min_element();
    (tmin > NEAR_M && tmax >= tmin).then_some(tmin)
}

/// Which face of `p` ([`box_faces`] order: +x, −x, +y, −y, +z, −z of the box) is nearest
/// to `point_in_world` (a point on its surface).
fn box_face(p: &Prim, point_in_world: Vec3A) -> usize {
    let local = p.box_from_world * (point_in_world - p.center);
    // The face whose plane the point is closest to, relative to the box's size.
    let gap = p.half - local.abs();
    let axis = gap.min_position();
    2 * axis + usize::from(local[axis] < 0.0)
}

fn shade(colour: Vec3, normal: impl Into<Vec3>) -> Vec3 {
    let lambert = normal
        .into()
        .normalize_or_zero()
        .dot(LIGHT.normalize())
        .abs();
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
    tilted_camera_pose(position_in_world, yaw, 0.0, height_m)
}

/// [`camera_pose`] with the camera tilted down by `tilt` radians (a pan-tilt head turning
/// about its own centre; negative tilts up).
pub fn tilted_camera_pose(position_in_world: Vec2, yaw: f32, tilt: f32, height_m: f32) -> Pose {
    let forward = Vec3::new(yaw.cos() * tilt.cos(), yaw.sin() * tilt.cos(), -tilt.sin());
    let right = Vec3::new(yaw.sin(), -yaw.cos(), 0.0);
    let down = forward.cross(right);
    Pose::new(
        glam::Quat::from_mat3(&Mat3::from_cols(right, down, forward)).normalize(),
        position_in_world.extend(height_m),
    )
}

/// The pose of a camera at `camera_in_world` looking at `target_in_world`, its image rows
/// level (x right, y down, z forward, as OpenCV). The target must not be straight above or
/// below the camera.
pub fn look_at_pose(camera_in_world: Vec3, target_in_world: Vec3) -> Pose {
    let forward = (target_in_world - camera_in_world).normalize();
    let right = forward.cross(Vec3::Z).normalize();
    let down = forward.cross(right);
    Pose::new(
        glam::Quat::from_mat3(&Mat3::from_cols(right, down, forward)).normalize(),
        camera_in_world,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_centres_its_target_and_level_look_at_is_camera_pose() {
        let eye = Vec3::new(1.0, 2.0, 0.88);
        let target = Vec3::new(2.0, 3.0, 0.3);
        let p = look_at_pose(eye, target);
        let k = PinholeIntrinsics::from_hfov(101, 77, 79.0);
        let px = k
            .project(p.inverse().transform_point(target))
            .expect("in front");
        assert!(
            (px.x - k.cx).abs() < 1e-3 && (px.y - k.cy).abs() < 1e-3,
            "{px}"
        );
        let level = look_at_pose(eye, Vec3::new(1.0, 5.0, 0.88));
        let same = camera_pose(Vec2::new(1.0, 2.0), std::f32::consts::FRAC_PI_2, 0.88);
        assert!(level.rotation.angle_between(same.rotation) < 1e-4);
    }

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
