//! Objects that move between the goals of a sequence: items go to other carriers, new ones
//! appear, some disappear. Every choice comes from the caller's seeded generator and every
//! change is returned as a log entry.

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};
use rand::seq::{IndexedRandom, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::generate::{Rect, spot_on};
use crate::priors::HousePriors;
use crate::{Scene, SceneObject};

/// How moved items choose their new carrier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MovePolicy {
    /// Any other carrier with room on a surface, uniformly (as the paper moves them).
    Uniform,
    /// Carriers weighted by how often ProcTHOR found the item's type on their type.
    Prior,
    /// As people put things away or leave them out: a (room type, carrier type) drawn by
    /// people's plausible votes from the Housekeep study, never where most said implausible,
    /// then one carrier of that kind ([`crate::people`]).
    People,
}

impl MovePolicy {
    /// The policy called `name` in the config (`tasks.move_policy`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "uniform" => Some(Self::Uniform),
            "prior" => Some(Self::Prior),
            "people" => Some(Self::People),
            _ => None,
        }
    }
}

/// One change to a scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// The object.
    pub object_id: String,
    /// Its carrier before (`None` for an added object).
    pub from: Option<String>,
    /// Its carrier after (`None` for a removed object).
    pub to: Option<String>,
    /// Its centre before, world frame (`None` when added).
    pub from_center: Option<Vec3>,
    /// Its centre after (`None` when removed).
    pub to_center: Option<Vec3>,
}

/// Moves, adds and removes carried objects.
pub struct Dynamics<'a> {
    priors: &'a HousePriors,
}

impl<'a> Dynamics<'a> {
    /// Dynamics with ProcTHOR's receptacle priors.
    pub fn new(priors: &'a HousePriors) -> Self {
        Self { priors }
    }

    /// A generator for the changes after goal `goal_index` of the sequence seeded `seed`.
    pub fn rng(seed: u64, goal_index: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ goal_index)
    }

    /// Moves up to `k` carried objects to other carriers. Objects that find no room anywhere
    /// stay.
    pub fn move_items(
        &self,
        scene: &mut Scene,
        k: usize,
        policy: MovePolicy,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Change> {
        let mut items: Vec<usize> = (0..scene.objects.len())
            .filter(|&i| scene.objects[i].parent.is_some() && scene.objects[i].pickupable)
            .collect();
        // Partial Fisher–Yates: the first k are a uniform sample.
        for i in 0..items.len().min(k) {
            let j = rng.random_range(i..items.len());
            items.swap(i, j);
        }
        items.truncate(k);
        items
            .into_iter()
            .filter_map(|i| {
                let id = scene.objects[i].id.clone();
                self.move_item(scene, &id, policy, rng)
            })
            .collect()
    }

    /// Moves the carried object `object_id` to another carrier with room on a surface
    /// (`None` if it is not carried or finds no room anywhere; then it stays).
    pub fn move_item(
        &self,
        scene: &mut Scene,
        object_id: &str,
        policy: MovePolicy,
        rng: &mut ChaCha8Rng,
    ) -> Option<Change> {
        let i = scene
            .objects
            .iter()
            .position(|o| o.id == object_id && o.parent.is_some())?;
        let from = scene.objects[i].parent.clone();
        let carriers = self.carriers(scene, from.as_deref());
        let t = scene.objects[i].object_type.clone();
        let order: Vec<usize> = match policy {
            MovePolicy::People => self.people_order(scene, &t, &carriers, rng),
            MovePolicy::Uniform | MovePolicy::Prior => {
                let weights: Vec<f64> = carriers
                    .iter()
                    .map(|&c| {
                        if policy == MovePolicy::Uniform {
                            return 1.0;
                        }
                        let r = &scene.objects[c].object_type;
                        0.5 + self
                            .priors
                            .receptacles
                            .get(r)
                            .and_then(|l| l.iter().find(|e| e.0 == t))
                            .map_or(0.0, |e| f64::from(e.1))
                    })
                    .collect();
                weighted_order(&weights, rng)
                    .into_iter()
                    .map(|o| carriers[o])
                    .collect()
            }
        };
        let size = scene.objects[i].bbox.size();
        let before = scene.objects[i].bbox.center;
        let (ci, center) = self.place_first(scene, &order, size, Some(i), rng)?;
        let carrier = scene.objects[ci].clone();
        let o = &mut scene.objects[i];
        o.bbox.center = center;
        o.parent = Some(carrier.id.clone());
        o.room = carrier.room.clone();
        Some(Change {
            object_id: o.id.clone(),
            from,
            to: o.parent.clone(),
            from_center: Some(before),
            to_center: Some(center),
        })
    }

    /// Removes a carried object (it left the house).
    pub fn remove_item(&self, scene: &mut Scene, object_id: &str) -> Option<Change> {
        let i = scene
            .objects
            .iter()
            .position(|o| o.id == object_id && o.parent.is_some())?;
        let o = scene.objects.remove(i);
        Some(Change {
            object_id: o.id,
            from: o.parent,
            to: None,
            from_center: Some(o.bbox.center),
            to_center: None,
        })
    }

    /// Puts `object` (its box's size and yaw are kept) on a carrier with room: a random one,
    /// or under [`MovePolicy::People`] where a person would put it.
    pub fn add_item(
        &self,
        scene: &mut Scene,
        mut object: SceneObject,
        policy: MovePolicy,
        rng: &mut ChaCha8Rng,
    ) -> Option<Change> {
        let carriers = self.carriers(scene, None);
        let (ci, center) = if policy == MovePolicy::People {
            let order = self.people_order(scene, &object.object_type, &carriers, rng);
            self.place_first(scene, &order, object.bbox.size(), None, rng)?
        } else {
            let &ci = carriers.choose(rng)?;
            let taken = taken_on(scene, ci, None);
            (
                ci,
                spot_on(
                    &scene.objects[ci],
                    object.bbox.size(),
                    &taken,
                    &carried_bottoms(scene, ci, None),
                    rng,
                )?
                .0,
            )
        };
        object.bbox.center = center;
        object.parent = Some(scene.objects[ci].id.clone());
        object.room = scene.objects[ci].room.clone();
        let change = Change {
            object_id: object.id.clone(),
            from: None,
            to: object.parent.clone(),
            from_center: None,
            to_center: Some(center),
        };
        scene.objects.push(object);
        Some(change)
    }

    /// The carriers in the order a person would try them for an object of `object_type`:
    /// (room type, carrier type) kinds drawn without replacement by people's weights (kinds of
    /// weight 0 left out), the carriers of a kind in random order.
    fn people_order(
        &self,
        scene: &Scene,
        object_type: &str,
        carriers: &[usize],
        rng: &mut ChaCha8Rng,
    ) -> Vec<usize> {
        let Some(people) = self.priors.people.as_ref() else {
            return Vec::new();
        };
        let mut kinds: BTreeMap<(Option<&str>, &str), Vec<usize>> = BTreeMap::new();
        for &c in carriers {
            let o = &scene.objects[c];
            kinds
                .entry((
                    scene.room_of(o).map(|r| r.room_type.as_str()),
                    o.object_type.as_str(),
                ))
                .or_default()
                .push(c);
        }
        let kinds: Vec<(f64, Vec<usize>)> = kinds
            .into_iter()
            .filter_map(|((room, carrier), list)| {
                let w = people.judgement(object_type, room, carrier)?.weight();
                (w > 0.0).then_some((w, list))
            })
            .collect();
        let weights: Vec<f64> = kinds.iter().map(|k| k.0).collect();
        let mut out = Vec::new();
        for k in weighted_order(&weights, rng) {
            let mut list = kinds[k].1.clone();
            list.shuffle(rng);
            out.extend(list);
        }
        out
    }

    /// The first carrier of `order` with room for an object of `size` (not counting `skip`'s
    /// own footprint), and the object's centre there.
    fn place_first(
        &self,
        scene: &Scene,
        order: &[usize],
        size: Vec3,
        skip: Option<usize>,
        rng: &mut ChaCha8Rng,
    ) -> Option<(usize, Vec3)> {
        order.iter().find_map(|&ci| {
            let taken = taken_on(scene, ci, skip);
            let carried = carried_bottoms(scene, ci, skip);
            spot_on(&scene.objects[ci], size, &taken, &carried, rng).map(|(center, _)| (ci, center))
        })
    }

    /// Floor-standing receptacles (by ProcTHOR's receptacle list) other than `except`.
    fn carriers(&self, scene: &Scene, except: Option<&str>) -> Vec<usize> {
        (0..scene.objects.len())
            .filter(|&c| {
                let o = &scene.objects[c];
                o.parent.is_none()
                    && Some(o.id.as_str()) != except
                    && o.object_type != "Fridge"
                    && o.bbox.z_interval().1 <= 1.6
                    && self
                        .priors
                        .receptacles
                        .get(&o.object_type)
                        .is_some_and(|l| !l.is_empty())
            })
            .collect()
    }
}

/// The objects on carrier `c` of `scene`, except the one at index `skip`.
fn carried_by(scene: &Scene, c: usize, skip: Option<usize>) -> impl Iterator<Item = &SceneObject> {
    let id = &scene.objects[c].id;
    scene
        .objects
        .iter()
        .enumerate()
        .filter(move |(j, o)| Some(*j) != skip && o.parent.as_ref() == Some(id))
        .map(|(_, o)| o)
}

/// The bottoms (world z) of what carrier `c` of `scene` carries, but `skip`: where the
/// renderer draws its seat or basin floor ([`crate::furniture::parts`]).
pub(crate) fn carried_bottoms(scene: &Scene, c: usize, skip: Option<usize>) -> Vec<f32> {
    carried_by(scene, c, skip)
        .map(|o| o.bbox.z_interval().0)
        .collect()
}

/// Footprints of the objects already on carrier `c` (except `skip`).
fn taken_on(scene: &Scene, c: usize, skip: Option<usize>) -> Vec<Rect> {
    carried_by(scene, c, skip)
        .map(|o| {
            let b = o.bbox.aabb();
            Rect {
                min: Vec2::new(b.min.x, b.min.y),
                max: Vec2::new(b.max.x, b.max.y),
            }
        })
        .collect()
}

/// Indices in a random order where heavier weights tend to come first (sampling without
/// replacement).
fn weighted_order(weights: &[f64], rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut left: Vec<usize> = (0..weights.len()).collect();
    let mut out = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let total: f64 = left.iter().map(|&i| weights[i].max(0.0)).sum();
        let mut x = rng.random::<f64>() * total;
        let mut pick = left.len() - 1;
        for (k, &i) in left.iter().enumerate() {
            x -= weights[i].max(0.0);
            if x <= 0.0 {
                pick = k;
                break;
            }
        }
        out.push(left.remove(pick));
    }
    out
}
