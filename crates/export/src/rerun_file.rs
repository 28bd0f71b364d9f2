//! A Rerun recording (`.rrd`, written by the Rerun SDK's file sink; no viewer needed) of a
//! scene graph, optionally its instance map and a navigation's decision trace.
//!
//! Entity paths, all in the world frame (z up, metres):
//! - `world/rooms/N`: each room's outline on the floor, labelled with its type;
//! - `world/graph/carriers`, `world/graph/objects`: the graph's boxes, labelled with their
//!   captions; `world/graph/points`: their points (when no map is given);
//! - `world/graph/edges`: the graph's edges, building node → room nodes (floating above the
//!   rooms) → carriers → carried objects; `world/graph/nodes`: the building and room nodes;
//! - `world/map/objects`, `world/map/structure`: the fused cloud, coloured by instance;
//! - on the `step` timeline, one step per decision: `world/robot` (where it was),
//!   `world/robot/trajectory` (everywhere it has been), `world/robot/action` (a line to the
//!   carrier or candidate it chose) and `log` (the decision in words).

use std::path::Path;

use glam::{Vec2, Vec3};
use oon_crsg::{Crsg, Layer};
use oon_mapping::InstanceMap;

use crate::trace::Trace;
use crate::{ExportError, palette};

/// What a recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RerunStats {
    /// Rooms logged.
    pub rooms: usize,
    /// Object boxes logged.
    pub objects: usize,
    /// Points logged.
    pub points: usize,
    /// Decisions on the timeline.
    pub decisions: usize,
}

/// Height of the room nodes above the floor, metres (the building node floats above them).
const ROOM_NODE_Z: f32 = 3.2;
/// Height of the building node, metres.
const BUILDING_NODE_Z: f32 = 4.4;

fn rr_err(e: impl std::fmt::Display) -> ExportError {
    ExportError::Rerun(e.to_string())
}

fn colour(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

fn xyz(p: Vec3) -> [f32; 3] {
    p.to_array()
}

/// Writes the recording to `out` (to a temporary name beside it, renamed when complete).
pub fn save(
    graph: &Crsg,
    map: Option<&InstanceMap>,
    trace: Option<&Trace>,
    out: &Path,
) -> Result<RerunStats, ExportError> {
    let part = out.with_extension("rrd.part");
    let stats = {
        let rec = rerun::RecordingStreamBuilder::new("openobject-nav")
            .save(&part)
            .map_err(rr_err)?;
        let stats = log_all(&rec, graph, map, trace).map_err(rr_err)?;
        rec.flush_blocking().map_err(rr_err)?;
        stats
    };
    std::fs::rename(&part, out).map_err(|source| ExportError::Write {
        what: "the Rerun recording",
        source,
    })?;
    Ok(stats)
}

fn log_all(
    rec: &rerun::RecordingStream,
    graph: &Crsg,
    map: Option<&InstanceMap>,
    trace: Option<&Trace>,
) -> Result<RerunStats, rerun::RecordingStreamError> {
    let mut stats = RerunStats::default();
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    // Rooms: outlines on the floor and a node above each.
    let mut room_nodes: Vec<(u32, Vec3)> = Vec::new();
    for r in &graph.rooms {
        if r.polygon_in_world.len() < 3 {
            continue;
        }
        let mut ring: Vec<[f32; 3]> = r
            .polygon_in_world
            .iter()
            .map(|p| [p.x, p.y, 0.01])
            .collect();
        ring.push(ring[0]);
        rec.log_static(
            format!("world/rooms/{}", r.id),
            &rerun::LineStrips3D::new([ring])
                .with_colors([colour([90, 90, 90])])
                .with_labels([r.room_type.clone()]),
        )?;
        let mean =
            r.polygon_in_world.iter().copied().sum::<Vec2>() / r.polygon_in_world.len() as f32;
        room_nodes.push((r.id, mean.extend(ROOM_NODE_Z)));
        stats.rooms += 1;
    }

    // Boxes, by layer.
    for (path, layer, rgb) in [
        ("world/graph/carriers", Layer::Carrier, palette::CARRIER),
        ("world/graph/objects", Layer::Object, palette::CARRIED),
    ] {
        let nodes: Vec<_> = graph.objects.iter().filter(|o| o.layer == layer).collect();
        if nodes.is_empty() {
            continue;
        }
        let boxes = rerun::Boxes3D::from_centers_and_half_sizes(
            nodes.iter().map(|o| xyz(o.bbox.center)),
            nodes.iter().map(|o| xyz(o.bbox.half_extents)),
        )
        .with_quaternions(nodes.iter().map(|o| {
            let q = o.bbox.rotation;
            rerun::Quaternion::from_xyzw([q.x, q.y, q.z, q.w])
        }))
        .with_colors(nodes.iter().map(|o| {
            if o.layer == Layer::Object && o.carrier.is_none() {
                colour(palette::OTHER)
            } else {
                colour(rgb)
            }
        }))
        .with_labels(nodes.iter().map(|o| format!("{} #{}", o.caption(), o.id)));
        rec.log_static(path, &boxes)?;
        stats.objects += nodes.len();
    }

    // The hierarchy as edges: building → rooms → carriers → carried objects.
    let building =
        room_nodes.iter().map(|(_, p)| p.truncate()).sum::<Vec2>() / room_nodes.len().max(1) as f32;
    let building = building.extend(BUILDING_NODE_Z);
    let mut edges: Vec<[[f32; 3]; 2]> = room_nodes
        .iter()
        .map(|(_, p)| [xyz(building), xyz(*p)])
        .collect();
    for c in graph.carriers() {
        if let Some((_, p)) = room_nodes.iter().find(|(id, _)| Some(*id) == c.room) {
            edges.push([xyz(*p), xyz(c.bbox.center)]);
        }
        for k in graph.carried_by(c.id) {
            edges.push([xyz(c.bbox.center), xyz(k.bbox.center)]);
        }
    }
    if !edges.is_empty() {
        rec.log_static(
            "world/graph/edges",
            &rerun::LineStrips3D::new(edges).with_colors([colour([120, 120, 200])]),
        )?;
    }
    let mut node_points = vec![xyz(building)];
    let mut node_labels = vec!["building".to_owned()];
    for (id, p) in &room_nodes {
        node_points.push(xyz(*p));
        node_labels.push(
            graph
                .room(*id)
                .map_or_else(String::new, |r| format!("{} {}", r.room_type, r.id)),
        );
    }
    rec.log_static(
        "world/graph/nodes",
        &rerun::Points3D::new(node_points)
            .with_radii([0.12])
            .with_colors([colour([60, 60, 160])])
            .with_labels(node_labels),
    )?;

    // Points: the fused cloud, or the graph's own.
    match map {
        Some(map) => {
            let objects = crate::ply::object_cloud(map);
            let structure = crate::ply::structure_cloud(map);
            for (path, cloud) in [
                ("world/map/objects", objects),
                ("world/map/structure", structure),
            ] {
                stats.points += cloud.len();
                rec.log_static(
                    path,
                    &rerun::Points3D::new(cloud.iter().map(|p| xyz(p.point_in_world)))
                        .with_colors(cloud.iter().map(|p| colour(p.rgb)))
                        .with_radii([0.012]),
                )?;
            }
        }
        None => {
            let cloud = crate::ply::graph_cloud(graph);
            stats.points += cloud.len();
            rec.log_static(
                "world/graph/points",
                &rerun::Points3D::new(cloud.iter().map(|p| xyz(p.point_in_world)))
                    .with_colors(cloud.iter().map(|p| colour(p.rgb)))
                    .with_radii([0.012]),
            )?;
        }
    }

    // The decisions over time.
    if let Some(trace) = trace {
        let mut been: Vec<[f32; 3]> = Vec::new();
        for (step, d) in trace.decisions.iter().enumerate() {
            rec.set_time_sequence("step", step as i64);
            let at = [d.robot_in_world[0], d.robot_in_world[1], 0.05];
            been.push(at);
            rec.log(
                "world/robot",
                &rerun::Points3D::new([at])
                    .with_radii([0.15])
                    .with_colors([colour([0, 110, 200])])
                    .with_labels([format!("goal {} step {}", d.goal + 1, d.step)]),
            )?;
            rec.log(
                "world/robot/trajectory",
                &rerun::LineStrips3D::new([been.clone()]).with_colors([colour([0, 110, 200])]),
            )?;
            let aim = d.action_id.and_then(|id| graph.object(id));
            match aim {
                Some(o) => rec.log(
                    "world/robot/action",
                    &rerun::LineStrips3D::new([[at, xyz(o.bbox.center)]])
                        .with_colors([colour([245, 130, 48])])
                        .with_labels([d.action.clone()]),
                )?,
                None => rec.log("world/robot/action", &rerun::Clear::flat())?,
            }
            let goal = trace.goals.get(d.goal).map_or("", String::as_str);
            let what = match (&d.action_caption, d.action_id) {
                (Some(c), Some(id)) => format!("{} {c} #{id}", d.action),
                _ => d.action.clone(),
            };
            rec.log(
                "log",
                &rerun::TextLog::new(format!(
                    "goal {} ({goal}), step {}: {what} ({})",
                    d.goal + 1,
                    d.step,
                    d.reason
                )),
            )?;
            stats.decisions += 1;
        }
    }
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_is_written_whole_and_holds_what_was_logged() {
        let dir = tempfile::tempdir().expect("tempdir");
        let out = dir.path().join("g.rrd");
        let trace =
            crate::trace::parse_trace(&crate::trace::tests::written_trace()).expect("trace");
        let stats = save(&crate::test_graph(), None, Some(&trace), &out).expect("saved");
        assert_eq!(
            stats,
            RerunStats {
                rooms: 1,
                objects: 3,
                points: 6,
                decisions: 1
            }
        );
        let bytes = std::fs::read(&out).expect("written");
        // An RRD stream starts with Rerun's magic.
        assert_eq!(&bytes[..4], b"RRF2", "{:?}", &bytes[..8.min(bytes.len())]);
        assert!(!out.with_extension("rrd.part").exists());
        // The labels are in the file.
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("kitchen counter #2"));
    }
}
