//! The mapping jobs: RGB-D frames and detections fused into an instance map
//! ([`map_frames`]), a map scored against its scene ([`evaluate_map_file`]), and the mapping
//! evaluation over scanned houses ([`run_map_bench`]).

use std::path::{Path, PathBuf};

use oon_bench::{MapEval, MappingRun};
use oon_config::{AssetHome, Config};
use oon_mapping::{
    DetectorSegmenter, FileSegmenter, InstanceMap, Levelled, MapReport, Mapper, RgbdDataset,
    RgbdSource, Segmenter,
};

use crate::{PipelineError, Progress, models};

/// What [`map_frames`] fuses.
#[derive(Debug, Clone)]
pub struct MapFramesOptions {
    /// A recording or RGB-D dataset folder, or a rosbag2 MCAP file when `bag` is set.
    pub frames: PathBuf,
    /// Read `frames` as a rosbag2 MCAP recording (topics, frames, tolerances: `[ros]`).
    pub bag: bool,
    /// The detections folder (`NNNNNN.png` + `NNNNNN.json` per frame); `None`:
    /// `frames/detections`.
    pub detections: Option<PathBuf>,
    /// Where the map is written.
    pub out: PathBuf,
    /// Use every n-th frame (`None`: `mapping.frame_stride`).
    pub stride: Option<usize>,
    /// Give objects CLIP features with this OpenAI-CLIP folder.
    pub clip: Option<PathBuf>,
    /// Run this real detector on the frames instead of reading detection files
    /// (`"nanodet"`).
    pub detector: Option<String>,
    /// Write pictures here: each frame with the detections the map received
    /// (`detections-NNNNNN.png`) and the map from above (`map-from-above.png`).
    pub pictures: Option<PathBuf>,
}

/// The detectors `map --detector` knows.
pub const DETECTORS: [&str; 1] = ["nanodet"];

/// A segmenter that also draws what it found in each frame.
struct Drawing<'a> {
    inner: &'a mut dyn Segmenter,
    dir: PathBuf,
}

impl Segmenter for Drawing<'_> {
    fn segment(
        &mut self,
        index: usize,
        frame: &oon_mapping::RgbdFrame,
    ) -> Result<Vec<oon_mapping::Detection>, oon_mapping::SegmentError> {
        let dets = self.inner.segment(index, frame)?;
        let out = self.dir.join(format!("detections-{index:06}.png"));
        let k = frame.intrinsics;
        if let Err(e) =
            oon_viz::map_pictures::save_detections(&frame.rgb, k.width, k.height, &dets, &out)
        {
            tracing::warn!(frame = index, error = %e, "picture not written");
        }
        Ok(dets)
    }
}

/// A simulator recording (it has `intrinsics.json`) or an RGB-D dataset (TUM, Replica, a
/// plain folder).
pub fn open_frames(dir: &Path) -> Result<Box<dyn RgbdSource>, PipelineError> {
    Ok(if dir.join("intrinsics.json").is_file() {
        Box::new(oon_sim::Recording::open(dir)?)
    } else {
        Box::new(RgbdDataset::open(dir)?)
    })
}

/// Fuses the frames of `options` with their detections into an instance map, written to
/// `options.out`; `progress` counts the frames ("frames").
pub fn map_frames(
    home: &AssetHome,
    cfg: &Config,
    options: &MapFramesOptions,
    progress: &dyn Progress,
) -> Result<(InstanceMap, MapReport), PipelineError> {
    let opened: Box<dyn RgbdSource> = if options.bag {
        let bag = oon_rosbag::BagSource::open(&options.frames, &cfg.ros)?;
        tracing::info!(topics = ?bag.topics, without_pose = bag.frames_without_pose(), "bag opened");
        Box::new(bag)
    } else {
        open_frames(&options.frames)?
    };
    // The graph's layers assume z up: a dataset whose world is otherwise is turned so.
    let up = glam::Vec3::from_array(cfg.mapping.world_up).normalize_or(glam::Vec3::Z);
    let levelled;
    let mut cfg = cfg.clone();
    let levelled_up = !up.abs_diff_eq(glam::Vec3::Z, 1e-6);
    let source: &dyn RgbdSource = if !levelled_up {
        opened.as_ref()
    } else {
        levelled = Levelled::new(opened.as_ref(), up);
        cfg.mapping.world_up = [0.0, 0.0, 1.0];
        tracing::info!(world_up = ?up, "frames turned so that up is +z");
        &levelled
    };
    let cfg = &cfg;
    let mut segmenter: Box<dyn Segmenter> = match options.detector.as_deref() {
        Some("nanodet") => Box::new(DetectorSegmenter::new(models::detector(home, cfg)?, cfg)),
        Some(other) => {
            return Err(PipelineError::Option(format!(
                "--detector {other}: the detectors are {}",
                DETECTORS.join(", ")
            )));
        }
        None => {
            let det_dir = options.detections.clone().unwrap_or_else(|| {
                if options.bag {
                    options.frames.with_extension("detections")
                } else {
                    options.frames.join("detections")
                }
            });
            if !det_dir.is_dir() {
                return Err(PipelineError::NoDetections { path: det_dir });
            }
            Box::new(FileSegmenter::new(&det_dir))
        }
    };
    let mut drawing;
    let segmenter: &mut dyn Segmenter = match &options.pictures {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|source| PipelineError::OutputFolder {
                path: dir.clone(),
                source,
            })?;
            drawing = Drawing {
                inner: segmenter.as_mut(),
                dir: dir.clone(),
            };
            &mut drawing
        }
        None => segmenter.as_mut(),
    };
    let encoder = models::text_encoder(home, cfg)?;
    let stride = options.stride.unwrap_or(cfg.mapping.frame_stride).max(1);
    let clip = match &options.clip {
        Some(dir) => Some(oon_embed::ClipEncoder::load(dir)?),
        None => None,
    };
    let mut mapper = Mapper::new(&cfg.mapping, encoder.as_ref());
    if let Some(clip) = &clip {
        mapper = mapper.with_image_encoder(clip);
    }
    progress.begin("frames", source.len().div_ceil(stride) as u64);
    let name = options.frames.display().to_string();
    let (mut map, report) = mapper.run(source, segmenter, Some(stride), &name, |done| {
        progress.set_position(done as u64)
    })?;
    progress.end();
    // A turned dataset's floor is wherever its origin put it: move the floor to z = 0.
    if let Some(floor) = map.floor_z().filter(|_| levelled_up) {
        map.translate(glam::Vec3::new(0.0, 0.0, -floor));
        tracing::info!(floor_z = floor, "floor moved to z = 0");
    }
    map.save(&options.out)?;
    if let Some(dir) = &options.pictures {
        oon_viz::map_pictures::save_map_from_above(&map, 100.0, &dir.join("map-from-above.png"))?;
    }
    if !report.skipped.is_empty() {
        tracing::warn!(
            skipped = report.skipped.len(),
            first = %report.skipped[0].reason,
            "frames skipped"
        );
    }
    Ok((map, report))
}

/// Writes the simulator recording (or any RGB-D dataset folder) `dir` as a rosbag2 MCAP file
/// `out` (topics and frames: `[ros] record_*`); `progress` counts the frames.
pub fn write_recording_bag(
    cfg: &Config,
    dir: &Path,
    out: &Path,
    progress: &dyn Progress,
) -> Result<oon_rosbag::Written, PipelineError> {
    let source = open_frames(dir)?;
    progress.begin("frames", source.len() as u64);
    let written = oon_rosbag::write_bag(source.as_ref(), out, &cfg.ros, |done| {
        progress.set_position(done as u64);
    })?;
    progress.end();
    Ok(written)
}

/// The map in `map_file` scored against the scene in `scene_file`; with the simulator
/// recording it was made from, only objects the frames showed count.
pub fn evaluate_map_file(
    cfg: &Config,
    map_file: &Path,
    scene_file: &Path,
    frames: Option<&Path>,
) -> Result<MapEval, PipelineError> {
    let map = InstanceMap::load(map_file)?;
    let scene = oon_sim::Scene::load(scene_file)?;
    let seen = match frames {
        Some(dir) => {
            let rec =
                oon_sim::Recording::open(dir).map_err(|source| PipelineError::NotARecording {
                    path: dir.to_owned(),
                    source,
                })?;
            let (seen, skipped) = oon_bench::recording_seen(&rec, &scene, cfg.mapping.voxel_m);
            if let Some(first) = skipped.first() {
                tracing::warn!(skipped = skipped.len(), %first, "unreadable frames left out");
            }
            Some(seen)
        }
        None => None,
    };
    Ok(oon_bench::evaluate_map(
        &map,
        &scene,
        seen.as_ref(),
        &cfg.map_eval,
    ))
}

/// The mapping evaluation: each generated house of `seeds` (and the ProcTHOR house of the
/// shared data when `procthor`) scanned with perfect and with the default perception, mapped,
/// made a graph and scored; `progress` counts the scans ("scans").
pub fn run_map_bench(
    home: &AssetHome,
    cfg: &Config,
    seeds: &[u64],
    procthor: bool,
    progress: &dyn Progress,
) -> Result<Vec<MappingRun>, PipelineError> {
    let priors = models::house_priors(home)?;
    let mut scenes = Vec::new();
    for &seed in seeds {
        scenes.push(oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(seed, None)?);
    }
    if procthor {
        let file = oon_config::data_dir().join("procthor-houses/procthor_train_1.json");
        scenes.push(oon_sim::procthor::import_house(&file, &priors.assets)?);
    }
    let encoder = models::text_encoder(home, cfg)?;
    let commonsense = models::procthor_prior(home, cfg, encoder.clone())?;
    progress.begin("scans", 2 * scenes.len() as u64);
    let mut runs = Vec::new();
    for scene in &scenes {
        for perfect in [true, false] {
            progress.message(&scene.name);
            runs.push(oon_bench::map_scene(
                scene,
                cfg,
                perfect,
                encoder.as_ref(),
                &commonsense,
            )?);
            progress.step();
        }
    }
    progress.end();
    Ok(runs)
}
