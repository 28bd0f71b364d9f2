//! The graph's types, its JSON format, and its tree view.

use std::collections::BTreeMap;
use std::path::Path;

use oon_config::files::{FileError, check_header};

use glam::{Vec2, Vec3};
use oon_geom::Obb;
use oon_mapping::CaptionCount;
use serde::{Deserialize, Serialize};

/// The `format` tag of graph files.
pub const CRSG_FORMAT: &str = "openobject-nav-crsg";
/// The graph format version this build reads and writes.
pub const CRSG_VERSION: u32 = 1;

/// Errors of building, saving and loading a graph.
#[derive(Debug, thiserror::Error)]
pub enum CrsgError {
    /// The graph or map file: unreadable, malformed, invalid, or not writable.
    #[error(transparent)]
    File(#[from] oon_config::files::FileError),
    /// The text encoder failed.
    #[error("text encoder: {0}")]
    Encoder(#[from] oon_core::EmbedError),
    /// The commonsense backend failed.
    #[error("commonsense: {0}")]
    Commonsense(#[from] oon_core::CommonsenseError),
}

/// Which layer an object node is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// Furniture that holds things (Eq. 4's set Ō).
    Carrier,
    /// Any other object; carried ones have a `carrier`.
    Object,
    /// A door or doorway: part of the building layer.
    Door,
}

/// How a carried object rests on its carrier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportKind {
    /// On the carrier's top surface.
    OnTop,
    /// Inside the carrier's box: on a shelf, a mattress, in a drawer or a fridge.
    Inside,
}

/// A room of the building layer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoomNode {
    /// Unique id.
    pub id: u32,
    /// Room type, e.g. `Kitchen` (from its objects, by commonsense).
    #[serde(rename = "type")]
    pub room_type: String,
    /// Outline in world x–y, counter-clockwise.
    pub polygon_in_world: Vec<Vec2>,
    /// Floor area, m².
    pub area_m2: f32,
}

/// An object of the carrier or object layer (or a door).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectNode {
    /// Unique id (the instance map's id).
    pub id: u32,
    /// Its layer.
    pub layer: Layer,
    /// Captions with counts, most frequent first.
    pub captions: Vec<CaptionCount>,
    /// SBERT feature of the captions: T_F.
    pub text_feature: Vec<f32>,
    /// CLIP feature, when an image encoder ran: V_F.
    #[serde(default)]
    pub clip_feature: Option<Vec<f32>>,
    /// Box, world frame.
    #[serde(rename = "box")]
    pub bbox: Obb,
    /// Points, world frame, downsampled.
    pub points_in_world: Vec<Vec3>,
    /// The room that holds its centre.
    pub room: Option<u32>,
    /// For a carried object: the carrier Oj with Oi ∈ C(Oj).
    pub carrier: Option<u32>,
    /// For a carried object: how it rests on its carrier.
    pub support: Option<SupportKind>,
    /// Number of detections merged into it.
    pub detections: u32,
    /// Mean camera depth when seen, metres (d̃).
    pub mean_depth_m: f32,
    /// When it was last seen, seconds.
    pub last_seen_s: f64,
    /// Ground-truth id, in simulated maps only (evaluation; never read by the method).
    #[serde(default)]
    pub source_id: Option<String>,
    /// The white-balanced colour of its closest view, when known (the instance map's
    /// `colour_rgb`; a white surface is about 1 in each channel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour_rgb: Option<[f32; 3]>,
}

impl ObjectNode {
    /// A node of the object layer (no carrier, no room yet) for an instance-map object, its
    /// points re-downsampled at `voxel_m`.
    pub fn from_map_object(o: &oon_mapping::MapObject, voxel_m: f32) -> Self {
        Self {
            id: o.id,
            layer: Layer::Object,
            captions: o.captions.clone(),
            text_feature: o.text_feature.clone(),
            clip_feature: o.clip_feature.clone(),
            bbox: o.bbox,
            points_in_world: oon_geom::voxel::voxel_downsample(&o.points_in_world, voxel_m),
            room: None,
            carrier: None,
            support: None,
            detections: o.detections,
            mean_depth_m: o.mean_depth_m,
            last_seen_s: o.last_seen_s,
            source_id: o.source_id.clone(),
            colour_rgb: o.colour_rgb,
        }
    }

    /// The most frequent caption.
    pub fn caption(&self) -> &str {
        self.top_captions(1).first().copied().unwrap_or("")
    }

    /// The `n` most frequent captions.
    pub fn top_captions(&self, n: usize) -> Vec<&str> {
        let mut c: Vec<&CaptionCount> = self.captions.iter().collect();
        c.sort_by_key(|c| std::cmp::Reverse(c.count));
        c.into_iter().take(n).map(|c| c.text.as_str()).collect()
    }
}

/// A bare object node around a box, for unit tests of the layers.
#[cfg(test)]
pub(crate) fn test_node(id: u32, center: Vec3, size: Vec3) -> ObjectNode {
    let bbox = Obb::upright(center, size, 0.0);
    ObjectNode {
        id,
        layer: Layer::Object,
        captions: Vec::new(),
        text_feature: Vec::new(),
        clip_feature: None,
        bbox,
        points_in_world: bbox.surface_points(0.05, 500),
        room: None,
        carrier: None,
        support: None,
        detections: 1,
        mean_depth_m: 1.0,
        last_seen_s: 0.0,
        source_id: None,
        colour_rgb: None,
    }
}

/// The Carrier-Relationship Scene Graph: building → rooms → carriers → carried objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crsg {
    /// Always [`CRSG_FORMAT`].
    pub format: String,
    /// [`CRSG_VERSION`].
    pub version: u32,
    /// What it was built from.
    pub source: String,
    /// The rooms (building layer), by id.
    pub rooms: Vec<RoomNode>,
    /// Every object node, by id.
    pub objects: Vec<ObjectNode>,
    /// Ids below this were given out once (adaptation never reuses the id of a removed
    /// object); 0 in graphs that never lost one.
    #[serde(default)]
    pub next_object_id: u32,
}

impl Crsg {
    /// An empty graph.
    pub fn new(source: impl Into<String>) -> Self {
        Self {
            format: CRSG_FORMAT.to_owned(),
            version: CRSG_VERSION,
            source: source.into(),
            rooms: Vec::new(),
            objects: Vec::new(),
            next_object_id: 0,
        }
    }

    /// The object with this id.
    pub fn object(&self, id: u32) -> Option<&ObjectNode> {
        self.objects
            .binary_search_by_key(&id, |o| o.id)
            .ok()
            .map(|i| &self.objects[i])
    }

    /// The room with this id.
    pub fn room(&self, id: u32) -> Option<&RoomNode> {
        self.rooms.iter().find(|r| r.id == id)
    }

    /// The carriers (Ō).
    pub fn carriers(&self) -> impl Iterator<Item = &ObjectNode> {
        self.objects.iter().filter(|o| o.layer == Layer::Carrier)
    }

    /// C(Oj): the objects carried by `carrier_id`, by id.
    pub fn carried_by(&self, carrier_id: u32) -> impl Iterator<Item = &ObjectNode> {
        self.objects
            .iter()
            .filter(move |o| o.carrier == Some(carrier_id))
    }

    /// Number of carrier → carried edges.
    pub fn edge_count(&self) -> usize {
        self.objects.iter().filter(|o| o.carrier.is_some()).count()
    }

    /// Reads and validates a graph file.
    pub fn load(file: &Path) -> Result<Self, CrsgError> {
        let g: Crsg = oon_config::files::read_json_versioned(file, (CRSG_FORMAT, CRSG_VERSION))?;
        g.validate(file)?;
        Ok(g)
    }

    /// Validates, then writes the graph atomically.
    pub fn save(&self, file: &Path) -> Result<(), CrsgError> {
        self.validate(file)?;
        Ok(oon_config::files::write_json(file, self, false)?)
    }

    /// Checks format, version, sorted unique ids and that every reference resolves.
    pub fn validate(&self, file: &Path) -> Result<(), CrsgError> {
        let bad = |json_path: String, reason: String| {
            CrsgError::File(FileError::invalid(file, json_path, reason))
        };
        check_header(
            file,
            (&self.format, self.version),
            (CRSG_FORMAT, CRSG_VERSION),
        )?;
        for (i, w) in self.objects.windows(2).enumerate() {
            if w[0].id >= w[1].id {
                return Err(bad(
                    format!("objects[{}].id", i + 1),
                    "object ids must be unique and ascending".into(),
                ));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(r) = o.room
                && self.room(r).is_none()
            {
                return Err(bad(format!("objects[{i}].room"), format!("no room {r}")));
            }
            if o.colour_rgb
                .is_some_and(|c| c.iter().any(|x| !(x.is_finite() && *x >= 0.0)))
            {
                return Err(bad(
                    format!("objects[{i}].colour_rgb"),
                    "each channel must be finite and non-negative".into(),
                ));
            }
            if let Some(c) = o.carrier {
                match self.object(c) {
                    Some(n) if n.layer == Layer::Carrier => {}
                    _ => {
                        return Err(bad(
                            format!("objects[{i}].carrier"),
                            format!("{c} is not a carrier"),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The tree building → rooms → carriers → carried objects as JSON: `{"source", "rooms":
    /// [{"id", "type", "area_m2", "carriers": [{"id", "caption", "carried": [{"id",
    /// "caption"}]}]}]}`, carriers in no room under a last room whose fields are null.
    pub fn tree_json(&self) -> serde_json::Value {
        let carrier = |c: &ObjectNode| -> serde_json::Value {
            let carried: Vec<serde_json::Value> = self
                .carried_by(c.id)
                .map(|k| serde_json::json!({"id": k.id, "caption": k.caption()}))
                .collect();
            serde_json::json!({"id": c.id, "caption": c.caption(), "carried": carried})
        };
        let mut rooms: Vec<serde_json::Value> = self
            .rooms
            .iter()
            .map(|r| {
                let carriers: Vec<serde_json::Value> = self
                    .carriers()
                    .filter(|c| c.room == Some(r.id))
                    .map(carrier)
                    .collect();
                serde_json::json!({
                    "id": r.id, "type": r.room_type, "area_m2": r.area_m2, "carriers": carriers,
                })
            })
            .collect();
        let outside: Vec<serde_json::Value> = self
            .carriers()
            .filter(|c| c.room.is_none())
            .map(carrier)
            .collect();
        if !outside.is_empty() {
            rooms.push(
                serde_json::json!({ "id": null, "type": null, "area_m2": null, "carriers": outside }),
            );
        }
        serde_json::json!({ "source": self.source, "rooms": rooms })
    }

    /// The tree building → rooms → carriers → carried objects, as indented text.
    pub fn render_tree(&self) -> String {
        let mut out = format!(
            "building ({} rooms, {} carriers, {} carried objects)\n",
            self.rooms.len(),
            self.carriers().count(),
            self.edge_count()
        );
        let mut by_room: BTreeMap<Option<u32>, Vec<&ObjectNode>> = BTreeMap::new();
        for c in self.carriers() {
            by_room.entry(c.room).or_default().push(c);
        }
        let mut rooms: Vec<Option<u32>> = self.rooms.iter().map(|r| Some(r.id)).collect();
        rooms.push(None);
        for (ri, room) in rooms.iter().enumerate() {
            let carriers = by_room.remove(room).unwrap_or_default();
            let last_room = ri + 1 == rooms.len();
            let (label, branch, pad) = match room.and_then(|r| self.room(r)) {
                Some(r) => (
                    format!("room {} {} ({:.1} m²)", r.id, r.room_type, r.area_m2),
                    if last_room { "└─ " } else { "├─ " },
                    if last_room { "   " } else { "│  " },
                ),
                None if carriers.is_empty() => continue,
                None => ("outside any room".to_owned(), "└─ ", "   "),
            };
            out.push_str(&format!("{branch}{label}\n"));
            for (ci, c) in carriers.iter().enumerate() {
                let last_c = ci + 1 == carriers.len();
                let kids: Vec<&ObjectNode> = self.carried_by(c.id).collect();
                out.push_str(&format!(
                    "{pad}{}{} #{} ({} carried)\n",
                    if last_c { "└─ " } else { "├─ " },
                    c.caption(),
                    c.id,
                    kids.len()
                ));
                let pad2 = format!("{pad}{}", if last_c { "   " } else { "│  " });
                for (ki, k) in kids.iter().enumerate() {
                    out.push_str(&format!(
                        "{pad2}{}{} #{}\n",
                        if ki + 1 == kids.len() {
                            "└─ "
                        } else {
                            "├─ "
                        },
                        k.caption(),
                        k.id
                    ));
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod colour_tests {
    use super::*;

    #[test]
    fn a_node_keeps_its_colour_and_a_colour_that_is_no_number_is_refused() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("crsg.json");
        let mut g = Crsg::new("test");
        let mut n = test_node(0, Vec3::ZERO, Vec3::ONE);
        n.colour_rgb = Some([0.6, 0.72, 1.05]);
        g.objects.push(n);
        g.next_object_id = 1;
        g.save(&file).expect("saves");
        assert_eq!(Crsg::load(&file).expect("loads"), g);
        g.objects[0].colour_rgb = Some([0.6, -0.1, 1.0]);
        let bad = dir.path().join("bad.json");
        let err = g.save(&bad).expect_err("a negative channel");
        assert!(err.to_string().contains("objects[0].colour_rgb"), "{err}");
        assert!(!bad.exists(), "nothing half-written");
    }
}
