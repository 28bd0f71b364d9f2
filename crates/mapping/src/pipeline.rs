//! The mapping run: frames from an [`RgbdSource`], detections from a [`Segmenter`], captions
//! through a text encoder, all into a [`Fusion`]. A frame that cannot be used (unreadable
//! file, bad pose, malformed detections, wrong size) is skipped with a warning and counted;
//! the run goes on.

use oon_config::MappingConfig;
use oon_embed::{EmbedError, TextEncoder};

use crate::fusion::{FeaturedDetection, FrameStats, Fusion};
use crate::{InstanceMap, RgbdSource, Segmenter};

/// A frame the run could not use, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedFrame {
    /// Its index in the dataset.
    pub index: usize,
    /// The error, naming the file and field.
    pub reason: String,
}

/// What a mapping run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapReport {
    /// Frames in the dataset.
    pub frames: usize,
    /// Frames fused (after the stride, without the skipped ones).
    pub fused: usize,
    /// Frames skipped, with their reasons.
    pub skipped: Vec<SkippedFrame>,
    /// Detection totals.
    pub stats: FrameStats,
    /// Objects in the final map.
    pub objects: usize,
}

/// Builds instance maps from datasets.
pub struct Mapper<'a> {
    cfg: MappingConfig,
    text: &'a dyn TextEncoder,
}

impl<'a> Mapper<'a> {
    /// A mapper with these parameters; captions are encoded with `text` (wrap it in a
    /// `CachedEncoder`: captions repeat).
    pub fn new(cfg: &MappingConfig, text: &'a dyn TextEncoder) -> Self {
        Self {
            cfg: cfg.clone(),
            text,
        }
    }

    /// The features of a frame's detections (those without a caption are left out).
    pub fn featurize(
        &self,
        detections: Vec<crate::Detection>,
    ) -> Result<Vec<FeaturedDetection>, EmbedError> {
        let detections: Vec<crate::Detection> = detections
            .into_iter()
            .filter(|d| !d.captions.is_empty())
            .collect();
        let texts: Vec<&str> = detections.iter().map(|d| d.captions[0].as_str()).collect();
        let features = self.text.encode_batch(&texts)?;
        Ok(detections
            .into_iter()
            .zip(features)
            .map(|(detection, text_feature)| FeaturedDetection {
                detection,
                text_feature,
                clip_feature: None,
            })
            .collect())
    }

    /// Maps every `stride`-th frame of `source` (the config's `frame_stride` when `None`);
    /// `progress` is called after each frame considered, with the number done so far.
    pub fn run(
        &self,
        source: &dyn RgbdSource,
        segmenter: &mut dyn Segmenter,
        stride: Option<usize>,
        name: &str,
        mut progress: impl FnMut(usize),
    ) -> Result<(InstanceMap, MapReport), EmbedError> {
        let stride = stride.unwrap_or(self.cfg.frame_stride).max(1);
        let mut fusion = Fusion::new(&self.cfg);
        let mut report = MapReport {
            frames: source.len(),
            ..MapReport::default()
        };
        for (done, index) in (0..source.len()).step_by(stride).enumerate() {
            let outcome = source
                .frame(index)
                .map_err(|e| e.to_string())
                .and_then(|frame| {
                    let dets = segmenter
                        .segment(index, &frame)
                        .map_err(|e| e.to_string())?;
                    Ok((frame, dets))
                });
            let fused = match outcome {
                Ok((frame, dets)) => {
                    let featured = self.featurize(dets)?;
                    fusion.forward(&frame, &featured).map_err(|e| e.to_string())
                }
                Err(reason) => Err(reason),
            };
            match fused {
                Ok(_) => report.fused += 1,
                Err(reason) => {
                    tracing::warn!(frame = index, %reason, "frame skipped");
                    report.skipped.push(SkippedFrame { index, reason });
                }
            }
            progress(done + 1);
        }
        report.stats = fusion.stats();
        let map = fusion.finish(name);
        report.objects = map.objects.len();
        Ok((map, report))
    }
}
