//! The scene model and its JSON format.

use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use glam::Vec2;
use oon_geom::{Obb, polygon};
use serde::{Deserialize, Serialize};

use crate::SceneError;

/// The `format` tag every scene file carries.
pub const SCENE_FORMAT: &str = "openobject-nav-scene";
/// The version of the scene format this build reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// A household scene: the ground truth the simulator renders and the benchmark scores
/// against. Geometry is in the world frame (metres, z up, floor at z = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Always [`SCENE_FORMAT`].
    pub format: String,
    /// Format version, [`SCENE_VERSION`].
    pub version: u32,
    /// A short name, e.g. the house file's stem.
    pub name: String,
    /// Where the scene came from (e.g. `procthor:procthor_train_1.json`), if imported.
    #[serde(default)]
    pub source: Option<String>,
    /// Rooms with their floor polygons.
    pub rooms: Vec<Room>,
    /// Wall segments (each side of a shared wall may appear once per room).
    pub walls: Vec<Wall>,
    /// Doors and open doorways between rooms.
    pub doors: Vec<Opening>,
    /// Windows.
    pub windows: Vec<Opening>,
    /// Every object: furniture and the small objects they carry.
    pub objects: Vec<SceneObject>,
}

/// A room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Unique id.
    pub id: String,
    /// Room type, e.g. `Kitchen`, `LivingRoom`, `Bedroom`, `Bathroom`.
    #[serde(rename = "type")]
    pub room_type: String,
    /// Floor outline in world x–y, counter-clockwise or clockwise, not closed (the last
    /// vertex connects back to the first).
    pub floor_polygon: Vec<Vec2>,
}

impl Room {
    /// Floor area, m².
    pub fn area_m2(&self) -> f32 {
        polygon::area(&self.floor_polygon)
    }
}

/// A straight wall from `start` to `end`, standing on the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// Unique id.
    pub id: String,
    /// The room this side of the wall faces; `None` for the exterior side.
    pub room: Option<String>,
    /// One end in world x–y.
    pub start: Vec2,
    /// The other end in world x–y.
    pub end: Vec2,
    /// Height, metres.
    pub height_m: f32,
}

/// A door or window: a hole in a wall between `start` and `end` (world x–y, on the wall's
/// line) from `bottom_m` to `top_m` above the floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opening {
    /// Unique id.
    pub id: String,
    /// The asset that fills the hole, if any (ProcTHOR's `assetId`).
    pub asset_id: Option<String>,
    /// The two rooms it connects (the same room twice for an exterior window).
    pub rooms: [String; 2],
    /// The wall it is cut into.
    pub wall: String,
    /// One side of the hole in world x–y.
    pub start: Vec2,
    /// The other side of the hole in world x–y.
    pub end: Vec2,
    /// Bottom of the hole above the floor, metres.
    pub bottom_m: f32,
    /// Top of the hole above the floor, metres.
    pub top_m: f32,
}

impl Opening {
    /// Width of the hole along the wall, metres.
    pub fn width_m(&self) -> f32 {
        self.start.distance(self.end)
    }
}

/// An object: furniture or a small item.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    /// Unique id.
    pub id: String,
    /// Object category, e.g. `CounterTop`, `Mug` (ProcTHOR's `objectType`).
    #[serde(rename = "type")]
    pub object_type: String,
    /// The asset it was made from, if any.
    pub asset_id: Option<String>,
    /// Its box in the world frame.
    #[serde(rename = "box")]
    pub bbox: Obb,
    /// The object that carries it (ground truth), if any.
    pub parent: Option<String>,
    /// The room whose floor holds its centre (ground truth), if any.
    pub room: Option<String>,
    /// Whether a person would pick it up and move it (a cup, a book), as opposed to furniture.
    pub pickupable: bool,
    /// Linear RGB colour in [0, 1], where the source gives one.
    #[serde(default)]
    pub color_rgb: Option<[f32; 3]>,
    /// Material categories, e.g. `Wood`, `Metal`, `Fabric`, most prominent first.
    #[serde(default)]
    pub materials: Vec<String>,
    /// How far it is open (0 closed … 1 open) for objects that open, e.g. a fridge.
    #[serde(default)]
    pub openness: Option<f32>,
}

/// A summary of a scene for people and scripts (`scene show`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneSummary {
    /// The scene's name.
    pub name: String,
    /// Each room: id, type and floor area.
    pub rooms: Vec<RoomSummary>,
    /// Number of wall segments.
    pub walls: usize,
    /// Number of doors and doorways.
    pub doors: usize,
    /// Number of windows.
    pub windows: usize,
    /// Every object: id, type and parent.
    pub objects: Vec<ObjectSummary>,
    /// Objects that carry others, with their children, in file order.
    pub carriers: Vec<CarrierSummary>,
}

/// One room in a [`SceneSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoomSummary {
    /// Room id.
    pub id: String,
    /// Room type.
    #[serde(rename = "type")]
    pub room_type: String,
    /// Floor area, m².
    pub area_m2: f32,
}

/// One object in a [`SceneSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectSummary {
    /// Object id.
    pub id: String,
    /// Object type.
    #[serde(rename = "type")]
    pub object_type: String,
    /// Parent id, if carried.
    pub parent: Option<String>,
    /// Room id, if inside one.
    pub room: Option<String>,
}

/// One carrier in a [`SceneSummary`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierSummary {
    /// Carrier id.
    pub id: String,
    /// Carrier type.
    #[serde(rename = "type")]
    pub object_type: String,
    /// Ids of the objects it carries.
    pub children: Vec<String>,
}

impl Scene {
    /// An empty scene of the current format version.
    pub fn empty(name: impl Into<String>) -> Self {
        Self {
            format: SCENE_FORMAT.to_owned(),
            version: SCENE_VERSION,
            name: name.into(),
            source: None,
            rooms: Vec::new(),
            walls: Vec::new(),
            doors: Vec::new(),
            windows: Vec::new(),
            objects: Vec::new(),
        }
    }

    /// Reads and validates a scene file.
    pub fn load(file: &Path) -> Result<Self, SceneError> {
        let scene: Scene =
            oon_config::files::read_json_versioned(file, (SCENE_FORMAT, SCENE_VERSION))?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// Validates, then writes the scene as pretty JSON, atomically (temp file + rename).
    pub fn save(&self, file: &Path) -> Result<(), SceneError> {
        self.validate(file)?;
        oon_config::files::write_json(file, self, true)
    }

    /// Checks the invariants the type cannot express: format and version, unique ids,
    /// references that resolve, closed simple floor polygons, finite positive geometry.
    /// `file` is only used to name the source in errors.
    pub fn validate(&self, file: &Path) -> Result<(), SceneError> {
        let bad = |path: String, reason: String| SceneError::invalid(file, path, reason);
        oon_config::files::check_header(
            file,
            (&self.format, self.version),
            (SCENE_FORMAT, SCENE_VERSION),
        )?;
        let mut room_ids = HashSet::new();
        for (i, r) in self.rooms.iter().enumerate() {
            if !room_ids.insert(r.id.as_str()) {
                return Err(bad(
                    format!("rooms[{i}].id"),
                    format!("duplicate room id {:?}", r.id),
                ));
            }
            polygon::validate_ring(&r.floor_polygon)
                .map_err(|e| bad(format!("rooms[{i}].floor_polygon"), e.to_string()))?;
        }
        let mut wall_ids = HashSet::new();
        for (i, w) in self.walls.iter().enumerate() {
            if !wall_ids.insert(w.id.as_str()) {
                return Err(bad(
                    format!("walls[{i}].id"),
                    format!("duplicate wall id {:?}", w.id),
                ));
            }
            if let Some(room) = &w.room
                && !room_ids.contains(room.as_str())
            {
                return Err(bad(format!("walls[{i}].room"), format!("no room {room:?}")));
            }
            if !(w.start.is_finite()
                && w.end.is_finite()
                && w.height_m.is_finite()
                && w.height_m > 0.0)
            {
                return Err(bad(
                    format!("walls[{i}]"),
                    "wall geometry must be finite with positive height".into(),
                ));
            }
        }
        for (kind, list) in [("doors", &self.doors), ("windows", &self.windows)] {
            let mut ids = HashSet::new();
            for (i, o) in list.iter().enumerate() {
                if !ids.insert(o.id.as_str()) {
                    return Err(bad(
                        format!("{kind}[{i}].id"),
                        format!("duplicate id {:?}", o.id),
                    ));
                }
                if !wall_ids.contains(o.wall.as_str()) {
                    return Err(bad(
                        format!("{kind}[{i}].wall"),
                        format!("no wall {:?}", o.wall),
                    ));
                }
                for (k, room) in o.rooms.iter().enumerate() {
                    if !room_ids.contains(room.as_str()) {
                        return Err(bad(
                            format!("{kind}[{i}].rooms[{k}]"),
                            format!("no room {room:?}"),
                        ));
                    }
                }
                if !(o.start.is_finite() && o.end.is_finite() && o.bottom_m < o.top_m) {
                    return Err(bad(
                        format!("{kind}[{i}]"),
                        "opening needs finite ends and bottom_m < top_m".into(),
                    ));
                }
            }
        }
        let mut object_ids = HashSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            if !object_ids.insert(o.id.as_str()) {
                return Err(bad(
                    format!("objects[{i}].id"),
                    format!("duplicate object id {:?}", o.id),
                ));
            }
            let b = &o.bbox;
            if !(b.center.is_finite() && b.half_extents.is_finite() && b.rotation.is_finite())
                || b.half_extents.min_element() < 0.0
            {
                return Err(bad(
                    format!("objects[{i}].box"),
                    "box must be finite with non-negative extents".into(),
                ));
            }
            if let Some(room) = &o.room
                && !room_ids.contains(room.as_str())
            {
                return Err(bad(
                    format!("objects[{i}].room"),
                    format!("no room {room:?}"),
                ));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            if let Some(p) = &o.parent {
                if !object_ids.contains(p.as_str()) {
                    return Err(bad(
                        format!("objects[{i}].parent"),
                        format!("no object {p:?}"),
                    ));
                }
                if p == &o.id {
                    return Err(bad(
                        format!("objects[{i}].parent"),
                        "an object cannot carry itself".into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The x–y bounds `(min, max)` of all rooms' floors, or `None` without rooms.
    pub fn floor_bounds(&self) -> Option<(Vec2, Vec2)> {
        oon_geom::polygon::bounds(
            self.rooms
                .iter()
                .flat_map(|r| r.floor_polygon.iter().copied()),
        )
    }

    /// The object with this id.
    pub fn object(&self, id: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// The room object `o` is in: its own `room` field, else the room under its centre.
    pub fn room_of(&self, o: &SceneObject) -> Option<&Room> {
        o.room
            .as_deref()
            .and_then(|id| self.rooms.iter().find(|r| r.id == id))
            .or_else(|| self.room_at(o.bbox.center.truncate()))
    }

    /// The id of the room whose floor polygon holds the world x–y point, if any.
    pub fn room_at(&self, point_in_world: Vec2) -> Option<&Room> {
        self.rooms
            .iter()
            .find(|r| polygon::contains(&r.floor_polygon, point_in_world))
    }

    /// The ground-truth children of every carrier, carriers in file order.
    pub fn children_by_parent(&self) -> Vec<(&SceneObject, Vec<&SceneObject>)> {
        let mut children: BTreeMap<&str, Vec<&SceneObject>> = BTreeMap::new();
        for o in &self.objects {
            if let Some(p) = &o.parent {
                children.entry(p.as_str()).or_default().push(o);
            }
        }
        self.objects
            .iter()
            .filter_map(|o| children.remove(o.id.as_str()).map(|c| (o, c)))
            .collect()
    }

    /// The summary `scene show` prints.
    pub fn summary(&self) -> SceneSummary {
        SceneSummary {
            name: self.name.clone(),
            rooms: self
                .rooms
                .iter()
                .map(|r| RoomSummary {
                    id: r.id.clone(),
                    room_type: r.room_type.clone(),
                    area_m2: (r.area_m2() * 100.0).round() / 100.0,
                })
                .collect(),
            walls: self.walls.len(),
            doors: self.doors.len(),
            windows: self.windows.len(),
            objects: self
                .objects
                .iter()
                .map(|o| ObjectSummary {
                    id: o.id.clone(),
                    object_type: o.object_type.clone(),
                    parent: o.parent.clone(),
                    room: o.room.clone(),
                })
                .collect(),
            carriers: self
                .children_by_parent()
                .into_iter()
                .map(|(c, kids)| CarrierSummary {
                    id: c.id.clone(),
                    object_type: c.object_type.clone(),
                    children: kids.iter().map(|k| k.id.clone()).collect(),
                })
                .collect(),
        }
    }
}

/// A piece of furniture standing on the floor for unit tests: `object_type` (its id too),
/// centred at `x`–`y` with its bottom at z = 0, `size` metres, turned by `yaw`.
#[cfg(test)]
pub(crate) fn test_piece(
    object_type: &str,
    x: f32,
    y: f32,
    size: glam::Vec3,
    yaw: f32,
) -> SceneObject {
    SceneObject {
        id: object_type.to_owned(),
        object_type: object_type.to_owned(),
        asset_id: None,
        bbox: Obb::upright(glam::Vec3::new(x, y, size.z / 2.0), size, yaw),
        parent: None,
        room: None,
        pickupable: false,
        color_rgb: None,
        materials: Vec::new(),
        openness: None,
    }
}
