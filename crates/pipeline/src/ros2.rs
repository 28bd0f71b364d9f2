//! The live ROS 2 node as a job ([`run_ros2_node`]): the models loaded, the graph read, the
//! node run (`oon_ros2::run`) until told to stop, the graph as it then stands written.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use oon_config::{AssetHome, Config};
use oon_crsg::Crsg;
use oon_mapping::DetectorSegmenter;
use oon_nav::Method;

use crate::PipelineError;
use crate::models::{self, LlmChoice};

/// What [`run_ros2_node`] runs.
#[derive(Debug, Clone)]
pub struct Ros2Options {
    /// The graph to start from (`graph build`'s, or a previous run's `--graph-out`).
    pub graph: PathBuf,
    /// Write the graph as it stands when the node stops (atomically).
    pub graph_out: Option<PathBuf>,
    /// The method.
    pub method: Method,
    /// Seeds every random choice.
    pub seed: u64,
    /// Stop after this many seconds.
    pub max_seconds: Option<f64>,
    /// Look picture goals up by CLIP with this OpenAI-CLIP folder.
    pub clip: Option<PathBuf>,
    /// The commonsense backend.
    pub llm: LlmChoice,
}

/// Runs the node (NanoDet for the frames and the goal pictures) until `stop` is set or
/// `options.max_seconds` pass.
pub fn run_ros2_node(
    home: &AssetHome,
    cfg: &Config,
    options: &Ros2Options,
    stop: &AtomicBool,
) -> Result<oon_ros2::NodeSummary, PipelineError> {
    let graph = Crsg::load(&options.graph)?;
    let encoder = models::text_encoder(home, cfg)?;
    let llm = models::commonsense_backend(home, cfg, &options.llm, encoder.clone())?;
    let detector = models::detector(home, cfg)?;
    let clip = match &options.clip {
        Some(dir) => Some(oon_embed::ClipEncoder::load(dir)?),
        None => None,
    };
    let llm_check = llm.image_check(cfg);
    let mut segmenter = DetectorSegmenter::new(&detector, cfg);
    let mut node_models = oon_ros2::NodeModels {
        nav: oon_nav::Models {
            text: encoder.as_ref(),
            image: clip.as_ref().map(|c| c as &dyn oon_core::ImageEncoder),
            commonsense: llm.commonsense.as_ref(),
            image_check: llm_check.as_ref().map(|c| c as &dyn oon_nav::ImageCheck),
        },
        segmenter: &mut segmenter,
        detector: &detector,
    };
    let summary = oon_ros2::run(
        cfg,
        oon_ros2::RunOptions {
            graph,
            method: options.method,
            seed: options.seed,
            max_seconds: options.max_seconds,
        },
        &mut node_models,
        stop,
    )?;
    if let Some(out) = &options.graph_out {
        summary.graph.save(out)?;
    }
    Ok(summary)
}
