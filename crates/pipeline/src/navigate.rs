//! Navigation jobs in the simulator: goals given by text or picture run in one house with its
//! graph ([`run_navigate`]), and the navigation evaluation over generated houses, every
//! method on the same sequences ([`run_nav_bench`]).

use std::path::{Path, PathBuf};

use oon_bench::failure::FailureCounts;
use oon_bench::{HouseSummaries, LevelRates, MethodSummary, NavHouse, RunRecord, SequenceRun};
use oon_config::{AssetHome, Config};
use oon_crsg::{Crsg, CrsgBuilder, QueryEngine};
use oon_nav::Method;
use oon_sim::{GoalKind, GtMapBuilder, NavGrid, Scene, TaskGenerator, TaskGoal};

use crate::models::{self, LlmChoice};
use crate::{PipelineError, Progress, io_error};

/// What [`run_navigate`] runs.
#[derive(Debug, Clone)]
pub struct NavigateOptions {
    /// The house (scene JSON, as scanned).
    pub scene: PathBuf,
    /// The graph built from its scan.
    pub graph: PathBuf,
    /// Text goals, in order ("a mug": any mug counts).
    pub goals: Vec<String>,
    /// Image goals after them: pictures with their detections in the folder of the same name.
    pub image_goals: Vec<PathBuf>,
    /// The method.
    pub method: Method,
    /// Seeds the robot's start, the objects moved between goals and every random choice.
    pub seed: u64,
    /// Write every decision to this JSONL file.
    pub trace: Option<PathBuf>,
    /// Draw the robot's path per goal over the house (PNG).
    pub top_down: Option<PathBuf>,
    /// Look image goals up by CLIP with this OpenAI-CLIP folder.
    pub clip: Option<PathBuf>,
    /// The commonsense backend.
    pub llm: LlmChoice,
}

/// Runs the goals of `options` in its house; each goal's target (for scoring alone) is the
/// object the user means: for a text goal the best match of the same query on the house's
/// ground-truth graph, for an image goal the object its picture's target detection names.
pub fn run_navigate(
    home: &AssetHome,
    cfg: &Config,
    options: &NavigateOptions,
) -> Result<SequenceRun, PipelineError> {
    if options.goals.is_empty() && options.image_goals.is_empty() {
        return Err(PipelineError::Option(
            "give at least one --goal TEXT or --image-goal PNG".to_owned(),
        ));
    }
    let scene = Scene::load(&options.scene)?;
    let graph = Crsg::load(&options.graph)?;
    let encoder = models::text_encoder(home, cfg)?;
    let llm = models::commonsense_backend(home, cfg, &options.llm, encoder.clone())?;
    let priors = models::house_priors(home)?;
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let truth_map = GtMapBuilder::new(&cfg.gt_map).build(&scene, encoder.as_ref())?;
    let prior = models::procthor_prior(home, cfg, encoder.clone())?;
    let (truth, _) = CrsgBuilder::new(&cfg.crsg).build(&truth_map, encoder.as_ref(), &prior)?;
    let mut goals = Vec::new();
    for text in &options.goals {
        // "a mug": any mug counts (scored against every mug in the house).
        let kind = if oon_nav::category_of(text).is_some() {
            GoalKind::Category
        } else {
            GoalKind::Text
        };
        goals.push(TaskGoal {
            kind,
            text: Some(text.clone()),
            image_view: None,
            label: text.clone(),
            target_id: true_target(&truth, cfg, text, encoder.as_ref())?,
            distractor_ids: Vec::new(),
            changes_before: Vec::new(),
        });
    }
    let mut pictures = Vec::new();
    for file in &options.image_goals {
        let (goal, picture) = image_goal(file, &scene, cfg.mapping.max_mask_fraction)?;
        pictures.push((goals.len(), picture));
        goals.push(goal);
    }
    let seq = TaskGenerator::new(&cfg.tasks, &cfg.robot, &priors)
        .with_goals(&scene, &nav, options.seed, goals)
        .map_err(|source| PipelineError::Goals {
            path: options.scene.clone(),
            source,
        })?
        .with_goal_pictures(pictures);
    let clip = match &options.clip {
        Some(dir) => Some(oon_embed::ClipEncoder::load(dir)?),
        None => None,
    };
    let llm_check = llm.image_check(cfg);
    let models = oon_nav::Models {
        text: encoder.as_ref(),
        image: clip.as_ref().map(|c| c as &dyn oon_core::ImageEncoder),
        commonsense: llm.commonsense.as_ref(),
        image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
    };
    let run = oon_bench::run_sequence(&seq, &graph, &nav, cfg, options.method, models)?;
    if let Some(file) = &options.trace {
        oon_config::files::write_jsonl(file, run.trace.iter())?;
    }
    if let Some(file) = &options.top_down {
        oon_viz::pictures::save_paths(&scene, &nav, &seq, &run, file)?;
    }
    Ok(run)
}

/// The scene object a text goal means: the best hit of the same query on the ground-truth
/// graph of the house as scanned (what the user saw when they last looked), if it scores at
/// least `nav.target_min_score`.
fn true_target(
    truth: &Crsg,
    cfg: &Config,
    text: &str,
    encoder: &dyn oon_core::TextEncoder,
) -> Result<String, PipelineError> {
    let engine = QueryEngine::new(truth, encoder, &cfg.query);
    let hits = engine.text(text)?;
    hits.iter()
        .filter(|h| h.score >= cfg.nav.target_min_score)
        .filter_map(|h| truth.object(h.object_id))
        .find(|o| o.carrier.is_some())
        .and_then(|o| o.source_id.clone())
        .ok_or_else(|| {
            PipelineError::Option(format!(
                "goal {text:?}: the house holds no carried object like it (best match {:?}); \
                 name something in `scene show`",
                hits.first().map(|h| &h.caption)
            ))
        })
}

/// An image goal read from `goal.png` and its detections in `goal/000000.{png,json}`: the
/// goal (its target is the scene object of the picture's target detection) and the picture.
fn image_goal(
    file: &Path,
    scene: &Scene,
    max_mask_fraction: f32,
) -> Result<(TaskGoal, oon_sim::GoalPicture), PipelineError> {
    let bad = |reason: String| PipelineError::ImageGoal {
        path: file.to_owned(),
        reason,
    };
    let img = image::open(file)
        .map_err(|e| bad(format!("cannot read the goal picture: {e}")))?
        .to_rgb8();
    let dir = file.with_extension("");
    let segmenter = oon_mapping::FileSegmenter::new(&dir);
    let detections = segmenter.read(0, img.width(), img.height()).map_err(|e| {
        bad(format!(
            "an image goal needs its detections in {} (written by `sim tasks --out`): {e}",
            dir.display()
        ))
    })?;
    // Masks mapping would drop as too big are no target, but may be what it rests on.
    let limit = max_mask_fraction * (img.width() * img.height()) as f32;
    let (detections, background) = detections
        .into_iter()
        .partition(|d| d.mask.len() as f32 <= limit);
    let picture = oon_sim::GoalPicture {
        width: img.width(),
        height: img.height(),
        rgb: img.pixels().map(|p| p.0).collect(),
        detections,
        background,
    };
    let d = picture
        .target_detection()
        .ok_or_else(|| bad("no object detected in the goal picture".to_owned()))?;
    let target_id = d
        .source_id
        .clone()
        .filter(|id| scene.object(id).is_some())
        .ok_or_else(|| {
            bad(format!(
                "its detection names no object of {} (source_id), so success cannot be scored",
                scene.name
            ))
        })?;
    let goal = TaskGoal {
        kind: GoalKind::Image,
        text: None,
        image_view: None,
        label: d.captions.first().cloned().unwrap_or_default(),
        target_id,
        distractor_ids: Vec::new(),
        changes_before: Vec::new(),
    };
    Ok((goal, picture))
}

/// What [`run_nav_bench`] runs.
#[derive(Debug, Clone)]
pub struct NavBenchOptions {
    /// Seeds of the generated houses.
    pub house_seeds: Vec<u64>,
    /// Sequences per house.
    pub sequences: usize,
    /// Methods (empty: all).
    pub methods: Vec<Method>,
    /// First sequence seed.
    pub seed: u64,
    /// Where moved objects go, over `tasks.move_policy`.
    pub move_policy: Option<String>,
    /// Write every goal's result as JSONL.
    pub out: Option<PathBuf>,
    /// Write each sequence run's decision trace to `DIR/HOUSE-seqN-METHOD.jsonl`.
    pub traces: Option<PathBuf>,
}

/// The navigation evaluation's results.
pub struct NavBenchOutcome {
    /// The methods run, in order.
    pub methods: Vec<Method>,
    /// Houses run.
    pub houses: usize,
    /// Sequences run (over all houses).
    pub sequences: usize,
    /// Every goal of every run.
    pub records: Vec<RunRecord>,
    /// Per method over all houses.
    pub pooled: Vec<MethodSummary>,
    /// Per house, per method.
    pub per_house: Vec<HouseSummaries>,
    /// Per method by goal level.
    pub levels: Vec<LevelRates>,
    /// Failed goals per method by stage.
    pub failures: Vec<FailureCounts>,
}

/// The navigation evaluation: generated houses, each scanned and mapped with the default
/// perception and turned into a graph; seeded sequences of goals with objects moved between
/// goals; every method on the same sequences. The configured backend (`llm.backend`)
/// answers every commonsense question of the scan and the navigation.
pub fn run_nav_bench(
    home: &AssetHome,
    cfg: &Config,
    options: &NavBenchOptions,
    progress: &dyn Progress,
) -> Result<NavBenchOutcome, PipelineError> {
    let mut cfg = cfg.clone();
    if let Some(p) = &options.move_policy {
        if oon_sim::MovePolicy::from_name(p).is_none() {
            return Err(PipelineError::Option(format!(
                "--move-policy {p:?}: use people, uniform or prior"
            )));
        }
        cfg.tasks.move_policy.clone_from(p);
    }
    let cfg = &cfg;
    let methods = if options.methods.is_empty() {
        Method::ALL.to_vec()
    } else {
        options.methods.clone()
    };
    let priors = models::house_priors(home)?;
    let encoder = models::text_encoder(home, cfg)?;
    let backend = models::commonsense_backend(home, cfg, &LlmChoice::default(), encoder.clone())?;
    let commonsense = backend.commonsense.as_ref();
    progress.begin("houses scanned", options.house_seeds.len() as u64);
    let mut built: Vec<NavHouse> = Vec::new();
    for &h in &options.house_seeds {
        let scene = oon_sim::HouseGenerator::new(&cfg.house, &priors).generate(h, None)?;
        progress.message(&scene.name);
        built.push(oon_bench::scan_house(
            scene,
            cfg,
            encoder.as_ref(),
            commonsense,
        )?);
        progress.step();
    }
    progress.end();
    let seqs = oon_bench::make_sequences(&built, options.sequences, options.seed, cfg, &priors)?;
    progress.begin("sequence runs", (seqs.len() * methods.len()) as u64);
    let runs = oon_bench::run_all(
        &built,
        &seqs,
        &methods,
        cfg,
        encoder.as_ref(),
        commonsense,
        &|r: &RunRecord| {
            progress.message(&format!(
                "{} seq {} {}",
                r.house,
                r.sequence,
                r.method.name()
            ));
            progress.step();
        },
    )?;
    progress.end();
    if let Some(dir) = &options.traces {
        std::fs::create_dir_all(dir).map_err(|e| io_error("create the trace folder", dir, e))?;
        for (r, run) in &runs {
            oon_config::files::write_jsonl(&dir.join(r.trace_file_name()), run.trace.iter())?;
        }
    }
    let records: Vec<RunRecord> = runs.into_iter().map(|(r, _)| r).collect();
    if let Some(file) = &options.out {
        oon_config::files::write_jsonl(file, records.iter())?;
    }
    let refs: Vec<&RunRecord> = records.iter().collect();
    let (pooled, per_house) = oon_bench::summaries_by_house(&methods, &refs);
    let levels: Vec<LevelRates> = methods
        .iter()
        .map(|m| {
            let mine: Vec<&RunRecord> = records.iter().filter(|r| r.method == *m).collect();
            LevelRates::new(*m, &mine)
        })
        .collect();
    let failures = oon_bench::failure::failure_counts(&refs);
    Ok(NavBenchOutcome {
        methods,
        houses: built.len(),
        sequences: seqs.len(),
        records,
        pooled,
        per_house,
        levels,
        failures,
    })
}
