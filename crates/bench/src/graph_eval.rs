//! A CRSG against the scene it was built from: carrier → carried edges, carriers, rooms.

use std::collections::{BTreeMap, BTreeSet};

use glam::Vec2;
use oon_crsg::{Crsg, Layer};
use oon_geom::OccupancyGrid;
use oon_geom::grid::CellState;
use oon_sim::Scene;
use serde::Serialize;

/// Why a graph cannot be evaluated.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The graph's objects carry no ground-truth ids to match with the scene.
    #[error(
        "the graph has no ground-truth object ids (it was not built from a ground-truth or \
         simulated map of this scene), so its objects cannot be matched with the scene's"
    )]
    NoSourceIds,
}

/// One ground-truth room and the graph room matched to it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoomMatch {
    /// The scene's room id.
    pub true_id: String,
    /// The scene's room type.
    pub true_type: String,
    /// The matched graph room, if any.
    pub found_id: Option<u32>,
    /// Its type.
    pub found_type: Option<String>,
    /// Intersection over union of the two floor areas.
    pub iou: f32,
}

/// The comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraphEval {
    /// Share of the graph's carrier → carried edges that the scene has.
    pub edge_precision: f32,
    /// Share of the scene's parent → child relations the graph has.
    pub edge_recall: f32,
    /// Share of the scene's objects that carry something that the graph has as carriers.
    pub carrier_recall: f32,
    /// Mean IoU of the scene's rooms with their matched graph rooms (0 for an unmatched one).
    pub room_iou_mean: f32,
    /// Rooms in the graph.
    pub rooms_found: usize,
    /// Rooms in the scene.
    pub rooms_true: usize,
    /// Share of matched rooms whose type is right.
    pub room_type_accuracy: f32,
    /// Edges in the graph.
    pub edges_found: usize,
    /// Edges in the scene.
    pub edges_true: usize,
    /// Per scene room.
    pub rooms: Vec<RoomMatch>,
    /// Scene edges the graph lacks, as (child, parent) scene ids.
    pub missed_edges: Vec<(String, String)>,
    /// Graph edges the scene lacks, as (child, parent) scene ids.
    pub spurious_edges: Vec<(String, String)>,
}

/// Compares `graph` with the ground truth of `scene`. Graph objects are matched to scene
/// objects through their ground-truth ids.
pub fn evaluate_graph(scene: &Scene, graph: &Crsg) -> Result<GraphEval, EvalError> {
    if !graph.objects.iter().any(|o| o.source_id.is_some()) {
        return Err(EvalError::NoSourceIds);
    }
    let source = |id: u32| graph.object(id).and_then(|o| o.source_id.clone());
    let found: BTreeSet<(String, String)> = graph
        .objects
        .iter()
        .filter_map(|o| Some((o.source_id.clone()?, source(o.carrier?)?)))
        .collect();
    let truth: BTreeSet<(String, String)> = scene
        .objects
        .iter()
        .filter_map(|o| Some((o.id.clone(), o.parent.clone()?)))
        .collect();
    let correct = found.intersection(&truth).count();
    let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f32 / b as f32 };

    let true_carriers: BTreeSet<&str> = truth.iter().map(|(_, p)| p.as_str()).collect();
    let found_carriers: BTreeSet<String> = graph
        .objects
        .iter()
        .filter(|o| o.layer == Layer::Carrier)
        .filter_map(|o| o.source_id.clone())
        .collect();
    let carriers_hit = true_carriers
        .iter()
        .filter(|c| found_carriers.contains(**c))
        .count();

    let rooms = match_rooms(scene, graph);
    let matched: Vec<&RoomMatch> = rooms.iter().filter(|r| r.found_id.is_some()).collect();
    let types_right = matched
        .iter()
        .filter(|r| r.found_type.as_deref() == Some(r.true_type.as_str()))
        .count();
    Ok(GraphEval {
        edge_precision: ratio(correct, found.len()),
        edge_recall: ratio(correct, truth.len()),
        carrier_recall: ratio(carriers_hit, true_carriers.len()),
        room_iou_mean: if rooms.is_empty() {
            0.0
        } else {
            rooms.iter().map(|r| r.iou).sum::<f32>() / rooms.len() as f32
        },
        rooms_found: graph.rooms.len(),
        rooms_true: scene.rooms.len(),
        room_type_accuracy: ratio(types_right, matched.len()),
        edges_found: found.len(),
        edges_true: truth.len(),
        rooms,
        missed_edges: truth.difference(&found).cloned().collect(),
        spurious_edges: found.difference(&truth).cloned().collect(),
    })
}

/// Rasterises every room of both on one 5 cm grid and matches them one to one, greedily
/// by descending IoU.
/// Each scene room with the graph room matched to it (by floor IoU, one to one).
pub fn match_rooms(scene: &Scene, graph: &Crsg) -> Vec<RoomMatch> {
    let polys_true: Vec<&[Vec2]> = scene
        .rooms
        .iter()
        .map(|r| r.floor_polygon.as_slice())
        .collect();
    let polys_found: Vec<&[Vec2]> = graph
        .rooms
        .iter()
        .map(|r| r.polygon_in_world.as_slice())
        .collect();
    let all: Vec<Vec2> = polys_true
        .iter()
        .chain(&polys_found)
        .flat_map(|p| p.iter().copied())
        .collect();
    let lo = all
        .iter()
        .copied()
        .fold(Vec2::splat(f32::INFINITY), Vec2::min);
    let hi = all
        .iter()
        .copied()
        .fold(Vec2::splat(f32::NEG_INFINITY), Vec2::max);
    let empty = || OccupancyGrid::covering(lo, hi, 0.1, 0.05, CellState::Free);
    let mask = |poly: &[Vec2]| -> BTreeSet<usize> {
        let mut g = empty();
        g.mark_polygon(poly, CellState::Occupied);
        (0..g.len())
            .filter(|&i| g.get(g.cell_of_index(i)) == CellState::Occupied)
            .collect()
    };
    let masks_true: Vec<BTreeSet<usize>> = polys_true.iter().map(|p| mask(p)).collect();
    let masks_found: Vec<BTreeSet<usize>> = polys_found.iter().map(|p| mask(p)).collect();
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (i, a) in masks_true.iter().enumerate() {
        for (j, b) in masks_found.iter().enumerate() {
            let inter = a.intersection(b).count();
            if inter > 0 {
                let union = a.len() + b.len() - inter;
                pairs.push((inter as f32 / union as f32, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut assigned: BTreeMap<usize, (usize, f32)> = BTreeMap::new();
    let mut used = BTreeSet::new();
    for (iou, i, j) in pairs {
        if !assigned.contains_key(&i) && !used.contains(&j) {
            assigned.insert(i, (j, iou));
            used.insert(j);
        }
    }
    scene
        .rooms
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let m = assigned.get(&i).map(|&(j, iou)| (&graph.rooms[j], iou));
            RoomMatch {
                true_id: r.id.clone(),
                true_type: r.room_type.clone(),
                found_id: m.map(|(g, _)| g.id),
                found_type: m.map(|(g, _)| g.room_type.clone()),
                iou: m.map_or(0.0, |(_, iou)| iou),
            }
        })
        .collect()
}
