//! The mapping run: frames from an [`RgbdSource`], detections from a [`Segmenter`], captions
//! through a text encoder, all into a [`Fusion`]. A frame that cannot be used (unreadable
//! file, bad pose, malformed detections, wrong size) is skipped with a warning and counted;
//! the run goes on.

use oon_config::MappingConfig;
use oon_core::{EmbedError, ImageEncoder, RgbImage, TextEncoder};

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

/// The colour crop of a mask's bounding box, grown by `padding` of its size on each side and
/// clipped to the image (one pixel for an empty mask).
pub fn crop(frame: &crate::RgbdFrame, mask: &[u32], padding: f32) -> RgbImage {
    let k = &frame.intrinsics;
    crop_rgb(k.width, k.height, &frame.rgb, mask, padding)
}

/// [`crop`] of a plain `width × height` colour image (row-major `rgb`).
pub fn crop_rgb(width: u32, height: u32, rgb: &[[u8; 3]], mask: &[u32], padding: f32) -> RgbImage {
    let (w, h) = (width.max(1), height.max(1));
    let (mut u0, mut v0, mut u1, mut v1) = (w, h, 0, 0);
    for &p in mask {
        let (u, v) = (p % w, p / w);
        (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
    }
    if u0 > u1 || v0 > v1 {
        (u0, v0, u1, v1) = (0, 0, 0, 0);
    }
    let pad_u = ((u1 - u0 + 1) as f32 * padding).round() as u32;
    let pad_v = ((v1 - v0 + 1) as f32 * padding).round() as u32;
    let (u0, v0) = (u0.saturating_sub(pad_u), v0.saturating_sub(pad_v));
    let (u1, v1) = ((u1 + pad_u).min(w - 1), (v1 + pad_v).min(h - 1));
    let (cw, ch) = (u1 - u0 + 1, v1 - v0 + 1);
    let mut pixels = Vec::with_capacity((cw * ch) as usize);
    for v in v0..=v1 {
        for u in u0..=u1 {
            pixels.push(rgb.get((v * w + u) as usize).copied().unwrap_or([0, 0, 0]));
        }
    }
    RgbImage {
        width: cw,
        height: ch,
        pixels,
    }
}

/// Builds instance maps from datasets.
pub struct Mapper<'a> {
    cfg: MappingConfig,
    text: &'a dyn TextEncoder,
    image: Option<&'a dyn ImageEncoder>,
}

impl<'a> Mapper<'a> {
    /// A mapper with these parameters; captions are encoded with `text` (wrap it in a
    /// `CachedEncoder`: captions repeat).
    pub fn new(cfg: &MappingConfig, text: &'a dyn TextEncoder) -> Self {
        Self {
            cfg: cfg.clone(),
            text,
            image: None,
        }
    }

    /// Also encodes each detection's image crop (its mask's bounding box, grown by
    /// `crop_padding` of its size on each side) with `image`: V_F of the paper.
    pub fn with_image_encoder(mut self, image: &'a dyn ImageEncoder) -> Self {
        self.image = Some(image);
        self
    }

    /// The features of a frame's detections (those without a caption are left out).
    pub fn featurize(
        &self,
        frame: &crate::RgbdFrame,
        detections: Vec<crate::Detection>,
    ) -> Result<Vec<FeaturedDetection>, EmbedError> {
        let detections: Vec<crate::Detection> = detections
            .into_iter()
            .filter(|d| !d.captions.is_empty())
            .collect();
        let texts: Vec<&str> = detections.iter().map(|d| d.captions[0].as_str()).collect();
        let features = self.text.encode_batch(&texts)?;
        let clip: Vec<Option<Vec<f32>>> = match self.image {
            Some(enc) => {
                let crops: Vec<RgbImage> = detections
                    .iter()
                    .map(|d| crop(frame, &d.mask, self.cfg.crop_padding))
                    .collect();
                let views: Vec<_> = crops.iter().map(RgbImage::view).collect();
                enc.encode_images(&views)?.into_iter().map(Some).collect()
            }
            None => vec![None; detections.len()],
        };
        Ok(detections
            .into_iter()
            .zip(features)
            .zip(clip)
            .map(
                |((detection, text_feature), clip_feature)| FeaturedDetection {
                    detection,
                    text_feature,
                    clip_feature,
                },
            )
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
                    let featured = self.featurize(&frame, dets)?;
                    fusion.fuse(&frame, &featured).map_err(|e| e.to_string())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Detection, RgbdFrame};
    use oon_core::{Embedding, RgbImageRef};
    use oon_geom::{PinholeIntrinsics, Pose};

    /// A fake text encoder for this unit test: a 2-vector from the text's length.
    struct FakeTextEncoder;
    impl TextEncoder for FakeTextEncoder {
        fn dim(&self) -> usize {
            2
        }
        fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
            Ok(texts.iter().map(|t| vec![t.len() as f32, 1.0]).collect())
        }
    }

    /// A fake image encoder for this unit test: the crop's mean colour and its size.
    struct FakeImageEncoder;
    impl ImageEncoder for FakeImageEncoder {
        fn dim(&self) -> usize {
            5
        }
        fn encode_images(&self, images: &[RgbImageRef<'_>]) -> Result<Vec<Embedding>, EmbedError> {
            Ok(images
                .iter()
                .map(|im| {
                    let n = im.pixels.len() as f32;
                    let mean =
                        |c: usize| im.pixels.iter().map(|p| f32::from(p[c])).sum::<f32>() / n;
                    vec![mean(0), mean(1), mean(2), im.width as f32, im.height as f32]
                })
                .collect())
        }
    }

    #[test]
    fn crops_are_the_padded_mask_box_and_feed_the_image_encoder() {
        let k = PinholeIntrinsics {
            width: 10,
            height: 8,
            fx: 10.0,
            fy: 10.0,
            cx: 5.0,
            cy: 4.0,
        };
        let mut rgb = vec![[0u8, 0, 0]; 80];
        // A red 4×2 block at u 3..7, v 2..4.
        for v in 2..4 {
            for u in 3..7 {
                rgb[v * 10 + u] = [255, 0, 0];
            }
        }
        let frame = RgbdFrame {
            intrinsics: k,
            world_from_camera: Pose::IDENTITY,
            rgb: rgb.into(),
            depth_m: vec![1.0; 80].into(),
            time_s: 0.0,
        };
        let mask: Vec<u32> = (2..4)
            .flat_map(|v| (3..7).map(move |u| v * 10 + u))
            .collect();
        let tight = crop(&frame, &mask, 0.0);
        assert_eq!((tight.width, tight.height), (4, 2));
        assert!(tight.pixels.iter().all(|p| *p == [255, 0, 0]));
        let padded = crop(&frame, &mask, 0.5);
        assert_eq!((padded.width, padded.height), (8, 4));
        let edge = crop(&frame, &[0], 1.0);
        assert_eq!(
            (edge.width, edge.height),
            (2, 2),
            "clipped at the image corner"
        );

        let text = FakeTextEncoder;
        let image = FakeImageEncoder;
        let cfg = MappingConfig {
            crop_padding: 0.0,
            ..MappingConfig::default()
        };
        let d = Detection {
            mask,
            captions: vec!["red box".into()],
            confidence: 1.0,
            source_id: None,
        };
        let no_clip = Mapper::new(&cfg, &text)
            .featurize(&frame, vec![d.clone()])
            .expect("features");
        assert_eq!(no_clip[0].clip_feature, None);
        assert_eq!(no_clip[0].text_feature, vec![7.0, 1.0]);
        let with = Mapper::new(&cfg, &text)
            .with_image_encoder(&image)
            .featurize(
                &frame,
                vec![
                    d,
                    Detection {
                        mask: vec![1],
                        captions: vec![],
                        confidence: 1.0,
                        source_id: None,
                    },
                ],
            )
            .expect("features");
        assert_eq!(with.len(), 1, "a detection without a caption is left out");
        assert_eq!(with[0].clip_feature, Some(vec![255.0, 0.0, 0.0, 4.0, 2.0]));
    }
}
