//! Boxes to masks: a detector's boxes ([`BoxDetection`]) made into the per-detection masks
//! the mapping pipeline fuses, with the frame's depth ([`BoxSegmenter`]); and a
//! [`Segmenter`] that runs an [`ObjectDetector`] and then that ([`DetectorSegmenter`]).
//!
//! For one frame:
//!
//! 1. **Floor level.** As fusion's structure step finds it ([`crate::fusion`]): the pixels
//!    outside every box, every `structure_pixel_stride`-th, with a normal from their
//!    neighbours; the horizontal ones' heights along `[mapping] world_up`, binned by
//!    `floor_tolerance_m`; the most populated bin below the camera is the floor. Its level is
//!    then the median height of the horizontal samples within one bin of that bin's centre
//!    (the bin alone is off by up to half a bin). No horizontal sample: no floor level.
//! 2. **Per box** (its pixels: every pixel the box touches, inside the image): a pixel is kept
//!    when its depth is a reading (finite, not 0, within `[mapping] depth_min_m`…`depth_max_m`)
//!    and its world point is more than `floor_margin_m` above the floor level (the floor
//!    would join everything that stands on it).
//! 3. The kept pixels are cut into **surfaces**: 4-neighbours are on one surface when their
//!    depths differ by at most `depth_step` × the nearer depth (connected components; a
//!    depth jump, a hole or the floor separates them).
//! 4. **The object** is the nearest surface (median depth) among those whose bounding
//!    rectangle covers at least `min_span` of the box: the detector fitted the box to the
//!    object, so it fills the box; an occluder in front (a chair before a table) fills less of
//!    it, and the wall or furniture behind it is farther. Ties: more pixels, then the first
//!    found (row-major). When no surface fills so much (an occluder that crosses the whole box
//!    cuts the object in two), surfaces whose depth ranges overlap are joined into layers and
//!    the nearest layer that fills the box is the object; failing that, the surface that fills
//!    most.
//! 5. **Overlaps.** A pixel two boxes' masks claim goes to the smaller box (by area; the
//!    earlier box on a tie): a thing on or beside furniture touches it in depth (a chair back
//!    against the table's edge, a cup on it), and the smaller box is the more specific
//!    evidence. Masks then do not overlap, as detection files need. A box left with fewer
//!    than `min_pixels` pixels (before or after this) gives no detection.
//! 6. **Captions** `["<colour> <class>", "<class>"]`: the colour is the word of
//!    [`oon_core::names::COLOURS`] most of the mask's pixels are nearest to (a vote over the
//!    pixels, robust to highlights and shadow at the edges; a tie goes to the earlier word of
//!    the list). An empty class is called "object". `confidence` = the box's score (clamped
//!    to [0, 1]; NaN is 0), `source_id` = `None`.
//!
//! Detections come out in the boxes' order, less the dropped ones. Deterministic, no I/O.
//! Limits: a thing standing on a table keeps the table top it touches inside its box (only
//! the floor is cut away); an occluder that fills more than `min_span` of the box and stands
//! apart in depth is taken for the object.

use glam::Vec3;
use oon_config::{BoxMaskConfig, Config, MappingConfig};
use oon_core::names::{COLOURS, colour_name};
use oon_core::{BoxDetection, ObjectDetector, RgbImageRef};
use oon_geom::DepthToWorld;

use crate::fusion::{floor_bin, structure_samples};
use crate::{Detection, RgbdFrame, SegmentError, Segmenter};

/// A box's pixels: columns `u0..u1`, rows `v0..v1` (half-open), inside the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rect {
    u0: usize,
    v0: usize,
    u1: usize,
    v1: usize,
}

impl Rect {
    /// Every pixel `box_px` (`[x1, y1, x2, y2]`) touches, clipped to a `w × h` image; `None`
    /// when that is no pixel or the box is not finite.
    fn of(box_px: [f32; 4], w: usize, h: usize) -> Option<Rect> {
        if !box_px.iter().all(|x| x.is_finite()) {
            return None;
        }
        let [x1, y1, x2, y2] = box_px;
        // Finite and clamped to the image: the casts are exact.
        let clip = |x: f32, hi: usize| x.clamp(0.0, hi as f32) as usize;
        let r = Rect {
            u0: clip(x1.floor(), w),
            v0: clip(y1.floor(), h),
            u1: clip(x2.ceil(), w),
            v1: clip(y2.ceil(), h),
        };
        (r.u0 < r.u1 && r.v0 < r.v1).then_some(r)
    }

    fn width(&self) -> usize {
        self.u1 - self.u0
    }

    fn area(&self) -> usize {
        self.width() * (self.v1 - self.v0)
    }
}

/// One surface inside a box: its pixels (image indices), the rectangle around them (box
/// columns and rows, inclusive) and its depths, ascending.
#[derive(Debug)]
struct Surface {
    pixels: Vec<u32>,
    bounds: [usize; 4],
    depths: Vec<f32>,
}

impl Surface {
    /// The share of a box of `area` pixels the rectangle around it covers.
    fn span(&self, area: usize) -> f32 {
        let [x0, y0, x1, y1] = self.bounds;
        ((x1 - x0 + 1) * (y1 - y0 + 1)) as f32 / area.max(1) as f32
    }

    /// Its median depth (the upper one of an even count).
    fn median(&self) -> f32 {
        self.depths
            .get(self.depths.len() / 2)
            .copied()
            .unwrap_or(f32::INFINITY)
    }

    /// Takes `other` in.
    fn absorb(&mut self, other: Surface) {
        self.pixels.extend(other.pixels);
        self.depths.extend(other.depths);
        self.depths.sort_unstable_by(f32::total_cmp);
        let ([a0, b0, a1, b1], [c0, d0, c1, d1]) = (self.bounds, other.bounds);
        self.bounds = [a0.min(c0), b0.min(d0), a1.max(c1), b1.max(d1)];
    }
}

/// The median of `values` (the upper one of an even count); `None` when empty.
fn median(values: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*m)
}

/// Makes a detector's boxes into masks of the object each box shows (see the module docs).
#[derive(Debug, Clone)]
pub struct BoxSegmenter {
    cfg: BoxMaskConfig,
    mapping: MappingConfig,
    up: Vec3,
}

impl BoxSegmenter {
    /// A segmenter with `cfg.box_mask`'s parameters and `cfg.mapping`'s up direction, depth
    /// range and floor (validated by the config's `validate`).
    pub fn new(cfg: &Config) -> Self {
        Self {
            cfg: cfg.box_mask.clone(),
            mapping: cfg.mapping.clone(),
            up: Vec3::from_array(cfg.mapping.world_up).normalize_or(Vec3::Z),
        }
    }

    /// The detections the boxes of one frame show: a mask each (ascending row-major pixel
    /// indices, no pixel in two masks), captioned with its colour and class. A frame whose
    /// depth or colour does not have one value per pixel gives none.
    pub fn segment(&self, frame: &RgbdFrame, boxes: &[BoxDetection]) -> Vec<Detection> {
        let k = &frame.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let n = k.pixel_count();
        if frame.depth_m.len() != n || frame.rgb.len() != n || n == 0 {
            return Vec::new();
        }
        let rects: Vec<Option<Rect>> = boxes.iter().map(|b| Rect::of(b.box_px, w, h)).collect();
        let mut covered = vec![false; n];
        for r in rects.iter().flatten() {
            for v in r.v0..r.v1 {
                covered[v * w + r.u0..v * w + r.u1].fill(true);
            }
        }
        let floor = self.floor_level(frame, &covered);
        let to_world = DepthToWorld::new(k, &frame.world_from_camera);
        let mut masks: Vec<Option<Vec<u32>>> = rects
            .iter()
            .map(|r| {
                r.map(|r| self.object_pixels(frame, r, floor, &to_world))
                    .filter(|m| m.len() >= self.cfg.min_pixels)
            })
            .collect();

        // Overlaps: each pixel to the smallest box that claims it.
        let mut order: Vec<usize> = (0..masks.len()).filter(|&i| masks[i].is_some()).collect();
        order.sort_by_key(|&i| (rects[i].map_or(0, |r| r.area()), i));
        let mut taken = vec![false; n];
        for i in order {
            if let Some(mask) = &mut masks[i] {
                mask.retain(|&p| !std::mem::replace(&mut taken[p as usize], true));
                mask.sort_unstable();
            }
        }

        boxes
            .iter()
            .zip(masks)
            .filter_map(|(b, mask)| {
                let mask = mask.filter(|m| m.len() >= self.cfg.min_pixels)?;
                let class = match b.class.trim() {
                    "" => "object",
                    c => c,
                };
                let colour = dominant_colour(&frame.rgb, &mask);
                Some(Detection {
                    mask,
                    captions: vec![format!("{colour} {class}"), class.to_owned()],
                    confidence: if b.score.is_nan() {
                        0.0
                    } else {
                        b.score.clamp(0.0, 1.0)
                    },
                    source_id: None,
                })
            })
            .collect()
    }

    /// The floor level along up, from the pixels no box covers (module docs, step 1).
    fn floor_level(&self, frame: &RgbdFrame, covered: &[bool]) -> Option<f32> {
        let mut heights = Vec::new();
        structure_samples(&self.mapping, self.up, frame, covered, |p, horizontal| {
            if horizontal {
                heights.push(p.dot(self.up));
            }
        });
        let camera = frame.world_from_camera.translation.dot(self.up);
        let bin = self.mapping.floor_tolerance_m;
        let centre = floor_bin(heights.iter().copied(), camera, bin)?;
        heights.retain(|h| (h - centre).abs() <= bin);
        median(&mut heights)
    }

    /// The pixels of the object in one box (module docs, steps 2–4), in no order.
    fn object_pixels(
        &self,
        frame: &RgbdFrame,
        r: Rect,
        floor: Option<f32>,
        to_world: &DepthToWorld,
    ) -> Vec<u32> {
        let w = frame.intrinsics.width as usize;
        let (lo, hi) = (self.mapping.depth_min_m, self.mapping.depth_max_m);
        let above_floor = floor.map(|f| f + self.cfg.floor_margin_m);
        // The kept depth of each box pixel (box-local, row-major); 0 = not kept.
        let (bw, bh) = (r.width(), r.v1 - r.v0);
        let mut depth = vec![0f32; bw * bh];
        for v in r.v0..r.v1 {
            for u in r.u0..r.u1 {
                let z = frame.depth_m[v * w + u];
                if !(z.is_finite() && z > 0.0 && z >= lo && z <= hi) {
                    continue;
                }
                if let Some(min) = above_floor {
                    // Image sizes are far below u32::MAX (the masks are u32 indices).
                    let p = to_world.point_in_world(u as u32, v as u32, z);
                    if p.dot(self.up) <= min {
                        continue;
                    }
                }
                depth[(v - r.v0) * bw + (u - r.u0)] = z;
            }
        }

        // Surfaces: connected components under the depth-continuity test.
        let step = self.cfg.depth_step;
        let joined = |a: f32, b: f32| b > 0.0 && (a - b).abs() <= step * a.min(b);
        let mut label = vec![false; bw * bh];
        let mut surfaces = Vec::new();
        let mut stack = Vec::new();
        for start in 0..bw * bh {
            if depth[start] == 0.0 || label[start] {
                continue;
            }
            label[start] = true;
            stack.push(start);
            let (mut pixels, mut depths) = (Vec::new(), Vec::new());
            let mut bounds = [bw, bh, 0, 0];
            while let Some(i) = stack.pop() {
                let (x, y) = (i % bw, i / bw);
                let z = depth[i];
                pixels.push(((r.v0 + y) * w + r.u0 + x) as u32);
                depths.push(z);
                bounds = [
                    bounds[0].min(x),
                    bounds[1].min(y),
                    bounds[2].max(x),
                    bounds[3].max(y),
                ];
                let mut visit = |j: usize| {
                    if !label[j] && joined(z, depth[j]) {
                        label[j] = true;
                        stack.push(j);
                    }
                };
                if x > 0 {
                    visit(i - 1);
                }
                if x + 1 < bw {
                    visit(i + 1);
                }
                if y > 0 {
                    visit(i - bw);
                }
                if y + 1 < bh {
                    visit(i + bw);
                }
            }
            depths.sort_unstable_by(f32::total_cmp);
            surfaces.push(Surface {
                pixels,
                bounds,
                depths,
            });
        }
        self.object(surfaces, r.area())
    }

    /// The pixels of the box's object among its surfaces (module docs, step 4).
    fn object(&self, mut surfaces: Vec<Surface>, area: usize) -> Vec<u32> {
        let fills = |s: &Surface| s.span(area) >= self.cfg.min_span;
        // The nearest of those that fill the box (ties: more pixels, then the first).
        let nearest = |all: &[Surface]| {
            all.iter()
                .enumerate()
                .filter(|(_, s)| fills(s))
                .min_by(|(_, a), (_, b)| {
                    a.median()
                        .total_cmp(&b.median())
                        .then(b.pixels.len().cmp(&a.pixels.len()))
                })
                .map(|(i, _)| i)
        };
        if let Some(i) = nearest(&surfaces) {
            return surfaces.swap_remove(i).pixels;
        }
        // The one that fills most, should no layer fill the box either.
        let widest = surfaces
            .iter()
            .enumerate()
            .max_by(|(i, a), (j, b)| {
                a.span(area)
                    .total_cmp(&b.span(area))
                    .then(a.pixels.len().cmp(&b.pixels.len()))
                    .then(j.cmp(i))
            })
            .map(|(i, _)| i);
        let Some(widest) = widest else {
            return Vec::new();
        };
        // Layers: surfaces whose depth ranges overlap, joined (an object cut in two by an
        // occluder that crosses the whole box).
        let mut order: Vec<usize> = (0..surfaces.len()).collect();
        order.sort_by(|&i, &j| surfaces[i].depths[0].total_cmp(&surfaces[j].depths[0]));
        let mut slots: Vec<Option<Surface>> = surfaces.into_iter().map(Some).collect();
        let widest_pixels = slots[widest].as_ref().map(|s| s.pixels.clone());
        let mut layers: Vec<Surface> = Vec::new();
        for i in order {
            let Some(s) = slots[i].take() else { continue };
            match layers.last_mut() {
                Some(layer) if s.depths[0] <= layer.depths[layer.depths.len() - 1] => {
                    layer.absorb(s)
                }
                _ => layers.push(s),
            }
        }
        match nearest(&layers) {
            Some(i) => layers.swap_remove(i).pixels,
            None => widest_pixels.unwrap_or_default(),
        }
    }
}

/// The colour word most of `mask`'s pixels are nearest to (ties: the earlier word of
/// [`COLOURS`]).
fn dominant_colour(rgb: &[[u8; 3]], mask: &[u32]) -> &'static str {
    let mut votes = [0usize; COLOURS.len()];
    for &p in mask {
        let c = rgb[p as usize].map(|x| f32::from(x) / 255.0);
        let name = colour_name(c);
        if let Some(i) = COLOURS.iter().position(|(n, _)| *n == name) {
            votes[i] += 1;
        }
    }
    let mut best = 0;
    for (i, &v) in votes.iter().enumerate() {
        if v > votes[best] {
            best = i;
        }
    }
    COLOURS[best].0
}

/// A [`Segmenter`] from an object detector: the detector's boxes on the frame's colour, made
/// into masks by a [`BoxSegmenter`].
#[derive(Debug, Clone)]
pub struct DetectorSegmenter<D: ObjectDetector> {
    detector: D,
    boxes: BoxSegmenter,
}

impl<D: ObjectDetector> DetectorSegmenter<D> {
    /// Runs `detector`, then makes its boxes into masks with `cfg`'s `[box_mask]` and
    /// `[mapping]`.
    pub fn new(detector: D, cfg: &Config) -> Self {
        Self {
            detector,
            boxes: BoxSegmenter::new(cfg),
        }
    }
}

impl<D: ObjectDetector> Segmenter for DetectorSegmenter<D> {
    fn segment(&mut self, index: usize, frame: &RgbdFrame) -> Result<Vec<Detection>, SegmentError> {
        let k = &frame.intrinsics;
        let image = RgbImageRef {
            width: k.width,
            height: k.height,
            pixels: &frame.rgb,
        };
        let boxes = self
            .detector
            .detect(image)
            .map_err(|source| SegmentError::Detector {
                frame: index,
                source,
            })?;
        Ok(self.boxes.segment(frame, &boxes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat3;
    use oon_core::DetectorError;
    use oon_geom::{Aabb, PinholeIntrinsics, Pose};

    const K: PinholeIntrinsics = PinholeIntrinsics {
        width: 160,
        height: 120,
        fx: 100.0,
        fy: 100.0,
        cx: 80.0,
        cy: 60.0,
    };

    /// A part of a scene: a box in the world (z up), the object it belongs to (1, 2, …) and
    /// its colour.
    struct Part(Aabb, u32, [u8; 3]);

    fn aabb(min: [f32; 3], max: [f32; 3]) -> Aabb {
        Aabb {
            min: Vec3::from_array(min),
            max: Vec3::from_array(max),
        }
    }

    /// A tiny ray caster: the parts on a grey floor (z = 0) before a white wall (x = 4), seen
    /// by a level camera 1 m up looking along +x. The world is turned by `world_from_z_up`
    /// (identity: z up). Returns the frame and the object seen at each pixel (0 = floor or
    /// wall).
    fn view(parts: &[Part], world_from_z_up: Mat3) -> (RgbdFrame, Vec<u32>) {
        let camera = Vec3::new(0.0, 0.0, 1.0);
        let rotation = Mat3::from_cols(-Vec3::Y, -Vec3::Z, Vec3::X);
        let (mut depth, mut ids, mut rgb) = (Vec::new(), Vec::new(), Vec::new());
        for v in 0..K.height {
            for u in 0..K.width {
                let ray = K.pixel_ray(u as f32, v as f32);
                let d = rotation * ray;
                let mut best = (f32::INFINITY, 0u32, [0u8; 3]);
                let mut hit = |t: f32, id: u32, c: [u8; 3]| {
                    if t > 0.0 && t < best.0 {
                        best = (t, id, c);
                    }
                };
                if d.z < 0.0 {
                    hit(-camera.z / d.z, 0, [128, 128, 128]);
                }
                if d.x > 0.0 {
                    hit((4.0 - camera.x) / d.x, 0, [240, 240, 240]);
                }
                for Part(b, id, c) in parts {
                    let t1 = (b.min - camera) / d;
                    let t2 = (b.max - camera) / d;
                    let (enter, exit) = (t1.min(t2).max_element(), t1.max(t2).min_element());
                    if enter <= exit {
                        hit(enter, *id, *c);
                    }
                }
                // Depth along the optical axis: the ray's camera z is 1.
                depth.push(best.0 * ray.z);
                ids.push(best.1);
                rgb.push(best.2);
            }
        }
        let pose = Pose::from_rotation_matrix(world_from_z_up * rotation, world_from_z_up * camera)
            .expect("rigid");
        let frame = RgbdFrame {
            intrinsics: K,
            world_from_camera: pose,
            rgb: rgb.into(),
            depth_m: depth.into(),
            time_s: 0.0,
        };
        (frame, ids)
    }

    /// The box around the pixels showing object `id`, grown by `pad` pixels.
    fn box_of(ids: &[u32], id: u32, class: &str, pad: f32) -> BoxDetection {
        let w = K.width as usize;
        let (mut x1, mut y1, mut x2, mut y2) = (f32::MAX, f32::MAX, 0f32, 0f32);
        for (p, _) in ids.iter().enumerate().filter(|(_, i)| **i == id) {
            let (u, v) = ((p % w) as f32, (p / w) as f32);
            (x1, y1, x2, y2) = (x1.min(u), y1.min(v), x2.max(u + 1.0), y2.max(v + 1.0));
        }
        BoxDetection {
            class: class.to_owned(),
            score: 0.8,
            box_px: [x1 - pad, y1 - pad, x2 + pad, y2 + pad],
        }
    }

    /// How many of `mask`'s pixels show object `id`, and how many pixels show it at all.
    fn hits(mask: &[u32], ids: &[u32], id: u32) -> (usize, usize) {
        let inside = mask.iter().filter(|&&p| ids[p as usize] == id).count();
        (inside, ids.iter().filter(|&&i| i == id).count())
    }

    fn segmenter() -> BoxSegmenter {
        BoxSegmenter::new(&Config::default())
    }

    /// A chair back (two posts and two rails) 2 m away before the wall: the wall shows
    /// through it, more of it than the chair in the box, and fills the box as the chair does.
    /// The mask is the chair, not the wall.
    #[test]
    fn the_mask_is_the_object_not_the_wall_behind_it() {
        let brown = [110, 70, 35];
        let parts = [
            Part(aabb([2.0, -0.3, 0.6], [2.05, -0.24, 1.3]), 1, brown),
            Part(aabb([2.0, 0.24, 0.6], [2.05, 0.3, 1.3]), 1, brown),
            Part(aabb([2.0, -0.3, 1.22], [2.05, 0.3, 1.3]), 1, brown),
            Part(aabb([2.0, -0.3, 0.6], [2.05, 0.3, 0.66]), 1, brown),
        ];
        let (frame, ids) = view(&parts, Mat3::IDENTITY);
        let b = box_of(&ids, 1, "chair", 1.0);
        let r = Rect::of(b.box_px, 160, 120).expect("in the image");
        let (_, chair) = hits(&[], &ids, 1);
        assert!(chair * 2 < r.area(), "the wall is most of the box");
        let d = segmenter().segment(&frame, std::slice::from_ref(&b));
        assert_eq!(d.len(), 1);
        let (inside, all) = hits(&d[0].mask, &ids, 1);
        assert_eq!(inside, d[0].mask.len(), "no wall pixel");
        assert!(inside * 10 >= all * 9, "{inside} of {all} chair pixels");
        assert!(d[0].mask.windows(2).all(|p| p[0] < p[1]), "ascending");
        assert_eq!(d[0].captions, ["brown chair", "chair"]);
        assert_eq!((d[0].confidence, d[0].source_id.as_deref()), (0.8, None));
    }

    /// A table (1.2 m wide, 0.7 m high, on the floor) behind a post 0.3 m wide that stands
    /// before the middle of it, from the floor to above the table: the mask is the table,
    /// without the post, and without the floor around the table's foot.
    #[test]
    fn an_occluder_in_front_and_the_floor_are_not_the_object() {
        let parts = [
            Part(aabb([2.5, -0.6, 0.0], [3.0, 0.6, 0.7]), 1, [150, 90, 40]),
            Part(aabb([1.5, -0.15, 0.0], [1.6, 0.15, 1.1]), 2, [40, 40, 160]),
        ];
        let (frame, ids) = view(&parts, Mat3::IDENTITY);
        let table = box_of(&ids, 1, "dining table", 3.0);
        let d = segmenter().segment(&frame, std::slice::from_ref(&table));
        assert_eq!(d.len(), 1);
        let mask = &d[0].mask;
        let (inside, all) = hits(mask, &ids, 1);
        assert_eq!(hits(mask, &ids, 2).0, 0, "no pixel of the post");
        assert_eq!(inside, mask.len(), "no floor or wall pixel");
        // The bottom 5 cm of 70 cm are cut with the floor.
        assert!(inside * 10 >= all * 8, "{inside} of {all} table pixels");
        // The box holds floor, and the post at its centre, that a mask could have taken.
        let r = Rect::of(table.box_px, 160, 120).expect("in the image");
        let centre = (r.v0 + r.v1) / 2 * 160 + (r.u0 + r.u1) / 2;
        assert_eq!(ids[centre], 2, "the post hides the box's centre");
    }

    /// The same table and post in a world whose up is −y (as the Kinect sample's is about):
    /// with `world_up = [0, -1, 0]` the floor is cut as before; taking z for up it is not.
    #[test]
    fn the_floor_is_found_along_the_configured_up() {
        let parts = [Part(
            aabb([2.5, -0.6, 0.0], [3.0, 0.6, 0.7]),
            1,
            [150, 90, 40],
        )];
        // z → −y: the floor is the plane y = 0, up is −y.
        let turn = Mat3::from_rotation_x(std::f32::consts::FRAC_PI_2);
        assert!((turn * Vec3::Z + Vec3::Y).length() < 1e-6);
        let (frame, ids) = view(&parts, turn);
        let table = box_of(&ids, 1, "table", 3.0);
        let mut cfg = Config::default();
        cfg.mapping.world_up = [0.0, -1.0, 0.0];
        let d = BoxSegmenter::new(&cfg).segment(&frame, std::slice::from_ref(&table));
        let (inside, _) = hits(&d[0].mask, &ids, 1);
        assert_eq!(inside, d[0].mask.len(), "no floor pixel");
        let wrong = segmenter().segment(&frame, std::slice::from_ref(&table));
        let (inside, _) = hits(&wrong[0].mask, &ids, 1);
        assert!(
            inside < wrong[0].mask.len(),
            "with z for up, the floor joins the table"
        );
    }

    /// A box over depth holes (0 and NaN) gives no detection; the other box still does, and
    /// boxes outside the image, inverted or not finite give none and do not panic.
    #[test]
    fn boxes_without_depth_or_pixels_give_no_detection() {
        let parts = [
            Part(aabb([2.0, -0.6, 0.8], [2.4, -0.2, 1.2]), 1, [200, 20, 20]),
            Part(aabb([2.0, 0.2, 0.8], [2.4, 0.6, 1.2]), 2, [20, 160, 40]),
        ];
        let (mut frame, ids) = view(&parts, Mat3::IDENTITY);
        let boxes = [box_of(&ids, 1, "cup", 1.0), box_of(&ids, 2, "bowl", 1.0)];
        let r = Rect::of(boxes[1].box_px, 160, 120).expect("in the image");
        let mut depth = frame.depth_m.to_vec();
        for v in r.v0..r.v1 {
            for u in r.u0..r.u1 {
                depth[v * 160 + u] = if u % 2 == 0 { 0.0 } else { f32::NAN };
            }
        }
        frame.depth_m = depth.into();
        let mut all = boxes.to_vec();
        for box_px in [
            [200.0, 10.0, 220.0, 30.0],
            [50.0, 50.0, 40.0, 40.0],
            [f32::NAN, 0.0, 10.0, 10.0],
            [0.0, 0.0, f32::INFINITY, 10.0],
        ] {
            all.push(BoxDetection {
                class: "ghost".into(),
                score: f32::NAN,
                box_px,
            });
        }
        let d = segmenter().segment(&frame, &all);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].captions, ["red cup", "cup"]);
        // A frame whose depth does not fit its camera gives nothing.
        frame.depth_m = vec![1.0; 10].into();
        assert!(segmenter().segment(&frame, &all).is_empty());
    }

    /// A red box in a grey-and-white room is a "red" one; a few pixels of another colour
    /// (a white label on it) do not change the word.
    #[test]
    fn the_caption_names_the_colour_most_pixels_have() {
        let parts = [
            Part(aabb([2.0, -0.2, 0.8], [2.4, 0.2, 1.2]), 1, [190, 25, 30]),
            Part(
                aabb([1.99, -0.05, 0.95], [2.0, 0.05, 1.05]),
                1,
                [250, 250, 250],
            ),
        ];
        let (frame, ids) = view(&parts, Mat3::IDENTITY);
        let b = box_of(&ids, 1, "storage box", 2.0);
        let d = segmenter().segment(&frame, &[b]);
        assert_eq!(d[0].captions, ["red storage box", "storage box"]);
        let white = d[0]
            .mask
            .iter()
            .filter(|&&p| frame.rgb[p as usize] == [250, 250, 250])
            .count();
        assert!(white > 0, "the label is in the mask");
    }

    /// A cup standing on a table touches it in depth: each pixel the two masks would share
    /// goes to the cup's (smaller) box, so the masks do not overlap and the table's has no
    /// cup pixel.
    #[test]
    fn a_pixel_two_masks_claim_goes_to_the_smaller_box() {
        let parts = [
            Part(aabb([2.0, -0.6, 0.0], [2.6, 0.6, 0.7]), 1, [150, 90, 40]),
            Part(aabb([2.1, -0.1, 0.7], [2.2, 0.1, 0.95]), 2, [20, 20, 200]),
        ];
        let (frame, ids) = view(&parts, Mat3::IDENTITY);
        let boxes = [box_of(&ids, 1, "table", 1.0), box_of(&ids, 2, "cup", 1.0)];
        let d = segmenter().segment(&frame, &boxes);
        assert_eq!(d.len(), 2);
        let (table, cup) = (&d[0].mask, &d[1].mask);
        assert!(
            cup.iter().all(|p| table.binary_search(p).is_err()),
            "no overlap"
        );
        assert_eq!(hits(table, &ids, 2).0, 0);
        let (inside, all) = hits(cup, &ids, 2);
        assert_eq!(inside, all, "the whole cup");
        assert_eq!(d[1].captions[0], "blue cup");
    }

    struct Fixed(Result<Vec<BoxDetection>, String>);

    impl ObjectDetector for Fixed {
        fn detect(&self, image: RgbImageRef<'_>) -> Result<Vec<BoxDetection>, DetectorError> {
            assert_eq!(image.pixels.len(), (image.width * image.height) as usize);
            self.0.clone().map_err(DetectorError::Model)
        }
    }

    /// The detector's boxes become masks; its failure is an error naming the frame.
    #[test]
    fn a_detector_segmenter_runs_the_detector_then_the_boxes() {
        let parts = [Part(
            aabb([2.0, -0.2, 0.8], [2.4, 0.2, 1.2]),
            1,
            [190, 25, 30],
        )];
        let (frame, ids) = view(&parts, Mat3::IDENTITY);
        let b = box_of(&ids, 1, "box", 1.0);
        let cfg = Config::default();
        let mut ok = DetectorSegmenter::new(Fixed(Ok(vec![b.clone()])), &cfg);
        let d = ok.segment(3, &frame).expect("detects");
        assert_eq!(d, segmenter().segment(&frame, &[b]));
        let mut failing = DetectorSegmenter::new(Fixed(Err("out of memory".into())), &cfg);
        let err = failing.segment(7, &frame).expect_err("fails");
        assert!(matches!(err, SegmentError::Detector { frame: 7, .. }));
        assert_eq!(err.to_string(), "frame 7: detector: out of memory");
    }
}
