//! One simulated mapping experiment: scan a house with the simulated robot, fuse what it saw
//! into an instance map, and score the map and the graph built from it against the truth.

use oon_config::Config;
use oon_crsg::{CrsgBuilder, CrsgError};
use oon_embed::{EmbedError, TextEncoder};
use oon_llm::Commonsense;
use oon_mapping::{Fusion, FusionError, InstanceMap, Mapper};
use oon_sim::{GtMapBuilder, NavGrid, Scene, SimRobot, SimRobotError};
use serde::Serialize;

use crate::{EdgeScore, MapEval, edge_score, evaluate_map};

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum MappingRunError {
    /// The scene has no navigable floor to start from.
    #[error("{0}: no navigable place to start the scan from")]
    NoStart(String),
    /// The robot could not be placed.
    #[error(transparent)]
    Robot(#[from] SimRobotError),
    /// Writing a frame failed (only when recording).
    #[error(transparent)]
    File(#[from] oon_config::files::FileError),
    /// The text encoder failed.
    #[error(transparent)]
    Embed(#[from] EmbedError),
    /// A frame could not be fused.
    #[error(transparent)]
    Fusion(#[from] FusionError),
    /// A graph could not be built.
    #[error(transparent)]
    Crsg(#[from] CrsgError),
}

/// The outcome of one experiment.
#[derive(Debug, Clone, Serialize)]
pub struct MappingRun {
    /// The scene's name.
    pub house: String,
    /// Whether perception was perfect.
    pub perfect: bool,
    /// Frames fused.
    pub frames: usize,
    /// Instance precision / recall / centroid error.
    pub eval: MapEval,
    /// Carrier → carried edges of the graph from the map against the ground-truth graph.
    pub edges: EdgeScore,
    /// The map itself.
    #[serde(skip)]
    pub map: InstanceMap,
}

/// Scans `scene` as `sim record` does (coverage tour, 8 headings per room), fuses every
/// frame, and scores the result. `perfect` turns the perception noise off.
pub fn map_scene(
    scene: &Scene,
    cfg: &Config,
    perfect: bool,
    encoder: &dyn TextEncoder,
    commonsense: &dyn Commonsense,
) -> Result<MappingRun, MappingRunError> {
    let nav = NavGrid::from_scene(scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let start = oon_sim::scan_start(scene, &nav)
        .ok_or_else(|| MappingRunError::NoStart(scene.name.clone()))?;
    let mut perception = cfg.perception.clone();
    perception.perfect |= perfect;
    let mut robot = SimRobot::new(
        scene,
        &nav,
        &cfg.robot,
        &perception,
        oon_nav::RobotPose {
            position_in_world: start,
            yaw: 0.0,
        },
    )?;
    robot.keep_seen_log(cfg.mapping.voxel_m);
    let mapper = Mapper::new(&cfg.mapping, encoder);
    let mut fusion = Fusion::new(&cfg.mapping);
    let mut failure: Option<MappingRunError> = None;
    let scan = oon_sim::scan(
        &mut robot,
        scene,
        &nav,
        8,
        |_| (),
        |obs| {
            if failure.is_some() {
                return;
            }
            let fused = mapper
                .featurize(obs.detections)
                .map_err(MappingRunError::from)
                .and_then(|dets| Ok(fusion.forward(&obs.frame, &dets)?));
            if let Err(e) = fused {
                failure = Some(e);
            }
        },
    )?;
    if let Some(e) = failure {
        return Err(e);
    }
    let map = fusion.finish(&format!("scan of {}", scene.name));
    let eval = evaluate_map(&map, scene, robot.seen_log(), &cfg.map_eval);
    let builder = CrsgBuilder::new(&cfg.crsg);
    let truth_map = GtMapBuilder::new(&cfg.gt_map).forward(scene, encoder)?;
    let (truth, _) = builder.forward(&truth_map, encoder, commonsense)?;
    let (found, _) = builder.forward(&map, encoder, commonsense)?;
    let edges = edge_score(&found, &truth, &eval);
    Ok(MappingRun {
        house: scene.name.clone(),
        perfect,
        frames: scan.observations,
        eval,
        edges,
        map,
    })
}
