//! One simulated mapping experiment: scan a house with the simulated robot, fuse what it saw
//! into an instance map, and score the map and the graph built from it against the truth.

use oon_config::Config;
use oon_core::{Commonsense, EmbedError, TextEncoder};
use oon_crsg::{CrsgBuilder, CrsgError};
use oon_mapping::{Fusion, FusionError, InstanceMap, Mapper};
use oon_sim::{GtMapBuilder, NavGrid, Scene};
use serde::Serialize;

use crate::scan_run::{ScanError, ScanOptions, run_scan};
use crate::{EdgeScore, MapEval, edge_score, evaluate_map};

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum MappingRunError {
    /// The scan could not run.
    #[error(transparent)]
    Scan(#[from] ScanError),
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
    /// Mean IoU of the scene's rooms with the graph's rooms (0 for a missed room).
    pub room_iou_mean: f32,
    /// Rooms in the graph built from the map.
    pub rooms_found: usize,
    /// Rooms in the scene.
    pub rooms_true: usize,
    /// The map itself.
    #[serde(skip)]
    pub map: InstanceMap,
}

/// Scans `scene` as `sim record` does (coverage tour, 8 headings per room, level and tilted
/// down by `robot.scan_tilt_deg`), fuses every frame, and scores the result. `perfect`
/// turns the perception noise off.
pub fn map_scene(
    scene: &Scene,
    cfg: &Config,
    perfect: bool,
    encoder: &dyn TextEncoder,
    commonsense: &dyn Commonsense,
) -> Result<MappingRun, MappingRunError> {
    let nav = NavGrid::from_scene(scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let mapper = Mapper::new(&cfg.mapping, encoder);
    let mut fusion = Fusion::new(&cfg.mapping);
    let mut failure: Option<MappingRunError> = None;
    let options = ScanOptions {
        perfect,
        keep_seen: true,
        record_to: None,
    };
    let scanned = run_scan(
        scene,
        &nav,
        cfg,
        options,
        |_, _| (),
        |obs| {
            if failure.is_some() {
                return;
            }
            let fused = mapper
                .featurize(&obs.frame, obs.detections.to_vec())
                .map_err(MappingRunError::from)
                .and_then(|dets| Ok(fusion.fuse(&obs.frame, &dets)?));
            if let Err(e) = fused {
                failure = Some(e);
            }
        },
    )?;
    if let Some(e) = failure {
        return Err(e);
    }
    let map = fusion.finish(&format!("scan of {}", scene.name));
    let eval = evaluate_map(&map, scene, scanned.seen.as_ref(), &cfg.map_eval);
    let builder = CrsgBuilder::new(&cfg.crsg);
    let truth_map = GtMapBuilder::new(&cfg.gt_map).build(scene, encoder)?;
    let (truth, _) = builder.build(&truth_map, encoder, commonsense)?;
    let (found, _) = builder.build(&map, encoder, commonsense)?;
    let edges = edge_score(&found, &truth, &eval);
    let rooms = crate::graph_eval::match_rooms(scene, &found);
    Ok(MappingRun {
        room_iou_mean: rooms.iter().map(|r| r.iou).sum::<f32>() / rooms.len().max(1) as f32,
        rooms_found: found.rooms.len(),
        rooms_true: scene.rooms.len(),
        house: scene.name.clone(),
        perfect,
        frames: scanned.scan.observations,
        eval,
        edges,
        map,
    })
}

/// Several runs pooled: counts summed, then the ratios (micro-averages); the centroid
/// median over all matches; room IoU averaged over all scene rooms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledRuns {
    /// Frames fused.
    pub frames: usize,
    /// True objects.
    pub true_objects: usize,
    /// Matched / counted map objects.
    pub precision: f32,
    /// Matched / true objects.
    pub recall: f32,
    /// Median centroid error over every match, metres.
    pub centroid_error_median_m: f32,
    /// Right / found edges.
    pub edge_precision: f32,
    /// Right / true edges.
    pub edge_recall: f32,
    /// Their harmonic mean.
    pub edge_f1: f32,
    /// Rooms found.
    pub rooms_found: usize,
    /// Rooms in the scenes.
    pub rooms_true: usize,
    /// Mean room IoU over every scene room.
    pub room_iou_mean: f32,
}

/// Pools `runs`.
pub fn pooled(runs: &[&MappingRun]) -> PooledRuns {
    let sum = |f: &dyn Fn(&MappingRun) -> usize| runs.iter().map(|r| f(r)).sum::<usize>();
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f32 / b as f32 };
    let matched = sum(&|r| r.eval.matched);
    let right_n = sum(&|r| r.edges.right);
    let (p, rc) = (
        ratio(right_n, sum(&|r| r.edges.found)),
        ratio(right_n, sum(&|r| r.edges.truth)),
    );
    let mut errors: Vec<f32> = runs
        .iter()
        .flat_map(|r| r.eval.matches.iter().map(|m| m.centroid_error_m))
        .collect();
    errors.sort_by(f32::total_cmp);
    let rooms_true = sum(&|r| r.rooms_true);
    PooledRuns {
        frames: sum(&|r| r.frames),
        true_objects: sum(&|r| r.eval.true_objects),
        precision: ratio(matched, sum(&|r| r.eval.map_objects)),
        recall: ratio(matched, sum(&|r| r.eval.true_objects)),
        centroid_error_median_m: crate::map_eval::median(&errors),
        edge_precision: p,
        edge_recall: rc,
        edge_f1: if p + rc > 0.0 {
            2.0 * p * rc / (p + rc)
        } else {
            0.0
        },
        rooms_found: sum(&|r| r.rooms_found),
        rooms_true,
        room_iou_mean: runs
            .iter()
            .map(|r| r.room_iou_mean * r.rooms_true as f32)
            .sum::<f32>()
            / rooms_true.max(1) as f32,
    }
}
