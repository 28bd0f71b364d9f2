//! The ground-truth instance map of a scene: what a perfect RGB-D mapping run would build.

use glam::{Vec2, Vec3};
use oon_config::GtMapConfig;
use oon_core::{EmbedError, TextEncoder};
use oon_geom::{Aabb, Obb};
use oon_mapping::{CaptionCount, InstanceMap, MapObject, caption_feature};

use crate::{Opening, Scene, attributes};

/// Builds an [`InstanceMap`] from a scene's ground truth: points sampled on every object's
/// box surface, captions from its category, colour and material, doors and windows as
/// objects, and walls (with their openings cut out) and floors as structure points.
pub struct GtMapBuilder {
    cfg: GtMapConfig,
}

impl GtMapBuilder {
    /// A builder with these sampling parameters.
    pub fn new(cfg: &GtMapConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// The map of `scene`; captions are encoded with `encoder`.
    pub fn build(
        &self,
        scene: &Scene,
        encoder: &dyn TextEncoder,
    ) -> Result<InstanceMap, EmbedError> {
        let mut map = InstanceMap::new(format!("ground truth of {}", scene.name));
        let spacing = self.cfg.surface_spacing_m;
        let cap = self.cfg.max_points_per_object;
        let push = |map: &mut InstanceMap,
                    bbox: Obb,
                    captions: Vec<(String, u32)>,
                    source: &str|
         -> Result<(), EmbedError> {
            let captions: Vec<CaptionCount> = captions
                .into_iter()
                .map(|(text, count)| CaptionCount { text, count })
                .collect();
            let text_feature = caption_feature(encoder, &captions)?;
            let detections = captions.iter().map(|c| c.count).sum();
            map.objects.push(MapObject {
                id: map.objects.len() as u32,
                points_in_world: bbox.surface_points(spacing, cap),
                bbox,
                captions,
                text_feature,
                clip_feature: None,
                detections,
                mean_depth_m: self.cfg.nominal_depth_m,
                last_seen_s: 0.0,
                source_id: Some(source.to_owned()),
                colour_rgb: None,
            });
            Ok(())
        };
        for o in &scene.objects {
            push(&mut map, o.bbox, attributes::captions(o), &o.id)?;
        }
        for (openings, word) in [(&scene.doors, "door"), (&scene.windows, "window")] {
            for o in openings {
                let caption = if word == "door"
                    && o.asset_id
                        .as_deref()
                        .is_some_and(|a| a.starts_with("Doorway"))
                {
                    "doorway"
                } else {
                    word
                };
                push(
                    &mut map,
                    opening_box(o),
                    vec![(caption.to_owned(), 3)],
                    &o.id,
                )?;
            }
        }
        map.structure.wall_points_in_world = self.wall_points(scene);
        map.structure.floor_points_in_world = self.floor_points(scene);
        Ok(map)
    }

    /// Points on every wall on a grid of `structure_spacing_m`, except inside door and window
    /// holes (of either side of a shared wall).
    fn wall_points(&self, scene: &Scene) -> Vec<Vec3> {
        let s = self.cfg.structure_spacing_m;
        let mut out = Vec::new();
        for w in &scene.walls {
            let length = w.start.distance(w.end);
            let dir = (w.end - w.start) / length.max(1e-6);
            // Holes on this wall's line, as (from, to, bottom, top) along the wall.
            let holes: Vec<(f32, f32, f32, f32)> = scene
                .doors
                .iter()
                .chain(&scene.windows)
                .filter_map(|o| {
                    let on_line = |p: Vec2| (p - w.start).perp_dot(dir).abs() < 0.02;
                    if !(on_line(o.start) && on_line(o.end)) {
                        return None;
                    }
                    let a = (o.start - w.start).dot(dir);
                    let b = (o.end - w.start).dot(dir);
                    Some((a.min(b), a.max(b), o.bottom_m, o.top_m))
                })
                .collect();
            let nu = (length / s).ceil().max(1.0) as usize;
            let nv = (w.height_m / s).ceil().max(1.0) as usize;
            for i in 0..=nu {
                let t = length * i as f32 / nu as f32;
                for j in 0..=nv {
                    let z = w.height_m * j as f32 / nv as f32;
                    if holes
                        .iter()
                        .any(|(a, b, lo, hi)| t > *a && t < *b && z > *lo && z < *hi)
                    {
                        continue;
                    }
                    let p = w.start + dir * t;
                    out.push(Vec3::new(p.x, p.y, z));
                }
            }
        }
        out
    }

    /// Points on every room's floor on a grid of `structure_spacing_m`.
    fn floor_points(&self, scene: &Scene) -> Vec<Vec3> {
        let s = self.cfg.structure_spacing_m;
        let mut out = Vec::new();
        for r in &scene.rooms {
            let pts: Vec<Vec3> = r.floor_polygon.iter().map(|p| p.extend(0.0)).collect();
            let Some(b) = Aabb::from_points(&pts) else {
                continue;
            };
            let (nx, ny) = (
                ((b.max.x - b.min.x) / s).ceil() as usize,
                ((b.max.y - b.min.y) / s).ceil() as usize,
            );
            for i in 0..nx {
                for j in 0..ny {
                    let p = Vec2::new(
                        b.min.x + (i as f32 + 0.5) * s,
                        b.min.y + (j as f32 + 0.5) * s,
                    );
                    if oon_geom::polygon::contains(&r.floor_polygon, p) {
                        out.push(p.extend(0.0));
                    }
                }
            }
        }
        out
    }
}

/// A thin box filling an opening: its x–y footprint is the door line.
fn opening_box(o: &Opening) -> Obb {
    let mid = (o.start + o.end) * 0.5;
    let along = o.end - o.start;
    let yaw = along.y.atan2(along.x);
    Obb::upright(
        Vec3::new(mid.x, mid.y, (o.bottom_m + o.top_m) * 0.5),
        Vec3::new(along.length(), 0.04, o.top_m - o.bottom_m),
        yaw,
    )
}
