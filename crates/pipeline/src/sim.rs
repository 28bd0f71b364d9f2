//! Simulator jobs that write more than one file: task sequences with their goal pictures.

use std::path::Path;

use oon_config::{AssetHome, Config};
use oon_sim::TaskSequence;

use crate::{PipelineError, io_error, models};

/// Task sequences with the `tasks.json` document they make.
pub struct TaskFiles {
    /// The sequences.
    pub sequences: Vec<TaskSequence>,
    /// `tasks.json`'s contents.
    pub document: serde_json::Value,
}

/// `sequences` task sequences of the house in `scene_file`, seeded `seed`, `seed + 1`, …,
/// with the `tasks.json` document they make. With `out`, the document is written there with
/// each image goal's picture (`goal-SEED-I.png`) and what the perception model makes of it
/// (`goal-SEED-I/`, the detections `navigate --image-goal` reads).
pub fn make_tasks(
    home: &AssetHome,
    cfg: &Config,
    scene_file: &Path,
    seed: u64,
    sequences: u64,
    out: Option<&Path>,
) -> Result<TaskFiles, PipelineError> {
    let scene = oon_sim::Scene::load(scene_file)?;
    let priors = models::house_priors(home)?;
    let nav = oon_sim::NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let generator = oon_sim::TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors);
    let seqs = (seed..seed + sequences)
        .map(|s| generator.generate(&scene, &nav, s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| PipelineError::Goals {
            path: scene_file.to_owned(),
            source,
        })?;
    let doc = serde_json::json!({
        "format": "openobject-nav-tasks",
        "version": 1,
        "scene": scene.name,
        "sequences": seqs,
    });
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| io_error("create", dir, e))?;
        oon_config::files::write_json(&dir.join("tasks.json"), &doc, true)?;
        for seq in &seqs {
            for i in 0..seq.goals.len() {
                if let Some(frame) = seq.goal_image(i, &cfg.robot) {
                    let file = dir.join(format!("goal-{}-{}.png", seq.seed, i));
                    oon_viz::pictures::save_rgb(&frame, &file)?;
                }
                // What the perception model makes of it, for `navigate --image-goal`.
                // All its masks, big ones included (what the target rests on).
                if let Some(p) = seq.goal_picture(i, &cfg.robot, &cfg.perception) {
                    let detections = dir.join(format!("goal-{}-{}", seq.seed, i));
                    std::fs::create_dir_all(&detections)
                        .map_err(|e| io_error("create", &detections, e))?;
                    oon_mapping::FileSegmenter::new(&detections).write(
                        0,
                        p.width,
                        p.height,
                        &[p.detections, p.background].concat(),
                    )?;
                }
            }
        }
    }
    Ok(TaskFiles {
        sequences: seqs,
        document: doc,
    })
}
