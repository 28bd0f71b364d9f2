//! Exporters: what the method built, in formats other tools open.
//!
//! - [`ply`]: a point cloud (the instance map's fused points, or a graph's) as binary PLY,
//!   coloured by instance, for MeshLab, CloudCompare or Open3D.
//! - [`dot`]: the Carrier-Relationship Scene Graph as Graphviz DOT (building → rooms →
//!   carriers → carried objects).
//! - `rerun` (cargo feature `rerun`): graph, map and decision trace as a Rerun recording
//!   (`.rrd`), with the robot's trajectory on a timeline.
//!
//! Writers produce bytes or write to any `std::io::Write`; the caller decides where they go
//! (the command line writes them atomically).

pub mod dot;
pub mod palette;
pub mod ply;
#[cfg(feature = "rerun")]
pub mod rerun_file;
pub mod trace;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Writing the output failed.
    #[error("writing {what}: {source}")]
    Write {
        /// What was being written.
        what: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A trace line is not a decision-trace record.
    #[error("trace line {line}: {reason}")]
    Trace {
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The Rerun SDK failed.
    #[error("rerun: {0}")]
    Rerun(String),
}

/// A small hand-made graph for the exporters' unit tests: a kitchen with a counter carrying
/// a mug, and a chair in no room.
#[cfg(test)]
pub(crate) fn test_graph() -> oon_crsg::Crsg {
    use glam::{Vec2, Vec3};
    use oon_crsg::{Layer, ObjectNode, RoomNode};
    let node = |id: u32, layer, caption: &str, center: Vec3, size: Vec3| ObjectNode {
        id,
        layer,
        captions: vec![oon_mapping::CaptionCount {
            text: caption.to_owned(),
            count: 1,
        }],
        text_feature: Vec::new(),
        clip_feature: None,
        bbox: oon_geom::Obb::upright(center, size, 0.3),
        points_in_world: vec![center, center + Vec3::splat(0.05)],
        room: None,
        carrier: None,
        support: None,
        detections: 1,
        mean_depth_m: 1.0,
        last_seen_s: 0.0,
        source_id: None,
        colour_rgb: None,
    };
    let mut g = oon_crsg::Crsg::new("test \"house\"");
    g.rooms.push(RoomNode {
        id: 1,
        room_type: "Kitchen".to_owned(),
        polygon_in_world: vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(4.0, 0.0),
            Vec2::new(4.0, 3.0),
            Vec2::new(0.0, 3.0),
        ],
        area_m2: 12.0,
    });
    let mut counter = node(
        2,
        Layer::Carrier,
        "kitchen counter",
        Vec3::new(1.0, 1.0, 0.45),
        Vec3::new(1.2, 0.6, 0.9),
    );
    counter.room = Some(1);
    let mut mug = node(
        3,
        Layer::Object,
        "red mug",
        Vec3::new(1.0, 1.0, 0.95),
        Vec3::splat(0.1),
    );
    mug.room = Some(1);
    mug.carrier = Some(2);
    let chair = node(
        4,
        Layer::Carrier,
        "chair",
        Vec3::new(6.0, 1.0, 0.45),
        Vec3::new(0.5, 0.5, 0.9),
    );
    g.objects = vec![counter, mug, chair];
    g.next_object_id = 5;
    g
}
