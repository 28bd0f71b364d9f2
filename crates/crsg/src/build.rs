//! Building a graph from an instance map: doors, rooms, carriers, carried objects.

use std::collections::BTreeMap;

use oon_config::CrsgConfig;
use oon_core::{Commonsense, TextEncoder, cosine};
use oon_mapping::InstanceMap;
use serde::Serialize;

use crate::carriers::{CarrierDecision, CarrierDetector};
use crate::rooms::RoomSegmenter;
use crate::support::Support;
use crate::{Crsg, CrsgError, Layer, ObjectNode, RoomNode};

/// What the build decided, for logs and debugging.
#[derive(Debug, Clone, Serialize)]
pub struct BuildReport {
    /// Floor height used, metres.
    pub floor_z: f32,
    /// Ids of the objects taken as doors.
    pub doors: Vec<u32>,
    /// The carrier layer's decision for every non-door object.
    pub carriers: Vec<CarrierDecision>,
}

/// Builds a [`Crsg`] from an instance map.
pub struct CrsgBuilder {
    cfg: CrsgConfig,
}

impl CrsgBuilder {
    /// A builder with these parameters.
    pub fn new(cfg: &CrsgConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// Builds the graph: doors by caption, rooms from walls and doors, the carrier layer
    /// (Eq. 2–4), the object layer (Eq. 5), room membership and room types.
    pub fn build(
        &self,
        map: &InstanceMap,
        encoder: &dyn TextEncoder,
        commonsense: &dyn Commonsense,
    ) -> Result<(Crsg, BuildReport), CrsgError> {
        let cfg = &self.cfg;
        let floor_z = floor_height(map);
        let mut nodes: Vec<ObjectNode> = map
            .objects
            .iter()
            .map(|o| ObjectNode::from_map_object(o, cfg.graph_voxel_m))
            .collect();
        nodes.sort_by_key(|n| n.id);

        // Doors: caption feature close to "door".
        let door_feature = encoder.encode(&cfg.door_query)?;
        let mut doors = Vec::new();
        for n in &mut nodes {
            if cosine(&n.text_feature, &door_feature) > cfg.door_sim_threshold {
                n.layer = Layer::Door;
                doors.push(n.id);
            }
        }
        let door_boxes: Vec<_> = nodes
            .iter()
            .filter(|n| n.layer == Layer::Door)
            .map(|n| n.bbox)
            .collect();
        let segmentation = RoomSegmenter::new(cfg).segment(
            &map.structure.wall_points_in_world,
            &map.structure.floor_points_in_world,
            floor_z,
            &door_boxes,
        );

        // Carrier layer.
        let candidates: Vec<&ObjectNode> =
            nodes.iter().filter(|n| n.layer != Layer::Door).collect();
        let detector = CarrierDetector::new(cfg);
        let mut decisions = detector.detect(&candidates, floor_z, encoder, commonsense)?;
        for d in decisions.iter().filter(|d| d.is_carrier) {
            if let Ok(i) = nodes.binary_search_by_key(&d.id, |n| n.id) {
                nodes[i].layer = Layer::Carrier;
            }
        }
        if cfg.carrier_by_holding {
            self.carriers_by_holding(&mut nodes, &mut decisions, &detector, floor_z);
        }

        // Object layer: C(Oj) for every carrier.
        let carriers: Vec<&ObjectNode> =
            nodes.iter().filter(|n| n.layer == Layer::Carrier).collect();
        let others: Vec<&ObjectNode> = nodes.iter().filter(|n| n.layer == Layer::Object).collect();
        let assignment = Support::new(cfg).assign(&carriers, &others, floor_z);
        let edges: Vec<(u32, u32, crate::SupportKind)> = others
            .iter()
            .zip(&assignment)
            .filter_map(|(o, a)| a.map(|(ci, kind)| (o.id, carriers[ci].id, kind)))
            .collect();
        for (object, carrier, kind) in edges {
            if let Ok(i) = nodes.binary_search_by_key(&object, |n| n.id) {
                nodes[i].carrier = Some(carrier);
                nodes[i].support = Some(kind);
            }
        }

        // Rooms: membership (`assign_rooms`), then type by commonsense from the objects in
        // them.
        assign_rooms(&mut nodes, |p| {
            segmentation
                .room_at(p, cfg.room_assign_radius_m)
                .map(|r| r as u32)
        });
        let mut rooms = Vec::with_capacity(segmentation.rooms.len());
        for (i, r) in segmentation.rooms.iter().enumerate() {
            let captions: Vec<&str> = nodes
                .iter()
                .filter(|n| n.room == Some(i as u32) && n.layer != Layer::Door)
                .map(|n| n.caption())
                .collect();
            let t = commonsense.room_type(&captions, &cfg.room_types)?;
            rooms.push(RoomNode {
                id: i as u32,
                room_type: cfg.room_types[t].clone(),
                polygon_in_world: r.polygon_in_world.clone(),
                area_m2: r.area_m2,
            });
        }

        let mut graph = Crsg::new(map.source.clone());
        graph.rooms = rooms;
        graph.objects = nodes;
        tracing::info!(
            rooms = graph.rooms.len(),
            carriers = graph.carriers().count(),
            edges = graph.edge_count(),
            doors = doors.len(),
            "built CRSG"
        );
        Ok((
            graph,
            BuildReport {
                floor_z,
                doors,
                carriers: decisions,
            },
        ))
    }
}

impl CrsgBuilder {
    /// Furniture the camera saw only the top of (a coffee table or desk on legs too thin to
    /// map, its box floating above the floor): a candidate that passed Eq. 2–3 and the
    /// commonsense filter and is big enough, but failed only the floor contact, becomes a
    /// carrier when an object the carriers do not hold rests on it (Eq. 5) — what it holds
    /// stands in for the legs. A shelf on the wall that holds things becomes one too, as a
    /// person would count it.
    fn carriers_by_holding(
        &self,
        nodes: &mut [ObjectNode],
        decisions: &mut [CarrierDecision],
        detector: &CarrierDetector,
        floor_z: f32,
    ) {
        let support = Support::new(&self.cfg);
        // (index into `decisions`, index into `nodes`) of each candidate that failed only
        // the floor contact.
        let floating: Vec<(usize, usize)> = decisions
            .iter()
            .enumerate()
            .filter(|(_, d)| {
                d.commonsense == Some(true) && d.size_and_floor == Some(false) && !d.is_carrier
            })
            .filter_map(|(k, d)| {
                let i = nodes.binary_search_by_key(&d.id, |n| n.id).ok()?;
                detector.big_enough(&nodes[i]).then_some((k, i))
            })
            .collect();
        if floating.is_empty() {
            return;
        }
        let holds = {
            let carriers: Vec<&ObjectNode> =
                nodes.iter().filter(|n| n.layer == Layer::Carrier).collect();
            let others: Vec<&ObjectNode> =
                nodes.iter().filter(|n| n.layer == Layer::Object).collect();
            let held = support.assign(&carriers, &others, floor_z);
            let floating_nodes: Vec<&ObjectNode> =
                floating.iter().map(|&(_, i)| &nodes[i]).collect();
            // What no carrier holds rests on them, the floating candidates themselves aside.
            let loose: Vec<&ObjectNode> = others
                .iter()
                .zip(&held)
                .filter(|(o, a)| a.is_none() && !floating_nodes.iter().any(|f| f.id == o.id))
                .map(|(o, _)| *o)
                .collect();
            let mut holds = vec![false; floating.len()];
            for (ci, _) in support
                .assign(&floating_nodes, &loose, floor_z)
                .into_iter()
                .flatten()
            {
                holds[ci] = true;
            }
            holds
        };
        for (&(k, i), h) in floating.iter().zip(holds) {
            decisions[k].holds_objects = Some(h);
            decisions[k].is_carrier = h;
            if h {
                nodes[i].layer = Layer::Carrier;
            }
        }
    }
}

/// The floor's height: the median z of the floor points, or the lowest object bottom when
/// the map has no floor points, or 0 for an empty map.
fn floor_height(map: &InstanceMap) -> f32 {
    map.floor_z().unwrap_or_else(|| {
        map.objects
            .iter()
            .map(|o| o.bbox.z_interval().0)
            .fold(None, |m: Option<f32>, b| Some(m.map_or(b, |m| m.min(b))))
            .unwrap_or(0.0)
    })
}

/// Each node's room: the room its centre is in (`room_at`), but a carried object's is its
/// carrier's when the carrier has one — a fork on the kitchen's counter top is in the kitchen
/// wherever the counter's edge falls, as adaptation places the objects it adds. A carrier
/// whose centre is in no room (a deep counter along a wall, its centre farther from the
/// room's floor than `room_at` reaches) is in the room most of its footprint's corners and
/// edge midpoints are in (the lowest id on a tie).
fn assign_rooms(nodes: &mut [ObjectNode], room_at: impl Fn(glam::Vec2) -> Option<u32>) {
    for n in nodes.iter_mut() {
        n.room = room_at(n.bbox.center.truncate());
        if n.room.is_none() && n.layer == Layer::Carrier {
            n.room = footprint_room(&n.bbox, &room_at);
        }
    }
    let carrier_rooms: BTreeMap<u32, u32> = nodes
        .iter()
        .filter(|n| n.layer == Layer::Carrier)
        .filter_map(|n| Some((n.id, n.room?)))
        .collect();
    for n in nodes.iter_mut() {
        if let Some(&room) = n.carrier.and_then(|c| carrier_rooms.get(&c)) {
            n.room = Some(room);
        }
    }
}

/// The room most of `bbox`'s footprint corners and edge midpoints are in, by `room_at`.
fn footprint_room(
    bbox: &oon_geom::Obb,
    room_at: impl Fn(glam::Vec2) -> Option<u32>,
) -> Option<u32> {
    let corners = bbox.footprint();
    let mut votes: BTreeMap<u32, usize> = BTreeMap::new();
    for (i, &a) in corners.iter().enumerate() {
        let b = corners[(i + 1) % corners.len()];
        for p in [a, (a + b) * 0.5] {
            if let Some(r) = room_at(p) {
                *votes.entry(r).or_default() += 1;
            }
        }
    }
    votes
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(r, _)| r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::test_node;
    use glam::Vec3;

    /// A coffee table seen only from its top (its box 0.2 m above the floor), a mug on it,
    /// and a bookshelf on the wall holding nothing.
    fn nodes() -> Vec<ObjectNode> {
        vec![
            test_node(1, Vec3::new(0.0, 0.0, 0.4), Vec3::new(0.9, 0.6, 0.4)),
            test_node(2, Vec3::new(0.0, 0.0, 0.65), Vec3::new(0.1, 0.1, 0.1)),
            test_node(3, Vec3::new(3.0, 0.0, 1.6), Vec3::new(1.0, 0.3, 0.4)),
        ]
    }

    /// Both furniture candidates as the detector leaves them: agreed on, floating.
    fn decisions() -> Vec<CarrierDecision> {
        [1, 3]
            .into_iter()
            .map(|id| CarrierDecision {
                id,
                similarity: 0.5,
                passes_similarity: true,
                commonsense: Some(true),
                size_and_floor: Some(false),
                holds_objects: None,
                top_without_legs: None,
                is_carrier: false,
            })
            .collect()
    }

    #[test]
    fn furniture_seen_only_from_its_top_is_a_carrier_when_something_rests_on_it() {
        let cfg = CrsgConfig::default();
        let builder = CrsgBuilder::new(&cfg);
        let detector = CarrierDetector::new(&cfg);
        let mut n = nodes();
        let mut d = decisions();
        assert!(!detector.size_and_floor(&n[0], 0.0) && detector.big_enough(&n[0]));
        builder.carriers_by_holding(&mut n, &mut d, &detector, 0.0);
        assert_eq!(
            n.iter().map(|o| o.layer).collect::<Vec<_>>(),
            [Layer::Carrier, Layer::Object, Layer::Object],
            "the table holds the mug; the empty shelf holds nothing"
        );
        assert_eq!(
            d.iter()
                .map(|d| (d.holds_objects, d.is_carrier))
                .collect::<Vec<_>>(),
            [(Some(true), true), (Some(false), false)]
        );
        // Without the mug, the table is what Eq. 4 says: no carrier.
        let mut n: Vec<ObjectNode> = nodes().into_iter().filter(|o| o.id != 2).collect();
        let mut d = decisions();
        builder.carriers_by_holding(&mut n, &mut d, &detector, 0.0);
        assert!(n.iter().all(|o| o.layer == Layer::Object));
    }

    #[test]
    fn a_deep_carrier_whose_centre_is_in_no_room_is_in_the_room_its_footprint_borders() {
        // Room 0 is x < 1 and room_at reaches nothing beyond; a counter 1.6 m deep from
        // x = 0.6 to 2.2 has its centre (1.4) outside, its front edge inside; the soap bottle
        // on its far end follows it. A carrier wholly beyond stays in no room.
        let mut n = vec![
            test_node(1, Vec3::new(1.4, 0.0, 0.45), Vec3::new(1.6, 2.4, 0.9)),
            test_node(2, Vec3::new(1.8, 0.5, 0.95), Vec3::new(0.08, 0.08, 0.2)),
            test_node(3, Vec3::new(5.0, 0.0, 0.45), Vec3::new(1.0, 0.6, 0.9)),
        ];
        n[0].layer = Layer::Carrier;
        n[2].layer = Layer::Carrier;
        n[1].carrier = Some(1);
        assign_rooms(&mut n, |p| (p.x < 1.0).then_some(0));
        assert_eq!(
            n.iter().map(|o| o.room).collect::<Vec<_>>(),
            [Some(0), Some(0), None]
        );
    }

    #[test]
    fn a_carried_object_is_in_its_carriers_room_wherever_its_centre_falls() {
        // Room 0 ends at x = 1; a counter's centre inside it, a fork at its far edge beyond,
        // a bowl on the floor beyond, and a fork on a carrier outside every room.
        let mut n = vec![
            test_node(1, Vec3::new(0.6, 0.0, 0.45), Vec3::new(1.0, 0.6, 0.9)),
            test_node(2, Vec3::new(1.05, 0.0, 0.91), Vec3::new(0.2, 0.03, 0.02)),
            test_node(3, Vec3::new(1.5, 0.0, 0.05), Vec3::new(0.2, 0.2, 0.1)),
            test_node(4, Vec3::new(5.0, 0.0, 0.45), Vec3::new(1.0, 0.6, 0.9)),
            test_node(5, Vec3::new(0.9, 0.0, 0.91), Vec3::new(0.2, 0.03, 0.02)),
        ];
        n[0].layer = Layer::Carrier;
        n[3].layer = Layer::Carrier;
        n[1].carrier = Some(1);
        n[4].carrier = Some(4);
        assign_rooms(&mut n, |p| (p.x < 1.0).then_some(0));
        assert_eq!(
            n.iter().map(|o| o.room).collect::<Vec<_>>(),
            [Some(0), Some(0), None, None, Some(0)],
            "the counter's fork is in its room; the bowl and the roomless carrier's fork by centre"
        );
    }
}
