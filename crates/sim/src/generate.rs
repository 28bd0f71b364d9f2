//! Procedural houses from a seed, furnished with ProcTHOR's real priors.
//!
//! 1. A room program: a kitchen and a living room, then bedrooms and bathrooms (more living
//!    rooms in large houses), each with a target area drawn from a realistic range.
//! 2. A floor plan: the house rectangle is sliced recursively into rectangular rooms of
//!    about those areas; layouts with rooms narrower than `min_room_side_m` or longer than
//!    3:1 are redrawn.
//! 3. Doors: a random spanning tree over rooms that share enough wall (living rooms first, a
//!    bathroom gets one door), plus extra doors with `extra_door_probability`. Windows on
//!    outside walls.
//! 4. Furniture: each room type's anchors (a kitchen's counter and fridge, a bedroom's bed…)
//!    then extras drawn by ProcTHOR's placement weights for that room type, each with a real
//!    asset's size, against a wall facing the room (or in the middle, where ProcTHOR puts
//!    it), never overlapping, clear of doors, and only where the room stays navigable.
//! 5. Small objects on every receptacle's top, drawn by `receptacles.json` counts, each with a
//!    colour and its asset's material; some categories get same-category distractors in
//!    other colours.
//!
//! Every random choice comes from one ChaCha8 generator seeded with the house's seed.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use glam::{Vec2, Vec3};
use oon_config::HouseConfig;
use oon_geom::Obb;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::attributes::COLOURS;
use crate::priors::HousePriors;
use crate::procthor::AssetInfo;
use crate::{Opening, Room, Scene, SceneObject, Wall};

/// Why no house could be made.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// No floor plan satisfied the constraints.
    #[error("no valid floor plan for {rooms} rooms after {tries} tries (seed {seed})")]
    NoLayout {
        /// Rooms asked for.
        rooms: usize,
        /// Layouts tried.
        tries: usize,
        /// The seed.
        seed: u64,
    },
    /// The priors have no asset of a type the room program needs.
    #[error("ProcTHOR's asset database has no usable {0} asset")]
    NoAsset(String),
}

/// An axis-aligned rectangle on the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub(crate) min: Vec2,
    pub(crate) max: Vec2,
}

impl Rect {
    fn size(&self) -> Vec2 {
        self.max - self.min
    }
    fn area(&self) -> f32 {
        let s = self.size();
        s.x * s.y
    }
    fn overlaps(&self, o: &Rect, margin: f32) -> bool {
        self.min.x < o.max.x + margin
            && o.min.x < self.max.x + margin
            && self.min.y < o.max.y + margin
            && o.min.y < self.max.y + margin
    }
    fn inside(&self, o: &Rect) -> bool {
        self.min.cmpge(o.min).all() && self.max.cmple(o.max).all()
    }
    fn corners(&self) -> Vec<Vec2> {
        vec![
            self.min,
            Vec2::new(self.max.x, self.min.y),
            self.max,
            Vec2::new(self.min.x, self.max.y),
        ]
    }
}

/// A door between two rooms on a shared wall line.
#[derive(Debug, Clone)]
struct Door {
    rooms: (usize, usize),
    start: Vec2,
    end: Vec2,
}

/// Builds houses.
pub struct HouseGenerator<'a> {
    cfg: HouseConfig,
    priors: &'a HousePriors,
}

const ROOM_AREAS: [(&str, f32, f32); 4] = [
    ("Kitchen", 10.0, 20.0),
    ("LivingRoom", 16.0, 30.0),
    ("Bedroom", 10.0, 18.0),
    ("Bathroom", 5.0, 9.0),
];

/// Furniture every room of a type gets, before the extras.
fn anchors(room_type: &str) -> &'static [&'static str] {
    match room_type {
        "Kitchen" => &["CounterTop", "Fridge", "DiningTable"],
        "LivingRoom" => &["Sofa", "TVStand", "CoffeeTable"],
        "Bedroom" => &["Bed", "Dresser", "SideTable"],
        "Bathroom" => &["Toilet", "Sink"],
        _ => &[],
    }
}

impl<'a> HouseGenerator<'a> {
    /// A generator with these parameters and priors.
    pub fn new(cfg: &HouseConfig, priors: &'a HousePriors) -> Self {
        Self {
            cfg: cfg.clone(),
            priors,
        }
    }

    /// The house of `seed`, with `rooms` rooms (or a seeded number between `rooms_min` and
    /// `rooms_max`).
    pub fn generate(&self, seed: u64, rooms: Option<usize>) -> Result<Scene, GenerateError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let k = rooms
            .unwrap_or_else(|| rng.random_range(self.cfg.rooms_min..=self.cfg.rooms_max))
            .max(1);
        let program = room_program(k, &mut rng);
        let tries = 400;
        let mut found = None;
        let (mut bad_plans, mut bad_doors) = (0, 0);
        for _ in 0..tries {
            match self.layout(&program, &mut rng) {
                None => bad_plans += 1,
                Some(plan) => match self.doors(&program, &plan, &mut rng) {
                    None => bad_doors += 1,
                    Some(doors) => {
                        found = Some((plan, doors));
                        break;
                    }
                },
            }
        }
        tracing::debug!(seed, bad_plans, bad_doors, "floor plans redrawn");
        let Some((plan, doors)) = found else {
            return Err(GenerateError::NoLayout {
                rooms: k,
                tries,
                seed,
            });
        };
        let mut scene = Scene::empty(format!("generated_{seed}_{k}rooms"));
        scene.source = Some(format!("generated: seed {seed}, {k} rooms"));
        let room_id = |i: usize| format!("room|{i}");
        for (i, (t, _)) in program.iter().enumerate() {
            scene.rooms.push(Room {
                id: room_id(i),
                room_type: (*t).to_owned(),
                floor_polygon: plan[i].corners(),
            });
        }
        // Four walls a room, counter-clockwise, each facing its room.
        for (i, r) in plan.iter().enumerate() {
            let c = r.corners();
            for s in 0..4 {
                scene.walls.push(Wall {
                    id: format!("wall|{i}|{s}"),
                    room: Some(room_id(i)),
                    start: c[s],
                    end: c[(s + 1) % 4],
                    height_m: self.cfg.wall_height_m,
                });
            }
        }
        let door_assets = self.priors.assets.assets_of_type("Doorway");
        for (n, d) in doors.iter().enumerate() {
            let wall = wall_on_line(&plan[d.rooms.0], d.rooms.0, d.start, d.end);
            scene.doors.push(Opening {
                id: format!("door|{}|{}", d.rooms.0, d.rooms.1),
                asset_id: door_assets.get(n % door_assets.len().max(1)).cloned(),
                rooms: [room_id(d.rooms.0), room_id(d.rooms.1)],
                wall,
                start: d.start,
                end: d.end,
                bottom_m: 0.0,
                top_m: self.cfg.door_height_m,
            });
        }
        self.windows(&mut scene, &plan, &mut rng);
        let mut furniture: Vec<(usize, Rect)> = Vec::new();
        for (i, (room_type, _)) in program.iter().enumerate() {
            self.furnish(
                &mut scene,
                i,
                room_type,
                &plan[i],
                &doors,
                &mut furniture,
                &mut rng,
            )?;
        }
        self.place_items(&mut scene, &mut rng);
        Ok(scene)
    }

    /// Slices the house rectangle into the program's rooms.
    fn layout(&self, program: &[(&str, f32)], rng: &mut ChaCha8Rng) -> Option<Vec<Rect>> {
        let total: f32 = program.iter().map(|p| p.1).sum();
        let aspect = rng.random_range(1.0f32..1.5);
        let w = snap((total * aspect).sqrt());
        let h = snap(total / w);
        let mut order: Vec<usize> = (0..program.len()).collect();
        shuffle(&mut order, rng);
        let mut out = vec![
            Rect {
                min: Vec2::ZERO,
                max: Vec2::ZERO
            };
            program.len()
        ];
        let house = Rect {
            min: Vec2::ZERO,
            max: Vec2::new(w, h),
        };
        slice(house, &order, program, &mut out, rng);
        let ok = out.iter().all(|r| {
            let s = r.size();
            s.min_element() >= self.cfg.min_room_side_m && s.max_element() / s.min_element() <= 3.0
        });
        ok.then_some(out)
    }

    /// A spanning tree of doors over rooms sharing enough wall, plus extras.
    fn doors(
        &self,
        program: &[(&str, f32)],
        plan: &[Rect],
        rng: &mut ChaCha8Rng,
    ) -> Option<Vec<Door>> {
        let n = plan.len();
        let need = self.cfg.door_width_m + 0.2;
        let mut shared: BTreeMap<(usize, usize), (Vec2, Vec2)> = BTreeMap::new();
        for i in 0..n {
            for j in (i + 1)..n {
                if let Some(seg) = shared_edge(&plan[i], &plan[j])
                    && seg.0.distance(seg.1) >= need
                {
                    shared.insert((i, j), seg);
                }
            }
        }
        let is_bath = |i: usize| program[i].0 == "Bathroom";
        let start = program
            .iter()
            .position(|p| p.0 == "LivingRoom")
            .unwrap_or(0);
        let mut visited = BTreeSet::from([start]);
        let mut chosen: Vec<(usize, usize)> = Vec::new();
        let mut degree = vec![0usize; n];
        while visited.len() < n {
            // Edges leaving the tree; a bathroom may only hang off the tree, never lead on.
            let frontier: Vec<((usize, usize), f64)> = shared
                .keys()
                .filter(|(a, b)| visited.contains(a) != visited.contains(b))
                .filter(|(a, b)| {
                    let inside = if visited.contains(a) { *a } else { *b };
                    !is_bath(inside)
                })
                .map(|&(a, b)| {
                    let living = program[a].0 == "LivingRoom" || program[b].0 == "LivingRoom";
                    ((a, b), if living { 3.0 } else { 1.0 })
                })
                .collect();
            let pick = frontier.choose_weighted(rng, |e| e.1).ok()?.0;
            visited.insert(pick.0);
            visited.insert(pick.1);
            degree[pick.0] += 1;
            degree[pick.1] += 1;
            chosen.push(pick);
        }
        for &(a, b) in shared.keys() {
            if !chosen.contains(&(a, b))
                && !is_bath(a)
                && !is_bath(b)
                && rng.random_bool(self.cfg.extra_door_probability)
            {
                chosen.push((a, b));
            }
        }
        chosen.sort_unstable();
        let w = self.cfg.door_width_m;
        Some(
            chosen
                .into_iter()
                .map(|(a, b)| {
                    let (s, e) = shared[&(a, b)];
                    let len = s.distance(e);
                    let dir = (e - s) / len;
                    let centre = snap(rng.random_range(w / 2.0 + 0.1..=len - w / 2.0 - 0.1));
                    Door {
                        rooms: (a, b),
                        start: s + dir * (centre - w / 2.0),
                        end: s + dir * (centre + w / 2.0),
                    }
                })
                .collect(),
        )
    }

    /// One window on the longest outside wall of most rooms.
    fn windows(&self, scene: &mut Scene, plan: &[Rect], rng: &mut ChaCha8Rng) {
        let house = plan.iter().fold(plan[0], |a, r| Rect {
            min: a.min.min(r.min),
            max: a.max.max(r.max),
        });
        let assets = self.priors.assets.assets_of_type("Window");
        for (i, r) in plan.iter().enumerate() {
            let c = r.corners();
            let outside = (0..4)
                .filter(|&s| {
                    let (a, b) = (c[s], c[(s + 1) % 4]);
                    (a.x == b.x && (a.x == house.min.x || a.x == house.max.x))
                        || (a.y == b.y && (a.y == house.min.y || a.y == house.max.y))
                })
                .max_by(|&s, &t| {
                    c[s].distance(c[(s + 1) % 4])
                        .total_cmp(&c[t].distance(c[(t + 1) % 4]))
                });
            let Some(s) = outside else { continue };
            if !rng.random_bool(0.8) {
                continue;
            }
            let (a, b) = (c[s], c[(s + 1) % 4]);
            let len = a.distance(b);
            let width = snap(rng.random_range(0.8f32..1.2).min(len - 0.4));
            let at = snap(rng.random_range(0.2 + width / 2.0..=len - 0.2 - width / 2.0));
            let dir = (b - a) / len;
            scene.windows.push(Opening {
                id: format!("window|{i}"),
                asset_id: assets.get(i % assets.len().max(1)).cloned(),
                rooms: [format!("room|{i}"), format!("room|{i}")],
                wall: format!("wall|{i}|{s}"),
                start: a + dir * (at - width / 2.0),
                end: a + dir * (at + width / 2.0),
                bottom_m: 0.8,
                top_m: 2.0,
            });
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn furnish(
        &self,
        scene: &mut Scene,
        room: usize,
        room_type: &str,
        rect: &Rect,
        doors: &[Door],
        placed: &mut Vec<(usize, Rect)>,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), GenerateError> {
        let cands = self
            .priors
            .furniture
            .get(room_type)
            .cloned()
            .unwrap_or_default();
        let mut wanted: Vec<String> = anchors(room_type).iter().map(|s| (*s).to_owned()).collect();
        let budget = self.cfg.furniture_max_cover * rect.area();
        let extras = rng.random_range(1..=4);
        for _ in 0..extras {
            if let Ok((t, _)) = cands.choose_weighted(rng, |c| c.1) {
                wanted.push(t.clone());
            }
        }
        let clear: Vec<Rect> = doors
            .iter()
            .map(|d| {
                let lo = d.start.min(d.end) - Vec2::splat(self.cfg.door_clearance_m);
                let hi = d.start.max(d.end) + Vec2::splat(self.cfg.door_clearance_m);
                Rect { min: lo, max: hi }
            })
            .collect();
        let mut cover = 0.0;
        for (n, t) in wanted.iter().enumerate() {
            let Some((asset, info)) = self.pick_asset(t, rect, rng) else {
                if anchors(room_type).contains(&t.as_str()) {
                    return Err(GenerateError::NoAsset(t.clone()));
                }
                continue;
            };
            let footprint = info.size.x * info.size.y;
            if cover + footprint > budget {
                continue;
            }
            let middle = self.priors.in_middle.contains(t) || t == "CoffeeTable";
            for _attempt in 0..40 {
                let (center, yaw, fp) = if middle {
                    place_middle(rect, info.size, rng)
                } else {
                    place_against_wall(rect, info.size, rng)
                };
                let fp_ok = fp.inside(&Rect {
                    min: rect.min + Vec2::splat(0.01),
                    max: rect.max - Vec2::splat(0.01),
                }) && !placed.iter().any(|(_, p)| p.overlaps(&fp, 0.05))
                    && !clear.iter().any(|c| c.overlaps(&fp, 0.0));
                if !fp_ok {
                    continue;
                }
                let mut trial: Vec<Rect> = placed
                    .iter()
                    .filter(|(r, _)| *r == room)
                    .map(|(_, p)| *p)
                    .collect();
                trial.push(fp);
                if !navigable(rect, &trial, doors, room) {
                    continue;
                }
                placed.push((room, fp));
                cover += footprint;
                scene.objects.push(SceneObject {
                    id: format!("{t}|{room}|{n}"),
                    object_type: t.clone(),
                    asset_id: Some(asset.clone()),
                    bbox: Obb::upright(center.extend(info.size.z / 2.0), info.size, yaw),
                    parent: None,
                    room: Some(format!("room|{room}")),
                    pickupable: false,
                    color_rgb: None,
                    materials: info.materials.clone(),
                    openness: (t == "Fridge").then_some(0.0),
                });
                break;
            }
        }
        Ok(())
    }

    /// A random asset of `t` that fits the room (and a standing one for sinks, a straight one
    /// for counters).
    fn pick_asset(
        &self,
        t: &str,
        rect: &Rect,
        rng: &mut ChaCha8Rng,
    ) -> Option<(String, AssetInfo)> {
        let (room_min, room_max) = (rect.size().min_element(), rect.size().max_element());
        let ok: Vec<&String> = self
            .priors
            .assets
            .assets_of_type(t)
            .iter()
            .filter(|a| {
                self.priors.assets.get(a).is_some_and(|i| {
                    let s = i.size;
                    s.x.min(s.y) <= room_min - 0.7
                        && s.x.max(s.y) <= room_max - 0.2
                        && s.z >= 0.2
                        && s.z <= 2.2
                        && (t != "Sink" || s.z >= 0.6)
                        && (t != "CounterTop" || s.y <= 1.3 && s.x <= 2.6)
                })
            })
            .collect();
        let a = ok.choose(rng)?;
        self.priors.assets.get(a).map(|i| ((*a).clone(), i.clone()))
    }

    /// Small objects on the surfaces (tops, shelves, seats) of every receptacle, then
    /// same-category distractors.
    fn place_items(&self, scene: &mut Scene, rng: &mut ChaCha8Rng) {
        let carriers: Vec<usize> = (0..scene.objects.len())
            .filter(|&i| {
                let o = &scene.objects[i];
                o.parent.is_none()
                    && self
                        .priors
                        .receptacles
                        .get(&o.object_type)
                        .is_some_and(|l| !l.is_empty())
                    && o.bbox.z_interval().1 <= 1.6
                    && o.object_type != "Fridge"
            })
            .collect();
        let mut surfaces: BTreeMap<usize, Vec<Rect>> = BTreeMap::new();
        let mut count = 0usize;
        for &ci in &carriers {
            let c = scene.objects[ci].clone();
            let area = c.bbox.footprint_area();
            let expected = area * self.cfg.items_per_m2 * rng.random_range(0.3f32..1.0);
            let n = (expected.round() as usize).min(self.cfg.max_items_per_surface);
            let table = &self.priors.receptacles[&c.object_type];
            for _ in 0..n {
                let Ok((t, _)) = table.choose_weighted(rng, |e| e.1) else {
                    break;
                };
                let t = t.clone();
                if let Some(o) = self.item_on(&c, &t, surfaces.entry(ci).or_default(), count, rng) {
                    scene.objects.push(o);
                    count += 1;
                }
            }
        }
        // Distractors: a second instance, in another colour, of the most common categories.
        let mut by_type: BTreeMap<String, usize> = BTreeMap::new();
        for o in scene.objects.iter().filter(|o| o.parent.is_some()) {
            *by_type.entry(o.object_type.clone()).or_default() += 1;
        }
        let mut common: Vec<(String, usize)> = by_type.into_iter().collect();
        common.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        for (t, _) in common.into_iter().take(self.cfg.distractor_categories) {
            let used: BTreeSet<String> = scene
                .objects
                .iter()
                .filter(|o| o.object_type == t)
                .filter_map(|o| {
                    o.color_rgb
                        .map(|c| crate::attributes::colour_name(c).to_owned())
                })
                .collect();
            for _ in 0..10 {
                let Some(&ci) = carriers.choose(rng) else {
                    break;
                };
                let c = scene.objects[ci].clone();
                if let Some(mut o) =
                    self.item_on(&c, &t, surfaces.entry(ci).or_default(), count, rng)
                {
                    let fresh: Vec<&(&str, [f32; 3])> =
                        COLOURS.iter().filter(|(n, _)| !used.contains(*n)).collect();
                    if let Some((_, rgb)) = fresh.choose(rng) {
                        o.color_rgb = Some(*rgb);
                    }
                    scene.objects.push(o);
                    count += 1;
                    break;
                }
            }
        }
    }

    /// One object of type `t` on a surface of `carrier`, clear of the items already there.
    fn item_on(
        &self,
        carrier: &SceneObject,
        t: &str,
        taken: &mut Vec<Rect>,
        serial: usize,
        rng: &mut ChaCha8Rng,
    ) -> Option<SceneObject> {
        let assets: Vec<&String> = self
            .priors
            .assets
            .assets_of_type(t)
            .iter()
            .filter(|a| self.priors.assets.get(a).is_some_and(|i| i.pickupable))
            .collect();
        let asset = (*assets.choose(rng)?).clone();
        let info = self.priors.assets.get(&asset)?.clone();
        let (center, fp) = spot_on(carrier, info.size, taken, &[], rng)?;
        taken.push(fp);
        let (_, colour) = COLOURS.choose(rng)?;
        Some(SceneObject {
            id: format!(
                "{t}|surface|{}|{serial}",
                carrier.id.split('|').nth(1).unwrap_or("0")
            ),
            object_type: t.to_owned(),
            asset_id: Some(asset),
            bbox: Obb::upright(center, info.size, 0.0),
            parent: Some(carrier.id.clone()),
            room: carrier.room.clone(),
            pickupable: true,
            color_rgb: Some(*colour),
            materials: info.materials.clone(),
            openness: None,
        })
    }
}

/// A free spot for an object of `size` on one of the surfaces of `carrier` (its top, a
/// shelf, a seat, a basin's floor: [`crate::furniture::surfaces`]) with room for its height,
/// clear of `taken` footprints (2 cm apart, 3 cm from the edge and the surface's inset): the
/// object's centre and footprint.
pub(crate) fn spot_on(
    carrier: &SceneObject,
    size: Vec3,
    taken: &[Rect],
    carried_bottoms_m: &[f32],
    rng: &mut ChaCha8Rng,
) -> Option<(Vec3, Rect)> {
    let fitting: Vec<crate::furniture::Surface> =
        crate::furniture::surfaces_over(carrier, carried_bottoms_m)
            .into_iter()
            .filter(|s| s.clearance_m >= size.z + 0.02)
            .collect();
    let surface = *fitting.choose(rng)?;
    let z = surface.z_m;
    let top = carrier.bbox.aabb();
    // The inset along the piece's axes, as world x–y margins (exact for quarter turns).
    let r = glam::Mat3::from_quat(carrier.bbox.rotation);
    let inset = Vec2::new(
        r.row(0).truncate().abs().dot(surface.inset_m),
        r.row(1).truncate().abs().dot(surface.inset_m),
    );
    let half = Vec2::new(size.x, size.y) * 0.5;
    let (lo, hi) = (
        top.min.truncate() + half + inset + 0.03,
        top.max.truncate() - half - inset - 0.03,
    );
    if lo.cmpgt(hi).any() {
        return None;
    }
    for _ in 0..12 {
        let p = Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        let fp = Rect {
            min: p - half,
            max: p + half,
        };
        if !taken.iter().any(|r| r.overlaps(&fp, 0.02)) {
            return Some((p.extend(z + size.z / 2.0 + 0.002), fp));
        }
    }
    None
}

/// The room program: types and target areas.
fn room_program(k: usize, rng: &mut ChaCha8Rng) -> Vec<(&'static str, f32)> {
    let living = 1 + usize::from(k >= 8) + usize::from(k >= 11);
    let kitchen = usize::from(k >= 2);
    let rest = k.saturating_sub(living + kitchen);
    let bedrooms = rest.div_ceil(2);
    let bathrooms = rest - bedrooms;
    let mut out = Vec::with_capacity(k);
    for (t, n) in [
        ("LivingRoom", living),
        ("Kitchen", kitchen),
        ("Bedroom", bedrooms),
        ("Bathroom", bathrooms),
    ] {
        let (_, lo, hi) = ROOM_AREAS
            .iter()
            .find(|r| r.0 == t)
            .copied()
            .unwrap_or((t, 10.0, 20.0));
        for _ in 0..n {
            out.push((t, rng.random_range(lo..hi)));
        }
    }
    out.truncate(k);
    out
}

/// Recursive slicing: splits `rect` between the rooms in `order` in proportion to their
/// target areas, along the rectangle's longer side.
fn slice(
    rect: Rect,
    order: &[usize],
    program: &[(&str, f32)],
    out: &mut [Rect],
    rng: &mut ChaCha8Rng,
) {
    if order.len() == 1 {
        out[order[0]] = rect;
        return;
    }
    let total: f32 = order.iter().map(|&i| program[i].1).sum();
    // The split point whose area share is nearest one half, jittered a little.
    let target = total * rng.random_range(0.4f32..0.6);
    let mut acc = 0.0;
    let mut m = 1;
    let mut best = f32::INFINITY;
    for (k, &i) in order.iter().enumerate().take(order.len() - 1) {
        acc += program[i].1;
        if (acc - target).abs() < best {
            best = (acc - target).abs();
            m = k + 1;
        }
    }
    let share: f32 = order[..m].iter().map(|&i| program[i].1).sum::<f32>() / total;
    let s = rect.size();
    let across_x = {
        let x = snap(rect.min.x + s.x * share);
        (
            Rect {
                min: rect.min,
                max: Vec2::new(x, rect.max.y),
            },
            Rect {
                min: Vec2::new(x, rect.min.y),
                max: rect.max,
            },
        )
    };
    let across_y = {
        let y = snap(rect.min.y + s.y * share);
        (
            Rect {
                min: rect.min,
                max: Vec2::new(rect.max.x, y),
            },
            Rect {
                min: Vec2::new(rect.min.x, y),
                max: rect.max,
            },
        )
    };
    // Cut the way that leaves the squarer pieces (judged by their narrowest side per room).
    let squareness = |(a, b): &(Rect, Rect)| {
        let per = |r: &Rect, n: usize| r.size().min_element() / (n as f32).sqrt();
        per(a, m).min(per(b, order.len() - m))
    };
    let (a, b) = if squareness(&across_x) >= squareness(&across_y) {
        across_x
    } else {
        across_y
    };
    slice(a, &order[..m], program, out, rng);
    slice(b, &order[m..], program, out, rng);
}

/// The common stretch of wall of two rooms, if they touch along a line.
fn shared_edge(a: &Rect, b: &Rect) -> Option<(Vec2, Vec2)> {
    let eps = 1e-3;
    let overlap = |a0: f32, a1: f32, b0: f32, b1: f32| (a0.max(b0), a1.min(b1));
    for (x, other) in [(a.max.x, b.min.x), (a.min.x, b.max.x)] {
        if (x - other).abs() < eps {
            let (lo, hi) = overlap(a.min.y, a.max.y, b.min.y, b.max.y);
            if hi > lo {
                return Some((Vec2::new(x, lo), Vec2::new(x, hi)));
            }
        }
    }
    for (y, other) in [(a.max.y, b.min.y), (a.min.y, b.max.y)] {
        if (y - other).abs() < eps {
            let (lo, hi) = overlap(a.min.x, a.max.x, b.min.x, b.max.x);
            if hi > lo {
                return Some((Vec2::new(lo, y), Vec2::new(hi, y)));
            }
        }
    }
    None
}

/// The id of room `i`'s wall that holds the segment `s–e`.
fn wall_on_line(r: &Rect, i: usize, s: Vec2, e: Vec2) -> String {
    let c = r.corners();
    let side = (0..4)
        .find(|&k| {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            let d = (b - a).normalize();
            (s - a).perp_dot(d).abs() < 1e-3 && (e - a).perp_dot(d).abs() < 1e-3
        })
        .unwrap_or(0);
    format!("wall|{i}|{side}")
}

/// Against a random wall, back to it, facing into the room: centre, yaw, footprint.
fn place_against_wall(r: &Rect, size: Vec3, rng: &mut ChaCha8Rng) -> (Vec2, f32, Rect) {
    let side = rng.random_range(0..4usize);
    let (w, d) = (size.x, size.y);
    // Local +y (the asset's front) turned into the room: bottom wall 0, right 90°, top 180°,
    // left −90°.
    let (yaw, half) = match side {
        0 | 2 => (
            if side == 0 { 0.0 } else { std::f32::consts::PI },
            Vec2::new(w, d) * 0.5,
        ),
        _ => (
            if side == 1 {
                std::f32::consts::FRAC_PI_2
            } else {
                -std::f32::consts::FRAC_PI_2
            },
            Vec2::new(d, w) * 0.5,
        ),
    };
    let gap = 0.02;
    let along = |lo: f32, hi: f32, h: f32, rng: &mut ChaCha8Rng| {
        if hi - lo <= 2.0 * h {
            (lo + hi) / 2.0
        } else {
            rng.random_range(lo + h..=hi - h)
        }
    };
    let c = match side {
        0 => Vec2::new(along(r.min.x, r.max.x, half.x, rng), r.min.y + half.y + gap),
        1 => Vec2::new(r.max.x - half.x - gap, along(r.min.y, r.max.y, half.y, rng)),
        2 => Vec2::new(along(r.min.x, r.max.x, half.x, rng), r.max.y - half.y - gap),
        _ => Vec2::new(r.min.x + half.x + gap, along(r.min.y, r.max.y, half.y, rng)),
    };
    (
        c,
        yaw,
        Rect {
            min: c - half,
            max: c + half,
        },
    )
}

/// Anywhere at least 0.4 m from the walls, turned by 0° or 90°.
fn place_middle(r: &Rect, size: Vec3, rng: &mut ChaCha8Rng) -> (Vec2, f32, Rect) {
    let turned = rng.random_bool(0.5);
    let half = if turned {
        Vec2::new(size.y, size.x)
    } else {
        Vec2::new(size.x, size.y)
    } * 0.5;
    let lo = r.min + half + 0.4;
    let hi = r.max - half - 0.4;
    let c = if lo.cmpgt(hi).any() {
        (r.min + r.max) * 0.5
    } else {
        Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y))
    };
    let yaw = if turned {
        std::f32::consts::FRAC_PI_2
    } else {
        0.0
    };
    (
        c,
        yaw,
        Rect {
            min: c - half,
            max: c + half,
        },
    )
}

/// Whether a robot of radius 0.18 m can still get from every door of the room to every
/// other, reach every piece of furniture within 1 m, and use at least a third of the floor.
fn navigable(r: &Rect, furniture: &[Rect], doors: &[Door], room: usize) -> bool {
    let cell = 0.05f32;
    let radius = 0.18f32;
    let nx = (r.size().x / cell).round() as i32;
    let ny = (r.size().y / cell).round() as i32;
    let centre = |x: i32, y: i32| r.min + (Vec2::new(x as f32, y as f32) + 0.5) * cell;
    let free = |p: Vec2| {
        p.x - r.min.x >= radius
            && r.max.x - p.x >= radius
            && p.y - r.min.y >= radius
            && r.max.y - p.y >= radius
            && !furniture.iter().any(|f| {
                let q = p.clamp(f.min, f.max);
                q.distance(p) < radius
            })
    };
    let mut grid = vec![false; (nx * ny) as usize];
    for y in 0..ny {
        for x in 0..nx {
            grid[(y * nx + x) as usize] = free(centre(x, y));
        }
    }
    // Door entry cells: just inside the room at each door's middle.
    let entries: Vec<(i32, i32)> = doors
        .iter()
        .filter(|d| d.rooms.0 == room || d.rooms.1 == room)
        .map(|d| {
            let m = (d.start + d.end) * 0.5;
            let inward = (r.min + r.max) * 0.5 - m;
            let step = if (d.start.x - d.end.x).abs() < 1e-3 {
                Vec2::new(inward.x.signum() * (radius + cell), 0.0)
            } else {
                Vec2::new(0.0, inward.y.signum() * (radius + cell))
            };
            let p = m + step - r.min;
            (
                ((p.x / cell) as i32).clamp(0, nx - 1),
                ((p.y / cell) as i32).clamp(0, ny - 1),
            )
        })
        .collect();
    let Some(&first) = entries.first() else {
        return true;
    };
    if entries.iter().any(|&(x, y)| !grid[(y * nx + x) as usize]) {
        return false;
    }
    let mut seen = vec![false; grid.len()];
    let mut queue = VecDeque::from([first]);
    seen[(first.1 * nx + first.0) as usize] = true;
    let mut reached = 0usize;
    while let Some((x, y)) = queue.pop_front() {
        reached += 1;
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (u, v) = (x + dx, y + dy);
            if u >= 0 && v >= 0 && u < nx && v < ny {
                let i = (v * nx + u) as usize;
                if grid[i] && !seen[i] {
                    seen[i] = true;
                    queue.push_back((u, v));
                }
            }
        }
    }
    let all_doors = entries.iter().all(|&(x, y)| seen[(y * nx + x) as usize]);
    let enough = reached as f32 >= grid.len() as f32 / 3.0;
    let reachable_furniture = furniture.iter().all(|f| {
        (0..ny).any(|y| {
            (0..nx).any(|x| {
                let p = centre(x, y);
                seen[(y * nx + x) as usize] && p.clamp(f.min, f.max).distance(p) <= 1.0
            })
        })
    });
    all_doors && enough && reachable_furniture
}

/// Rounds to the 5 cm grid.
fn snap(v: f32) -> f32 {
    (v / 0.05).round() * 0.05
}

/// Fisher–Yates with the house's generator.
fn shuffle<T>(v: &mut [T], rng: &mut ChaCha8Rng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piece(t: &str, size: Vec3, yaw: f32) -> SceneObject {
        crate::scene::test_piece(t, 2.0, 3.0, size, yaw)
    }

    /// Bottoms and centres of `n` items of `size` put on `carrier` one after another.
    fn put(carrier: &SceneObject, size: Vec3, n: usize) -> Vec<(f32, Vec2)> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut taken = Vec::new();
        let mut out = Vec::new();
        for _ in 0..n {
            if let Some((c, fp)) = spot_on(carrier, size, &taken, &[], &mut rng) {
                taken.push(fp);
                out.push((c.z - size.z / 2.0, c.truncate()));
            }
        }
        out
    }

    #[test]
    fn an_item_on_a_sofa_lies_on_the_seat_not_on_top_of_the_backrest() {
        for yaw in [0.0, std::f32::consts::FRAC_PI_2] {
            let sofa = piece("Sofa", Vec3::new(2.0, 0.9, 0.85), yaw);
            let seat = 0.5 * 0.85;
            let items = put(&sofa, Vec3::new(0.1, 0.1, 0.2), 8);
            assert!(items.len() >= 4, "{} placed", items.len());
            for (bottom, at) in items {
                assert!(
                    (bottom - seat).abs() < 0.01,
                    "bottom {bottom} vs seat {seat}"
                );
                assert!((bottom - 0.85).abs() > 0.2, "on the backrest's top");
                // In front of any backrest: at least its thickness (0.2 m) in from the side.
                let local = sofa.bbox.rotation.inverse() * (at.extend(0.0) - sofa.bbox.center);
                assert!(local.y.abs() <= 0.45 - 0.2 - 0.05 + 1e-4, "{local}");
            }
        }
    }

    #[test]
    fn an_item_in_a_sink_or_bathtub_lies_on_the_basin_floor() {
        for (t, size) in [
            ("Sink", Vec3::new(0.6, 0.5, 0.9)),
            ("Bathtub", Vec3::new(1.7, 0.8, 0.6)),
        ] {
            let basin = piece(t, size, 0.0);
            // A sink's basin is 0.2 m deep; a bathtub's floor is halfway up.
            let floor = if t == "Sink" {
                size.z - 0.2
            } else {
                0.5 * size.z
            };
            let items = put(&basin, Vec3::new(0.08, 0.08, 0.15), 3);
            assert!(!items.is_empty(), "{t}");
            for (bottom, _) in items {
                assert!((bottom - floor).abs() < 0.01, "{t}: {bottom} vs {floor}");
                assert!(size.z - bottom > 0.15, "{t}: on the rim");
            }
        }
    }
}
