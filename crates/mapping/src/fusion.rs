//! Fusion: posed RGB-D frames and their detections → an open-vocabulary instance map
//! (ConceptGraphs' association and merging, DESIGN.md "Instance map").
//!
//! For each detection: back-project the mask's valid depth pixels into the world, voxel-
//! downsample, keep DBSCAN's largest cluster, and drop it when too small (or its mask too
//! large). It is then compared with the objects that existed when the frame arrived:
//! `spatial` = the share of its points within one voxel of the object's, `appearance` = CLIP
//! cosine when both have CLIP features, else the SBERT cosine of their captions. It joins the
//! best object when `spatial + appearance` exceeds the threshold, else becomes a new object.
//! Every few frames objects are denoised and near-duplicates merged; at the end objects seen
//! too few times are dropped. Pixels outside the detections give the structure points: floor
//! (horizontal, at the floor level) and walls (vertical).
//!
//! Pure: no I/O; encoders run before (see [`crate::pipeline`]).

use std::cell::OnceCell;
use std::collections::BTreeMap;

use glam::Vec3;
use oon_config::MappingConfig;
use oon_core::protocol::{PixelHistogram, seen_colour};
use oon_core::{Embedding, cosine, normalize};
use oon_geom::{Aabb, Dbscan, DepthToWorld, Obb, VoxelSet, voxel::voxel_downsample};

use crate::{CaptionCount, Detection, InstanceMap, MapObject, RgbdFrame};

/// A detection with its encoded features, ready to fuse.
#[derive(Debug, Clone, PartialEq)]
pub struct FeaturedDetection {
    /// The detection.
    pub detection: Detection,
    /// SBERT feature of its first caption (unit length).
    pub text_feature: Embedding,
    /// CLIP feature of its image crop (unit length), when an image encoder ran.
    pub clip_feature: Option<Embedding>,
}

/// Why a frame cannot be fused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FusionError {
    /// Depth or colour does not have one value per pixel of the intrinsics.
    #[error("frame has {depth} depth values and {rgb} colours for a {width}×{height} camera")]
    FrameSize {
        /// Depth values.
        depth: usize,
        /// Colour values.
        rgb: usize,
        /// Camera width.
        width: u32,
        /// Camera height.
        height: u32,
    },
    /// A mask names a pixel outside the image.
    #[error("detection {detection} has pixel {pixel}, outside the {pixels}-pixel image")]
    MaskOutside {
        /// Index of the detection in the frame.
        detection: usize,
        /// The pixel.
        pixel: u32,
        /// Pixels in the image.
        pixels: usize,
    },
}

/// What happened to one frame's detections.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Detections given.
    pub detections: usize,
    /// Dropped: mask larger than `max_mask_fraction` of the image.
    pub too_large: usize,
    /// Dropped: fewer than `min_points` points after denoising.
    pub too_small: usize,
    /// Joined an existing object.
    pub associated: usize,
    /// Started a new object.
    pub created: usize,
    /// Mask pixels without a usable depth (NaN, 0, out of range).
    pub invalid_depth_pixels: usize,
}

impl std::ops::AddAssign for FrameStats {
    fn add_assign(&mut self, o: Self) {
        self.detections += o.detections;
        self.too_large += o.too_large;
        self.too_small += o.too_small;
        self.associated += o.associated;
        self.created += o.created;
        self.invalid_depth_pixels += o.invalid_depth_pixels;
    }
}

/// One object being built.
#[derive(Debug, Clone)]
struct Track {
    /// One point per occupied voxel.
    points_in_world: Vec<Vec3>,
    /// The voxels of `points_in_world`, made when first needed (an object of one frame that
    /// nothing overlaps never needs them).
    voxels: OnceCell<VoxelSet>,
    voxel_m: f32,
    aabb: Aabb,
    captions: Vec<CaptionCount>,
    text_sum: Vec<f32>,
    text_feature: Vec<f32>,
    clip_sum: Option<Vec<f32>>,
    clip_feature: Option<Vec<f32>>,
    detections: u32,
    depth_sum: f64,
    last_seen_s: f64,
    sources: BTreeMap<String, u32>,
    /// Sum of the horizontal unit directions from the camera to the object, one per
    /// detection: where it was seen from.
    view_sum: Vec3,
    /// The colour of each view that had one ([`oon_core::protocol::seen_colour`]).
    colours: Vec<[f32; 3]>,
    /// Index of the detection that started it, in its frame.
    first_detection: usize,
    /// Changed since it was last denoised.
    dirty: bool,
}

/// How one detection saw its object: the mean depth, the horizontal direction from the
/// camera, and the white-balanced colour.
type Seen = (f32, Vec3, Option<[f32; 3]>);

/// A detection's share of its points within one voxel of `t`'s.
fn spatial(t: &Track, points: &[Vec3]) -> f32 {
    t.voxels().overlap_ratio(points)
}

fn aabb_touch(a: &Aabb, b: &Aabb, margin: f32) -> bool {
    (a.min - Vec3::splat(margin)).cmple(b.max).all()
        && (b.min - Vec3::splat(margin)).cmple(a.max).all()
}

fn unit(v: &[f32]) -> Vec<f32> {
    let mut u = v.to_vec();
    normalize(&mut u);
    u
}

fn add_into(sum: &mut [f32], v: &[f32]) {
    for (s, x) in sum.iter_mut().zip(v) {
        *s += x;
    }
}

impl Track {
    fn new(
        points_in_world: Vec<Vec3>,
        aabb: Aabb,
        d: &FeaturedDetection,
        (depth, view, colour): Seen,
        t: f64,
        voxel_m: f32,
        first_detection: usize,
    ) -> Self {
        let mut track = Self {
            voxels: OnceCell::new(),
            voxel_m,
            points_in_world,
            aabb,
            captions: Vec::new(),
            text_sum: d.text_feature.clone(),
            text_feature: unit(&d.text_feature),
            clip_sum: d.clip_feature.clone(),
            clip_feature: d.clip_feature.as_deref().map(unit),
            detections: 1,
            depth_sum: f64::from(depth),
            last_seen_s: t,
            sources: BTreeMap::new(),
            view_sum: view,
            colours: colour.into_iter().collect(),
            first_detection,
            dirty: true,
        };
        track.add_labels(&d.detection, 1);
        track
    }

    fn add_labels(&mut self, d: &Detection, n: u32) {
        for c in &d.captions {
            match self.captions.iter_mut().find(|x| x.text == *c) {
                Some(x) => x.count += n,
                None => self.captions.push(CaptionCount {
                    text: c.clone(),
                    count: n,
                }),
            }
        }
        if let Some(s) = &d.source_id {
            *self.sources.entry(s.clone()).or_default() += n;
        }
    }

    fn voxels(&self) -> &VoxelSet {
        self.voxels.get_or_init(|| self.voxels_of_points())
    }

    fn voxels_of_points(&self) -> VoxelSet {
        VoxelSet::from_points(&self.points_in_world, self.voxel_m)
    }

    /// Keeps the points `points` that fall in voxels it does not occupy yet.
    fn add_points(&mut self, points: &[Vec3]) {
        let mut voxels = self
            .voxels
            .take()
            .unwrap_or_else(|| self.voxels_of_points());
        for p in points {
            if voxels.insert(*p) {
                self.points_in_world.push(*p);
            }
        }
        self.voxels = voxels.into();
        if let Some(a) = Aabb::from_points(&self.points_in_world) {
            self.aabb = a;
        }
        self.dirty = true;
    }

    fn absorb(
        &mut self,
        points: &[Vec3],
        d: &FeaturedDetection,
        (depth, view, colour): Seen,
        t: f64,
    ) {
        self.add_points(points);
        self.view_sum += view;
        self.colours.extend(colour);
        add_into(&mut self.text_sum, &d.text_feature);
        self.text_feature = unit(&self.text_sum);
        match (&mut self.clip_sum, &d.clip_feature) {
            (Some(sum), Some(f)) => {
                add_into(sum, f);
                self.clip_feature = Some(unit(sum));
            }
            (None, Some(f)) => {
                self.clip_sum = Some(f.clone());
                self.clip_feature = Some(unit(f));
            }
            _ => {}
        }
        self.detections += 1;
        self.depth_sum += f64::from(depth);
        self.last_seen_s = self.last_seen_s.max(t);
        self.add_labels(&d.detection, 1);
    }

    fn merge(&mut self, other: Track) {
        self.add_points(&other.points_in_world);
        add_into(&mut self.text_sum, &other.text_sum);
        self.text_feature = unit(&self.text_sum);
        match (&mut self.clip_sum, other.clip_sum) {
            (Some(sum), Some(f)) => add_into(sum, &f),
            (s @ None, Some(f)) => *s = Some(f),
            _ => {}
        }
        self.clip_feature = self.clip_sum.as_deref().map(unit);
        self.detections += other.detections;
        self.view_sum += other.view_sum;
        self.depth_sum += other.depth_sum;
        self.colours.extend(other.colours);
        self.last_seen_s = self.last_seen_s.max(other.last_seen_s);
        for c in other.captions {
            match self.captions.iter_mut().find(|x| x.text == c.text) {
                Some(x) => x.count += c.count,
                None => self.captions.push(c),
            }
        }
        for (s, n) in other.sources {
            *self.sources.entry(s).or_default() += n;
        }
    }

    /// The per-channel median of its views' colours: a close-up, whose frame holds little
    /// but the object and its carrier, is balanced against no true white, and one view alone
    /// can be far off.
    fn colour(&self) -> Option<[f32; 3]> {
        if self.colours.is_empty() {
            return None;
        }
        let mut out = [0.0; 3];
        for (ch, o) in out.iter_mut().enumerate() {
            let mut v: Vec<f32> = self.colours.iter().map(|c| c[ch]).collect();
            v.sort_by(f32::total_cmp);
            *o = v[v.len() / 2];
        }
        Some(out)
    }

    /// Appearance similarity: CLIP when both have it, else the captions' SBERT features.
    fn appearance(&self, text: &[f32], clip: Option<&[f32]>) -> f32 {
        match (&self.clip_feature, clip) {
            (Some(a), Some(b)) => cosine(a, b),
            _ => cosine(&self.text_feature, text),
        }
    }
}

/// The fusion state: objects so far and the structure points.
pub struct Fusion {
    cfg: MappingConfig,
    up: Vec3,
    tracks: Vec<Track>,
    frames: usize,
    dbscan: Dbscan,
    horizontal: (VoxelSet, Vec<Vec3>),
    vertical: (VoxelSet, Vec<Vec3>),
    camera_heights: Vec<f32>,
    stats: FrameStats,
    /// Whether floor (horizontal) points are kept: a one-frame observation needs only the
    /// walls (to extend furniture seen from one side back to them).
    keep_floor: bool,
    /// A one-frame observation's frame and the pixels its detections cover, kept instead of
    /// its structure points: the walls are found only if some object needs them (the last
    /// frame only: for fusing one frame).
    deferred_walls: Option<(RgbdFrame, Vec<bool>)>,
    /// Whether [`Fusion::fuse`] defers the structure points so.
    defer_walls: bool,
    /// Detections too small to be objects alone (fewer than `min_points` points), pooled
    /// with the ones like them (overlapping, alike) over frames, each with its evidence (the
    /// points of its detections, summed) and the frame it last grew in.
    fragments: Vec<(Track, usize, usize)>,
    /// Whether fragments that did not grow in the last `merge_every_frames` frames are let
    /// go of ([`Fusion::keeping_fragments`]).
    forget_fragments: bool,
}

impl Fusion {
    /// An empty map with these parameters (validated by the config's `validate`).
    pub fn new(cfg: &MappingConfig) -> Self {
        let up = Vec3::from_array(cfg.world_up).normalize_or(Vec3::Z);
        Self {
            cfg: cfg.clone(),
            up,
            tracks: Vec::new(),
            frames: 0,
            dbscan: Dbscan::new(cfg.dbscan_eps_m, cfg.dbscan_min_points),
            horizontal: (VoxelSet::new(cfg.structure_voxel_m), Vec::new()),
            vertical: (VoxelSet::new(cfg.structure_voxel_m), Vec::new()),
            camera_heights: Vec::new(),
            stats: FrameStats::default(),
            keep_floor: true,
            forget_fragments: true,
            deferred_walls: None,
            defer_walls: false,
            fragments: Vec::new(),
        }
    }

    /// Objects so far (before the final filter).
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// Whether there is no object yet.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// Totals over all frames so far.
    pub fn stats(&self) -> FrameStats {
        self.stats
    }

    /// The world points of one detection: back-projected valid depth of its mask, voxel-
    /// downsampled and denoised; with the mean depth of its valid pixels and the count of
    /// invalid ones.
    fn detection_points(&self, frame: &RgbdFrame, mask: &[u32]) -> (Vec<Vec3>, f32, usize) {
        let to_world = DepthToWorld::new(&frame.intrinsics, &frame.world_from_camera);
        let (lo, hi) = (self.cfg.depth_min_m, self.cfg.depth_max_m);
        let mut points = Vec::with_capacity(mask.len());
        let (mut sum, mut invalid) = (0f64, 0usize);
        // The pixel's row, found by a division only when the mask (ascending) enters another.
        let w = frame.intrinsics.width.max(1);
        let (mut v, mut row_start) = (0u32, 0u32);
        for &p in mask {
            let z = frame.depth_m[p as usize];
            if !(z.is_finite() && z >= lo && z <= hi && z > 0.0) {
                invalid += 1;
                continue;
            }
            if p < row_start || p - row_start >= w {
                v = p / w;
                row_start = v * w;
            }
            sum += f64::from(z);
            points.push(to_world.point_in_world(p - row_start, v, z));
        }
        let mean = if points.is_empty() {
            0.0
        } else {
            (sum / points.len() as f64) as f32
        };
        let mut points = voxel_downsample(&points, self.cfg.voxel_m);
        if points.len() >= self.cfg.min_points {
            points = self.dbscan.largest_cluster(&points);
        }
        (points, mean, invalid)
    }

    /// Fuses one frame and its detections.
    pub fn fuse(
        &mut self,
        frame: &RgbdFrame,
        detections: &[FeaturedDetection],
    ) -> Result<FrameStats, FusionError> {
        let k = &frame.intrinsics;
        let n = k.pixel_count();
        if frame.depth_m.len() != n || frame.rgb.len() != n {
            return Err(FusionError::FrameSize {
                depth: frame.depth_m.len(),
                rgb: frame.rgb.len(),
                width: k.width,
                height: k.height,
            });
        }
        for (i, d) in detections.iter().enumerate() {
            if let Some(&p) = d.detection.mask.iter().find(|&&p| p as usize >= n) {
                return Err(FusionError::MaskOutside {
                    detection: i,
                    pixel: p,
                    pixels: n,
                });
            }
        }
        let mut stats = FrameStats {
            detections: detections.len(),
            ..FrameStats::default()
        };
        let existing = self.tracks.len();
        let mut covered = vec![false; n];
        let voxel = self.cfg.voxel_m;
        let histogram = (!detections.is_empty()).then(|| PixelHistogram::new(&frame.rgb));
        for (di, d) in detections.iter().enumerate() {
            let mask = &d.detection.mask;
            if mask.len() as f32 > self.cfg.max_mask_fraction * n as f32 {
                stats.too_large += 1;
                continue; // a wall- or floor-sized mask: its pixels stay structure
            }
            for &p in mask {
                covered[p as usize] = true;
            }
            let (points, depth, invalid) = self.detection_points(frame, mask);
            stats.invalid_depth_pixels += invalid;
            let Some(aabb) = Aabb::from_points(&points) else {
                stats.too_small += 1;
                continue;
            };
            let view = self.view_direction(frame, &points);
            let colour = self.view_colour(&frame.rgb, mask, histogram.as_ref());
            let small = points.len() < self.cfg.min_points;
            let best = self.tracks[..existing]
                .iter()
                .enumerate()
                .filter(|(_, t)| aabb_touch(&t.aabb, &aabb, voxel))
                .filter_map(|(i, t)| {
                    let s = spatial(t, &points);
                    (s > 0.0).then(|| {
                        let a = t.appearance(&d.text_feature, d.clip_feature.as_deref());
                        (i, s + a)
                    })
                })
                .filter(|(_, score)| *score > self.cfg.association_threshold)
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)));
            match best {
                Some((i, _)) => {
                    self.tracks[i].absorb(&points, d, (depth, view, colour), frame.time_s);
                    stats.associated += 1;
                }
                // Too small to start an object alone: pooled with others like it.
                None if small => {
                    stats.too_small += 1;
                    if let Some(t) =
                        self.pool_fragment(points, aabb, d, (depth, view, colour), frame.time_s, di)
                    {
                        self.tracks.push(t);
                        stats.created += 1;
                    }
                }
                None => {
                    self.tracks.push(Track::new(
                        points,
                        aabb,
                        d,
                        (depth, view, colour),
                        frame.time_s,
                        voxel,
                        di,
                    ));
                    stats.created += 1;
                }
            }
        }
        if self.defer_walls {
            self.deferred_walls = Some((frame.clone(), covered));
        } else {
            self.add_structure(frame, &covered);
        }
        self.frames += 1;
        if self.frames.is_multiple_of(self.cfg.merge_every_frames) {
            self.denoise_and_merge();
        }
        self.stats += stats;
        Ok(stats)
    }

    /// Floor and wall points from the pixels no detection covers (see [`structure_samples`]),
    /// one per structure voxel.
    fn add_structure(&mut self, frame: &RgbdFrame, covered: &[bool]) {
        self.camera_heights
            .push(frame.world_from_camera.translation.dot(self.up));
        let keep_floor = self.keep_floor;
        let (horizontal, vertical) = (&mut self.horizontal, &mut self.vertical);
        structure_samples(&self.cfg, self.up, frame, covered, |p, is_floor| {
            let (set, points) = if is_floor {
                if !keep_floor {
                    return;
                }
                (&mut horizontal.0, &mut horizontal.1)
            } else {
                (&mut vertical.0, &mut vertical.1)
            };
            if set.insert(p) {
                points.push(p);
            }
        });
    }

    /// The wall points: those fused so far, or a deferred frame's (the same points
    /// [`Fusion::add_structure`] would have kept).
    fn wall_points(&self) -> std::borrow::Cow<'_, [Vec3]> {
        let Some((frame, covered)) = &self.deferred_walls else {
            return std::borrow::Cow::Borrowed(&self.vertical.1);
        };
        let (mut set, mut points) = (VoxelSet::new(self.cfg.structure_voxel_m), Vec::new());
        structure_samples(&self.cfg, self.up, frame, covered, |p, is_floor| {
            if !is_floor && set.insert(p) {
                points.push(p);
            }
        });
        std::borrow::Cow::Owned(points)
    }

    /// Pools a detection too small to be an object alone with the fragments like it — whose
    /// points it overlaps within a voxel and whose captions' SBERT feature is within
    /// `merge_text_similarity` of its own — and returns the pooled fragment as an object
    /// once the points of its detections, summed, reach `min_points` over two frames or more:
    /// a pen seen in five frames is as much evidence as a mug seen in one, though its own
    /// voxels never reach the mug's.
    fn pool_fragment(
        &mut self,
        points: Vec<Vec3>,
        aabb: Aabb,
        d: &FeaturedDetection,
        seen: Seen,
        t: f64,
        di: usize,
    ) -> Option<Track> {
        if !self.cfg.pool_small {
            return None;
        }
        let voxel = self.cfg.voxel_m;
        let n = points.len();
        let frame = self.frames;
        let alike = self.fragments.iter().position(|(f, _, last)| {
            *last != frame
                && aabb_touch(&f.aabb, &aabb, voxel)
                && spatial(f, &points) > 0.0
                && f.appearance(&d.text_feature, d.clip_feature.as_deref())
                    > self.cfg.merge_text_similarity
        });
        match alike {
            Some(i) => {
                let (f, evidence, last) = &mut self.fragments[i];
                f.absorb(&points, d, seen, t);
                *evidence += n;
                *last = frame;
                (*evidence >= self.cfg.min_points).then(|| self.fragments.swap_remove(i).0)
            }
            None => {
                self.fragments
                    .push((Track::new(points, aabb, d, seen, t, voxel, di), n, frame));
                None
            }
        }
    }

    /// This pool, keeping every fragment however long ago it last grew: for pooling a
    /// navigation goal's visits ([`Fusion::pool`]), where the frames of two visits to one
    /// carrier may be many frames apart.
    pub fn keeping_fragments(mut self) -> Self {
        self.forget_fragments = false;
        self
    }

    /// Lets go of the fragments that did not grow in the last `merge_every_frames` frames.
    fn forget_stale_fragments(&mut self) {
        if !self.forget_fragments {
            return;
        }
        let horizon = self.frames.saturating_sub(self.cfg.merge_every_frames);
        self.fragments.retain(|f| f.2 >= horizon);
    }

    /// The white-balanced colour of the detection `mask` in the picture `rgb`
    /// ([`seen_colour`], `histogram` the picture's), if it reads its surface: no channel
    /// brighter than `colour_brightest` times the frame's white.
    fn view_colour(
        &self,
        rgb: &[[u8; 3]],
        mask: &[u32],
        histogram: Option<&PixelHistogram>,
    ) -> Option<[f32; 3]> {
        seen_colour(rgb, mask, self.cfg.colour_white_quantile, histogram)
            .filter(|c| c.iter().all(|&v| v <= self.cfg.colour_brightest))
    }

    /// The horizontal unit direction from the camera of `frame` to the centre of `points`
    /// (not empty): where an object was seen from.
    fn view_direction(&self, frame: &RgbdFrame, points: &[Vec3]) -> Vec3 {
        let centre = points.iter().copied().sum::<Vec3>() / points.len() as f32;
        let to_object = centre - frame.world_from_camera.translation;
        (to_object - self.up * to_object.dot(self.up)).normalize_or_zero()
    }

    /// Denoises the objects that changed, then merges pairs that overlap and look alike.
    fn denoise_and_merge(&mut self) {
        self.forget_stale_fragments();
        for t in self.tracks.iter_mut().filter(|t| t.dirty) {
            let kept = self.dbscan.largest_cluster(&t.points_in_world);
            if !kept.is_empty() && kept.len() < t.points_in_world.len() {
                t.voxels = OnceCell::new();
                t.points_in_world = kept;
                if let Some(a) = Aabb::from_points(&t.points_in_world) {
                    t.aabb = a;
                }
            }
            t.dirty = false;
        }
        let mut i = 0;
        while i < self.tracks.len() {
            let mut j = i + 1;
            while j < self.tracks.len() {
                if self.should_merge(i, j) {
                    let other = self.tracks.remove(j);
                    self.tracks[i].merge(other);
                } else {
                    j += 1;
                }
            }
            i += 1;
        }
    }

    fn should_merge(&self, i: usize, j: usize) -> bool {
        let (a, b) = (&self.tracks[i], &self.tracks[j]);
        if !aabb_touch(&a.aabb, &b.aabb, self.cfg.voxel_m) {
            return false;
        }
        let (small, large) = if a.points_in_world.len() <= b.points_in_world.len() {
            (a, b)
        } else {
            (b, a)
        };
        if spatial(large, &small.points_in_world) <= self.cfg.merge_overlap {
            return false;
        }
        if let (Some(x), Some(y)) = (&a.clip_feature, &b.clip_feature)
            && cosine(x, y) <= self.cfg.merge_visual_similarity
        {
            return false;
        }
        cosine(&a.text_feature, &b.text_feature) > self.cfg.merge_text_similarity
    }

    /// The floor level: the most populated height bin of the horizontal points below the
    /// mean camera height (the ceiling is above it), or `None` without horizontal points.
    fn floor_level(&self) -> Option<f32> {
        let cam = if self.camera_heights.is_empty() {
            f32::INFINITY
        } else {
            self.camera_heights.iter().sum::<f32>() / self.camera_heights.len() as f32
        };
        floor_bin(
            self.horizontal.1.iter().map(|p| p.dot(self.up)),
            cam,
            self.cfg.floor_tolerance_m,
        )
    }

    /// Final denoise and merge, then the map: objects with at least `min_detections`
    /// detections, points capped, captions most frequent first; floor and wall points.
    pub fn finish(self, source: &str) -> InstanceMap {
        self.finish_with_origins(source, true).0
    }

    /// The objects one frame shows on its own (what the robot sees at one moment, for
    /// adapting the graph), each with the index of the detection it came from: every kept
    /// detection is its own object (two are joined only when they overlap and look alike,
    /// as in [`Fusion::finish`]), with no minimum number of detections.
    pub fn observe(
        cfg: &MappingConfig,
        frame: &RgbdFrame,
        detections: &[FeaturedDetection],
    ) -> Result<Vec<(usize, MapObject)>, FusionError> {
        let mut one = cfg.clone();
        one.min_detections = 1;
        one.association_threshold = f32::INFINITY;
        let mut fusion = Fusion::new(&one);
        fusion.keep_floor = false;
        fusion.defer_walls = true;
        fusion.fuse(frame, detections)?;
        // Each detection's points were denoised as it came in: only merging is left.
        let (map, origins) = fusion.finish_with_origins("one frame", false);
        Ok(origins.into_iter().zip(map.objects).collect())
    }

    /// Pools the detections of one more frame that are too small to be objects alone (see
    /// [`Fusion::fuse`]) with the earlier frames' — one visit's, for a robot looking at a
    /// carrier from several headings — and returns the pooled fragments that became objects
    /// in this frame, each with the index of this frame's detection that completed it.
    /// Detections big enough alone, or with a mask outside the frame, are left out.
    pub fn pool(
        &mut self,
        frame: &RgbdFrame,
        detections: &[FeaturedDetection],
    ) -> Vec<(usize, MapObject)> {
        let n = frame.intrinsics.pixel_count();
        let mut promoted = Vec::new();
        let mut histogram: Option<PixelHistogram> = None;
        for (di, d) in detections.iter().enumerate() {
            let mask = &d.detection.mask;
            if frame.depth_m.len() != n
                || mask.iter().any(|&p| p as usize >= n)
                || mask.len() as f32 > self.cfg.max_mask_fraction * n as f32
            {
                continue;
            }
            let (points, depth, _) = self.detection_points(frame, mask);
            if points.len() >= self.cfg.min_points {
                continue;
            }
            let Some(aabb) = Aabb::from_points(&points) else {
                continue;
            };
            let view = self.view_direction(frame, &points);
            let colour = if frame.rgb.len() == n {
                let h = histogram.get_or_insert_with(|| PixelHistogram::new(&frame.rgb));
                self.view_colour(&frame.rgb, mask, Some(h))
            } else {
                None
            };
            if let Some(mut t) =
                self.pool_fragment(points, aabb, d, (depth, view, colour), frame.time_s, di)
            {
                t.first_detection = di;
                promoted.push(t);
            }
        }
        self.frames += 1;
        if self.frames.is_multiple_of(self.cfg.merge_every_frames) {
            self.forget_stale_fragments();
        }
        if promoted.is_empty() {
            return Vec::new();
        }
        let mut one = self.cfg.clone();
        one.min_detections = 1;
        let mut objects = Fusion::new(&one);
        objects.keep_floor = false;
        objects.tracks = promoted;
        let (map, origins) = objects.finish_with_origins("pooled fragments", true);
        origins.into_iter().zip(map.objects).collect()
    }

    /// [`Fusion::finish`], with the first detection (index in its frame) of each object;
    /// `denoise_all` denoises every object again first.
    fn finish_with_origins(mut self, source: &str, denoise_all: bool) -> (InstanceMap, Vec<usize>) {
        let mut origins = Vec::new();
        for t in &mut self.tracks {
            t.dirty = denoise_all;
        }
        self.denoise_and_merge();
        let mut map = InstanceMap::new(source);
        let z_up = self.up.abs_diff_eq(Vec3::Z, 1e-4);
        let floor = self.floor_level();
        // Indexed only when some object is a slab to extend back to a wall.
        let walls = OnceCell::new();
        for t in std::mem::take(&mut self.tracks) {
            if (t.detections as usize) < self.cfg.min_detections {
                continue;
            }
            let colour = t.colour();
            let points = cap_points(
                t.points_in_world,
                self.cfg.voxel_m,
                self.cfg.max_points_per_object,
            );
            let bbox = if z_up {
                Obb::upright_from_points_pca(&points)
            } else {
                Obb::from_points_pca(&points)
            };
            let Some(mut bbox) = bbox else { continue };
            if z_up {
                self.extrude_to_wall(&mut bbox, t.view_sum, &walls);
            }
            let mut captions = t.captions;
            captions.sort_by_key(|c| std::cmp::Reverse(c.count));
            let source_id = t
                .sources
                .iter()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
                .map(|(s, _)| s.clone());
            origins.push(t.first_detection);
            map.objects.push(MapObject {
                id: map.objects.len() as u32,
                points_in_world: points,
                bbox,
                captions,
                text_feature: t.text_feature,
                clip_feature: t.clip_feature,
                detections: t.detections,
                mean_depth_m: (t.depth_sum / f64::from(t.detections.max(1))) as f32,
                last_seen_s: t.last_seen_s,
                source_id,
                colour_rgb: colour,
            });
        }
        if let Some(floor) = floor {
            let tol = self.cfg.floor_tolerance_m;
            map.structure.floor_points_in_world = self
                .horizontal
                .1
                .iter()
                .copied()
                .filter(|p| (p.dot(self.up) - floor).abs() <= tol)
                .collect();
        }
        map.structure.wall_points_in_world = self.vertical.1;
        (map, origins)
    }
}

impl Fusion {
    /// A piece of furniture seen from one side only is a thin slab; when a wall stands not
    /// far behind it (away from where it was seen from), it is taken to reach back to that
    /// wall, as furniture stands against walls. Only upright boxes at least
    /// `extrude_min_height_m` tall and at most `extrude_max_thickness_m` deep along the
    /// viewing direction are extended, by at most `extrude_max_m`, and only when at least
    /// `extrude_wall_min_points` wall points lie behind them within their width (at any
    /// height above their bottom).
    /// `walls` indexes the wall points ([`Fusion::wall_points`]) once it is first needed.
    fn extrude_to_wall(
        &self,
        bbox: &mut Obb,
        view_sum: Vec3,
        walls: &OnceCell<oon_geom::PointIndex>,
    ) {
        let c = &self.cfg;
        let h = bbox.half_extents;
        let dir = Vec3::new(view_sum.x, view_sum.y, 0.0).normalize_or_zero();
        if 2.0 * h.z < c.extrude_min_height_m || dir == Vec3::ZERO {
            return;
        }
        let (ax, ay) = (bbox.rotation * Vec3::X, bbox.rotation * Vec3::Y);
        let (axis, depth_half, width_half, is_x) = if ax.dot(dir).abs() >= ay.dot(dir).abs() {
            (ax * ax.dot(dir).signum(), h.x, h.y, true)
        } else {
            (ay * ay.dot(dir).signum(), h.y, h.x, false)
        };
        if 2.0 * depth_half > c.extrude_max_thickness_m {
            return;
        }
        let walls = walls.get_or_init(|| oon_geom::PointIndex::new(&self.wall_points()));
        if walls.is_empty() {
            return;
        }
        let far = bbox.center + axis * depth_half;
        let lateral = axis.cross(Vec3::Z);
        let (bottom, _) = bbox.z_interval();
        let reach = c.extrude_max_m + width_half + 3.0;
        let mut behind: Vec<f32> = walls
            .within(far, reach)
            .into_iter()
            .filter_map(|i| {
                let p = walls.point(i);
                let t = (p - far).dot(axis);
                // Any height: the wall right behind is hidden by the object itself.
                let inside = (p - bbox.center).dot(lateral).abs() <= width_half && p.z >= bottom;
                (inside && t > 0.0 && t <= c.extrude_max_m).then_some(t)
            })
            .collect();
        if behind.len() < c.extrude_wall_min_points {
            return;
        }
        behind.sort_by(f32::total_cmp);
        // The k-th nearest, so that a few stray points do not stop it short.
        let d = behind[c.extrude_wall_min_points - 1];
        bbox.center += axis * (0.5 * d);
        if is_x {
            bbox.half_extents.x += 0.5 * d;
        } else {
            bbox.half_extents.y += 0.5 * d;
        }
    }
}

/// The floor level from the heights (along up) of horizontal points: the centre of the most
/// populated `bin`-high bin below `camera_height` (the ceiling is above it; the lower bin wins
/// a tie), or `None` without such points.
pub(crate) fn floor_bin(
    heights: impl IntoIterator<Item = f32>,
    camera_height: f32,
    bin: f32,
) -> Option<f32> {
    let mut bins: BTreeMap<i64, usize> = BTreeMap::new();
    for h in heights {
        if h < camera_height {
            *bins.entry((h / bin).floor() as i64).or_default() += 1;
        }
    }
    let (&b, _) = bins.iter().max_by(|x, y| x.1.cmp(y.1).then(y.0.cmp(x.0)))?;
    Some((b as f32 + 0.5) * bin)
}

/// The structure samples of a frame: every `stride`-th pixel no detection covers, with a
/// surface normal from its right and lower neighbours, handed to `each(point, is_floor)`:
/// horizontal surfaces (`true`) and vertical ones (`false`); slanted ones are skipped.
pub(crate) fn structure_samples(
    cfg: &MappingConfig,
    up: Vec3,
    frame: &RgbdFrame,
    covered: &[bool],
    mut each: impl FnMut(Vec3, bool),
) {
    let k = &frame.intrinsics;
    let s = cfg.structure_pixel_stride as usize;
    let (w, h) = (k.width as usize, k.height as usize);
    let (lo, hi) = (cfg.depth_min_m, cfg.depth_max_m);
    let to_world = DepthToWorld::new(k, &frame.world_from_camera);
    let point = |u: usize, v: usize| -> Option<(f32, Vec3)> {
        let i = v * w + u;
        let z = frame.depth_m[i];
        (z.is_finite() && z >= lo && z <= hi && z > 0.0 && !covered[i])
            .then(|| (z, to_world.point_in_world(u as u32, v as u32, z)))
    };
    for v in (0..h.saturating_sub(s)).step_by(s) {
        for u in (0..w.saturating_sub(s)).step_by(s) {
            let (Some((z, p)), Some((zr, pr)), Some((zd, pd))) =
                (point(u, v), point(u + s, v), point(u, v + s))
            else {
                continue;
            };
            // Neighbours on another surface (a depth jump) give no normal.
            let jump = cfg.structure_max_depth_jump * z;
            if (zr - z).abs() > jump || (zd - z).abs() > jump {
                continue;
            }
            let normal = (pr - p).cross(pd - p).normalize_or_zero();
            let c = normal.dot(up).abs();
            if c >= cfg.horizontal_min_cos {
                each(p, true);
            } else if c <= cfg.vertical_max_cos {
                each(p, false);
            }
        }
    }
}

/// At most `cap` points: re-downsampled with voxels growing by a quarter until they fit.
fn cap_points(mut points: Vec<Vec3>, voxel_m: f32, cap: usize) -> Vec<Vec3> {
    let mut v = voxel_m;
    while points.len() > cap {
        v *= 1.25;
        points = voxel_downsample(&points, v);
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat3;
    use oon_geom::{PinholeIntrinsics, Pose};

    const K: PinholeIntrinsics = PinholeIntrinsics {
        width: 160,
        height: 120,
        fx: 100.0,
        fy: 100.0,
        cx: 80.0,
        cy: 60.0,
    };

    /// A tiny ray caster: boxes (id 1, 2, …) on a floor (z = 0) before a wall (x = 4).
    /// Returns the frame and the box id seen at each pixel (0 = floor or wall).
    fn view(camera_in_world: Vec3, boxes: &[Aabb]) -> (RgbdFrame, Vec<u32>) {
        // Looking along +x, level: camera x = world −y, camera y = world −z.
        let rotation = Mat3::from_cols(-Vec3::Y, -Vec3::Z, Vec3::X);
        let pose = Pose::from_rotation_matrix(rotation, camera_in_world).expect("rigid");
        let (mut depth, mut ids) = (Vec::new(), Vec::new());
        for v in 0..K.height {
            for u in 0..K.width {
                let d = rotation * K.pixel_ray(u as f32, v as f32);
                let o = camera_in_world;
                let mut best = (f32::INFINITY, 0u32);
                if d.z < 0.0 {
                    best = best.min_by_t(-o.z / d.z, 0);
                }
                if d.x > 0.0 {
                    best = best.min_by_t((4.0 - o.x) / d.x, 0);
                }
                for (i, b) in boxes.iter().enumerate() {
                    let t1 = (b.min - o) / d;
                    let t2 = (b.max - o) / d;
                    let enter = t1.min(t2).max_element();
                    let exit = t1.max(t2).min_element();
                    if enter <= exit && enter > 0.0 {
                        best = best.min_by_t(enter, i as u32 + 1);
                    }
                }
                depth.push(best.0);
                ids.push(best.1);
            }
        }
        let frame = RgbdFrame {
            intrinsics: K,
            world_from_camera: pose,
            rgb: vec![[128, 128, 128]; depth.len()].into(),
            depth_m: depth.into(),
            time_s: camera_in_world.y as f64,
        };
        (frame, ids)
    }

    trait MinByT {
        fn min_by_t(self, t: f32, id: u32) -> Self;
    }
    impl MinByT for (f32, u32) {
        fn min_by_t(self, t: f32, id: u32) -> Self {
            if t > 0.0 && t < self.0 { (t, id) } else { self }
        }
    }

    fn boxes() -> Vec<Aabb> {
        vec![
            Aabb {
                min: Vec3::new(2.0, -0.4, 0.0),
                max: Vec3::new(2.3, -0.1, 0.3),
            },
            Aabb {
                min: Vec3::new(2.0, 0.2, 0.0),
                max: Vec3::new(2.3, 0.5, 0.3),
            },
        ]
    }

    fn feature(i: usize) -> Vec<f32> {
        let mut f = vec![0.0; 4];
        f[i] = 1.0;
        f
    }

    /// Detections of the boxes in view, captioned and featured by `captions[id − 1]`.
    fn detections(ids: &[u32], captions: &[(&str, usize)]) -> Vec<FeaturedDetection> {
        (1..=captions.len() as u32)
            .map(|id| {
                let (caption, f) = captions[id as usize - 1];
                FeaturedDetection {
                    detection: Detection {
                        mask: (0..ids.len() as u32)
                            .filter(|&p| ids[p as usize] == id)
                            .collect(),
                        captions: vec![caption.to_owned()],
                        confidence: 1.0,
                        source_id: Some(format!("box{id}")),
                    },
                    text_feature: feature(f),
                    clip_feature: None,
                }
            })
            .collect()
    }

    #[test]
    fn an_object_keeps_the_median_colour_of_its_views_white_balanced() {
        // Box 1 looks red in two views and blue in one, the closest (the walls and floor are
        // gray 128, the frames' white): the median of the views.
        let views = [
            (-1.0, [200, 30, 30]),
            (0.9, [30, 30, 200]),
            (-0.8, [190, 40, 30]),
        ]
        .map(|(x, rgb)| (x, rgb, None));
        let c = box_colour(&views).expect("a colour");
        let want = [190.0 / 128.0, 30.0 / 128.0, 30.0 / 128.0];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-3, "{c:?} against {want:?}");
        }
    }

    /// The colour fusion gives box 1 of [`boxes`] seen from each `(x, its colour, the rest's
    /// grey)` (the rest as rendered when no grey is given).
    fn box_colour(views: &[(f32, [u8; 3], Option<u8>)]) -> Option<[f32; 3]> {
        let mut fusion = Fusion::new(&MappingConfig::default());
        for &(x, rgb, grey) in views {
            let (frame, ids) = view(Vec3::new(x, 0.0, 0.5), &boxes());
            let painted: Vec<[u8; 3]> = frame
                .rgb
                .iter()
                .zip(&ids)
                .map(|(p, &id)| match (id, grey) {
                    (1, _) => rgb,
                    (_, Some(g)) => [g; 3],
                    (_, None) => *p,
                })
                .collect();
            let frame = RgbdFrame {
                rgb: painted.into(),
                ..frame
            };
            fusion
                .fuse(&frame, &detections(&ids, &[("box", 0), ("ball", 1)]))
                .expect("fuses");
        }
        let map = fusion.finish("test");
        map.objects
            .iter()
            .find(|o| o.captions[0].text == "box")
            .expect("the box")
            .colour_rgb
    }

    #[test]
    fn a_view_brighter_than_its_frames_white_gives_the_object_no_colour() {
        // Box 1 is pink (200, 150, 160). Two views see it in a frame whose other pixels are
        // dim (60: a white lit by another light), where it is over three times "white"; one
        // sees it against gray 128. Only that view's colour counts; with none such, the box
        // has no colour.
        let pink = [200, 150, 160];
        let c = box_colour(&[
            (-1.0, pink, Some(60)),
            (0.9, pink, Some(60)),
            (-0.8, pink, Some(128)),
        ])
        .expect("a colour");
        let want = [200.0 / 128.0, 150.0 / 128.0, 160.0 / 128.0];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-3, "{c:?} against {want:?}");
        }
        let dim = [
            (-1.0, pink, Some(60)),
            (0.9, pink, Some(60)),
            (-0.8, pink, Some(60)),
        ];
        assert_eq!(box_colour(&dim), None);
    }

    #[test]
    fn one_frame_gives_one_object_per_kept_detection_with_its_index() {
        let (frame, ids) = view(Vec3::new(0.0, 0.0, 0.5), &boxes());
        let mut dets = detections(&ids, &[("red box", 0), ("blue box", 1)]);
        // A detection in front of both with too few pixels is dropped; indices still point
        // at the detections given.
        dets.insert(
            0,
            FeaturedDetection {
                detection: Detection {
                    mask: vec![0, 1],
                    captions: vec!["speck".to_owned()],
                    confidence: 1.0,
                    source_id: None,
                },
                text_feature: feature(2),
                clip_feature: None,
            },
        );
        let seen = Fusion::observe(&MappingConfig::default(), &frame, &dets).expect("fused");
        let found: Vec<(usize, &str)> = seen
            .iter()
            .map(|(i, o)| (*i, o.captions[0].text.as_str()))
            .collect();
        assert_eq!(found, [(1, "red box"), (2, "blue box")]);
        for (i, o) in &seen {
            let truth = boxes()[i - 1];
            assert!(o.bbox.center.distance(truth.center()) < 0.2, "{:?}", o.bbox);
            assert_eq!(o.detections, 1);
        }
    }

    fn map_of(
        views: &[f32],
        captions: &[(&str, usize)],
        cfg: &MappingConfig,
    ) -> (InstanceMap, FrameStats) {
        let mut fusion = Fusion::new(cfg);
        for &y in views {
            let (frame, ids) = view(Vec3::new(0.0, y, 0.5), &boxes());
            fusion
                .fuse(&frame, &detections(&ids, captions))
                .expect("fuses");
        }
        let stats = fusion.stats();
        (fusion.finish("test"), stats)
    }

    #[test]
    fn boxes_seen_from_several_views_become_one_object_each() {
        let cfg = MappingConfig::default();
        let (map, stats) = map_of(
            &[-0.1, 0.0, 0.1, 0.05],
            &[("red box", 0), ("blue box", 1)],
            &cfg,
        );
        assert_eq!(stats.created, 2, "{stats:?}");
        assert_eq!(stats.associated, 6, "{stats:?}");
        assert_eq!(map.objects.len(), 2);
        for (o, b) in map.objects.iter().zip(boxes()) {
            assert_eq!(o.detections, 4);
            assert_eq!(o.captions[0].count, 4);
            assert!(
                o.points_in_world
                    .iter()
                    .all(|p| b.contains(*p) || b.to_obb().distance_to_point(*p) < 0.03)
            );
            // Seen from the front: the box's front face and top.
            let (lo, hi) = o.bbox.z_interval();
            assert!(lo.abs() < 0.03 && (hi - 0.3).abs() < 0.03, "{lo} {hi}");
            assert!((o.mean_depth_m - 2.1).abs() < 0.2, "{}", o.mean_depth_m);
            assert!(o.source_id.is_some());
        }
        let floor = &map.structure.floor_points_in_world;
        assert!(
            floor.len() > 100 && floor.iter().all(|p| p.z.abs() < 0.06),
            "{}",
            floor.len()
        );
        let walls = &map.structure.wall_points_in_world;
        assert!(walls.len() > 100);
        assert!(walls.iter().filter(|p| (p.x - 4.0).abs() < 0.05).count() * 10 > walls.len() * 9);
        map.validate(std::path::Path::new("test"))
            .expect("valid map");
    }

    #[test]
    fn same_place_different_thing_is_a_new_object_and_too_few_sightings_are_dropped() {
        let cfg = MappingConfig::default();
        // The left box is called "red box" twice, then "lamp" (orthogonal feature) twice:
        // spatial 1 + appearance 0 stays under the 1.2 threshold, so two objects of two
        // detections each, both under min_detections = 3.
        let mut fusion = Fusion::new(&cfg);
        for (i, y) in [-0.1f32, 0.0, 0.1, 0.05].into_iter().enumerate() {
            let (frame, ids) = view(Vec3::new(0.0, y, 0.5), &boxes());
            let caption = if i < 2 { ("red box", 0) } else { ("lamp", 2) };
            fusion
                .fuse(&frame, &detections(&ids, &[caption]))
                .expect("fuses");
        }
        assert_eq!(fusion.len(), 2);
        assert!(fusion.finish("test").objects.is_empty());
        let (kept, _) = map_of(
            &[0.0, 0.1],
            &[("red box", 0)],
            &MappingConfig {
                min_detections: 2,
                ..cfg
            },
        );
        assert_eq!(kept.objects.len(), 1);
    }

    #[test]
    fn holes_in_depth_are_skipped_and_counted() {
        let cfg = MappingConfig::default();
        let mut fusion = Fusion::new(&cfg);
        let (mut frame, ids) = view(Vec3::new(0.0, 0.0, 0.5), &boxes());
        let dets = detections(&ids, &[("red box", 0), ("blue box", 1)]);
        let mask = &dets[0].detection.mask;
        let depth = std::sync::Arc::make_mut(&mut frame.depth_m);
        for (j, &p) in mask.iter().enumerate() {
            depth[p as usize] = match j % 3 {
                0 => f32::NAN,
                1 => 0.0,
                _ => depth[p as usize],
            };
        }
        depth[0] = f32::INFINITY;
        let stats = fusion.fuse(&frame, &dets).expect("fuses");
        assert_eq!(
            stats.invalid_depth_pixels,
            mask.len().div_ceil(3) + (mask.len() + 1) / 3
        );
        assert_eq!(stats.created, 2);
        let map = Fusion::finish(fusion, "test");
        assert!(map.objects.is_empty(), "one sighting each");
        assert!(
            map.structure
                .floor_points_in_world
                .iter()
                .all(|p| p.is_finite())
        );
    }

    #[test]
    fn huge_and_tiny_masks_are_dropped_and_bad_frames_are_errors() {
        let mut fusion = Fusion::new(&MappingConfig::default());
        let (frame, _) = view(Vec3::new(0.0, 0.0, 0.5), &boxes());
        let all: Vec<u32> = (0..K.pixel_count() as u32).collect();
        let det = |mask: Vec<u32>| FeaturedDetection {
            detection: Detection {
                mask,
                captions: vec!["x".into()],
                confidence: 1.0,
                source_id: None,
            },
            text_feature: feature(0),
            clip_feature: None,
        };
        let stats = fusion
            .fuse(&frame, &[det(all), det(vec![0, 1, 2])])
            .expect("fuses");
        assert_eq!((stats.too_large, stats.too_small, stats.created), (1, 1, 0));
        let err = fusion
            .fuse(&frame, &[det(vec![K.pixel_count() as u32])])
            .expect_err("outside");
        assert!(matches!(err, FusionError::MaskOutside { .. }), "{err}");
        let mut short = frame.clone();
        std::sync::Arc::make_mut(&mut short.depth_m).pop();
        assert!(matches!(
            fusion.fuse(&short, &[]),
            Err(FusionError::FrameSize { .. })
        ));
    }

    #[test]
    fn same_frames_same_map() {
        let cfg = MappingConfig {
            merge_every_frames: 2,
            ..MappingConfig::default()
        };
        let run = || {
            map_of(
                &[-0.1, 0.0, 0.1, 0.05, 0.02],
                &[("red box", 0), ("blue box", 1)],
                &cfg,
            )
            .0
        };
        assert_eq!(run(), run());
    }

    #[test]
    fn deferred_wall_points_are_the_ones_fused_at_once() {
        let cfg = MappingConfig::default();
        let (frame, ids) = view(Vec3::new(0.0, 0.0, 0.5), &boxes());
        let dets = detections(&ids, &[("red box", 0), ("blue box", 1)]);
        let mut eager = Fusion::new(&cfg);
        let mut deferred = Fusion::new(&cfg);
        eager.keep_floor = false;
        deferred.keep_floor = false;
        deferred.defer_walls = true;
        eager.fuse(&frame, &dets).expect("fuses");
        deferred.fuse(&frame, &dets).expect("fuses");
        assert!(
            deferred.vertical.1.is_empty(),
            "nothing found before it is needed"
        );
        assert!(!eager.vertical.1.is_empty(), "the view shows a wall");
        assert_eq!(eager.wall_points(), deferred.wall_points());
    }

    #[test]
    fn a_slab_before_a_wall_reaches_back_to_it() {
        let cfg = MappingConfig::default();
        let mut fusion = Fusion::new(&cfg);
        let wall: Vec<Vec3> = (0..40)
            .flat_map(|i| {
                (0..20).map(move |k| Vec3::new(3.0, -1.0 + i as f32 * 0.05, k as f32 * 0.1))
            })
            .collect();
        fusion.vertical.1 = wall;
        let index = OnceCell::new();
        // A 1 m wide, 0.8 m tall front face at x = 2.4, seen from −x.
        let mut b = Obb::upright(Vec3::new(2.4, 0.0, 0.4), Vec3::new(0.02, 1.0, 0.8), 0.0);
        fusion.extrude_to_wall(&mut b, Vec3::X, &index);
        let (lo, hi) = (b.center.x - b.half_extents.x, b.center.x + b.half_extents.x);
        assert!(
            (lo - 2.39).abs() < 1e-3 && (hi - 3.0).abs() < 1e-3,
            "{lo} {hi}"
        );
        // Seen from the other side, or too far from the wall, or a low thing: unchanged.
        for (mut b, view) in [
            (
                Obb::upright(Vec3::new(2.4, 0.0, 0.4), Vec3::new(0.02, 1.0, 0.8), 0.0),
                -Vec3::X,
            ),
            (
                Obb::upright(Vec3::new(1.0, 0.0, 0.4), Vec3::new(0.02, 1.0, 0.8), 0.0),
                Vec3::X,
            ),
            (
                Obb::upright(Vec3::new(2.4, 0.0, 0.1), Vec3::new(0.02, 1.0, 0.2), 0.0),
                Vec3::X,
            ),
        ] {
            let before = b;
            fusion.extrude_to_wall(&mut b, view, &index);
            assert_eq!(b, before);
        }
    }

    /// A 6 cm cube 1.5 m ahead: a handful of voxels in any one frame, short of `min_points`.
    fn small_cube() -> Vec<Aabb> {
        vec![Aabb {
            min: Vec3::new(1.5, -0.03, 0.2),
            max: Vec3::new(1.56, 0.03, 0.26),
        }]
    }

    /// [`small_cube`] from six cameras 1 cm apart, each frame with its object ids.
    fn small_cube_views() -> Vec<(RgbdFrame, Vec<u32>)> {
        (0..6)
            .map(|k| view(Vec3::new(0.0, 0.01 * k as f32, 0.5), &small_cube()))
            .collect()
    }

    #[test]
    fn a_small_thing_seen_in_several_frames_is_an_object_though_no_frame_alone_makes_one() {
        let cfg = MappingConfig::default();
        let frames = small_cube_views();
        let dets = |ids: &[u32]| detections(ids, &[("pen", 0)]);
        let (points, _, _) =
            Fusion::new(&cfg).detection_points(&frames[0].0, &dets(&frames[0].1)[0].detection.mask);
        assert!(
            !points.is_empty() && points.len() < cfg.min_points,
            "{} points",
            points.len()
        );
        // One frame alone: nothing.
        let one = Fusion::observe(&cfg, &frames[0].0, &dets(&frames[0].1)).expect("fuses");
        assert!(one.is_empty());
        // A scan of six frames: one object, with every detection.
        let mut scan = Fusion::new(&cfg);
        for (f, ids) in &frames {
            scan.fuse(f, &dets(ids)).expect("fuses");
        }
        let map = scan.finish("scan");
        assert_eq!(map.objects.len(), 1);
        assert_eq!(map.objects[0].detections, 6);
        assert_eq!(map.objects[0].captions[0].text, "pen");
        // A visit's pool: an object in the frame that completes the evidence, not before.
        let mut pool = Fusion::new(&cfg);
        let mut made = Vec::new();
        for (k, (f, ids)) in frames.iter().enumerate() {
            for (i, o) in pool.pool(f, &dets(ids)) {
                made.push((k, i, o.detections));
            }
        }
        let needed = cfg.min_points.div_ceil(points.len());
        assert_eq!(
            made.first().map(|m| (m.0 + 1, m.1)),
            Some((needed.max(2), 0)),
            "{made:?}"
        );
        // Things unlike each other are not pooled: a pen and a spoon seen by turns in as
        // many frames do not add up.
        assert!(needed >= 2 && needed <= frames.len());
        let mut pool = Fusion::new(&cfg);
        for (k, (f, ids)) in frames.iter().take(needed).enumerate() {
            let d = detections(ids, &[(if k % 2 == 0 { "pen" } else { "spoon" }, k % 2)]);
            assert!(pool.pool(f, &d).is_empty(), "frame {k}");
        }
    }

    #[test]
    fn a_pool_keeping_fragments_adds_up_sightings_many_frames_apart() {
        // A navigation goal's visits: the pen in one frame of each visit, every visit's
        // other frames (more than twice `merge_every_frames`) showing nothing of it.
        let cfg = MappingConfig::default();
        let frames = small_cube_views();
        let dets = |ids: &[u32]| detections(ids, &[("pen", 0)]);
        let pooled_in = |mut pool: Fusion| {
            for (k, (f, ids)) in frames.iter().enumerate() {
                for _ in 0..=2 * cfg.merge_every_frames {
                    assert!(pool.pool(f, &[]).is_empty());
                }
                if !pool.pool(f, &dets(ids)).is_empty() {
                    return Some(k);
                }
            }
            None
        };
        // A visit's pool lets go of a fragment that has not grown for that long.
        assert_eq!(pooled_in(Fusion::new(&cfg)), None);
        let (points, _, _) =
            Fusion::new(&cfg).detection_points(&frames[0].0, &dets(&frames[0].1)[0].detection.mask);
        let needed = cfg.min_points.div_ceil(points.len()).max(2);
        assert_eq!(
            pooled_in(Fusion::new(&cfg).keeping_fragments()),
            Some(needed - 1)
        );
    }
}
