//! CRSG adaptation (paper Sec. III-D): while the robot moves, what it sees updates what the
//! graph says carriers carry.
//!
//! 1. Observed objects are matched to the graph's carriers: the nearest carrier whose box is
//!    within `adapt_carrier_distance_m` (x–y) of the observed centre, whose size is within
//!    `adapt_max_size_ratio` of the observed one (box diagonals: a view sees part of big
//!    furniture, never a much bigger thing) and whose appearance (CLIP when both have it,
//!    else SBERT of the captions) is at least `adapt_min_similarity`. A carrier the
//!    segmenter missed in this view counts as seen when an observed object rests on it.
//!    With `adapt_grow_carriers`, a matched carrier's box grows (in its own axes) to hold
//!    what the view saw of it, up to `adapt_max_size_ratio` times its diagonal at once.
//! 2. For each seen carrier, the other observed objects it carries (`h` of Eq. 5, against
//!    the graph's carrier box, which is more complete than one view of it) are paired with
//!    the objects the graph lists on it (centre within `adapt_object_distance_m`, size
//!    within `adapt_max_size_ratio`, appearance at least `adapt_min_similarity`): paired ones are kept (their box and time updated),
//!    unpaired observed ones are added as new nodes on that carrier.
//! 3. A listed object that is not paired although the camera sees through its place (its
//!    centre projects into the image, and the depth there reaches at least
//!    `adapt_visible_margin_m` beyond the centre: the ray passed where the object would be)
//!    is removed: it is no longer there. A segmenter that merely missed the object does not
//!    remove it: the depth then stops at the object's front.
//!
//! Pure: the caller turns frames into observed objects (for instance with the mapping
//! crate's fusion over one frame).

use oon_config::CrsgConfig;
use oon_core::cosine;
use oon_geom::bbox::Obb;
use oon_geom::{PinholeIntrinsics, Pose};

use crate::carriers::CarrierDetector;
use crate::support::Support;
use crate::{Crsg, Layer, ObjectNode};

/// A new carrier's centre lies at least this far outside every known carrier's box, metres.
const NEW_CARRIER_CLEARANCE_M: f32 = 0.05;

/// The camera a set of observed objects was seen with: to tell whether a listed object's
/// place was in view.
#[derive(Debug, Clone, Copy)]
pub struct CameraView<'a> {
    /// The camera.
    pub intrinsics: PinholeIntrinsics,
    /// Where it was.
    pub world_from_camera: Pose,
    /// Its depth image, metres, 0 or NaN for no reading.
    pub depth_m: &'a [f32],
}

/// An observed object matched to a carrier of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CarrierMatch {
    /// Index of the observed object.
    pub observed: usize,
    /// The graph carrier's id.
    pub carrier: u32,
}

/// What one adaptation step changed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AdaptReport {
    /// Every matched carrier.
    pub matched_carriers: Vec<CarrierMatch>,
    /// Every carrier seen: the matched ones, then those the segmenter missed in this view but
    /// that an observed object rests on (`h` of Eq. 5).
    pub seen_carriers: Vec<u32>,
    /// Listed objects seen again in place.
    pub kept: Vec<u32>,
    /// New nodes, as (object id, carrier id).
    pub added: Vec<(u32, u32)>,
    /// Removed nodes, as (object id, the carrier it was listed on).
    pub removed: Vec<(u32, u32)>,
    /// Carriers added: furniture the graph did not know, seen holding something.
    pub added_carriers: Vec<u32>,
    /// Every observed object seen on a matched carrier, as (index of the observed object,
    /// the graph node it was kept as or added as).
    pub seen: Vec<(usize, u32)>,
}

/// Applies observations to a graph.
pub struct Adapter {
    cfg: CrsgConfig,
}

/// How many times bigger the larger box is than the smaller, by their diagonals (1 for
/// equal sizes): one view of an object sees a part of it, so sizes only roughly agree.
fn size_ratio(a: &ObjectNode, b: &ObjectNode) -> f32 {
    let (da, db) = (a.bbox.size().length(), b.bbox.size().length());
    da.max(db) / da.min(db).max(1e-3)
}

fn appearance(a: &ObjectNode, b: &ObjectNode) -> f32 {
    match (&a.clip_feature, &b.clip_feature) {
        (Some(x), Some(y)) => cosine(x, y),
        _ => cosine(&a.text_feature, &b.text_feature),
    }
}

/// `carrier_in_world` grown, in its own axes, to hold the points (else the box corners) of
/// `seen`, a view of it; `None` when it already holds them, or when the grown box's diagonal
/// would exceed `max_ratio` times the present one (a view of something else).
fn grown(carrier_in_world: &Obb, seen: &ObjectNode, max_ratio: f32) -> Option<Obb> {
    let box_from_world = carrier_in_world.rotation.inverse();
    let (mut lo, mut hi) = (
        -carrier_in_world.half_extents,
        carrier_in_world.half_extents,
    );
    let corners = seen.bbox.corners();
    let points: &[glam::Vec3] = if seen.points_in_world.is_empty() {
        &corners
    } else {
        &seen.points_in_world
    };
    for p in points {
        let point_in_box = box_from_world * (*p - carrier_in_world.center);
        lo = lo.min(point_in_box);
        hi = hi.max(point_in_box);
    }
    let half = (hi - lo) * 0.5;
    if half == carrier_in_world.half_extents
        || half.length() > max_ratio * carrier_in_world.half_extents.length()
    {
        return None;
    }
    Some(Obb {
        center: carrier_in_world.center + carrier_in_world.rotation * ((lo + hi) * 0.5),
        half_extents: half,
        rotation: carrier_in_world.rotation,
    })
}

/// Folds an observation `o` of node `g` into it: its captions are counted in, and the node
/// takes the observation's features (and its ground-truth id, for evaluation) when the
/// observation saw it closer than any view before — a node follows its clearest view, not
/// its first, farthest one.
fn follow_best_view(g: &mut ObjectNode, o: &ObjectNode) {
    // The colour of many views is kept over one view's; a node without one takes it.
    if g.colour_rgb.is_none() {
        g.colour_rgb = o.colour_rgb;
    }
    for c in &o.captions {
        match g.captions.iter_mut().find(|x| x.text == c.text) {
            Some(x) => x.count += c.count,
            None => g.captions.push(c.clone()),
        }
    }
    g.captions.sort_by_key(|c| std::cmp::Reverse(c.count));
    if o.mean_depth_m < g.mean_depth_m {
        g.text_feature = o.text_feature.clone();
        if o.clip_feature.is_some() {
            g.clip_feature = o.clip_feature.clone();
        }
        g.mean_depth_m = o.mean_depth_m;
        g.source_id = o.source_id.clone();
    }
}

impl Adapter {
    /// An adapter with the `adapt_*` and object-layer parameters of `cfg`.
    pub fn new(cfg: &CrsgConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// Whether the camera saw through the place of `o`.
    fn in_clear_view(&self, o: &ObjectNode, view: &CameraView<'_>) -> bool {
        let k = &view.intrinsics;
        let point_in_camera = view
            .world_from_camera
            .inverse()
            .transform_point(o.bbox.center);
        let Some(px) = k.project(point_in_camera) else {
            return false;
        };
        let (u, v) = (px.x.floor(), px.y.floor());
        if u < 0.0 || v < 0.0 || u >= k.width as f32 || v >= k.height as f32 {
            return false;
        }
        let d = view.depth_m[(v as u32 * k.width + u as u32) as usize];
        // The object, were it there, would stop the ray at its front, short of its centre;
        // a reading beyond the centre means the camera sees what is behind its place.
        d.is_finite() && d > 0.0 && d >= point_in_camera.z + self.cfg.adapt_visible_margin_m
    }

    /// Updates `graph` with `observed` (objects seen in one view, world frame) seen through
    /// `view`; `floor_z` is the floor height the graph was built with.
    pub fn adapt(
        &self,
        graph: &mut Crsg,
        observed: &[ObjectNode],
        view: &CameraView<'_>,
        floor_z: f32,
    ) -> AdaptReport {
        let c = &self.cfg;
        let mut report = AdaptReport::default();
        for (i, o) in observed.iter().enumerate() {
            let centre = o.bbox.center;
            let best = graph
                .carriers()
                .filter(|cr| {
                    size_ratio(o, cr) <= c.adapt_max_size_ratio
                        && appearance(o, cr) >= c.adapt_min_similarity
                })
                .map(|cr| {
                    // How far the observed centre is from the carrier's box (0 inside: a
                    // partial view of big furniture has its centre off the carrier's), x–y.
                    let at = glam::Vec3::new(centre.x, centre.y, cr.bbox.center.z);
                    let centres = cr.bbox.center.truncate().distance(centre.truncate());
                    (cr.id, cr.bbox.distance_to_point(at), centres)
                })
                .filter(|(_, d, _)| *d <= c.adapt_carrier_distance_m)
                .min_by(|a, b| {
                    a.1.total_cmp(&b.1)
                        .then(a.2.total_cmp(&b.2))
                        .then(a.0.cmp(&b.0))
                });
            if let Some((id, _, _)) = best
                && !report.matched_carriers.iter().any(|m| m.carrier == id)
            {
                report.matched_carriers.push(CarrierMatch {
                    observed: i,
                    carrier: id,
                });
            }
        }
        // A carrier's box grows to hold what a view saw of it: the scan may have seen one end
        // of a bed, whose other end then holds pillows on no carrier.
        if c.adapt_grow_carriers {
            for &CarrierMatch {
                observed: i,
                carrier: id,
            } in &report.matched_carriers
            {
                if let Ok(k) = graph.objects.binary_search_by_key(&id, |n| n.id) {
                    let carrier = &mut graph.objects[k];
                    if let Some(b) = grown(&carrier.bbox, &observed[i], c.adapt_max_size_ratio) {
                        carrier.bbox = b;
                    }
                }
            }
        }
        let support = Support::new(c);
        let as_carrier: Vec<usize> = report.matched_carriers.iter().map(|m| m.observed).collect();
        report.seen_carriers = report.matched_carriers.iter().map(|m| m.carrier).collect();
        // Each other observed object goes to its best carrier by `h` (as the graph was built);
        // a carrier the segmenter missed in this view is still seen when something observed
        // rests on it (the carrier layer is furniture, which stays put).
        let carriers: Vec<&ObjectNode> = graph.carriers().collect();
        let others: Vec<usize> = (0..observed.len())
            .filter(|i| !as_carrier.contains(i))
            .collect();
        let refs: Vec<&ObjectNode> = others.iter().map(|&i| &observed[i]).collect();
        let mut on: Vec<(usize, u32, crate::SupportKind)> = support
            .assign(&carriers, &refs, floor_z)
            .into_iter()
            .zip(&others)
            .filter_map(|(m, &i)| m.map(|(ci, kind)| (i, carriers[ci].id, kind)))
            .collect();
        let mut next_id = graph
            .objects
            .iter()
            .map(|o| o.id + 1)
            .max()
            .unwrap_or(0)
            .max(graph.next_object_id);
        // Furniture the graph does not know (the scan missed it, or it was brought in):
        // an observed object that passes Eq. 4's size-and-floor test, clear of every known
        // carrier's box, becomes a carrier when something else observed rests on it (Eq. 5).
        let unplaced: Vec<usize> = others
            .iter()
            .copied()
            .filter(|i| !on.iter().any(|m| m.0 == *i))
            .collect();
        let furniture: Vec<usize> = if c.adapt_add_carriers {
            let detector = CarrierDetector::new(c);
            unplaced
                .iter()
                .copied()
                .filter(|&i| {
                    let o = &observed[i];
                    // Its centre outside every known carrier's box: not a part of one seen
                    // from an odd angle (which its own carrier did not match).
                    detector.size_and_floor(o, floor_z)
                        && carriers.iter().all(|cr| {
                            cr.bbox.distance_to_point(o.bbox.center) > NEW_CARRIER_CLEARANCE_M
                        })
                })
                .collect()
        } else {
            Vec::new()
        };
        drop(carriers);
        if !furniture.is_empty() {
            let rest: Vec<usize> = unplaced
                .iter()
                .copied()
                .filter(|i| !furniture.contains(i))
                .collect();
            let new_refs: Vec<&ObjectNode> = furniture.iter().map(|&i| &observed[i]).collect();
            let rest_refs: Vec<&ObjectNode> = rest.iter().map(|&i| &observed[i]).collect();
            let placed: Vec<(usize, usize, crate::SupportKind)> = support
                .assign(&new_refs, &rest_refs, floor_z)
                .into_iter()
                .zip(&rest)
                .filter_map(|(m, &i)| m.map(|(k, kind)| (i, k, kind)))
                .collect();
            let mut ids: Vec<Option<u32>> = vec![None; furniture.len()];
            for &(i, k, kind) in &placed {
                let id = match ids[k] {
                    Some(id) => id,
                    None => {
                        let id = next_id;
                        next_id += 1;
                        let mut node = observed[furniture[k]].clone();
                        node.id = id;
                        node.layer = Layer::Carrier;
                        node.carrier = None;
                        node.support = None;
                        node.room = room_of(graph, node.bbox.center.truncate());
                        tracing::trace!(
                            id = node.id,
                            caption = node.caption(),
                            center = ?node.bbox.center,
                            size = ?node.bbox.size(),
                            "adapt: added a carrier"
                        );
                        report.added_carriers.push(id);
                        report.seen_carriers.push(id);
                        ids[k] = Some(id);
                        // Above every id in the graph: the objects stay sorted by id.
                        graph.objects.push(node);
                        id
                    }
                };
                on.push((i, id, kind));
            }
        }
        for &(_, id, _) in &on {
            if !report.seen_carriers.contains(&id) {
                report.seen_carriers.push(id);
            }
        }
        for &carrier_id in &report.seen_carriers.clone() {
            let Some(carrier) = graph.object(carrier_id).cloned() else {
                continue;
            };
            let seen_on: Vec<(usize, crate::SupportKind)> = on
                .iter()
                .filter(|(_, id, _)| *id == carrier_id)
                .map(|&(i, _, kind)| (i, kind))
                .collect();
            let listed: Vec<u32> = graph.carried_by(carrier_id).map(|o| o.id).collect();
            let mut paired_listed = Vec::new();
            for (i, kind) in seen_on {
                let o = &observed[i];
                let pair = listed
                    .iter()
                    .filter(|id| !paired_listed.contains(*id))
                    .filter_map(|&id| graph.object(id).map(|g| (id, g)))
                    .filter(|(_, g)| {
                        size_ratio(o, g) <= c.adapt_max_size_ratio
                            && appearance(o, g) >= c.adapt_min_similarity
                    })
                    .map(|(id, g)| (id, appearance(o, g), g.bbox.center.distance(o.bbox.center)))
                    .filter(|(_, _, d)| *d <= c.adapt_object_distance_m)
                    // The listed object that looks most like it (two pillows side by side on a
                    // sofa: the black one is the black pillow's node, though the red one's
                    // centre is nearer), then the nearest.
                    .max_by(|a, b| {
                        a.1.total_cmp(&b.1)
                            .then(b.2.total_cmp(&a.2))
                            .then(b.0.cmp(&a.0))
                    });
                match pair {
                    Some((id, _, _)) => {
                        paired_listed.push(id);
                        if let Ok(k) = graph.objects.binary_search_by_key(&id, |n| n.id) {
                            let g = &mut graph.objects[k];
                            g.bbox = o.bbox;
                            g.points_in_world = o.points_in_world.clone();
                            g.last_seen_s = g.last_seen_s.max(o.last_seen_s);
                            g.detections += o.detections;
                            follow_best_view(g, o);
                        }
                        report.kept.push(id);
                        report.seen.push((i, id));
                    }
                    None => {
                        let mut node = o.clone();
                        node.id = next_id;
                        next_id += 1;
                        node.layer = Layer::Object;
                        node.carrier = Some(carrier_id);
                        node.support = Some(kind);
                        node.room = carrier.room;
                        tracing::trace!(
                            id = node.id,
                            carrier = carrier_id,
                            caption = node.caption(),
                            center = ?node.bbox.center,
                            size = ?node.bbox.size(),
                            "adapt: added"
                        );
                        report.added.push((node.id, carrier_id));
                        report.seen.push((i, node.id));
                        graph.objects.push(node);
                    }
                }
            }
            for id in listed {
                if paired_listed.contains(&id) {
                    continue;
                }
                let gone = graph
                    .object(id)
                    .is_some_and(|g| self.in_clear_view(g, view));
                if gone && let Ok(k) = graph.objects.binary_search_by_key(&id, |n| n.id) {
                    let g = graph.objects.remove(k);
                    tracing::trace!(
                        id,
                        carrier = carrier_id,
                        caption = g.caption(),
                        center = ?g.bbox.center,
                        size = ?g.bbox.size(),
                        "adapt: removed"
                    );
                    report.removed.push((id, carrier_id));
                }
            }
        }
        graph.next_object_id = next_id;
        report
    }
}

/// The room of `graph` whose polygon holds `point_in_world`, if any.
fn room_of(graph: &Crsg, point_in_world: glam::Vec2) -> Option<u32> {
    graph
        .rooms
        .iter()
        .find(|r| {
            r.polygon_in_world.len() >= 3
                && oon_geom::polygon::contains(&r.polygon_in_world, point_in_world)
        })
        .map(|r| r.id)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::test_node;
    use glam::{Mat3, Vec3};

    fn captioned(mut n: ObjectNode, feature: Vec<f32>) -> ObjectNode {
        n.text_feature = feature;
        n
    }

    const TABLE: [f32; 3] = [1.0, 0.0, 0.0];
    const MUG: [f32; 3] = [0.0, 1.0, 0.0];

    /// Tables A (id 1, at x = 0) and B (id 2, at x = 6), a mug (id 3) listed on A.
    fn graph() -> Crsg {
        let mut g = Crsg::new("test");
        let mut a = captioned(
            test_node(1, Vec3::new(0.0, 0.0, 0.375), Vec3::new(1.0, 0.8, 0.75)),
            TABLE.to_vec(),
        );
        a.layer = Layer::Carrier;
        let mut b = captioned(
            test_node(2, Vec3::new(6.0, 0.0, 0.375), Vec3::new(1.0, 0.8, 0.75)),
            TABLE.to_vec(),
        );
        b.layer = Layer::Carrier;
        let mut mug = captioned(
            test_node(3, Vec3::new(0.1, 0.0, 0.8), Vec3::new(0.1, 0.1, 0.1)),
            MUG.to_vec(),
        );
        mug.carrier = Some(1);
        g.objects = vec![a, b, mug];
        g
    }

    /// A camera 2 m in front of (−x of) `x`, looking at it along +x, seeing nothing nearer
    /// than 10 m but what is listed.
    fn looking_at(x: f32, depth: &mut Vec<f32>) -> CameraView<'_> {
        let k = PinholeIntrinsics::from_hfov(64, 48, 90.0);
        *depth = vec![10.0; k.pixel_count()];
        let rotation = Mat3::from_cols(-Vec3::Y, -Vec3::Z, Vec3::X);
        CameraView {
            intrinsics: k,
            world_from_camera: Pose::from_rotation_matrix(rotation, Vec3::new(x - 2.0, 0.0, 0.9))
                .expect("rigid"),
            depth_m: depth,
        }
    }

    fn seen_table(x: f32) -> ObjectNode {
        // One view of a table: its front half.
        captioned(
            test_node(
                100,
                Vec3::new(x - 0.2, 0.0, 0.375),
                Vec3::new(0.6, 0.8, 0.75),
            ),
            TABLE.to_vec(),
        )
    }

    fn seen_mug(x: f32) -> ObjectNode {
        captioned(
            test_node(101, Vec3::new(x, 0.05, 0.8), Vec3::new(0.1, 0.1, 0.1)),
            MUG.to_vec(),
        )
    }

    #[test]
    fn a_mug_moved_from_table_a_to_table_b_leaves_a_and_appears_on_b() {
        let mut g = graph();
        let adapter = Adapter::new(&CrsgConfig::default());
        // The robot sees table A, empty.
        let mut depth = Vec::new();
        let r = adapter.adapt(
            &mut g,
            &[seen_table(0.0)],
            &looking_at(0.0, &mut depth),
            0.0,
        );
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 1
            }]
        );
        assert_eq!(r.removed, [(3, 1)]);
        assert!(g.object(3).is_none() && g.carried_by(1).count() == 0);
        // Then table B, with the mug.
        let r = adapter.adapt(
            &mut g,
            &[seen_table(6.0), seen_mug(6.1)],
            &looking_at(6.0, &mut depth),
            0.0,
        );
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 2
            }]
        );
        assert_eq!(r.added, [(4, 2)]);
        assert_eq!(r.seen, [(1, 4)], "observed object 1 became node 4");
        let on_b: Vec<u32> = g.carried_by(2).map(|o| o.id).collect();
        assert_eq!(on_b, [4]);
        assert_eq!(g.object(4).map(|o| o.layer), Some(Layer::Object));
        // Seen again: kept, not added twice.
        let r = adapter.adapt(
            &mut g,
            &[seen_table(6.0), seen_mug(6.12)],
            &looking_at(6.0, &mut depth),
            0.0,
        );
        assert_eq!((r.kept.as_slice(), r.added.len()), ([4].as_slice(), 0));
        assert_eq!(r.seen, [(1, 4)]);
    }

    #[test]
    fn furniture_the_graph_did_not_know_becomes_a_carrier_with_what_it_holds() {
        const SIDE_TABLE: [f32; 3] = [0.6, 0.0, 0.8];
        // A side table at x = 3, which the scan missed, holds the mug.
        let side_table = || {
            captioned(
                test_node(100, Vec3::new(3.0, 0.0, 0.3), Vec3::new(0.5, 0.5, 0.6)),
                SIDE_TABLE.to_vec(),
            )
        };
        let mug = || {
            captioned(
                test_node(101, Vec3::new(3.0, 0.0, 0.65), Vec3::new(0.1, 0.1, 0.1)),
                MUG.to_vec(),
            )
        };
        let mut depth = Vec::new();
        let view = looking_at(3.0, &mut depth);
        let mut g = graph();
        let r =
            Adapter::new(&CrsgConfig::default()).adapt(&mut g, &[side_table(), mug()], &view, 0.0);
        assert_eq!(r.added_carriers, [4]);
        assert!(r.seen_carriers.contains(&4));
        assert_eq!(g.object(4).map(|o| o.layer), Some(Layer::Carrier));
        assert_eq!(r.added, [(5, 4)], "the mug on the new side table");
        assert_eq!(g.carried_by(4).map(|o| o.id).collect::<Vec<_>>(), [5]);
        // Without it, the mug is lost: on no carrier the graph knows.
        let cfg = CrsgConfig {
            adapt_add_carriers: false,
            ..CrsgConfig::default()
        };
        let mut g = graph();
        let r = Adapter::new(&cfg).adapt(&mut g, &[side_table(), mug()], &view, 0.0);
        assert!(r.added_carriers.is_empty() && r.added.is_empty());
        // Alone (holding nothing seen), or standing within a known carrier's box (a part of
        // table A seen oddly), furniture is not added.
        let mut g = graph();
        let r = Adapter::new(&CrsgConfig::default()).adapt(&mut g, &[side_table()], &view, 0.0);
        assert!(r.added_carriers.is_empty());
        let mut part_of_a = side_table();
        part_of_a.bbox.center = Vec3::new(0.3, 0.0, 0.3);
        let mut on_part = mug();
        on_part.bbox.center = Vec3::new(0.3, 0.0, 0.65);
        let r =
            Adapter::new(&CrsgConfig::default()).adapt(&mut g, &[part_of_a, on_part], &view, 0.0);
        assert!(r.added_carriers.is_empty());
    }

    #[test]
    fn a_seen_object_is_the_listed_one_it_looks_like_and_its_node_follows_its_closest_view() {
        // Table A holds a red pillow (3, at x = 0.1) and a black one (4, at x = 0.3); the seen
        // one looks like both (0.75 and 1.0), most like the black one.
        const BLACK: [f32; 3] = [0.0, 0.8, -0.6];
        let mut g = graph();
        let mut black = captioned(
            test_node(4, Vec3::new(0.3, 0.0, 0.8), Vec3::new(0.1, 0.1, 0.1)),
            BLACK.to_vec(),
        );
        black.carrier = Some(1);
        black.mean_depth_m = 3.0;
        black.captions = vec![oon_mapping::CaptionCount {
            text: "pillow".into(),
            count: 2,
        }];
        g.objects.push(black);
        // The black pillow seen from 1 m, at x = 0.15: nearer the red one's centre.
        let mut seen = captioned(
            test_node(101, Vec3::new(0.15, 0.0, 0.8), Vec3::new(0.1, 0.1, 0.1)),
            [0.0, 0.75, -0.66].to_vec(),
        );
        seen.mean_depth_m = 1.0;
        seen.captions = vec![oon_mapping::CaptionCount {
            text: "black pillow".into(),
            count: 3,
        }];
        seen.source_id = Some("Pillow|black".into());
        let mut depth = Vec::new();
        let r = Adapter::new(&CrsgConfig::default()).adapt(
            &mut g,
            &[seen_table(0.0), seen],
            &looking_at(0.0, &mut depth),
            0.0,
        );
        assert_eq!(
            r.seen,
            [(1, 4)],
            "the black pillow's node, not the nearer red one"
        );
        let node = g.object(4).expect("kept");
        assert_eq!(node.caption(), "black pillow", "its captions counted in");
        assert_eq!(node.top_captions(2), ["black pillow", "pillow"]);
        assert_eq!(
            (
                node.mean_depth_m,
                node.text_feature.as_slice(),
                node.source_id.as_deref()
            ),
            (1.0, [0.0, 0.75, -0.66].as_slice(), Some("Pillow|black")),
            "the closer view's features"
        );
    }

    #[test]
    fn a_carrier_the_scan_saw_one_end_of_grows_to_hold_what_lies_on_its_other_end() {
        // The scan saw table A's left half (x from −0.5 to 0); a view now shows the whole
        // table (to x = 0.5), a mug standing on its right half at x = 0.3.
        let half_known = || {
            let mut g = graph();
            let a = &mut g.objects[0];
            a.bbox = Obb::upright(Vec3::new(-0.25, 0.0, 0.375), Vec3::new(0.5, 0.8, 0.75), 0.0);
            a.points_in_world = a.bbox.surface_points(0.05, 500);
            g.objects.truncate(2);
            g
        };
        let whole = captioned(
            test_node(100, Vec3::new(0.0, 0.0, 0.375), Vec3::new(1.0, 0.8, 0.75)),
            TABLE.to_vec(),
        );
        let mug = seen_mug(0.3);
        let mut depth = Vec::new();
        let view = looking_at(0.0, &mut depth);
        let mut g = half_known();
        let r = Adapter::new(&CrsgConfig::default()).adapt(
            &mut g,
            &[whole.clone(), mug.clone()],
            &view,
            0.0,
        );
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 1
            }]
        );
        assert_eq!(r.added, [(3, 1)], "the mug, on table A");
        let a = g.object(1).expect("table A").bbox;
        assert!(
            (a.center.x - 0.0).abs() < 0.03 && (a.size().x - 1.0).abs() < 0.06,
            "A grew to the whole table: {a:?}"
        );
        // Without growing, the mug lies beyond A's box: on no carrier.
        let cfg = CrsgConfig {
            adapt_grow_carriers: false,
            ..CrsgConfig::default()
        };
        let mut g = half_known();
        let r = Adapter::new(&cfg).adapt(&mut g, &[whole.clone(), mug.clone()], &view, 0.0);
        assert!(r.added.is_empty(), "{:?}", r.added);
        // A view of something far bigger near A (a wall's worth) matches nothing it could
        // grow A into.
        let mut g = half_known();
        let mut huge = whole;
        huge.bbox = Obb::upright(Vec3::new(0.0, 0.0, 0.375), Vec3::new(6.0, 0.8, 0.75), 0.0);
        huge.points_in_world = huge.bbox.surface_points(0.05, 500);
        Adapter::new(&CrsgConfig::default()).adapt(&mut g, &[huge], &view, 0.0);
        assert!(g.object(1).expect("table A").bbox.size().x < 0.6);
    }

    #[test]
    fn what_the_camera_could_not_see_stays() {
        let mut g = graph();
        let adapter = Adapter::new(&CrsgConfig::default());
        // Table A seen, but something stands in front of the mug (depth 1 m at every pixel).
        let mut depth = Vec::new();
        let mut view = looking_at(0.0, &mut depth);
        let near = vec![1.0; view.depth_m.len()];
        view.depth_m = &near;
        let r = adapter.adapt(&mut g, &[seen_table(0.0)], &view, 0.0);
        assert!(r.removed.is_empty());
        assert!(g.object(3).is_some());
        // Looking away from A (at B): nothing about A changes.
        let r = adapter.adapt(
            &mut g,
            &[seen_table(6.0)],
            &looking_at(6.0, &mut depth),
            0.0,
        );
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 2
            }]
        );
        assert!(r.removed.is_empty() && g.object(3).is_some());
        // Something unlike a table where table A stands is no table: no match.
        let chair = captioned(
            test_node(100, Vec3::new(0.0, 0.0, 0.4), Vec3::new(0.5, 0.5, 0.8)),
            MUG.to_vec(),
        );
        let r = adapter.adapt(&mut g, &[chair], &looking_at(0.0, &mut depth), 0.0);
        assert!(r.matched_carriers.is_empty());
    }

    #[test]
    fn a_missed_detection_of_an_object_that_is_there_removes_nothing() {
        let mut g = graph();
        let adapter = Adapter::new(&CrsgConfig::default());
        // Table A seen, the mug not detected, but the depth at the mug's centre stops at its
        // front (2 m to its centre from the camera, its front 5 cm nearer).
        let mut depth = Vec::new();
        let mut view = looking_at(0.0, &mut depth);
        let at_mug = vec![2.05; view.depth_m.len()];
        view.depth_m = &at_mug;
        let r = adapter.adapt(&mut g, &[seen_table(0.0)], &view, 0.0);
        assert!(r.removed.is_empty(), "{r:?}");
        assert!(g.object(3).is_some());
    }

    #[test]
    fn a_carrier_the_segmenter_missed_is_seen_through_what_rests_on_it() {
        let adapter = Adapter::new(&CrsgConfig::default());
        let mut g = graph();
        let mut depth = Vec::new();
        // Only the mug on table B was detected, not the table.
        let r = adapter.adapt(&mut g, &[seen_mug(6.1)], &looking_at(6.0, &mut depth), 0.0);
        assert!(r.matched_carriers.is_empty());
        assert_eq!(r.seen_carriers, [2]);
        assert_eq!(r.added, [(4, 2)], "added once, on its one best carrier");
        assert_eq!(g.carried_by(2).count(), 1);
        assert!(
            g.object(3).is_some(),
            "table A was not in view: its mug stays"
        );
    }

    #[test]
    fn a_partial_view_of_big_furniture_still_matches_it() {
        let adapter = Adapter::new(&CrsgConfig::default());
        let mut g = graph();
        // A long counter, 3 m: seen from one end, the view's centre is 1 m off its centre.
        let mut counter = captioned(
            test_node(5, Vec3::new(0.0, 4.0, 0.45), Vec3::new(3.0, 0.6, 0.9)),
            TABLE.to_vec(),
        );
        counter.layer = Layer::Carrier;
        g.objects.push(counter);
        let end_of_it = captioned(
            test_node(100, Vec3::new(-1.0, 4.0, 0.45), Vec3::new(1.0, 0.6, 0.9)),
            TABLE.to_vec(),
        );
        let mut depth = Vec::new();
        let r = adapter.adapt(&mut g, &[end_of_it], &looking_at(0.0, &mut depth), 0.0);
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 5
            }]
        );
    }

    #[test]
    fn sizes_must_agree_for_a_match() {
        let adapter = Adapter::new(&CrsgConfig::default());
        let mut depth = Vec::new();
        // Something table-like but three times table A's size where A stands (a big
        // sectional, say): not table A.
        let mut g = graph();
        let huge = captioned(
            test_node(100, Vec3::new(0.0, 0.0, 0.5), Vec3::new(3.0, 2.4, 1.0)),
            TABLE.to_vec(),
        );
        let r = adapter.adapt(&mut g, &[huge], &looking_at(0.0, &mut depth), 0.0);
        assert!(r.matched_carriers.is_empty(), "{r:?}");
        // Table A seen with a mug-like thing where the mug is listed but far bigger (a
        // vase): the listed mug is not it; the vase is added and the mug, whose place the
        // camera sees through, is removed.
        let mut g = graph();
        let vase = captioned(
            test_node(101, Vec3::new(0.1, 0.0, 0.95), Vec3::new(0.3, 0.3, 0.4)),
            MUG.to_vec(),
        );
        let r = adapter.adapt(
            &mut g,
            &[seen_table(0.0), vase],
            &looking_at(0.0, &mut depth),
            0.0,
        );
        assert_eq!(
            r.matched_carriers,
            [CarrierMatch {
                observed: 0,
                carrier: 1
            }]
        );
        assert!(r.kept.is_empty(), "{r:?}");
        assert_eq!(
            (r.added.as_slice(), r.removed.as_slice()),
            ([(4, 1)].as_slice(), [(3, 1)].as_slice())
        );
        // The same mug seen again, a little smaller (half of it in view): kept.
        let mut g = graph();
        let half_mug = captioned(
            test_node(101, Vec3::new(0.08, 0.0, 0.8), Vec3::new(0.05, 0.1, 0.1)),
            MUG.to_vec(),
        );
        let r = adapter.adapt(
            &mut g,
            &[seen_table(0.0), half_mug],
            &looking_at(0.0, &mut depth),
            0.0,
        );
        assert_eq!((r.kept.as_slice(), r.added.len()), ([3].as_slice(), 0));
    }
}
