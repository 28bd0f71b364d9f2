//! Where detections come from: the [`Segmenter`] trait, and the detection-file format that
//! lets any external segmenter (CropFormer, SAM, Grounded-SAM, …) feed the mapping pipeline.
//!
//! A detections folder holds, for frame `i` of a dataset, two files named by the frame index
//! with six digits:
//! - `NNNNNN.png`: a label image of the frame's size, 16-bit (or 8-bit) grey; the value `k > 0`
//!   marks the pixels of the detection whose `label` is `k`, 0 marks no detection;
//! - `NNNNNN.json`: `{"detections": [{"label": 1, "captions": ["black mug", "mug"],
//!   "confidence": 0.93}]}`: captions most likely first (at least one), confidence in [0, 1]
//!   (optional, default 1), and optionally `"source_id"`, the ground-truth object it shows
//!   (simulated data only; the method never reads it).
//!
//! Labels must be unique within a file; pixels whose value no detection names are ignored.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use image::{ImageBuffer, Luma};
use oon_config::files::{FileError, read_json, write_atomic, write_json};
use serde::{Deserialize, Serialize};

use crate::{Detection, RgbdFrame};

/// Why a segmenter produced no detections for a frame.
#[derive(Debug, thiserror::Error)]
pub enum SegmentError {
    /// A detection file is missing, unreadable or malformed.
    #[error(transparent)]
    File(#[from] FileError),
    /// The object detector gave no answer for a frame.
    #[error("frame {frame}: {source}")]
    Detector {
        /// The frame's index in the dataset.
        frame: usize,
        /// Why the detector failed.
        source: oon_core::DetectorError,
    },
}

/// Something that finds and captions object instances in RGB-D frames.
pub trait Segmenter {
    /// The detections of frame `index` (its position in the dataset), masks in the frame's
    /// pixel layout.
    fn segment(&mut self, index: usize, frame: &RgbdFrame) -> Result<Vec<Detection>, SegmentError>;
}

fn default_confidence() -> f32 {
    1.0
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DetectionRecord {
    label: u32,
    captions: Vec<String>,
    #[serde(default = "default_confidence")]
    confidence: f32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    source_id: Option<String>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DetectionsFile {
    detections: Vec<DetectionRecord>,
}

/// Reads detections from a folder in the format above.
#[derive(Debug, Clone)]
pub struct FileSegmenter {
    dir: PathBuf,
}

impl FileSegmenter {
    /// Detections from the files in `dir`.
    pub fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_owned(),
        }
    }

    /// The files of frame `index`: (label image, captions JSON).
    pub fn files(&self, index: usize) -> (PathBuf, PathBuf) {
        (
            self.dir.join(format!("{index:06}.png")),
            self.dir.join(format!("{index:06}.json")),
        )
    }

    /// The detections of frame `index`, for an image of `width × height` pixels.
    pub fn read(&self, index: usize, width: u32, height: u32) -> Result<Vec<Detection>, FileError> {
        let (png, json) = self.files(index);
        let file: DetectionsFile = read_json(&json)?;
        let mut order = BTreeMap::new();
        for (i, d) in file.detections.iter().enumerate() {
            let at = |field: &str| format!("detections[{i}].{field}");
            if d.label == 0 {
                return Err(FileError::invalid(
                    &json,
                    at("label"),
                    "0 means no detection",
                ));
            }
            if order.insert(d.label, i).is_some() {
                return Err(FileError::invalid(
                    &json,
                    at("label"),
                    format!("label {} appears twice", d.label),
                ));
            }
            if d.captions.iter().all(|c| c.trim().is_empty()) {
                return Err(FileError::invalid(
                    &json,
                    at("captions"),
                    "a detection needs a caption",
                ));
            }
            if !(0.0..=1.0).contains(&d.confidence) {
                return Err(FileError::invalid(
                    &json,
                    at("confidence"),
                    format!("must be in [0, 1], got {}", d.confidence),
                ));
            }
        }
        let img = image::open(&png)
            .map_err(|e| FileError::invalid(&png, ".", format!("cannot read image: {e}")))?;
        if (img.width(), img.height()) != (width, height) {
            return Err(FileError::invalid(
                &png,
                ".",
                format!(
                    "{}×{} label image for a {width}×{height} frame",
                    img.width(),
                    img.height()
                ),
            ));
        }
        let labels: Vec<u32> = match img {
            image::DynamicImage::ImageLuma8(g) => g.into_raw().into_iter().map(u32::from).collect(),
            image::DynamicImage::ImageLuma16(g) => {
                g.into_raw().into_iter().map(u32::from).collect()
            }
            other => {
                return Err(FileError::invalid(
                    &png,
                    ".",
                    format!(
                        "a label image must be 8- or 16-bit grey, not {:?}",
                        other.color()
                    ),
                ));
            }
        };
        let mut masks: Vec<Vec<u32>> = vec![Vec::new(); file.detections.len()];
        for (p, k) in labels.into_iter().enumerate() {
            if let Some(&i) = order.get(&k) {
                masks[i].push(p as u32);
            }
        }
        Ok(file
            .detections
            .into_iter()
            .zip(masks)
            .map(|(d, mask)| Detection {
                mask,
                captions: d
                    .captions
                    .into_iter()
                    .filter(|c| !c.trim().is_empty())
                    .collect(),
                confidence: d.confidence,
                source_id: d.source_id,
            })
            .collect())
    }

    /// Writes the detections of frame `index` (masks must not overlap) for an image of
    /// `width × height` pixels: the label image first, then the JSON, each atomically.
    pub fn write(
        &self,
        index: usize,
        width: u32,
        height: u32,
        detections: &[Detection],
    ) -> Result<(), FileError> {
        let (png, json) = self.files(index);
        let mut labels: ImageBuffer<Luma<u16>, Vec<u16>> = ImageBuffer::new(width, height);
        let mut seen = BTreeSet::new();
        for (k, d) in detections.iter().enumerate() {
            let label = u16::try_from(k + 1)
                .map_err(|_| FileError::invalid(&png, ".", "more than 65535 detections"))?;
            for &p in &d.mask {
                let (u, v) = (p % width.max(1), p / width.max(1));
                if v >= height || !seen.insert(p) {
                    return Err(FileError::invalid(
                        &png,
                        format!("detection {k}"),
                        format!("pixel {p} is outside the image or in two masks"),
                    ));
                }
                labels.put_pixel(u, v, Luma([label]));
            }
        }
        let mut bytes = Vec::new();
        labels
            .write_to(
                &mut std::io::Cursor::new(&mut bytes),
                image::ImageFormat::Png,
            )
            .map_err(|e| FileError::invalid(&png, ".", format!("cannot encode PNG: {e}")))?;
        write_atomic(&png, &bytes).map_err(|cause| FileError::Write {
            file: png.clone(),
            cause,
        })?;
        let file = DetectionsFile {
            detections: detections
                .iter()
                .enumerate()
                .map(|(k, d)| DetectionRecord {
                    label: k as u32 + 1,
                    captions: d.captions.clone(),
                    confidence: d.confidence,
                    source_id: d.source_id.clone(),
                })
                .collect(),
        };
        write_json(&json, &file, false)
    }
}

impl Segmenter for FileSegmenter {
    fn segment(&mut self, index: usize, frame: &RgbdFrame) -> Result<Vec<Detection>, SegmentError> {
        let k = &frame.intrinsics;
        Ok(self.read(index, k.width, k.height)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detection(mask: Vec<u32>, caption: &str) -> Detection {
        Detection {
            mask,
            captions: vec![caption.to_owned()],
            confidence: 0.5,
            source_id: Some("Mug|1".into()),
        }
    }

    #[test]
    fn files_round_trip_and_bad_ones_name_the_field() {
        let dir = tempfile::tempdir().expect("tempdir");
        let s = FileSegmenter::new(dir.path());
        let dets = vec![detection(vec![0, 1, 5], "mug"), detection(vec![7], "book")];
        s.write(3, 4, 2, &dets).expect("writes");
        assert_eq!(s.read(3, 4, 2).expect("reads"), dets);
        assert!(
            s.read(3, 5, 2)
                .expect_err("size")
                .to_string()
                .contains("4×2")
        );
        assert!(
            s.read(4, 4, 2)
                .expect_err("missing")
                .to_string()
                .contains("000004.json")
        );
        let err = s
            .write(5, 4, 2, &[detection(vec![1], "a"), detection(vec![1], "b")])
            .expect_err("overlap");
        assert!(err.to_string().contains("two masks"), "{err}");

        let (_, json) = s.files(3);
        for (text, field) in [
            (
                r#"{"detections":[{"label":1,"captions":[]}]}"#,
                "detections[0].captions",
            ),
            (
                r#"{"detections":[{"label":1,"captions":["a"]},{"label":1,"captions":["b"]}]}"#,
                "detections[1].label",
            ),
            (
                r#"{"detections":[{"label":1,"captions":["a"],"confidence":2}]}"#,
                "confidence",
            ),
            (
                r#"{"detections":[{"label":1,"captions":["a"]"#,
                "000003.json",
            ),
        ] {
            std::fs::write(&json, text).expect("writes");
            let err = s.read(3, 4, 2).expect_err(text).to_string();
            assert!(err.contains(field), "{err}");
        }
    }

    #[test]
    fn eight_bit_label_images_are_read() {
        let dir = tempfile::tempdir().expect("tempdir");
        let s = FileSegmenter::new(dir.path());
        let (png, json) = s.files(0);
        image::GrayImage::from_fn(3, 1, |u, _| image::Luma([[0, 2, 2][u as usize]]))
            .save(&png)
            .expect("saves");
        std::fs::write(&json, r#"{"detections":[{"label":2,"captions":["cup"]}]}"#)
            .expect("writes");
        let d = s.read(0, 3, 1).expect("reads");
        assert_eq!(d[0].mask, [1, 2]);
        assert_eq!(d[0].confidence, 1.0);
    }
}
