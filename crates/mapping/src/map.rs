//! The instance map type and its JSON format.

use std::collections::HashSet;
use std::path::Path;

use glam::Vec3;
use oon_core::{EmbedError, Embedding, TextEncoder, normalize};
use oon_geom::Obb;
use serde::{Deserialize, Serialize};

/// The `format` tag of instance-map files.
pub const MAP_FORMAT: &str = "openobject-nav-instance-map";
/// The instance-map format version this build reads and writes.
pub const MAP_VERSION: u32 = 1;

/// Errors of instance-map files: the shared document-file error.
pub type MapError = oon_config::files::FileError;

/// A caption and how many detections produced it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CaptionCount {
    /// The caption.
    pub text: String,
    /// Number of detections that gave it.
    pub count: u32,
}

/// One object instance of the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapObject {
    /// Unique id within the map.
    pub id: u32,
    /// Its points, world frame (voxel-downsampled).
    pub points_in_world: Vec<Vec3>,
    /// Its box, world frame.
    #[serde(rename = "box")]
    pub bbox: Obb,
    /// Captions with counts, most frequent first.
    pub captions: Vec<CaptionCount>,
    /// SBERT feature of the captions (unit length): T_F of the paper.
    pub text_feature: Vec<f32>,
    /// CLIP feature of its image crops (unit length), when an image encoder ran: V_F.
    #[serde(default)]
    pub clip_feature: Option<Vec<f32>>,
    /// Number of detections merged into it.
    pub detections: u32,
    /// Mean camera depth of those detections, metres: d̃ of Eq. 6.
    pub mean_depth_m: f32,
    /// When it was last seen, seconds since the start of the recording.
    pub last_seen_s: f64,
    /// The ground-truth scene object it was made from, in simulated or ground-truth maps only.
    /// For evaluation: the method never reads it.
    #[serde(default)]
    pub source_id: Option<String>,
    /// The white-balanced colour of its closest view (median of its pixels over the frame's
    /// white; a white surface is about 1 in each channel), when a view had pixels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub colour_rgb: Option<[f32; 3]>,
}

impl MapObject {
    /// The `n` most frequent captions (ties keep their order).
    pub fn top_captions(&self, n: usize) -> Vec<&str> {
        let mut c: Vec<&CaptionCount> = self.captions.iter().collect();
        c.sort_by_key(|c| std::cmp::Reverse(c.count));
        c.into_iter().take(n).map(|c| c.text.as_str()).collect()
    }

    /// The most frequent caption, or "" when there is none.
    pub fn caption(&self) -> &str {
        self.top_captions(1).first().copied().unwrap_or("")
    }
}

/// Points of the building itself, world frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Structure {
    /// Points on walls.
    pub wall_points_in_world: Vec<Vec3>,
    /// Points on the floor.
    pub floor_points_in_world: Vec<Vec3>,
}

/// An open-vocabulary 3D instance map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceMap {
    /// Always [`MAP_FORMAT`].
    pub format: String,
    /// [`MAP_VERSION`].
    pub version: u32,
    /// Where the map came from (a scene name, a recording folder).
    pub source: String,
    /// The objects.
    pub objects: Vec<MapObject>,
    /// Walls and floor.
    pub structure: Structure,
}

/// The SBERT feature of a caption list: the count-weighted mean of the captions' embeddings,
/// scaled to unit length.
pub fn caption_feature(
    encoder: &dyn TextEncoder,
    captions: &[CaptionCount],
) -> Result<Embedding, EmbedError> {
    let texts: Vec<&str> = captions.iter().map(|c| c.text.as_str()).collect();
    let vectors = encoder.encode_batch(&texts)?;
    let mut acc = vec![0f32; encoder.dim()];
    for (v, c) in vectors.iter().zip(captions) {
        for (a, x) in acc.iter_mut().zip(v) {
            *a += c.count as f32 * x;
        }
    }
    normalize(&mut acc);
    Ok(acc)
}

impl InstanceMap {
    /// An empty map.
    pub fn new(source: impl Into<String>) -> Self {
        Self {
            format: MAP_FORMAT.to_owned(),
            version: MAP_VERSION,
            source: source.into(),
            objects: Vec::new(),
            structure: Structure::default(),
        }
    }

    /// Reads and validates a map file.
    pub fn load(file: &Path) -> Result<Self, MapError> {
        let map: InstanceMap =
            oon_config::files::read_json_versioned(file, (MAP_FORMAT, MAP_VERSION))?;
        map.validate(file)?;
        Ok(map)
    }

    /// Moves everything in the map by `offset` (world frame): points, boxes, structure.
    pub fn translate(&mut self, offset: Vec3) {
        for o in &mut self.objects {
            for p in &mut o.points_in_world {
                *p += offset;
            }
            o.bbox.center += offset;
        }
        for p in self
            .structure
            .floor_points_in_world
            .iter_mut()
            .chain(&mut self.structure.wall_points_in_world)
        {
            *p += offset;
        }
    }

    /// The floor's height along z: the median of the floor points' z, if there are any.
    pub fn floor_z(&self) -> Option<f32> {
        let mut z: Vec<f32> = self
            .structure
            .floor_points_in_world
            .iter()
            .map(|p| p.z)
            .collect();
        if z.is_empty() {
            return None;
        }
        let mid = z.len() / 2;
        Some(*z.select_nth_unstable_by(mid, f32::total_cmp).1)
    }

    /// Validates, then writes the map atomically.
    pub fn save(&self, file: &Path) -> Result<(), MapError> {
        self.validate(file)?;
        oon_config::files::write_json(file, self, false)
    }

    /// Checks format, version, unique ids, finite geometry and consistent feature sizes.
    pub fn validate(&self, file: &Path) -> Result<(), MapError> {
        let bad = |json_path: String, reason: String| MapError::invalid(file, json_path, reason);
        oon_config::files::check_header(
            file,
            (&self.format, self.version),
            (MAP_FORMAT, MAP_VERSION),
        )?;
        let mut ids = HashSet::new();
        let dim = self.objects.first().map(|o| o.text_feature.len());
        for (i, o) in self.objects.iter().enumerate() {
            if !ids.insert(o.id) {
                return Err(bad(
                    format!("objects[{i}].id"),
                    format!("duplicate id {}", o.id),
                ));
            }
            if let Some(j) = o.points_in_world.iter().position(|p| !p.is_finite()) {
                return Err(bad(
                    format!("objects[{i}].points_in_world[{j}]"),
                    "point is not finite".into(),
                ));
            }
            if Some(o.text_feature.len()) != dim || o.text_feature.iter().any(|x| !x.is_finite()) {
                return Err(bad(
                    format!("objects[{i}].text_feature"),
                    "text features must be finite and all of one length".into(),
                ));
            }
            if o.captions.is_empty() {
                return Err(bad(
                    format!("objects[{i}].captions"),
                    "an object needs a caption".into(),
                ));
            }
            if !(o.mean_depth_m.is_finite() && o.mean_depth_m >= 0.0) {
                return Err(bad(
                    format!("objects[{i}].mean_depth_m"),
                    "must be finite and non-negative".into(),
                ));
            }
            if o.colour_rgb
                .is_some_and(|c| c.iter().any(|x| !(x.is_finite() && *x >= 0.0)))
            {
                return Err(bad(
                    format!("objects[{i}].colour_rgb"),
                    "each channel must be finite and non-negative".into(),
                ));
            }
        }
        for (name, pts) in [
            ("wall_points_in_world", &self.structure.wall_points_in_world),
            (
                "floor_points_in_world",
                &self.structure.floor_points_in_world,
            ),
        ] {
            if let Some(j) = pts.iter().position(|p| !p.is_finite()) {
                return Err(bad(
                    format!("structure.{name}[{j}]"),
                    "point is not finite".into(),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(id: u32) -> MapObject {
        MapObject {
            id,
            points_in_world: vec![Vec3::ZERO, Vec3::ONE],
            bbox: Obb::upright(Vec3::splat(0.5), Vec3::ONE, 0.0),
            captions: vec![
                CaptionCount {
                    text: "cup".into(),
                    count: 1,
                },
                CaptionCount {
                    text: "black cup".into(),
                    count: 3,
                },
            ],
            text_feature: vec![1.0, 0.0],
            clip_feature: None,
            detections: 4,
            mean_depth_m: 1.2,
            last_seen_s: 3.0,
            source_id: None,
            colour_rgb: Some([0.1, 0.1, 0.12]),
        }
    }

    #[test]
    fn round_trips_and_rejects_bad_files() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("map.json");
        let mut map = InstanceMap::new("test");
        map.objects = vec![object(0), object(1)];
        map.save(&file).expect("saves");
        assert_eq!(InstanceMap::load(&file).expect("loads"), map);
        assert_eq!(map.objects[0].top_captions(1), ["black cup"]);

        map.objects[1].id = 0;
        let err = map
            .save(&dir.path().join("dup.json"))
            .expect_err("duplicate ids");
        assert!(err.to_string().contains("objects[1].id"), "{err}");
        assert!(!dir.path().join("dup.json").exists());
        map.objects[1].id = 1;
        map.objects[1].colour_rgb = Some([0.5, f32::NAN, 0.2]);
        let err = map
            .save(&dir.path().join("nan.json"))
            .expect_err("a colour that is no number");
        assert!(err.to_string().contains("objects[1].colour_rgb"), "{err}");
        assert!(!dir.path().join("nan.json").exists());

        let text = std::fs::read_to_string(&file)
            .expect("reads")
            .replace("\"version\":1", "\"version\":7");
        std::fs::write(&file, text).expect("writes");
        let err = InstanceMap::load(&file).expect_err("newer version");
        assert!(err.to_string().contains("version 7"), "{err}");
    }
}
