//! The end-to-end jobs of openobject-nav as library functions, each the whole of one CLI
//! command: [`demo::run_demo`] (scan → record → map → graph → tasks → navigate → pictures and
//! metrics) and [`paper::run_paper`] (the paper's experiments with their resume logic), and
//! loading the models they use from the asset home ([`models`]). A job reports its progress
//! through [`Progress`] and returns what it made; printing is the caller's.

pub mod commonsense;
pub mod demo;
pub mod graph;
pub mod mapping;
pub mod models;
pub mod navigate;
pub mod paper;
mod progress;
pub mod ros2;
pub mod sim;

use std::path::{Path, PathBuf};

pub use demo::{DemoHouse, DemoOptions, DemoOutcome, run_demo};
pub use models::{LlmBackend, LlmChoice};
pub use navigate::{
    NavBenchOptions, NavBenchOutcome, NavigateOptions, run_nav_bench, run_navigate,
};
/// A source of the knowledge base (`commonsense rank --kb-without`).
pub use oon_kb::Source as KbSource;
pub use paper::{PaperOptions, PaperOutcome, run_paper};
pub use progress::{Progress, Silent};

/// Why a job stopped. Each lower crate's error passes through unchanged (it names the file,
/// field and reason); the job's own say what it was doing.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// An option is out of range or unknown.
    #[error("{0}")]
    Option(String),
    /// A file or folder could not be read or written.
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The output folder could not be made.
    #[error("cannot create the output folder {path} (give another with --out DIR): {source}")]
    OutputFolder {
        /// The folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The house has no task sequence of the goals asked for.
    #[error(
        "{scene}: no sequence of {goals} goals: {source} (try another --seed, more --rooms or fewer --goals)"
    )]
    NoSequence {
        /// The house.
        scene: String,
        /// Goals asked for.
        goals: usize,
        /// Why not.
        source: oon_sim::TaskError,
    },
    /// Goals could not be placed in the house.
    #[error("{path}: {source}")]
    Goals {
        /// The scene file.
        path: PathBuf,
        /// Why not.
        source: oon_sim::TaskError,
    },
    /// An image goal's picture or detections are unusable.
    #[error("{path}: {reason}")]
    ImageGoal {
        /// The picture.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Frames to map have no detections.
    #[error(
        "no detections at {path}: give --detector nanodet (a real detector, run on the frames) or --detections DIR (per frame NNNNNN.png + NNNNNN.json, see docs/mapping.md)"
    )]
    NoDetections {
        /// Where they were looked for.
        path: PathBuf,
    },
    /// A folder given as a simulator recording is not one.
    #[error("{path} is not a simulator recording: {source}")]
    NotARecording {
        /// The folder.
        path: PathBuf,
        /// Why not.
        source: oon_config::files::FileError,
    },
    /// The scan kept no log of what it saw.
    #[error("the scan kept no log of what it saw")]
    NoSeenLog,
    /// The paper's run has no scene.
    #[error("no scenes: paper.generated_houses is empty and paper.procthor_house is off")]
    NoScenes,
    /// The output folder's `run.json` is not a run description.
    #[error("{path}: not a run description: {source}")]
    BadRunDescription {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        source: serde_json::Error,
    },
    /// The output folder holds a run made with other settings.
    #[error(
        "{out} holds a run made with other settings (--quick, --seed, --llm or the config differ): resume it with the same ones, or give another --out"
    )]
    OtherSettings {
        /// The folder.
        out: PathBuf,
    },
    /// A line of the results file is not a result record.
    #[error("{path}:{line}: not a result record: {source}")]
    BadRecord {
        /// The file.
        path: PathBuf,
        /// Its line, from 1.
        line: usize,
        /// What is wrong.
        source: serde_json::Error,
    },
    /// A result could not be written as JSON.
    #[error("cannot write a result as JSON: {0}")]
    Json(serde_json::Error),
    /// A model or data file is missing from the asset home.
    #[error(transparent)]
    Missing(#[from] oon_config::MissingAsset),
    /// A file the job reads or writes (a scene, a map, a recording, …).
    #[error(transparent)]
    File(#[from] oon_config::files::FileError),
    /// The text encoder.
    #[error(transparent)]
    Embed(#[from] oon_core::EmbedError),
    /// A rosbag2 recording.
    #[error(transparent)]
    Bag(#[from] oon_rosbag::BagError),
    /// The live ROS 2 node.
    #[error(transparent)]
    Ros2(#[from] oon_ros2::NodeError),
    /// The object detector's model.
    #[error(transparent)]
    Detector(#[from] oon_detect::DetectError),
    /// The commonsense backend.
    #[error(transparent)]
    Commonsense(#[from] oon_core::CommonsenseError),
    /// The local model.
    #[error(transparent)]
    LocalModel(#[from] oon_llm::LocalModelError),
    /// The knowledge base.
    #[error(transparent)]
    Kb(#[from] oon_kb::KbError),
    /// The house generator.
    #[error(transparent)]
    Generate(#[from] oon_sim::GenerateError),
    /// The task generator.
    #[error(transparent)]
    Task(#[from] oon_sim::TaskError),
    /// The scan.
    #[error(transparent)]
    Scan(#[from] oon_bench::ScanError),
    /// A graph.
    #[error(transparent)]
    Crsg(#[from] oon_crsg::CrsgError),
    /// Scoring a graph.
    #[error(transparent)]
    Eval(#[from] oon_bench::EvalError),
    /// Mapping a scene for the benchmark.
    #[error(transparent)]
    MappingRun(#[from] oon_bench::MappingRunError),
    /// A navigation run.
    #[error(transparent)]
    NavRun(#[from] oon_bench::NavRunError),
    /// A picture.
    #[error(transparent)]
    Viz(#[from] oon_viz::VizError),
}

/// An I/O error of `action` on `path`.
pub(crate) fn io_error(action: &'static str, path: &Path, source: std::io::Error) -> PipelineError {
    PipelineError::Io {
        action,
        path: path.to_owned(),
        source,
    }
}

/// Writes `bytes` to `path` atomically (temp file, then rename).
pub(crate) fn write(path: &Path, bytes: &[u8]) -> Result<(), PipelineError> {
    oon_config::files::write_atomic(path, bytes).map_err(|e| io_error("write", path, e))
}

/// [`oon_bench::run_scan`] telling `progress` each room ("rooms scanned").
pub fn scan_with_progress(
    scene: &oon_sim::Scene,
    nav: &oon_sim::NavGrid,
    cfg: &oon_config::Config,
    options: oon_bench::ScanOptions<'_>,
    progress: &dyn Progress,
) -> Result<oon_bench::ScannedHouse, oon_bench::ScanError> {
    progress.begin("rooms scanned", 0);
    let scanned = oon_bench::run_scan(
        scene,
        nav,
        cfg,
        options,
        |room, rooms| {
            progress.set_len(rooms as u64);
            progress.message(room);
            progress.step();
        },
        |_| (),
    )?;
    progress.end();
    Ok(scanned)
}
