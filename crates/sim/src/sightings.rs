//! What the camera showed, and what perception detected, of a few chosen scene objects over
//! the frames a robot took: ground truth for telling why a navigation goal failed (never in
//! view, in view but never detected, …). For evaluation only; the method never reads it.

use std::sync::Arc;

use glam::Vec2;
use oon_mapping::Detection;
use serde::Serialize;

use crate::render::NO_INSTANCE;
use crate::{NavGrid, Scene};

/// One object's record over the frames logged.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Sighting {
    /// Frames that showed at least one of its pixels.
    pub frames_in_view: u32,
    /// The most pixels it covered in one frame.
    pub max_pixels: u32,
    /// The nearest a frame that showed it was taken from: camera to the object's footprint,
    /// x–y, metres.
    pub nearest_m: Option<f32>,
    /// Frames with a detection of it (a detection whose ground-truth `source_id` is it).
    pub frames_detected: u32,
    /// The largest mask of such a detection, pixels.
    pub max_detected_pixels: u32,
    /// Index (among the frames logged) of the first frame that showed it.
    pub first_in_view: Option<u32>,
    /// Index of the first frame with a detection of it.
    pub first_detected: Option<u32>,
}

/// The visible objects of a frame: (1 + scene object index, pixels), by index. What
/// [`Sightings::add`] reads, kept with a cached view so a view seen again need not be
/// rendered again.
pub type Visible = Arc<[(u32, u32)]>;

/// The visible objects of a frame's instance image (1 + object index per pixel,
/// [`NO_INSTANCE`] for none) of a scene of `objects` objects (instances beyond are ignored).
pub fn visible(instance: &[u32], objects: usize) -> Visible {
    let mut counts = vec![0u32; objects + 1];
    for &i in instance {
        if i != NO_INSTANCE
            && let Some(n) = counts.get_mut(i as usize)
        {
            *n += 1;
        }
    }
    counts
        .iter()
        .enumerate()
        .filter(|&(i, &n)| i > 0 && n > 0)
        .map(|(i, &n)| (i as u32, n))
        .collect()
}

/// Sightings of the chosen objects, frame by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Sightings {
    /// Per chosen object: its id, its instance number (1 + index in the scene) if the scene
    /// has it, and its record.
    objects: Vec<(String, Option<u32>, Sighting)>,
    frames: u32,
}

impl Sightings {
    /// An empty log of the objects `ids` of `scene` (an id the scene lacks is kept, never
    /// seen).
    pub fn new(scene: &Scene, ids: &[&str]) -> Self {
        let objects = ids
            .iter()
            .map(|id| {
                let instance = scene
                    .objects
                    .iter()
                    .position(|o| o.id == *id)
                    .map(|i| i as u32 + 1);
                ((*id).to_owned(), instance, Sighting::default())
            })
            .collect();
        Self { objects, frames: 0 }
    }

    /// Adds one frame: what it showed (`visible`), its detections, and where the camera was
    /// (x–y), in `scene`.
    pub fn add(
        &mut self,
        scene: &Scene,
        visible: &[(u32, u32)],
        detections: &[Detection],
        camera_in_world: Vec2,
    ) {
        let frame = self.frames;
        self.frames += 1;
        for (id, instance, s) in &mut self.objects {
            let Some(instance) = *instance else { continue };
            let pixels = visible
                .binary_search_by_key(&instance, |v| v.0)
                .map_or(0, |i| visible[i].1);
            if pixels > 0 {
                s.frames_in_view += 1;
                s.max_pixels = s.max_pixels.max(pixels);
                s.first_in_view.get_or_insert(frame);
                if let Some(o) = scene.objects.get(instance as usize - 1) {
                    let d = NavGrid::footprint_distance(&o.bbox, camera_in_world);
                    s.nearest_m = Some(s.nearest_m.map_or(d, |n| n.min(d)));
                }
            }
            let detected = detections
                .iter()
                .filter(|d| d.source_id.as_deref() == Some(id.as_str()))
                .map(|d| d.mask.len() as u32)
                .max();
            if let Some(px) = detected {
                s.frames_detected += 1;
                s.max_detected_pixels = s.max_detected_pixels.max(px);
                s.first_detected.get_or_insert(frame);
            }
        }
    }

    /// Frames logged.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The record of object `id`, if it was chosen.
    pub fn get(&self, id: &str) -> Option<&Sighting> {
        self.objects
            .iter()
            .find(|(i, ..)| i == id)
            .map(|(_, _, s)| s)
    }

    /// Every chosen object with its record, in the order given.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Sighting)> {
        self.objects.iter().map(|(id, _, s)| (id.as_str(), s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(id: &str, x: f32) -> crate::SceneObject {
        let mut o = crate::scene::test_piece("Mug", x, 0.0, glam::Vec3::splat(0.2), 0.0);
        o.id = id.to_owned();
        o
    }

    fn detection(source: Option<&str>, pixels: u32) -> Detection {
        Detection {
            mask: (0..pixels).collect(),
            captions: vec!["mug".to_owned()],
            confidence: 0.9,
            source_id: source.map(str::to_owned),
        }
    }

    #[test]
    fn visible_counts_pixels_per_instance_in_order() {
        let v = visible(&[3, NO_INSTANCE, 1, 3, 3, 1, NO_INSTANCE, 2, 9], 3);
        assert_eq!(
            &v[..],
            &[(1, 2), (2, 1), (3, 3)],
            "instance 9 is not in the scene"
        );
        assert!(visible(&[NO_INSTANCE; 4], 3).is_empty());
    }

    #[test]
    fn a_log_counts_views_and_detections_of_the_chosen_objects_only() {
        let mut scene = Scene::empty("test");
        scene.objects = vec![object("A", 0.0), object("B", 5.0)];
        let mut log = Sightings::new(&scene, &["B", "missing"]);
        // Frame 0 shows A only; frame 1 shows B (40 px) from 2.9 m, detected with a 30-px
        // mask beside a false positive; frame 2 shows B (10 px) from 0.9 m, not detected.
        log.add(&scene, &[(1, 50)], &[detection(Some("A"), 45)], Vec2::ZERO);
        log.add(
            &scene,
            &[(1, 5), (2, 40)],
            &[detection(Some("B"), 30), detection(None, 99)],
            Vec2::new(2.0, 0.0),
        );
        log.add(&scene, &[(2, 10)], &[], Vec2::new(4.0, 0.0));
        assert_eq!(log.frames(), 3);
        let b = log.get("B").expect("chosen");
        assert_eq!(b.frames_in_view, 2);
        assert_eq!(b.max_pixels, 40);
        assert_eq!(b.first_in_view, Some(1));
        assert_eq!(b.frames_detected, 1);
        assert_eq!(b.max_detected_pixels, 30);
        assert_eq!(b.first_detected, Some(1));
        let nearest = b.nearest_m.expect("seen");
        assert!((nearest - 0.9).abs() < 1e-4, "{nearest}");
        assert_eq!(log.get("missing"), Some(&Sighting::default()));
        assert_eq!(log.get("A"), None, "A was not chosen");
    }
}
