//! The simulated perception model: a rendered frame → detections, as a segmenter + captioner
//! (CropFormer + Tokenize Anything in the paper) would report them.
//!
//! Every visible object with enough pixels is a candidate. It is missed with a chance that
//! grows with its distance beyond `clear_range_m` and with its hidden share (1 − its visible
//! pixels / the pixels its whole box would cover there); a detected one is captioned from its
//! attributes ("black ceramic mug"), wrongly with a chance that grows the same way: a wrong
//! colour, a synonym ("cup"), or a confusable category ("bowl"). Now and then a false
//! positive appears on a wall or the floor. All draws come from a generator seeded by the
//! config's seed and a seed per frame (the simulated robot's is its camera pose, so a view
//! seen twice is perceived the same way); `perfect` turns every error off.

use glam::Vec2;
use oon_config::PerceptionConfig;
use oon_core::names::type_phrase;
use oon_geom::polygon;
use oon_mapping::Detection;
use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Scene;
use crate::attributes::{self, COLOURS, colour_name};
use crate::render::{Frame, NO_INSTANCE};

/// The perception model.
pub struct Perception {
    cfg: PerceptionConfig,
}

const FALSE_POSITIVE_NOUNS: [&str; 8] = [
    "cup",
    "book",
    "box",
    "bottle",
    "bag",
    "shoe",
    "towel",
    "picture frame",
];

impl Perception {
    /// A perception model with these noise parameters.
    pub fn new(cfg: &PerceptionConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// The detections of `frame` of `scene`; `frame_seed` seeds this frame's noise.
    pub fn detect(&self, scene: &Scene, frame: &Frame, frame_seed: u64) -> Vec<Detection> {
        let c = &self.cfg;
        let mut rng =
            ChaCha8Rng::seed_from_u64(c.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ frame_seed);
        let n_pixels = frame.instance.len();
        // Each object's pixels, by instance id (1 + its index; an id of no object is no
        // detection).
        let mut masks: Vec<Vec<u32>> = vec![Vec::new(); scene.objects.len() + 1];
        for (i, &id) in frame.instance.iter().enumerate() {
            if id != NO_INSTANCE
                && let Some(mask) = masks.get_mut(id as usize)
            {
                mask.push(i as u32);
            }
        }
        let mut out = Vec::new();
        for (object, mask) in scene.objects.iter().zip(masks.into_iter().skip(1)) {
            if mask.len() < c.min_pixels
                || mask.len() as f32 > c.max_mask_fraction * n_pixels as f32
            {
                continue;
            }
            let depths: Vec<f32> = mask
                .iter()
                .map(|&i| frame.rgbd.depth_m[i as usize])
                .filter(|d| *d > 0.0)
                .collect();
            if depths.is_empty() {
                continue; // beyond the depth range: a captioner may see it, the map cannot use it
            }
            let mean_depth = depths.iter().sum::<f32>() / depths.len() as f32;
            let hidden = 1.0 - visible_share(frame, object, mask.len());
            let far = (mean_depth - c.clear_range_m).max(0.0);
            let p_miss =
                (c.miss_base + c.miss_per_m * far + c.miss_occlusion * hidden).clamp(0.0, 0.95);
            let p_err = (c.caption_error_base
                + c.caption_error_per_m * far
                + c.caption_error_occlusion * hidden)
                .clamp(0.0, 0.95);
            // Draw both always, so that one object's outcome does not shift the next one's.
            let (u_miss, u_err, u_kind) = (
                rng.random::<f32>(),
                rng.random::<f32>(),
                rng.random::<f32>(),
            );
            if !c.perfect && u_miss < p_miss {
                continue;
            }
            let wrong = !c.perfect && u_err < p_err;
            let captions = self.captions(object, wrong.then_some(u_kind), &mut rng);
            out.push(Detection {
                mask,
                captions,
                confidence: if c.perfect { 1.0 } else { 1.0 - p_miss },
                source_id: Some(object.id.clone()),
            });
        }
        if !c.perfect
            && rng.random::<f32>() < c.false_positive_rate
            && let Some(d) = false_positive(frame, &mut rng, c.min_pixels)
        {
            out.push(d);
        }
        out
    }

    /// The captions of an object, most likely first; `error` (a uniform draw) picks the kind of
    /// mistake when there is one.
    fn captions(
        &self,
        o: &crate::SceneObject,
        error: Option<f32>,
        rng: &mut ChaCha8Rng,
    ) -> Vec<String> {
        let truth = attributes::captions(o);
        let noun = type_phrase(&o.object_type);
        let full = truth
            .first()
            .map(|c| c.0.clone())
            .unwrap_or_else(|| noun.clone());
        let Some(kind) = error else {
            return truth.into_iter().map(|c| c.0).collect();
        };
        let c = &self.cfg;
        let colour = o.color_rgb.map(colour_name);
        let swap_noun = |with: &str| {
            full.strip_suffix(noun.as_str())
                .map(|adj| format!("{adj}{with}"))
        };
        let wrong = if kind < c.error_colour_share && colour.is_some() {
            let current = colour.unwrap_or("gray");
            let others: Vec<&str> = COLOURS
                .iter()
                .map(|c| c.0)
                .filter(|n| *n != current)
                .collect();
            let new = others.choose(rng).copied().unwrap_or("gray");
            full.replacen(current, new, 1)
        } else if kind < c.error_colour_share + c.error_synonym_share
            && !attributes::synonyms(&noun).is_empty()
        {
            let s = attributes::synonyms(&noun)
                .choose(rng)
                .copied()
                .unwrap_or("object");
            swap_noun(s).unwrap_or_else(|| s.to_owned())
        } else {
            let pool = attributes::confusables(&noun);
            let s = pool
                .iter()
                .copied()
                .filter(|s| *s != noun)
                .collect::<Vec<_>>()
                .choose(rng)
                .copied()
                .unwrap_or("object");
            swap_noun(s).unwrap_or_else(|| s.to_owned())
        };
        let bare = wrong
            .split_whitespace()
            .last()
            .unwrap_or("object")
            .to_owned();
        vec![wrong, bare]
    }
}

/// The share of an object's whole silhouette (its box projected at its pose) that is visible.
fn visible_share(frame: &Frame, o: &crate::SceneObject, visible_pixels: usize) -> f32 {
    let camera_from_world = frame.rgbd.world_from_camera.inverse();
    let mut corners = Vec::with_capacity(8);
    for p in o.bbox.corners() {
        match frame
            .rgbd
            .intrinsics
            .project(camera_from_world.transform_point(p))
        {
            Some(px) => corners.push(px),
            None => return 1.0, // partly behind the camera: close, treat as fully seen
        }
    }
    let hull = polygon::convex_hull(&corners);
    // Only the part of the silhouette inside the image can be seen at all.
    let (w, h) = (
        frame.rgbd.intrinsics.width as f32,
        frame.rgbd.intrinsics.height as f32,
    );
    let image = [
        Vec2::ZERO,
        Vec2::new(w, 0.0),
        Vec2::new(w, h),
        Vec2::new(0.0, h),
    ];
    let area = polygon::area(&polygon::clip_convex(&hull, &image));
    if area < 1.0 {
        return 1.0;
    }
    (visible_pixels as f32 / area).clamp(0.0, 1.0)
}

/// A detection on a patch of wall or floor.
fn false_positive(frame: &Frame, rng: &mut ChaCha8Rng, min_pixels: usize) -> Option<Detection> {
    let (w, h) = (
        frame.rgbd.intrinsics.width as i64,
        frame.rgbd.intrinsics.height as i64,
    );
    let i = rng.random_range(0..frame.instance.len());
    if frame.instance[i] != NO_INSTANCE || frame.rgbd.depth_m[i] <= 0.0 {
        return None;
    }
    let (u0, v0) = ((i as i64) % w, (i as i64) / w);
    let half = rng.random_range(5..15i64);
    let mut mask = Vec::new();
    for v in (v0 - half).max(0)..(v0 + half).min(h) {
        for u in (u0 - half).max(0)..(u0 + half).min(w) {
            let j = (v * w + u) as usize;
            if frame.instance[j] == NO_INSTANCE && frame.rgbd.depth_m[j] > 0.0 {
                mask.push(j as u32);
            }
        }
    }
    if mask.len() < min_pixels {
        return None;
    }
    let noun = FALSE_POSITIVE_NOUNS.choose(rng).copied().unwrap_or("box");
    let colour = COLOURS.choose(rng).map(|c| c.0).unwrap_or("gray");
    Some(Detection {
        mask,
        captions: vec![format!("{colour} {noun}"), noun.to_owned()],
        confidence: rng.random_range(0.3..0.6),
        source_id: None,
    })
}

/// The perception model as a [`oon_mapping::Segmenter`]: each frame's detections come from
/// rendering the scene at the frame's camera and running [`Perception`] on that (its noise
/// seeded by the camera pose, as the simulated robot's), so any posed frames of a scene (a
/// recording's, a trajectory's) can be mapped without re-recording.
pub struct SimSegmenter<'a> {
    scene: &'a Scene,
    renderer: crate::Renderer,
    perception: Perception,
}

impl<'a> SimSegmenter<'a> {
    /// A segmenter for `scene` with this perception model and the robot's camera (its depth
    /// range and lighting, [`crate::Renderer::new`]).
    pub fn new(scene: &'a Scene, cfg: &PerceptionConfig, robot: &oon_config::RobotConfig) -> Self {
        Self {
            scene,
            renderer: crate::Renderer::new(scene, robot),
            perception: Perception::new(cfg),
        }
    }
}

impl oon_mapping::Segmenter for SimSegmenter<'_> {
    fn segment(
        &mut self,
        _index: usize,
        frame: &oon_mapping::RgbdFrame,
    ) -> Result<Vec<Detection>, oon_mapping::SegmentError> {
        let rendered = self
            .renderer
            .render(&frame.intrinsics, &frame.world_from_camera);
        let seed = crate::view_seed(&frame.world_from_camera);
        Ok(self.perception.detect(self.scene, &rendered, seed))
    }
}
