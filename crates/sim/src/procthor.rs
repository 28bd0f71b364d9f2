//! Import of ProcTHOR house JSON (the format of ProcTHOR-10k and AI2-THOR's test houses).
//!
//! ProcTHOR is a Unity scene: metres, **y up**, left-handed, floor plan in the x–z plane,
//! Euler rotations in degrees. Our world is right-handed with z up, so a ProcTHOR point
//! `(x, y, z)` becomes `(x, z, y)` and a yaw of θ degrees about Unity's y becomes a yaw of
//! −θ about our z. Object sizes are not in the house file: they come from ProcTHOR's
//! `asset-database.json` ([`AssetDatabase`]), and `position` is the centre of the asset's
//! box. Small (pickupable) objects get a colour and materials in the vocabulary of generated
//! houses: the file's colour, else the one the asset's material names name, else one drawn
//! from the scene's name and the object's id (docs/scene-format.md, "From ProcTHOR").

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat3, Quat, Vec2, Vec3};
use oon_geom::{Obb, polygon};
use serde::Deserialize;

use crate::attributes::{COLOURS, colour_in_material_name, material_adjective, material_in_name};
use crate::{Opening, Room, Scene, SceneError, SceneObject, Wall};

/// Facts about one asset, from ProcTHOR's asset database.
#[derive(Debug, Clone, PartialEq)]
pub struct AssetInfo {
    /// The object category, e.g. `CounterTop`.
    pub object_type: String,
    /// Box size in the world frame (x, y, z; z up), metres.
    pub size: Vec3,
    /// Whether it is something one picks up (`primaryProperty == "CanPickup"`).
    pub pickupable: bool,
    /// Material categories in the order listed, without repeats.
    pub materials: Vec<String>,
    /// The materials' own names ("Porcelain_Off_White_Mat"), in the order listed, without
    /// repeats: where an asset's colour variant shows.
    pub material_names: Vec<String>,
}

/// ProcTHOR's `asset-database.json`: the size, category and materials of 1,653 assets.
#[derive(Debug, Clone, Default)]
pub struct AssetDatabase {
    by_id: HashMap<String, AssetInfo>,
    /// object type → asset ids, sorted.
    by_type: std::collections::BTreeMap<String, Vec<String>>,
}

#[derive(Deserialize)]
struct RawAsset {
    #[serde(rename = "assetId")]
    asset_id: String,
    #[serde(rename = "boundingBox")]
    bounding_box: RawXyz,
    #[serde(rename = "objectType")]
    object_type: String,
    #[serde(rename = "primaryProperty", default)]
    primary_property: Option<String>,
    #[serde(default)]
    materials: Vec<Vec<String>>,
}

#[derive(Deserialize, Clone, Copy)]
struct RawXyz {
    x: f32,
    y: f32,
    z: f32,
}

impl RawXyz {
    /// A Unity (y-up) point as a world (z-up) point.
    fn to_world(self) -> Vec3 {
        Vec3::new(self.x, self.z, self.y)
    }
}

impl AssetDatabase {
    /// Reads `asset-database.json`.
    pub fn load(file: &Path) -> Result<Self, SceneError> {
        let raw: HashMap<String, Vec<RawAsset>> = oon_config::files::read_json(file)?;
        let mut by_id = HashMap::new();
        let mut keys: Vec<&String> = raw.keys().collect();
        keys.sort();
        for key in keys {
            for (i, a) in raw[key].iter().enumerate() {
                let size = a.bounding_box.to_world();
                if !(size.is_finite() && size.min_element() >= 0.0) {
                    return Err(SceneError::invalid(
                        file,
                        format!("{key}[{i}].boundingBox"),
                        "size must be finite and non-negative",
                    ));
                }
                let mut materials: Vec<String> = Vec::new();
                for m in a.materials.iter().filter_map(|m| m.first()) {
                    if !materials.contains(m) {
                        materials.push(m.clone());
                    }
                }
                let mut material_names: Vec<String> = Vec::new();
                for m in a.materials.iter().filter_map(|m| m.get(1)) {
                    if !material_names.contains(m) {
                        material_names.push(m.clone());
                    }
                }
                by_id.insert(
                    a.asset_id.clone(),
                    AssetInfo {
                        object_type: a.object_type.clone(),
                        size,
                        pickupable: a.primary_property.as_deref() == Some("CanPickup"),
                        materials,
                        material_names,
                    },
                );
            }
        }
        let mut db = Self {
            by_id: HashMap::new(),
            by_type: Default::default(),
        };
        let mut ids: Vec<(String, AssetInfo)> = by_id.into_iter().collect();
        ids.sort_by(|a, b| a.0.cmp(&b.0));
        for (id, info) in ids {
            db.insert(id, info);
        }
        Ok(db)
    }

    /// The ids of every asset of an object type, sorted.
    pub fn assets_of_type(&self, object_type: &str) -> &[String] {
        self.by_type.get(object_type).map_or(&[], Vec::as_slice)
    }

    /// The asset with this id.
    pub fn get(&self, asset_id: &str) -> Option<&AssetInfo> {
        self.by_id.get(asset_id)
    }

    /// Number of assets.
    pub fn len(&self) -> usize {
        self.by_id.len()
    }

    /// Whether the database is empty.
    pub fn is_empty(&self) -> bool {
        self.by_id.is_empty()
    }

    /// Adds an asset (for tests and hand-made scenes).
    pub fn insert(&mut self, asset_id: impl Into<String>, info: AssetInfo) {
        let id = asset_id.into();
        let ids = self.by_type.entry(info.object_type.clone()).or_default();
        if let Err(at) = ids.binary_search(&id) {
            ids.insert(at, id.clone());
        }
        self.by_id.insert(id, info);
    }
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawHouse {
    rooms: Vec<RawRoom>,
    walls: Vec<RawWall>,
    #[serde(default)]
    doors: Vec<RawOpening>,
    #[serde(default)]
    windows: Vec<RawOpening>,
    objects: Vec<RawObject>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawRoom {
    id: String,
    room_type: String,
    floor_polygon: Vec<RawXyz>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawWall {
    id: String,
    room_id: String,
    polygon: Vec<RawXyz>,
    /// ProcTHOR's invisible walls between the rooms of an open plan: no wall stands there.
    #[serde(default)]
    empty: bool,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawOpening {
    id: String,
    #[serde(default)]
    asset_id: Option<String>,
    room0: String,
    room1: String,
    wall0: String,
    hole_polygon: Vec<RawXyz>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawObject {
    id: String,
    asset_id: String,
    position: RawXyz,
    rotation: RawXyz,
    #[serde(default)]
    children: Vec<RawObject>,
    #[serde(default)]
    color: Option<RawRgb>,
    #[serde(default)]
    openness: Option<f32>,
}

#[derive(Deserialize, Clone, Copy)]
struct RawRgb {
    r: f32,
    g: f32,
    b: f32,
}

/// Unity's Euler angles (degrees; applied about z, then x, then y) as a rotation in our world
/// frame. Unity's rotation matrix `R_u` acts on (x, y, z) coordinates; ours acts on the same
/// vectors with y and z swapped, so `R_world = P · R_u · P` with `P` the swap (a proper
/// rotation again, as `P` is applied on both sides).
fn world_from_unity_rotation(euler_deg: RawXyz) -> Quat {
    let r_unity = Mat3::from_rotation_y(euler_deg.y.to_radians())
        * Mat3::from_rotation_x(euler_deg.x.to_radians())
        * Mat3::from_rotation_z(euler_deg.z.to_radians());
    let swap = Mat3::from_cols(Vec3::X, Vec3::Z, Vec3::Y);
    Quat::from_mat3(&(swap * r_unity * swap)).normalize()
}

/// Reads a ProcTHOR house file into a [`Scene`], taking sizes from `assets`.
///
/// Errors name the file and the JSON path: a missing field or wrong type, an asset the
/// database does not know, a floor polygon that is not a closed simple ring, a wall or
/// opening that refers to something absent.
pub fn import_house(file: &Path, assets: &AssetDatabase) -> Result<Scene, SceneError> {
    let raw: RawHouse = oon_config::files::read_json(file)?;
    let name = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "house".to_owned());
    let mut scene = Scene::empty(name);
    scene.source = Some(format!(
        "procthor:{}",
        file.file_name()
            .map(|s| s.to_string_lossy())
            .unwrap_or_default()
    ));

    for (i, r) in raw.rooms.iter().enumerate() {
        let floor: Vec<Vec2> = r
            .floor_polygon
            .iter()
            .map(|p| p.to_world().truncate())
            .collect();
        let ring = polygon::validate_ring(&floor).map_err(|e| {
            SceneError::invalid(file, format!("rooms[{i}].floorPolygon"), e.to_string())
        })?;
        scene.rooms.push(Room {
            id: r.id.clone(),
            room_type: r.room_type.clone(),
            floor_polygon: ring,
        });
    }
    let room_exists = |id: &str| raw.rooms.iter().any(|r| r.id == id);

    for (i, w) in raw.walls.iter().enumerate() {
        let path = format!("walls[{i}].polygon");
        if w.polygon.len() < 4 {
            return Err(SceneError::invalid(
                file,
                path,
                format!("a wall needs 4 corners, got {}", w.polygon.len()),
            ));
        }
        // The two corners on the floor, in file order (ProcTHOR lists them first for
        // interior walls and last for exterior ones).
        let floor_y = w.polygon.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        let top_y = w
            .polygon
            .iter()
            .map(|p| p.y)
            .fold(f32::NEG_INFINITY, f32::max);
        let bottom: Vec<Vec3> = w
            .polygon
            .iter()
            .filter(|p| p.y - floor_y < 1e-3)
            .map(|p| p.to_world())
            .collect();
        let (a, b) = match bottom.as_slice() {
            [a, b] => (*a, *b),
            _ => {
                return Err(SceneError::invalid(
                    file,
                    path,
                    format!("a wall needs 2 corners on the floor, got {}", bottom.len()),
                ));
            }
        };
        let height = top_y - floor_y;
        if !(a.is_finite() && b.is_finite() && height.is_finite() && height > 0.0)
            || a.truncate().distance(b.truncate()) < 1e-4
        {
            return Err(SceneError::invalid(
                file,
                path,
                "wall corners must span a finite, non-zero length and height",
            ));
        }
        let room = if w.room_id == "exterior" {
            None
        } else if room_exists(&w.room_id) {
            Some(w.room_id.clone())
        } else {
            return Err(SceneError::invalid(
                file,
                format!("walls[{i}].roomId"),
                format!("no room {:?}", w.room_id),
            ));
        };
        if w.empty {
            continue; // an open-plan boundary: nothing to see or bump into
        }
        scene.walls.push(Wall {
            id: w.id.clone(),
            room,
            start: a.truncate(),
            end: b.truncate(),
            height_m: height,
        });
    }

    for (kind, list) in [("doors", &raw.doors), ("windows", &raw.windows)] {
        for (i, o) in list.iter().enumerate() {
            let opening = import_opening(file, kind, i, o, &scene.walls, &room_exists)?;
            if kind == "doors" {
                scene.doors.push(opening);
            } else {
                scene.windows.push(opening);
            }
        }
    }

    for (i, o) in raw.objects.iter().enumerate() {
        let path = format!("objects[{i}]");
        let parent = import_object(file, &path, o, None, assets, &mut scene)?;
        for (j, c) in o.children.iter().enumerate() {
            import_object(
                file,
                &format!("{path}.children[{j}]"),
                c,
                Some(&parent),
                assets,
                &mut scene,
            )?;
        }
    }
    scene.validate(file)?;
    Ok(scene)
}

fn import_opening(
    file: &Path,
    kind: &str,
    i: usize,
    o: &RawOpening,
    walls: &[Wall],
    room_exists: &dyn Fn(&str) -> bool,
) -> Result<Opening, SceneError> {
    let wall = walls.iter().find(|w| w.id == o.wall0).ok_or_else(|| {
        SceneError::invalid(
            file,
            format!("{kind}[{i}].wall0"),
            format!("no wall {:?}", o.wall0),
        )
    })?;
    for (field, room) in [("room0", &o.room0), ("room1", &o.room1)] {
        if !room_exists(room) {
            return Err(SceneError::invalid(
                file,
                format!("{kind}[{i}].{field}"),
                format!("no room {room:?}"),
            ));
        }
    }
    let path = format!("{kind}[{i}].holePolygon");
    let [lo, hi] = match o.hole_polygon.as_slice() {
        [lo, hi, ..] => [*lo, *hi],
        _ => return Err(SceneError::invalid(file, path, "a hole needs two corners")),
    };
    let length = wall.start.distance(wall.end);
    let (x0, x1) = (lo.x.min(hi.x), lo.x.max(hi.x));
    if !(x0.is_finite() && x1.is_finite() && lo.y.is_finite() && hi.y.is_finite())
        || x0 < -1e-3
        || x1 > length + 1e-3
        || lo.y >= hi.y
    {
        return Err(SceneError::invalid(
            file,
            path,
            format!(
                "hole [{x0}, {x1}] × [{}, {}] does not fit its {length:.2} m wall",
                lo.y, hi.y
            ),
        ));
    }
    let dir = (wall.end - wall.start) / length;
    Ok(Opening {
        id: o.id.clone(),
        asset_id: o.asset_id.clone(),
        rooms: [o.room0.clone(), o.room1.clone()],
        wall: wall.id.clone(),
        start: wall.start + dir * x0,
        end: wall.start + dir * x1,
        bottom_m: lo.y,
        top_m: hi.y,
    })
}

fn import_object(
    file: &Path,
    path: &str,
    o: &RawObject,
    parent: Option<&str>,
    assets: &AssetDatabase,
    scene: &mut Scene,
) -> Result<String, SceneError> {
    let info = assets.get(&o.asset_id).ok_or_else(|| {
        SceneError::invalid(
            file,
            format!("{path}.assetId"),
            format!(
                "unknown asset {:?} (not in ProcTHOR's asset-database.json)",
                o.asset_id
            ),
        )
    })?;
    let center = o.position.to_world();
    let rot = o.rotation;
    if !(center.is_finite() && rot.x.is_finite() && rot.y.is_finite() && rot.z.is_finite()) {
        return Err(SceneError::invalid(
            file,
            format!("{path}.position"),
            "position and rotation must be finite",
        ));
    }
    let room = scene.room_at(center.truncate()).map(|r| r.id.clone());
    let given = o.color.map(|c| [c.r, c.g, c.b]);
    let (color_rgb, materials) = if info.pickupable {
        small_object_looks(&scene.name, &o.id, given, info)
    } else {
        (given, info.materials.clone())
    };
    scene.objects.push(SceneObject {
        id: o.id.clone(),
        object_type: info.object_type.clone(),
        asset_id: Some(o.asset_id.clone()),
        bbox: Obb {
            center,
            half_extents: info.size * 0.5,
            rotation: world_from_unity_rotation(rot),
        },
        parent: parent.map(str::to_owned),
        room,
        pickupable: info.pickupable,
        color_rgb,
        materials,
        openness: o.openness,
    });
    Ok(o.id.clone())
}

/// A small (pickupable) object's colour and materials, in the vocabulary of generated
/// houses: the colour the house gives it, else the one its asset's material names name (the
/// asset's colour variant: `Vase_Tall_2` is "Porcelain_Red_Mat"), else one of [`COLOURS`]
/// drawn from the scene's name and the object's id (FNV-1a: the same file gives the same
/// colours); the asset's material categories, plus the material its material names name
/// when no category is a material (ProcTHOR files many under the object's own name).
fn small_object_looks(
    scene: &str,
    id: &str,
    given: Option<[f32; 3]>,
    info: &AssetInfo,
) -> (Option<[f32; 3]>, Vec<String>) {
    let from_asset = || {
        let name = info
            .material_names
            .iter()
            .find_map(|n| colour_in_material_name(n))?;
        COLOURS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, rgb)| *rgb)
    };
    let seeded = || {
        let mut h = oon_core::hash::Fnv1a::new();
        h.bytes(format!("{scene}\u{1f}{id}").as_bytes());
        let h = h.finish();
        COLOURS[(h % COLOURS.len() as u64) as usize].1
    };
    let colour = given.or_else(from_asset).unwrap_or_else(seeded);
    let mut materials = info.materials.clone();
    if !materials.iter().any(|m| material_adjective(m).is_some())
        && let Some(m) = info.material_names.iter().find_map(|n| material_in_name(n))
    {
        materials.push(m.to_owned());
    }
    (Some(colour), materials)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unity_yaw_maps_to_negative_world_yaw() {
        // In Unity, a yaw of +90° turns an object's forward (+z) to +x. Unity z is our y, so
        // our box must turn +y into +x: a rotation of −90° about z.
        let b = Obb::upright(Vec3::ZERO, Vec3::ONE, -90f32.to_radians());
        let forward_in_world = b.rotation * Vec3::Y;
        assert!(
            (forward_in_world - Vec3::X).length() < 1e-5,
            "{forward_in_world}"
        );
        let p = RawXyz {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        }
        .to_world();
        assert_eq!(p, Vec3::new(1.0, 3.0, 2.0));
    }
}
