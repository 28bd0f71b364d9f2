//! NanoDet-g (COCO's 80 classes) as a TF.js graph model, with its pre- and post-processing.
//!
//! Pre-processing: the image is stretched to `input_size` × `input_size` (bilinear, half-pixel
//! centres), its channels taken as B, G, R (`[detector] bgr`) and normalised as
//! `(x − mean) / std` per channel, NCHW. The network gives, for each of its three grids
//! (strides 8, 16 and 32 at 416), one output of `cells × 80` class scores (already through a
//! sigmoid) and one of `cells × 4·bins` box sides: the left, top, right and bottom distances
//! from the cell's centre `((x + 0.5)·stride, (y + 0.5)·stride)`, each a softmax over `bins`
//! bins whose expectation is multiplied by the stride. Post-processing keeps each class above
//! `score_threshold` at each cell, suppresses per class the boxes overlapping a better one
//! by more than `nms_iou` (ties broken by cell order, so the result is deterministic), and
//! returns the boxes in the original image's pixels, best first. The grids' strides and the
//! bins are read from the outputs' shapes.

use crate::DetectError;
use crate::tfjs::GraphModel;
use candle_core::{Device, Tensor};
use oon_config::DetectorConfig;
use oon_core::{BoxDetection, DetectorError, ObjectDetector, RgbImageRef};
use std::path::Path;

/// COCO's 80 class names in the network's order, as a goal says them.
pub const COCO_CLASSES: [&str; 80] = [
    "person",
    "bicycle",
    "car",
    "motorcycle",
    "airplane",
    "bus",
    "train",
    "truck",
    "boat",
    "traffic light",
    "fire hydrant",
    "stop sign",
    "parking meter",
    "bench",
    "bird",
    "cat",
    "dog",
    "horse",
    "sheep",
    "cow",
    "elephant",
    "bear",
    "zebra",
    "giraffe",
    "backpack",
    "umbrella",
    "handbag",
    "tie",
    "suitcase",
    "frisbee",
    "skis",
    "snowboard",
    "sports ball",
    "kite",
    "baseball bat",
    "baseball glove",
    "skateboard",
    "surfboard",
    "tennis racket",
    "bottle",
    "wine glass",
    "cup",
    "fork",
    "knife",
    "spoon",
    "bowl",
    "banana",
    "apple",
    "sandwich",
    "orange",
    "broccoli",
    "carrot",
    "hot dog",
    "pizza",
    "donut",
    "cake",
    "chair",
    "couch",
    "potted plant",
    "bed",
    "dining table",
    "toilet",
    "tv",
    "laptop",
    "mouse",
    "remote",
    "keyboard",
    "cell phone",
    "microwave",
    "oven",
    "toaster",
    "sink",
    "refrigerator",
    "book",
    "clock",
    "vase",
    "scissors",
    "teddy bear",
    "hair drier",
    "toothbrush",
];

/// A grid's two outputs as found: the scores' name, and the boxes' name with their bins.
type GridOutputs = (Option<String>, Option<(String, usize)>);

/// One output grid of the network.
#[derive(Debug, Clone)]
struct Level {
    stride: f32,
    side: usize,
    scores: String,
    boxes: String,
    bins: usize,
}

/// NanoDet, loaded.
#[derive(Debug)]
pub struct NanoDet {
    cfg: DetectorConfig,
    graph: GraphModel,
    levels: Vec<Level>,
}

/// A box before suppression, in network-input pixels.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    class: usize,
    score: f32,
    box_px: [f32; 4],
    order: usize,
}

fn iou(a: &[f32; 4], b: &[f32; 4]) -> f32 {
    let w = (a[2].min(b[2]) - a[0].max(b[0])).max(0.0);
    let h = (a[3].min(b[3]) - a[1].max(b[1])).max(0.0);
    let inter = w * h;
    let area = |r: &[f32; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let union = area(a) + area(b) - inter;
    if union > 0.0 { inter / union } else { 0.0 }
}

/// The expectation of a softmax over `logits`' bins.
fn expected_bin(logits: &[f32]) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    let mut mean = 0.0;
    for (k, &l) in logits.iter().enumerate() {
        let e = (l - max).exp();
        sum += e;
        mean += e * k as f32;
    }
    mean / sum
}

/// The weights of a bilinear (triangle-filter) resampling from `from` to `to` samples, the
/// filter widened by the scale when shrinking so that every input pixel counts (as PIL's
/// `resize(BILINEAR)` does; plain bilinear sampling would read only some pixels and alias):
/// for each output, its inputs and their weights, summing to 1.
fn resample_weights(from: usize, to: usize) -> Vec<Vec<(usize, f32)>> {
    let scale = from as f32 / to as f32;
    let support = scale.max(1.0);
    (0..to)
        .map(|o| {
            let centre = (o as f32 + 0.5) * scale;
            let lo = (centre - support).floor().max(0.0) as usize;
            let hi = ((centre + support).ceil() as usize).min(from);
            let mut w: Vec<(usize, f32)> = (lo..hi)
                .map(|i| (i, 1.0 - ((i as f32 + 0.5 - centre) / support).abs()))
                .filter(|&(_, w)| w > 0.0)
                .collect();
            let sum: f32 = w.iter().map(|&(_, w)| w).sum();
            for (_, v) in &mut w {
                *v /= sum;
            }
            w
        })
        .collect()
}

impl NanoDet {
    /// Loads the graph model at `model_json` (its weights beside it) and finds its grids.
    pub fn new(cfg: &DetectorConfig, model_json: &Path) -> Result<Self, DetectError> {
        let graph = GraphModel::load(model_json)?;
        let bad = |reason: String| DetectError::File {
            file: model_json.to_owned(),
            reason,
        };
        // The outputs' shapes come from the signature only when run, so run once on zeros.
        let s = cfg.input_size;
        let zeros = Tensor::zeros((1, 3, s, s), candle_core::DType::F32, &Device::Cpu)
            .map_err(|e| bad(e.to_string()))?;
        let outputs = graph.run(&zeros)?;
        let mut by_cells: std::collections::BTreeMap<usize, GridOutputs> = Default::default();
        for (name, t) in &outputs {
            let dims = t.dims();
            let [1, cells, width] = dims else {
                return Err(bad(format!(
                    "output {name} has shape {dims:?}, not [1, cells, k]"
                )));
            };
            let entry = by_cells.entry(*cells).or_default();
            if *width == COCO_CLASSES.len() {
                entry.0 = Some(name.clone());
            } else if width % 4 == 0 {
                entry.1 = Some((name.clone(), width / 4));
            } else {
                return Err(bad(format!(
                    "output {name}: {width} values a cell is neither 80 classes nor 4 sides"
                )));
            }
        }
        let mut levels = Vec::new();
        for (cells, (scores, boxes)) in by_cells {
            let side = (cells as f64).sqrt().round() as usize;
            let (Some(scores), Some((boxes, bins))) = (scores, boxes) else {
                return Err(bad(format!(
                    "the grid of {cells} cells lacks its scores or its boxes"
                )));
            };
            if side * side != cells || !s.is_multiple_of(side) {
                return Err(bad(format!(
                    "a grid of {cells} cells is not square in a {s}-pixel input"
                )));
            }
            levels.push(Level {
                stride: (s / side) as f32,
                side,
                scores,
                boxes,
                bins,
            });
        }
        levels.sort_by(|a, b| a.stride.total_cmp(&b.stride));
        tracing::debug!(
            strides = ?levels.iter().map(|l| l.stride).collect::<Vec<_>>(),
            bins = levels.first().map(|l| l.bins),
            "nanodet loaded"
        );
        Ok(Self {
            cfg: cfg.clone(),
            graph,
            levels,
        })
    }

    /// The grids' strides, finest first.
    pub fn strides(&self) -> Vec<f32> {
        self.levels.iter().map(|l| l.stride).collect()
    }

    /// The network's input for `image`: 1 × 3 × S × S, channels in the configured order,
    /// normalised.
    pub fn input(&self, image: RgbImageRef<'_>) -> Result<Tensor, DetectorError> {
        let (w, h) = image
            .checked_size()
            .map_err(|e| DetectorError::Image(e.to_string()))?;
        let order: [usize; 3] = if self.cfg.bgr { [2, 1, 0] } else { [0, 1, 2] };
        let s = self.cfg.input_size;
        let ys = resample_weights(h, s);
        let xs = resample_weights(w, s);
        let mut planes = Vec::with_capacity(3 * s * s);
        for (c, &src) in order.iter().enumerate() {
            let (mean, std) = (self.cfg.mean[c], self.cfg.std[c]);
            let at = |y: usize, x: usize| f32::from(image.pixels[y * w + x][src]);
            for wy in &ys {
                for wx in &xs {
                    let mut v = 0.0;
                    for &(y, a) in wy {
                        for &(x, b) in wx {
                            v += a * b * at(y, x);
                        }
                    }
                    planes.push((v - mean) / std);
                }
            }
        }
        Tensor::from_vec(planes, (1, 3, s, s), &Device::Cpu)
            .map_err(|e| DetectorError::Model(e.to_string()))
    }

    /// Decodes the network's outputs into boxes in an image of `width` × `height` pixels.
    fn decode(
        &self,
        outputs: &std::collections::BTreeMap<String, Tensor>,
        width: usize,
        height: usize,
    ) -> Result<Vec<BoxDetection>, DetectorError> {
        let model = |e: candle_core::Error| DetectorError::Model(e.to_string());
        let classes = COCO_CLASSES.len();
        let mut candidates = Vec::new();
        for level in &self.levels {
            let get = |name: &str| -> Result<Vec<f32>, DetectorError> {
                outputs
                    .get(name)
                    .ok_or_else(|| DetectorError::Model(format!("no output {name}")))?
                    .flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(model)
            };
            let scores = get(&level.scores)?;
            let boxes = get(&level.boxes)?;
            let bins = level.bins;
            for cell in 0..level.side * level.side {
                let row = &scores[cell * classes..(cell + 1) * classes];
                if !row.iter().any(|&s| s > self.cfg.score_threshold) {
                    continue;
                }
                let sides = &boxes[cell * 4 * bins..(cell + 1) * 4 * bins];
                let d: Vec<f32> = sides
                    .chunks_exact(bins)
                    .map(|b| expected_bin(b) * level.stride)
                    .collect();
                let cx = ((cell % level.side) as f32 + 0.5) * level.stride;
                let cy = ((cell / level.side) as f32 + 0.5) * level.stride;
                let box_px = [cx - d[0], cy - d[1], cx + d[2], cy + d[3]];
                for (class, &score) in row.iter().enumerate() {
                    if score > self.cfg.score_threshold {
                        candidates.push(Candidate {
                            class,
                            score,
                            box_px,
                            order: candidates.len(),
                        });
                    }
                }
            }
        }
        candidates.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.order.cmp(&b.order)));
        let mut kept: Vec<Candidate> = Vec::new();
        for c in candidates {
            if kept
                .iter()
                .any(|k| k.class == c.class && iou(&k.box_px, &c.box_px) > self.cfg.nms_iou)
            {
                continue;
            }
            kept.push(c);
            if kept.len() == self.cfg.max_detections {
                break;
            }
        }
        let s = self.cfg.input_size as f32;
        let (sx, sy) = (width as f32 / s, height as f32 / s);
        Ok(kept
            .into_iter()
            .map(|c| BoxDetection {
                class: COCO_CLASSES[c.class].to_owned(),
                score: c.score,
                box_px: [
                    (c.box_px[0] * sx).clamp(0.0, width as f32),
                    (c.box_px[1] * sy).clamp(0.0, height as f32),
                    (c.box_px[2] * sx).clamp(0.0, width as f32),
                    (c.box_px[3] * sy).clamp(0.0, height as f32),
                ],
            })
            .collect())
    }
}

impl ObjectDetector for NanoDet {
    fn detect(&self, image: RgbImageRef<'_>) -> Result<Vec<BoxDetection>, DetectorError> {
        let input = self.input(image)?;
        let outputs = self
            .graph
            .run(&input)
            .map_err(|e| DetectorError::Model(e.to_string()))?;
        self.decode(&outputs, image.width as usize, image.height as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_by_hand() {
        assert_eq!(iou(&[0., 0., 2., 2.], &[1., 0., 3., 2.]), 2.0 / 6.0);
        assert_eq!(iou(&[0., 0., 1., 1.], &[2., 2., 3., 3.]), 0.0);
        assert_eq!(iou(&[0., 0., 1., 1.], &[0., 0., 1., 1.]), 1.0);
    }

    #[test]
    fn resampling_weights() {
        // Growing 2 → 4 is plain bilinear with half-pixel centres: output 1 reads 0.75·in0 + 0.25·in1.
        let up = resample_weights(2, 4);
        assert_eq!(up[0], [(0, 1.0)]);
        assert_eq!(up[1], [(0, 0.75), (1, 0.25)]);
        // Halving 4 → 2 weighs every input: output 0 is centred at 1.0 with a triangle two
        // inputs wide on each side, so inputs 0, 1, 2 weigh 0.75, 0.75, 0.25 (then / 1.75).
        let down = resample_weights(4, 2);
        let want = [(0, 0.75 / 1.75), (1, 0.75 / 1.75), (2, 0.25 / 1.75)];
        assert_eq!(down[0].len(), 3);
        for (&(i, w), (j, v)) in down[0].iter().zip(want) {
            assert!(i == j && (w - v).abs() < 1e-6, "{:?}", down[0]);
        }
        for row in down.iter().chain(&up) {
            assert!((row.iter().map(|&(_, w)| w).sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_softmax_expectation() {
        // One bin dominating gives its index; equal logits give the middle.
        assert!((expected_bin(&[0., 0., 50., 0.]) - 2.0).abs() < 1e-6);
        assert!((expected_bin(&[1.; 11]) - 5.0).abs() < 1e-6);
    }
}
