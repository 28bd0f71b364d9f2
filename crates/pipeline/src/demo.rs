//! The demo, the main job end to end, into one folder: a house (generated, or a ProcTHOR
//! house), its RGB-D scan recorded as a dataset, the instance map fused from that recording,
//! the Carrier-Relationship Scene Graph built from the map, and a sequence of goals
//! navigated with that graph while objects move between goals; pictures, the graph as JSON
//! and as a tree, metrics and the decision trace.

use std::path::PathBuf;
use std::time::Instant;

use oon_bench::{MapEval, RunRates, ScanOptions, SequenceRun};
use oon_config::{AssetHome, Config};
use oon_crsg::{Crsg, CrsgBuilder};
use oon_mapping::{FileSegmenter, Mapper};
use oon_nav::Method;
use oon_sim::{NavGrid, Scene, TaskGenerator};
use serde_json::json;

use crate::models::{self, LlmChoice};
use crate::{PipelineError, Progress, io_error, write};

/// Which house the demo runs in.
#[derive(Debug, Clone)]
pub enum DemoHouse {
    /// A generated house of this many rooms (`None`: drawn from `house.rooms_min..=rooms_max`),
    /// seeded by the demo's seed.
    Generated {
        /// Its rooms.
        rooms: Option<usize>,
    },
    /// A ProcTHOR house JSON.
    Procthor(PathBuf),
}

/// What the demo does.
#[derive(Debug, Clone)]
pub struct DemoOptions {
    /// The folder everything is written into (created; the demo's files in it, `scan/` among
    /// them, are replaced).
    pub out: PathBuf,
    /// The house.
    pub house: DemoHouse,
    /// Seeds the generated house, the robot's start, the goals and the objects moved.
    pub seed: u64,
    /// Goals in the sequence, 1 to 10.
    pub goals: usize,
    /// The navigation method.
    pub method: Method,
    /// Where moved objects go, over `tasks.move_policy`.
    pub move_policy: Option<String>,
    /// The commonsense backend of navigation.
    pub llm: LlmChoice,
}

/// What the demo made (its files are in [`DemoOptions::out`]).
pub struct DemoOutcome {
    /// The house.
    pub scene: Scene,
    /// The graph built from the scan's map.
    pub graph: Crsg,
    /// The graph as a tree (`crsg.txt`).
    pub tree: String,
    /// Frames recorded by the scan.
    pub frames: usize,
    /// Objects of the instance map.
    pub map_objects: usize,
    /// The map against the house.
    pub map_eval: MapEval,
    /// The navigation run.
    pub run: SequenceRun,
    /// The run's success rate and SPL.
    pub rates: RunRates,
    /// Wall time, seconds.
    pub seconds: f64,
    /// `metrics.json`'s contents.
    pub metrics: serde_json::Value,
}

/// Runs the demo with the models of `home` and the parameters of `cfg`.
pub fn run_demo(
    home: &AssetHome,
    cfg: &Config,
    options: &DemoOptions,
    progress: &dyn Progress,
) -> Result<DemoOutcome, PipelineError> {
    let started = Instant::now();
    if !(1..=10).contains(&options.goals) {
        return Err(PipelineError::Option(format!(
            "--goals {}: give 1 to 10",
            options.goals
        )));
    }
    let method = options.method;
    let mut cfg = cfg.clone();
    cfg.tasks.goals_min = options.goals;
    cfg.tasks.goals_max = options.goals;
    if let Some(p) = &options.move_policy {
        cfg.tasks.move_policy.clone_from(p);
    }
    let cfg = &cfg;
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|source| PipelineError::OutputFolder {
        path: out.clone(),
        source,
    })?;
    let encoder = models::text_encoder(home, cfg)?;
    let llm = models::commonsense_backend(home, cfg, &options.llm, encoder.clone())?;
    let prior = models::procthor_prior(home, cfg, encoder.clone())?;
    let priors = models::house_priors(home)?;
    // Refused before the scan, not after it.
    TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors).policy()?;

    // 1. The house.
    let scene = match &options.house {
        DemoHouse::Procthor(file) => {
            let db = home.require(home.procthor_db("asset-database.json"))?;
            let assets = oon_sim::procthor::AssetDatabase::load(&db)?;
            oon_sim::procthor::import_house(file, &assets)?
        }
        DemoHouse::Generated { rooms } => {
            oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(options.seed, *rooms)?
        }
    };
    scene.save(&out.join("scene.json"))?;
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);

    // 2. The scan, recorded as an RGB-D dataset.
    let scan_dir = out.join("scan");
    // A scan of an earlier run would leave its extra frames behind.
    if scan_dir.join("poses.txt").is_file() {
        std::fs::remove_dir_all(&scan_dir)
            .map_err(|e| io_error("replace the earlier scan", &scan_dir, e))?;
    }
    let scan_options = ScanOptions {
        perfect: false,
        keep_seen: true,
        record_to: Some(&scan_dir),
    };
    let recorded = crate::scan_with_progress(&scene, &nav, cfg, scan_options, progress)?;
    let frames = recorded.frames;
    let seen_log = recorded.seen.ok_or(PipelineError::NoSeenLog)?;

    // 3. The instance map, fused from the recording as `map --frames` does.
    let recording = oon_sim::Recording::open(&scan_dir)?;
    let mut segmenter = FileSegmenter::new(&scan_dir.join("detections"));
    let stride = cfg.mapping.frame_stride.max(1);
    progress.begin("frames fused", frames.div_ceil(stride) as u64);
    let mapper = Mapper::new(&cfg.mapping, encoder.as_ref());
    let (map, report) = mapper.run(
        &recording,
        &mut segmenter,
        Some(stride),
        &format!("scan of {}", scene.name),
        |done| progress.set_position(done as u64),
    )?;
    progress.end();
    map.save(&out.join("map.json"))?;
    let map_eval = oon_bench::evaluate_map(&map, &scene, Some(&seen_log), &cfg.map_eval);

    // 4. The graph.
    progress.begin("", 0);
    stage(progress, "building the scene graph");
    let (graph, _) = CrsgBuilder::new(&cfg.crsg).build(&map, encoder.as_ref(), &prior)?;
    graph.save(&out.join("crsg.json"))?;
    let tree = graph.render_tree();
    write(&out.join("crsg.txt"), tree.as_bytes())?;
    let graph_eval = oon_bench::evaluate_graph(&scene, &graph)?;
    stage(progress, "drawing the scene graph");
    let dropped = oon_viz::crsg_pictures::save_crsg(&graph, Some(&scene), &out.join("crsg.png"))?;
    tracing::debug!(dropped, "graph labels that did not fit");

    // 5. The goals, objects moving between them.
    stage(progress, "making the goals");
    let seq = TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors)
        .generate(&scene, &nav, options.seed)
        .map_err(|e| match e {
            oon_sim::TaskError::TooFewTargets { .. } | oon_sim::TaskError::NoStart => {
                PipelineError::NoSequence {
                    scene: scene.name.clone(),
                    goals: options.goals,
                    source: e,
                }
            }
            other => PipelineError::Task(other),
        })?;
    let tasks_doc = json!({
        "format": "openobject-nav-tasks",
        "version": 1,
        "scene": scene.name,
        "sequences": [&seq],
    });
    oon_config::files::write_json(&out.join("tasks.json"), &tasks_doc, true)?;
    let mut goal_pictures = Vec::new();
    for i in 0..seq.goals.len() {
        let picture = seq
            .goal_image(i, &cfg.robot)
            .map(|frame| oon_viz::pictures::rgb_image(&frame));
        if let Some(p) = &picture {
            oon_viz::pictures::write_png(p, &out.join(format!("goal-{}-picture.png", i + 1)))?;
        }
        goal_pictures.push(picture);
    }
    stage(
        progress,
        &format!(
            "navigating to {} goals ({})",
            seq.goals.len(),
            method.name()
        ),
    );
    let llm_check = llm.image_check(cfg);
    let models = oon_nav::Models {
        text: encoder.as_ref(),
        image: None,
        commonsense: llm.commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let run = oon_bench::run_sequence(&seq, &graph, &nav, cfg, method, models)?;
    oon_config::files::write_jsonl(&out.join("trace.jsonl"), run.trace.iter())?;
    run.graph.save(&out.join("crsg-after.json"))?;
    stage(progress, "drawing the goals");
    for (i, result) in run.goals.iter().enumerate() {
        let view = oon_viz::crsg_pictures::GoalView {
            index: i,
            result,
            path: run.paths.get(i).map_or(&[], Vec::as_slice),
            accepted: run.accepted.get(i).and_then(Option::as_ref),
            picture: goal_pictures.get(i).and_then(Option::as_ref),
        };
        oon_viz::crsg_pictures::save_goal(
            &seq,
            &nav,
            &[&run.graph, &graph],
            &run.trace,
            &view,
            run.goals.len(),
            &out.join(format!("goal-{}.png", i + 1)),
        )?;
    }
    progress.end();

    let rates = run.rates();
    let seconds = started.elapsed().as_secs_f64();
    let metrics = json!({
        "house": scene.name,
        "rooms": scene.rooms.len(),
        "frames_recorded": frames,
        "frames_fused": report.fused,
        "map": {
            "objects": map.objects.len(),
            "precision": map_eval.precision,
            "recall": map_eval.recall,
            "centroid_error_median_m": map_eval.centroid_error_median_m,
        },
        "graph": {
            "rooms": graph.rooms.len(),
            "carriers": graph.carriers().count(),
            "carried_objects": graph.edge_count(),
            "edge_precision": graph_eval.edge_precision,
            "edge_recall": graph_eval.edge_recall,
            "room_iou_mean": graph_eval.room_iou_mean,
            "room_type_accuracy": graph_eval.room_type_accuracy,
        },
        "navigation": {
            "method": method.name(),
            "seed": options.seed,
            "sr": rates.sr,
            "spl": rates.spl,
            "goals": run.goals,
        },
        "seconds": seconds,
        "out": out,
    });
    oon_config::files::write_json(&out.join("metrics.json"), &metrics, true)?;
    Ok(DemoOutcome {
        scene,
        graph,
        tree,
        frames,
        map_objects: map.objects.len(),
        map_eval,
        run,
        rates,
        seconds,
        metrics,
    })
}

/// A stage of the demo, for the progress line and the log.
fn stage(progress: &dyn Progress, what: &str) {
    progress.message(what);
    tracing::info!("{what}");
}
