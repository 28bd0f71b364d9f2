//! What a scan actually showed of each scene object: ground truth for judging an instance map
//! built from that scan. A mapper can only know the surfaces it saw, so its centroids are
//! compared with the centroid of those same surfaces, not with the box centre of a fridge
//! whose back stands against a wall.

use std::collections::BTreeSet;

use glam::Vec3;
use oon_geom::VoxelSet;
use oon_mapping::RgbdFrame;

use crate::render::NO_INSTANCE;

/// One object's record.
#[derive(Debug, Clone)]
struct Seen {
    /// Visible pixels per frame in which it showed at all.
    pixels: Vec<u32>,
    voxels: VoxelSet,
    /// Sum and count of one point per occupied voxel.
    sum: [f64; 3],
    count: u32,
}

/// Per scene object: in how many frames and with how many pixels it showed, and the centroid
/// of its surface points the camera saw (one point per voxel, so a surface seen in many
/// frames weighs as much as one seen once). Filled frame by frame from ground-truth
/// instance images; for evaluation only.
#[derive(Debug, Clone)]
pub struct SeenLog {
    objects: Vec<Seen>,
    voxel_m: f32,
}

impl SeenLog {
    /// An empty log for a scene of `objects` objects, points pooled in voxels of `voxel_m`.
    pub fn new(objects: usize, voxel_m: f32) -> Self {
        Self {
            objects: vec![
                Seen {
                    pixels: Vec::new(),
                    voxels: VoxelSet::new(voxel_m),
                    sum: [0.0; 3],
                    count: 0,
                };
                objects
            ],
            voxel_m,
        }
    }

    /// Adds a frame and its instance image (1 + object index per pixel, 0 for none; the
    /// layout of the frame's depth). Pixels without depth count as seen but give no point.
    pub fn add(&mut self, frame: &RgbdFrame, instance: &[u32]) {
        let k = &frame.intrinsics;
        let w = k.width as usize;
        let mut pixels = vec![0u32; self.objects.len()];
        for (i, &id) in instance.iter().enumerate() {
            if id == NO_INSTANCE {
                continue;
            }
            let Some(o) = self.objects.get_mut(id as usize - 1) else {
                continue;
            };
            pixels[id as usize - 1] += 1;
            let z = frame.depth_m.get(i).copied().unwrap_or(0.0);
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let p = frame.world_from_camera.transform_point(k.unproject(
                (i % w) as f32,
                (i / w) as f32,
                z,
            ));
            if o.voxels.insert(p) {
                o.sum[0] += f64::from(p.x);
                o.sum[1] += f64::from(p.y);
                o.sum[2] += f64::from(p.z);
                o.count += 1;
            }
        }
        for (o, n) in self.objects.iter_mut().zip(pixels) {
            if n > 0 {
                o.pixels.push(n);
            }
        }
    }

    /// Indices of the objects shown with at least `min_pixels` pixels in at least
    /// `min_frames` frames.
    pub fn visible(&self, min_pixels: usize, min_frames: usize) -> BTreeSet<usize> {
        self.objects
            .iter()
            .enumerate()
            .filter(|(_, o)| {
                o.pixels
                    .iter()
                    .filter(|&&n| n as usize >= min_pixels)
                    .count()
                    >= min_frames
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// The centroid of object `index`'s seen surface, or `None` when no point of it was seen.
    pub fn centroid(&self, index: usize) -> Option<Vec3> {
        let o = self.objects.get(index)?;
        (o.count > 0).then(|| {
            let n = f64::from(o.count);
            Vec3::new(
                (o.sum[0] / n) as f32,
                (o.sum[1] / n) as f32,
                (o.sum[2] / n) as f32,
            )
        })
    }

    /// The voxel side the points were pooled at, metres.
    pub fn voxel_m(&self) -> f32 {
        self.voxel_m
    }
}
