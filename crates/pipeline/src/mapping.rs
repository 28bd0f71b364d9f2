//! The mapping jobs: RGB-D frames and detections fused into an instance map
//! ([`map_frames`]), a map scored against its scene ([`evaluate_map_file`]), and the mapping
//! evaluation over scanned houses ([`run_map_bench`]).

use std::path::{Path, PathBuf};

use oon_bench::{MapEval, MappingRun};
use oon_config::{AssetHome, Config};
use oon_mapping::{FileSegmenter, InstanceMap, MapReport, Mapper, RgbdDataset, RgbdSource};

use crate::{PipelineError, Progress, models};

/// What [`map_frames`] fuses.
#[derive(Debug, Clone)]
pub struct MapFramesOptions {
    /// A recording or RGB-D dataset folder.
    pub frames: PathBuf,
    /// The detections folder (`NNNNNN.png` + `NNNNNN.json` per frame); `None`:
    /// `frames/detections`.
    pub detections: Option<PathBuf>,
    /// Where the map is written.
    pub out: PathBuf,
    /// Use every n-th frame (`None`: `mapping.frame_stride`).
    pub stride: Option<usize>,
    /// Give objects CLIP features with this OpenAI-CLIP folder.
    pub clip: Option<PathBuf>,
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
    let source = open_frames(&options.frames)?;
    let det_dir = options
        .detections
        .clone()
        .unwrap_or_else(|| options.frames.join("detections"));
    if !det_dir.is_dir() {
        return Err(PipelineError::NoDetections { path: det_dir });
    }
    let mut segmenter = FileSegmenter::new(&det_dir);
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
    let (map, report) = mapper.run(
        source.as_ref(),
        &mut segmenter,
        Some(stride),
        &name,
        |done| progress.set_position(done as u64),
    )?;
    progress.end();
    map.save(&options.out)?;
    if !report.skipped.is_empty() {
        tracing::warn!(
            skipped = report.skipped.len(),
            first = %report.skipped[0].reason,
            "frames skipped"
        );
    }
    Ok((map, report))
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
