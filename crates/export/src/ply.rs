//! Point clouds as binary little-endian PLY: `x y z` (float, metres, world frame), `red
//! green blue` (uchar) and `instance` (int: the map object's id, 0 for walls and floor).

use std::io::Write;

use glam::Vec3;
use oon_crsg::{Crsg, Layer};
use oon_mapping::InstanceMap;

use crate::ExportError;
use crate::palette;

/// One coloured point of a cloud.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudPoint {
    /// Where it is, world frame.
    pub point_in_world: Vec3,
    /// Its colour.
    pub rgb: [u8; 3],
    /// The instance it belongs to (0: structure).
    pub instance: u32,
}

/// The fused cloud of an instance map: every object's points in its instance colour, then
/// the wall and floor points in grey (when `structure`).
pub fn map_cloud(map: &InstanceMap, structure: bool) -> Vec<CloudPoint> {
    let mut out = object_cloud(map);
    if structure {
        out.extend(structure_cloud(map));
    }
    out
}

/// The map's object points, each in its instance colour.
pub fn object_cloud(map: &InstanceMap) -> Vec<CloudPoint> {
    map.objects
        .iter()
        .flat_map(|o| {
            let rgb = palette::instance_colour(o.id);
            o.points_in_world.iter().map(move |&p| CloudPoint {
                point_in_world: p,
                rgb,
                instance: o.id,
            })
        })
        .collect()
}

/// The map's wall points, then its floor points, in their greys (instance 0).
pub fn structure_cloud(map: &InstanceMap) -> Vec<CloudPoint> {
    [
        (&map.structure.wall_points_in_world, palette::WALL),
        (&map.structure.floor_points_in_world, palette::FLOOR),
    ]
    .into_iter()
    .flat_map(|(points, rgb)| {
        points.iter().map(move |&p| CloudPoint {
            point_in_world: p,
            rgb,
            instance: 0,
        })
    })
    .collect()
}

/// A graph's points: carriers brown, carried objects red, the rest grey (the graph keeps
/// each object's points, not the walls).
pub fn graph_cloud(graph: &Crsg) -> Vec<CloudPoint> {
    graph
        .objects
        .iter()
        .flat_map(|o| {
            let rgb = match (o.layer, o.carrier) {
                (Layer::Carrier, _) => palette::CARRIER,
                (Layer::Object, Some(_)) => palette::CARRIED,
                _ => palette::OTHER,
            };
            o.points_in_world.iter().map(move |&p| CloudPoint {
                point_in_world: p,
                rgb,
                instance: o.id,
            })
        })
        .collect()
}

/// Writes `points` as binary PLY, with `comment` (one line) in the header.
pub fn write_ply(
    points: &[CloudPoint],
    comment: &str,
    mut out: impl Write,
) -> Result<(), ExportError> {
    let fail = |source| ExportError::Write {
        what: "the PLY cloud",
        source,
    };
    let comment: String = comment
        .chars()
        .filter(|c| *c != '\n' && *c != '\r')
        .collect();
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment {comment}\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\n\
         property int instance\nend_header\n",
        points.len()
    );
    let mut bytes = Vec::with_capacity(header.len() + points.len() * 19);
    bytes.extend_from_slice(header.as_bytes());
    for p in points {
        for c in p.point_in_world.to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&p.rgb);
        bytes.extend_from_slice(&(p.instance as i32).to_le_bytes());
    }
    out.write_all(&bytes).map_err(fail)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads back what [`write_ply`] wrote: header lines and the vertices.
    fn read_back(bytes: &[u8]) -> (Vec<String>, Vec<CloudPoint>) {
        let end = b"end_header\n";
        let at = bytes
            .windows(end.len())
            .position(|w| w == end)
            .expect("a header")
            + end.len();
        let header: Vec<String> = String::from_utf8(bytes[..at].to_vec())
            .expect("ASCII header")
            .lines()
            .map(str::to_owned)
            .collect();
        let body = &bytes[at..];
        assert_eq!(body.len() % 19, 0, "19 bytes per vertex");
        let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let points = body
            .chunks(19)
            .map(|v| CloudPoint {
                point_in_world: Vec3::new(f(&v[0..4]), f(&v[4..8]), f(&v[8..12])),
                rgb: [v[12], v[13], v[14]],
                instance: i32::from_le_bytes([v[15], v[16], v[17], v[18]]) as u32,
            })
            .collect();
        (header, points)
    }

    #[test]
    fn ply_round_trips_points_colours_and_instances() {
        let points = vec![
            CloudPoint {
                point_in_world: Vec3::new(1.5, -2.25, 0.75),
                rgb: [1, 2, 3],
                instance: 7,
            },
            CloudPoint {
                point_in_world: Vec3::new(0.0, 10.0, 2.5),
                rgb: [250, 128, 0],
                instance: 0,
            },
        ];
        let mut bytes = Vec::new();
        write_ply(&points, "scan of house\nwith a newline", &mut bytes).expect("written");
        let (header, back) = read_back(&bytes);
        assert_eq!(header[0], "ply");
        assert!(header.contains(&"element vertex 2".to_owned()));
        assert!(header.contains(&"comment scan of housewith a newline".to_owned()));
        assert_eq!(back, points);
    }

    #[test]
    fn map_cloud_colours_by_instance_and_keeps_structure_on_request() {
        let mut map = InstanceMap::new("test");
        map.objects.push(oon_mapping::MapObject {
            id: 4,
            points_in_world: vec![Vec3::ZERO, Vec3::X],
            bbox: oon_geom::Obb::upright(Vec3::ZERO, Vec3::ONE, 0.0),
            captions: Vec::new(),
            text_feature: Vec::new(),
            clip_feature: None,
            detections: 1,
            mean_depth_m: 1.0,
            last_seen_s: 0.0,
            source_id: None,
            colour_rgb: None,
        });
        map.structure.wall_points_in_world = vec![Vec3::Z];
        let with = map_cloud(&map, true);
        assert_eq!(with.len(), 3);
        assert_eq!(with[0].rgb, palette::instance_colour(4));
        assert_eq!(with[0].instance, 4);
        assert_eq!(with[2].rgb, palette::WALL);
        assert_eq!(with[2].instance, 0);
        assert_eq!(map_cloud(&map, false).len(), 2);
    }
}
