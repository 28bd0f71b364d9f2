//! Building a graph from an instance map: doors, rooms, carriers, carried objects.

use oon_config::CrsgConfig;
use oon_embed::{TextEncoder, cosine};
use oon_llm::Commonsense;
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
    pub fn forward(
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
        let segmentation = RoomSegmenter::new(cfg).forward(
            &map.structure.wall_points_in_world,
            &map.structure.floor_points_in_world,
            floor_z,
            &door_boxes,
        );

        // Carrier layer.
        let candidates: Vec<&ObjectNode> =
            nodes.iter().filter(|n| n.layer != Layer::Door).collect();
        let decisions =
            CarrierDetector::new(cfg).forward(&candidates, floor_z, encoder, commonsense)?;
        for d in decisions.iter().filter(|d| d.is_carrier) {
            if let Ok(i) = nodes.binary_search_by_key(&d.id, |n| n.id) {
                nodes[i].layer = Layer::Carrier;
            }
        }

        // Object layer: C(Oj) for every carrier.
        let carriers: Vec<&ObjectNode> =
            nodes.iter().filter(|n| n.layer == Layer::Carrier).collect();
        let others: Vec<&ObjectNode> = nodes.iter().filter(|n| n.layer == Layer::Object).collect();
        let assignment = Support::new(cfg).forward(&carriers, &others, floor_z);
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

        // Rooms: membership by centre, type by commonsense from the objects in them.
        for n in &mut nodes {
            n.room = segmentation
                .room_at(n.bbox.center.truncate(), cfg.room_assign_radius_m)
                .map(|r| r as u32);
        }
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

/// The floor's height: the median z of the floor points, or the lowest object bottom when
/// the map has no floor points, or 0 for an empty map.
fn floor_height(map: &InstanceMap) -> f32 {
    let mut z: Vec<f32> = map
        .structure
        .floor_points_in_world
        .iter()
        .map(|p| p.z)
        .collect();
    if z.is_empty() {
        return map
            .objects
            .iter()
            .map(|o| o.bbox.z_interval().0)
            .fold(None, |m: Option<f32>, b| Some(m.map_or(b, |m| m.min(b))))
            .unwrap_or(0.0);
    }
    z.sort_by(f32::total_cmp);
    z[z.len() / 2]
}
