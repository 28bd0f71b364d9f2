//! The CRSG as RViz markers ([`GraphMarkers`]): rooms as outlines on the floor with their
//! type, carriers as boxes with their caption, carried objects as balls with theirs, and the
//! graph's edges (object → carrier → room) as lines. The array starts with a `DELETEALL`, so
//! objects the graph no longer holds disappear from RViz. Pure.

use glam::{Vec2, Vec3};
use oon_crsg::{Crsg, Layer, ObjectNode};

use crate::msgs::{ColorRgba, Header, Marker, MarkerArray, Pose, Quaternion, Time, Vector3};

/// Turns a graph into RViz markers.
#[derive(Debug, Clone)]
pub struct GraphMarkers {
    frame_id: String,
}

fn point(p: Vec3) -> Vector3 {
    Vector3 {
        x: f64::from(p.x),
        y: f64::from(p.y),
        z: f64::from(p.z),
    }
}

const ROOM: ColorRgba = ColorRgba {
    r: 0.30,
    g: 0.55,
    b: 0.95,
    a: 1.0,
};
const CARRIER: ColorRgba = ColorRgba {
    r: 0.95,
    g: 0.65,
    b: 0.20,
    a: 0.45,
};
const OBJECT: ColorRgba = ColorRgba {
    r: 0.20,
    g: 0.80,
    b: 0.35,
    a: 0.9,
};
const EDGE: ColorRgba = ColorRgba {
    r: 0.6,
    g: 0.6,
    b: 0.6,
    a: 0.8,
};
const TEXT: ColorRgba = ColorRgba {
    r: 1.0,
    g: 1.0,
    b: 1.0,
    a: 1.0,
};

impl GraphMarkers {
    /// Markers in the frame `frame_id` (the world frame the graph is in).
    pub fn new(frame_id: &str) -> Self {
        Self {
            frame_id: frame_id.to_owned(),
        }
    }

    fn marker(&self, stamp: Time, ns: &str, id: u32, kind: i32) -> Marker {
        Marker {
            header: Header {
                stamp,
                frame_id: self.frame_id.clone(),
            },
            ns: ns.to_owned(),
            id: id as i32,
            kind,
            action: Marker::ADD,
            ..Marker::default()
        }
    }

    fn label(&self, stamp: Time, ns: &str, id: u32, at: Vec3, text: &str, size: f64) -> Marker {
        Marker {
            pose: Pose {
                position: point(at),
                orientation: Quaternion::default(),
            },
            scale: Vector3 {
                x: 0.0,
                y: 0.0,
                z: size,
            },
            color: TEXT,
            text: text.to_owned(),
            ..self.marker(stamp, ns, id, Marker::TEXT_VIEW_FACING)
        }
    }

    /// The markers of `graph`, stamped `stamp`.
    pub fn render(&self, graph: &Crsg, stamp: Time) -> MarkerArray {
        let mut markers = vec![Marker {
            action: Marker::DELETE_ALL,
            ..self.marker(stamp, "", 0, 0)
        }];
        for room in &graph.rooms {
            let ring = &room.polygon_in_world;
            if ring.len() >= 3 {
                markers.push(Marker {
                    scale: Vector3 {
                        x: 0.04,
                        ..Vector3::default()
                    },
                    color: ROOM,
                    points: ring
                        .iter()
                        .chain(ring.first())
                        .map(|p| point(p.extend(0.02)))
                        .collect(),
                    ..self.marker(stamp, "rooms", room.id, Marker::LINE_STRIP)
                });
            }
            let centre = room_centre(ring);
            markers.push(self.label(
                stamp,
                "room_labels",
                room.id,
                centre.extend(0.1),
                &format!("{} {}", room.room_type, room.id),
                0.3,
            ));
        }
        let mut edges = Vec::new();
        for o in &graph.objects {
            let c = o.bbox.center;
            match o.layer {
                Layer::Carrier => {
                    let size = o.bbox.size();
                    markers.push(Marker {
                        pose: Pose {
                            position: point(c),
                            orientation: Quaternion {
                                x: f64::from(o.bbox.rotation.x),
                                y: f64::from(o.bbox.rotation.y),
                                z: f64::from(o.bbox.rotation.z),
                                w: f64::from(o.bbox.rotation.w),
                            },
                        },
                        scale: point(size.max(Vec3::splat(0.01))),
                        color: CARRIER,
                        ..self.marker(stamp, "carriers", o.id, Marker::CUBE)
                    });
                    markers.push(self.label(
                        stamp,
                        "carrier_labels",
                        o.id,
                        top(o) + Vec3::Z * 0.15,
                        o.caption(),
                        0.15,
                    ));
                    if let Some(room) = o.room.and_then(|r| graph.room(r)) {
                        edges.push((top(o), room_centre(&room.polygon_in_world).extend(0.1)));
                    }
                }
                Layer::Object => {
                    let Some(carrier) = o.carrier.and_then(|c| graph.object(c)) else {
                        continue;
                    };
                    let d = f64::from(o.bbox.size().max_element().clamp(0.05, 0.3));
                    markers.push(Marker {
                        pose: Pose {
                            position: point(c),
                            orientation: Quaternion::default(),
                        },
                        scale: Vector3 { x: d, y: d, z: d },
                        color: OBJECT,
                        ..self.marker(stamp, "objects", o.id, Marker::SPHERE)
                    });
                    markers.push(self.label(
                        stamp,
                        "object_labels",
                        o.id,
                        c + Vec3::Z * 0.12,
                        o.caption(),
                        0.08,
                    ));
                    edges.push((c, top(carrier)));
                }
                Layer::Door => {}
            }
        }
        if !edges.is_empty() {
            markers.push(Marker {
                scale: Vector3 {
                    x: 0.015,
                    ..Vector3::default()
                },
                color: EDGE,
                points: edges
                    .iter()
                    .flat_map(|(a, b)| [point(*a), point(*b)])
                    .collect(),
                ..self.marker(stamp, "edges", 0, Marker::LINE_LIST)
            });
        }
        MarkerArray { markers }
    }
}

/// The middle of a carrier's top face.
fn top(o: &ObjectNode) -> Vec3 {
    let c = o.bbox.center;
    Vec3::new(c.x, c.y, o.bbox.aabb().max.z)
}

/// The mean of a room outline's corners (its centre for the label).
fn room_centre(ring: &[Vec2]) -> Vec2 {
    if ring.is_empty() {
        return Vec2::ZERO;
    }
    ring.iter().copied().sum::<Vec2>() / ring.len() as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_crsg::RoomNode;
    use oon_geom::Obb;
    use oon_mapping::CaptionCount;

    fn node(
        id: u32,
        layer: Layer,
        caption: &str,
        center: Vec3,
        carrier: Option<u32>,
    ) -> ObjectNode {
        ObjectNode {
            id,
            layer,
            captions: vec![CaptionCount {
                text: caption.to_owned(),
                count: 1,
            }],
            text_feature: Vec::new(),
            clip_feature: None,
            bbox: Obb::upright(center, Vec3::new(1.0, 0.6, 0.8), 0.3),
            points_in_world: Vec::new(),
            room: Some(1),
            carrier,
            support: None,
            detections: 1,
            mean_depth_m: 1.0,
            last_seen_s: 0.0,
            source_id: None,
            colour_rgb: None,
        }
    }

    #[test]
    fn a_graph_becomes_boxes_balls_labels_and_edges_after_a_delete_all() {
        let mut g = Crsg::new("test");
        g.rooms.push(RoomNode {
            id: 1,
            room_type: "kitchen".to_owned(),
            polygon_in_world: vec![
                Vec2::new(0.0, 0.0),
                Vec2::new(4.0, 0.0),
                Vec2::new(4.0, 3.0),
                Vec2::new(0.0, 3.0),
            ],
            area_m2: 12.0,
        });
        g.objects.push(node(
            10,
            Layer::Carrier,
            "table",
            Vec3::new(2.0, 1.5, 0.4),
            None,
        ));
        g.objects.push(node(
            11,
            Layer::Object,
            "mug",
            Vec3::new(2.0, 1.5, 0.85),
            Some(10),
        ));
        // Not carried: not drawn.
        g.objects.push(node(
            12,
            Layer::Object,
            "lamp",
            Vec3::new(3.0, 1.5, 0.4),
            None,
        ));
        let m = GraphMarkers::new("map").render(&g, Time { sec: 5, nanosec: 7 });
        assert_eq!(m.markers[0].action, Marker::DELETE_ALL);
        let by_ns = |ns: &str| m.markers.iter().filter(|k| k.ns == ns).collect::<Vec<_>>();
        let rooms = by_ns("rooms");
        assert_eq!(rooms.len(), 1);
        assert_eq!(rooms[0].points.len(), 5, "the outline is closed");
        assert_eq!(by_ns("room_labels")[0].text, "kitchen 1");
        let boxes = by_ns("carriers");
        assert_eq!(
            (boxes.len(), boxes[0].id, boxes[0].kind),
            (1, 10, Marker::CUBE)
        );
        assert!((boxes[0].scale.x - 1.0).abs() < 1e-6 && (boxes[0].scale.z - 0.8).abs() < 1e-6);
        let yaw = 2.0
            * boxes[0]
                .pose
                .orientation
                .z
                .atan2(boxes[0].pose.orientation.w);
        assert!((yaw - 0.3).abs() < 1e-5, "the box keeps its yaw: {yaw}");
        assert_eq!(by_ns("carrier_labels")[0].text, "table");
        let balls = by_ns("objects");
        assert_eq!((balls.len(), balls[0].id), (1, 11));
        assert_eq!(by_ns("object_labels")[0].text, "mug");
        // Table top → kitchen centre, mug → table top.
        let edges = by_ns("edges");
        let p = &edges[0].points;
        assert_eq!(p.len(), 4);
        assert!((p[0].z - 0.8).abs() < 1e-5, "from the table's top");
        assert!(
            (p[1].x - 2.0).abs() < 1e-6 && (p[1].y - 1.5).abs() < 1e-6,
            "to the room"
        );
        assert!(
            (p[2].z - 0.85).abs() < 1e-5 && (p[3].z - 0.8).abs() < 1e-5,
            "mug to table"
        );
        assert!(
            m.markers
                .iter()
                .all(|k| k.header.frame_id == "map" && k.header.stamp.sec == 5)
        );
    }
}
