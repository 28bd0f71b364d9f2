//! Inspection: which parts of each carrier the camera has seen closely enough to tell it
//! holds nothing.
//!
//! The paper crosses a carrier off once the robot went to it and looked around, and crosses
//! off on the way every carrier seen within `r` holding no candidate. A glimpse of one corner
//! from 1.5 m does not show a pen on the far end: a small object covers too few pixels to be
//! detected there, or was hidden. So each carrier is sampled at points where things lie —
//! a grid over its top, and over the level halfway up (a seat, a basin's floor, a shelf) —
//! and a point counts as **seen** when a frame looked at it from within
//! `nav.inspect_range_m` and its depth reading either reached the point (nothing in front
//! of it) or, for a point halfway up, stopped on the carrier itself (the point is inside
//! solid furniture, where no camera sees anything). A point over the top is seen only when
//! reached: the top's own edge in front of it (a counter above the camera) hides what lies
//! there. Points below a level camera's view from where the robot stands are looked down at
//! ([`Inspection::look_down_points`]). A carrier is **inspected** when `nav.inspect_coverage` of its
//! points are seen; only then is it crossed off, or after `nav.inspect_visits` visits.
//! Until then the robot comes back to it from the side facing its unseen points
//! ([`Inspection::unseen_centre`]).
//!
//! Only the robot's own frames and its graph's boxes are used (no ground truth).

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};
use oon_config::NavConfig;
use oon_crsg::{CameraView, Crsg};
use oon_geom::Obb;

/// Sample points are this far apart over a carrier's levels, metres.
const SPACING_M: f32 = 0.25;
/// Points lie this far above the level they sample (where a thing's body is).
const LIFT_M: f32 = 0.03;
/// A depth reading this close to a point's depth reaches it; a reading stopping this close to
/// the carrier's box stops on the carrier, metres.
const DEPTH_TOLERANCE_M: f32 = 0.08;
/// A point this close to the edge of a level camera's view is looked down at too, radians.
const LOOK_MARGIN_RAD: f32 = 0.1;
/// Carriers lower than this have one level (their top).
const TWO_LEVELS_MIN_HEIGHT_M: f32 = 0.5;
/// A point of a carrier's changed box this close to a point seen on its old box is seen,
/// metres (within one grid cell's half diagonal).
const CARRIED_OVER_M: f32 = SPACING_M * std::f32::consts::FRAC_1_SQRT_2;

/// How much of one carrier has been seen.
#[derive(Debug, Clone, PartialEq)]
struct Coverage {
    /// The carrier's box the points were laid on.
    bbox: Obb,
    points_in_world: Vec<Vec3>,
    seen: Vec<bool>,
}

impl Coverage {
    fn new(bbox: Obb) -> Self {
        let points_in_world = sample_points(&bbox);
        let seen = vec![false; points_in_world.len()];
        Self {
            bbox,
            points_in_world,
            seen,
        }
    }

    /// `self` (laid on a changed box) keeps as seen each point that lies within
    /// [`CARRIED_OVER_M`] of a point `old` had seen: what the camera saw of a carrier stays
    /// seen when its box grows.
    fn carry_over(&mut self, old: &Coverage) {
        let seen_before: Vec<Vec3> = old
            .points_in_world
            .iter()
            .zip(&old.seen)
            .filter(|(_, s)| **s)
            .map(|(p, _)| *p)
            .collect();
        for (p, seen) in self.points_in_world.iter().zip(self.seen.iter_mut()) {
            *seen = seen_before.iter().any(|q| q.distance(*p) <= CARRIED_OVER_M);
        }
    }

    fn share_seen(&self) -> f32 {
        if self.seen.is_empty() {
            return 1.0;
        }
        self.seen.iter().filter(|s| **s).count() as f32 / self.seen.len() as f32
    }
}

/// Whether `point` lies over the top of box `bbox` (where the carrier's own body in front of
/// it hides it, rather than holding it).
fn over_top(bbox: &Obb, point: Vec3) -> bool {
    point.z > bbox.center.z + bbox.half_extents.z
}

/// The points where things would lie on a carrier with box `bbox`: a grid `SPACING_M`
/// apart over its top and, for one at least `TWO_LEVELS_MIN_HEIGHT_M` tall, over the level
/// halfway up; each `LIFT_M` above its level.
pub fn sample_points(bbox: &Obb) -> Vec<Vec3> {
    let h = bbox.half_extents;
    let (nx, ny) = (
        ((2.0 * h.x / SPACING_M).ceil() as usize).max(1),
        ((2.0 * h.y / SPACING_M).ceil() as usize).max(1),
    );
    let mut levels = vec![h.z];
    if 2.0 * h.z >= TWO_LEVELS_MIN_HEIGHT_M {
        levels.push(0.0);
    }
    let mut out = Vec::with_capacity(nx * ny * levels.len());
    for z in levels {
        for j in 0..ny {
            for i in 0..nx {
                let local = Vec3::new(
                    -h.x + (i as f32 + 0.5) * 2.0 * h.x / nx as f32,
                    -h.y + (j as f32 + 0.5) * 2.0 * h.y / ny as f32,
                    z + LIFT_M,
                );
                out.push(bbox.center + bbox.rotation * local);
            }
        }
    }
    out
}

/// The inspection of a goal's carriers, frame by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    range_m: f32,
    coverage_needed: f32,
    carriers: BTreeMap<u32, Coverage>,
}

impl Inspection {
    /// Nothing seen yet, with the `inspect_*` parameters of `cfg`.
    pub fn new(cfg: &NavConfig) -> Self {
        Self {
            range_m: cfg.inspect_range_m,
            coverage_needed: cfg.inspect_coverage,
            carriers: BTreeMap::new(),
        }
    }

    /// Marks the points of `graph`'s carriers that `view` saw (within range, reached by its
    /// depth or inside the carrier). A carrier whose box changed (adaptation grew it) is
    /// sampled afresh, its points near ones seen before still seen.
    pub fn observe(&mut self, graph: &Crsg, view: &CameraView<'_>) {
        let camera_in_world = view.world_from_camera.translation;
        let camera_from_world = view.world_from_camera.inverse();
        let k = &view.intrinsics;
        for carrier in graph.carriers() {
            if carrier.bbox.distance_to_point(camera_in_world) > self.range_m {
                continue;
            }
            let c = self
                .carriers
                .entry(carrier.id)
                .or_insert_with(|| Coverage::new(carrier.bbox));
            if c.bbox != carrier.bbox {
                let old = std::mem::replace(c, Coverage::new(carrier.bbox));
                c.carry_over(&old);
            }
            let inflated = Obb {
                half_extents: c.bbox.half_extents + Vec3::splat(DEPTH_TOLERANCE_M),
                ..c.bbox
            };
            let bbox = c.bbox;
            for (p, seen) in c.points_in_world.iter().zip(c.seen.iter_mut()) {
                if *seen || p.distance(camera_in_world) > self.range_m {
                    continue;
                }
                let p_cam = camera_from_world.transform_point(*p);
                let Some(px) = k.project(p_cam) else {
                    continue;
                };
                let (u, v) = (px.x.round(), px.y.round());
                if u < 0.0 || v < 0.0 || u >= k.width as f32 || v >= k.height as f32 {
                    continue;
                }
                let d = view
                    .depth_m
                    .get(v as usize * k.width as usize + u as usize)
                    .copied()
                    .unwrap_or(0.0);
                if !(d.is_finite() && d > 0.0) {
                    continue;
                }
                let reached = d >= p_cam.z - DEPTH_TOLERANCE_M;
                let on_carrier = || {
                    let hit_in_world = view.world_from_camera.transform_point(k.unproject(u, v, d));
                    inflated.contains(hit_in_world)
                };
                // A point over the top hidden by the carrier's own edge (a counter above
                // the camera) is not seen: a thing lying there would be hidden too.
                if reached || (!over_top(&bbox, *p) && on_carrier()) {
                    *seen = true;
                }
            }
        }
    }

    /// The share of `carrier`'s points seen (0 for a carrier no frame came near).
    pub fn share_seen(&self, carrier: u32) -> f32 {
        self.carriers
            .get(&carrier)
            .map_or(0.0, Coverage::share_seen)
    }

    /// Whether `carrier` was inspected: at least `nav.inspect_coverage` of it seen.
    pub fn inspected(&self, carrier: u32) -> bool {
        self.share_seen(carrier) >= self.coverage_needed
    }

    /// Where to look down at from `stand_in_world` to see what of `carrier` (box `bbox`) a
    /// level camera `eye_height_m` above the floor, seeing `half_vfov` radians below its
    /// axis, would not: of the carrier's points not seen yet, those below that view (a low
    /// table's top from close by, a lower shelf), each level's middle, the levels with most
    /// such points first, at most `n`.
    pub fn look_down_points(
        &self,
        carrier: u32,
        bbox: &Obb,
        stand_in_world: Vec2,
        eye_height_m: f32,
        half_vfov: f32,
        n: usize,
    ) -> Vec<Vec3> {
        let fresh;
        let c = match self.carriers.get(&carrier).filter(|c| c.bbox == *bbox) {
            Some(c) => c,
            None => {
                fresh = Coverage::new(*bbox);
                &fresh
            }
        };
        // Levels by height, in millimetres; per level, the points below the view.
        let mut levels: BTreeMap<i32, (Vec3, usize)> = BTreeMap::new();
        for (p, _) in c.points_in_world.iter().zip(&c.seen).filter(|(_, s)| !**s) {
            let below = (eye_height_m - p.z).atan2(p.truncate().distance(stand_in_world));
            if below > half_vfov - LOOK_MARGIN_RAD {
                let e = levels
                    .entry((p.z * 1000.0).round() as i32)
                    .or_insert((Vec3::ZERO, 0));
                e.0 += *p;
                e.1 += 1;
            }
        }
        let mut out: Vec<(Vec3, usize)> = levels
            .into_values()
            .map(|(sum, k)| (sum / k as f32, k))
            .collect();
        out.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.z.total_cmp(&b.0.z)));
        out.into_iter().take(n).map(|(p, _)| p).collect()
    }

    /// The middle (x–y) of `carrier`'s unseen points, when some of it was seen and some not:
    /// where to look from next.
    pub fn unseen_centre(&self, carrier: u32) -> Option<Vec2> {
        let c = self.carriers.get(&carrier)?;
        let unseen: Vec<Vec2> = c
            .points_in_world
            .iter()
            .zip(&c.seen)
            .filter(|(_, s)| !**s)
            .map(|(p, _)| p.truncate())
            .collect();
        if unseen.is_empty() || unseen.len() == c.seen.len() {
            return None;
        }
        Some(unseen.iter().copied().sum::<Vec2>() / unseen.len() as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_nodes::node;
    use glam::Quat;
    use oon_geom::{PinholeIntrinsics, Pose};

    /// A level camera at `eye`, looking along +x, and a depth image of a floor-less world
    /// holding only an axis-aligned box `solid` (ray-cast exactly).
    fn view_of(eye: Vec3, solid: &Obb, k: &PinholeIntrinsics) -> (Pose, Vec<f32>) {
        // Camera frame (x right, y down, z forward) to world (x forward, y left, z up).
        let rotation = Quat::from_mat3(&glam::Mat3::from_cols(
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, 0.0),
        ));
        let world_from_camera = Pose::new(rotation, eye);
        let aabb = solid.aabb();
        let mut depth = vec![0.0; k.pixel_count()];
        for v in 0..k.height {
            for u in 0..k.width {
                let dir = world_from_camera.rotation * k.pixel_ray(u as f32, v as f32);
                // Slab test; depth along the optical axis is the ray parameter (ray z = 1).
                let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
                for a in 0..3 {
                    let (o, d) = (eye[a], dir[a]);
                    let (lo, hi) = (aabb.min[a], aabb.max[a]);
                    if d.abs() < 1e-9 {
                        if o < lo || o > hi {
                            t0 = f32::INFINITY;
                        }
                        continue;
                    }
                    let (a0, a1) = ((lo - o) / d, (hi - o) / d);
                    t0 = t0.max(a0.min(a1));
                    t1 = t1.min(a0.max(a1));
                }
                if t0 <= t1 && t0.is_finite() {
                    depth[(v * k.width + u) as usize] = t0;
                }
            }
        }
        (world_from_camera, depth)
    }

    fn cfg() -> NavConfig {
        NavConfig::default()
    }

    /// A graph of one carrier, id 1, with box `solid`.
    fn one_carrier(solid: &Obb) -> Crsg {
        let mut g = Crsg::new("test");
        g.objects = vec![node(
            1,
            solid.center,
            2.0 * solid.half_extents,
            vec![1.0],
            None,
        )];
        g
    }

    /// `inspection` of `g` takes in a 160 × 120 frame from a level camera at `eye` looking
    /// along +x at the box `solid` ([`view_of`]).
    fn look_from(inspection: &mut Inspection, g: &Crsg, solid: &Obb, eye: Vec3) {
        let k = PinholeIntrinsics::from_hfov(160, 120, 79.0);
        let (pose, depth) = view_of(eye, solid, &k);
        inspection.observe(
            g,
            &CameraView {
                intrinsics: k,
                world_from_camera: pose,
                depth_m: &depth,
            },
        );
    }

    #[test]
    fn a_glimpse_of_one_end_does_not_inspect_a_long_table_and_the_far_end_is_next() {
        // A 3 m table, 0.75 m high, from x = 1 to x = 4; the camera 0.5 m before it.
        let table = Obb::upright(Vec3::new(2.5, 0.0, 0.375), Vec3::new(3.0, 0.8, 0.75), 0.0);
        let g = one_carrier(&table);
        let mut inspection = Inspection::new(&cfg());
        look_from(&mut inspection, &g, &table, Vec3::new(0.5, 0.0, 0.88));
        let near_end = inspection.share_seen(1);
        assert!(near_end > 0.0 && near_end < 0.5, "{near_end}");
        assert!(!inspection.inspected(1));
        let next = inspection.unseen_centre(1).expect("part seen");
        assert!(next.x > 2.5, "the far end: {next}");
        // From the middle of its long side (looking along +x from x = 1.7 and again from
        // x = 3.0), the rest comes into range.
        for x in [1.7, 3.0] {
            look_from(&mut inspection, &g, &table, Vec3::new(x, 0.0, 0.88));
        }
        assert!(
            inspection.share_seen(1) > near_end,
            "{}",
            inspection.share_seen(1)
        );
    }

    #[test]
    fn what_was_seen_of_a_carrier_stays_seen_when_its_box_grows() {
        // The near half of a 3 m table seen; then adaptation grows its box by 0.5 m at the
        // far end: the near half is still seen, the new end is not.
        let table = Obb::upright(Vec3::new(2.5, 0.0, 0.375), Vec3::new(3.0, 0.8, 0.75), 0.0);
        let mut g = one_carrier(&table);
        let mut inspection = Inspection::new(&cfg());
        look_from(&mut inspection, &g, &table, Vec3::new(0.5, 0.0, 0.88));
        let seen = inspection.share_seen(1);
        assert!(seen > 0.0);
        let grown = Obb::upright(Vec3::new(2.75, 0.0, 0.375), Vec3::new(3.5, 0.8, 0.75), 0.0);
        g.objects[0].bbox = grown;
        // A frame from the same place with no depth reading on the table (a world holding
        // only a box far off) takes in the new box and sees nothing more of it.
        let far = Obb::upright(Vec3::new(90.0, 0.0, 0.5), Vec3::splat(1.0), 0.0);
        look_from(&mut inspection, &g, &far, Vec3::new(0.5, 0.0, 0.88));
        let after = inspection.share_seen(1);
        assert!(
            after > 0.6 * seen && after < seen,
            "seen {seen} of the old box, {after} of the grown one"
        );
        assert!(inspection.unseen_centre(1).is_some_and(|c| c.x > 2.5));
    }

    #[test]
    fn points_lie_over_the_top_and_halfway_up_a_tall_carrier() {
        let low = Obb::upright(Vec3::new(0.0, 0.0, 0.2), Vec3::new(1.0, 0.5, 0.4), 0.0);
        let p = sample_points(&low);
        assert_eq!(p.len(), 4 * 2);
        assert!(p.iter().all(|q| (q.z - (0.4 + LIFT_M)).abs() < 1e-5));
        let sofa = Obb::upright(Vec3::new(0.0, 0.0, 0.45), Vec3::new(2.0, 0.9, 0.9), 0.3);
        let p = sample_points(&sofa);
        assert_eq!(p.len(), 2 * 8 * 4);
        assert!(p.iter().any(|q| (q.z - (0.45 + LIFT_M)).abs() < 1e-5));
        assert!(
            p.iter()
                .all(|q| sofa.distance_to_point(*q) <= LIFT_M + 1e-4)
        );
    }

    #[test]
    fn a_counter_above_the_camera_hides_its_top_from_it() {
        // A 0.95 m counter, 0.6 m deep, its front 0.5 m ahead of the camera.
        let counter = Obb::upright(Vec3::new(1.3, 0.0, 0.475), Vec3::new(0.6, 1.0, 0.95), 0.0);
        let g = one_carrier(&counter);
        let seen_from = |eye: Vec3| {
            let mut inspection = Inspection::new(&cfg());
            look_from(&mut inspection, &g, &counter, eye);
            let c = &inspection.carriers[&1];
            let top: Vec<bool> = c
                .seen
                .iter()
                .zip(&c.points_in_world)
                .filter(|(_, p)| over_top(&c.bbox, **p))
                .map(|(s, _)| *s)
                .collect();
            top.iter().filter(|s| **s).count() as f32 / top.len() as f32
        };
        // From 0.88 m the counter's front edge hides its top; from 1.1 m it is in view.
        assert_eq!(seen_from(Vec3::new(0.5, 0.0, 0.88)), 0.0);
        assert!(seen_from(Vec3::new(0.5, 0.0, 1.1)) > 0.5);
    }

    #[test]
    fn a_low_table_by_the_robot_is_looked_down_at_not_a_far_one() {
        // A coffee table 0.45 m high, 1 m × 0.6 m; a camera 1.1 m up seeing 0.41 rad below
        // its axis (79° × 4:3).
        let table = Obb::upright(Vec3::new(1.0, 0.0, 0.225), Vec3::new(1.0, 0.6, 0.45), 0.0);
        let inspection = Inspection::new(&cfg());
        let half_vfov = ((79.0f32.to_radians() / 2.0).tan() * 0.75).atan();
        let near = inspection.look_down_points(1, &table, Vec2::new(0.2, 0.0), 1.1, half_vfov, 2);
        assert_eq!(near.len(), 1, "its top: {near:?}");
        assert!((near[0].z - (0.45 + LIFT_M)).abs() < 1e-4);
        assert!(table.distance_to_point(near[0]) <= LIFT_M + 1e-4);
        let far = inspection.look_down_points(1, &table, Vec2::new(-2.5, 0.0), 1.1, half_vfov, 2);
        assert!(far.is_empty(), "{far:?}");
        let none = inspection.look_down_points(1, &table, Vec2::new(0.2, 0.0), 1.1, half_vfov, 0);
        assert!(none.is_empty());
    }

    #[test]
    fn a_carrier_no_frame_came_near_is_not_inspected() {
        let inspection = Inspection::new(&cfg());
        assert_eq!(inspection.share_seen(7), 0.0);
        assert!(!inspection.inspected(7));
        assert_eq!(inspection.unseen_centre(7), None);
    }
}
