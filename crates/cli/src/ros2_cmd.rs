//! `openobject-nav ros2 …`: the live ROS 2 node.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context as _;
use clap::Args;
use oon_nav::Method;

use crate::{AppContext, models};

/// `ros2 --graph crsg.json`.
#[derive(Args)]
pub struct Ros2Args {
    /// The graph to start from (`graph build`'s, or a previous run's --graph-out).
    #[arg(long, value_name = "FILE")]
    graph: PathBuf,
    /// Write the graph as it stands when the node stops (Ctrl-C or --max-seconds).
    #[arg(long, value_name = "FILE")]
    graph_out: Option<PathBuf>,
    /// The DDS domain (default ros.domain_id; ROS_DOMAIN_ID when set).
    #[arg(long, value_name = "N")]
    domain_id: Option<u32>,
    /// The colour image topic (default ros.rgb_topic, else ros.record_rgb_topic).
    #[arg(long, value_name = "TOPIC")]
    rgb_topic: Option<String>,
    /// The depth image topic (16UC1 mm or 32FC1 m, registered to colour).
    #[arg(long, value_name = "TOPIC")]
    depth_topic: Option<String>,
    /// The camera-info topic.
    #[arg(long, value_name = "TOPIC")]
    camera_info_topic: Option<String>,
    /// The camera's optical frame in tf (default: the colour images' frame_id).
    #[arg(long, value_name = "FRAME")]
    frame_id: Option<String>,
    /// The method: ours, ours-text, ours-llm, only-carriers-random, only-carriers-llm,
    /// no-update, reset-each-goal, nearest-unexplored.
    #[arg(long, default_value = "ours")]
    method: String,
    /// Seeds every random choice.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_name = "S")]
    max_seconds: Option<f64>,
    /// Look picture goals up by CLIP with this OpenAI-CLIP folder (docs/clip.md).
    #[arg(long, value_name = "DIR")]
    clip: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    llm: models::LlmArgs,
}

/// Runs the node until Ctrl-C or --max-seconds.
pub fn run(args: Ros2Args, ctx: &AppContext) -> anyhow::Result<()> {
    let method: Method = args.method.parse()?;
    let mut config = ctx.config.clone();
    let env_domain = std::env::var("ROS_DOMAIN_ID").ok();
    let domain = match (args.domain_id, env_domain) {
        (Some(d), _) => Some(d),
        (None, Some(v)) => Some(
            v.trim()
                .parse::<u32>()
                .with_context(|| format!("ROS_DOMAIN_ID={v:?} is not a domain number"))?,
        ),
        (None, None) => None,
    };
    if let Some(d) = domain {
        anyhow::ensure!(d <= 232, "--domain-id {d}: a ROS 2 domain is 0–232");
        config.ros.domain_id = d;
    }
    for (value, field) in [
        (args.rgb_topic, &mut config.ros.rgb_topic),
        (args.depth_topic, &mut config.ros.depth_topic),
        (args.camera_info_topic, &mut config.ros.camera_info_topic),
        (args.frame_id, &mut config.ros.camera_frame),
    ] {
        if let Some(v) = value {
            *field = v;
        }
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot catch Ctrl-C")?;
    let options = oon_pipeline::ros2::Ros2Options {
        graph: args.graph,
        graph_out: args.graph_out.clone(),
        method,
        seed: args.seed,
        max_seconds: args.max_seconds,
        clip: args.clip,
        llm: args.llm.choice(),
    };
    let summary = oon_pipeline::ros2::run_ros2_node(&ctx.home, &config, &options, &stop)?;
    let in_layer = |layer| {
        summary
            .graph
            .objects
            .iter()
            .filter(|o| o.layer == layer)
            .count()
    };
    let (carriers, objects) = (
        in_layer(oon_crsg::Layer::Carrier),
        in_layer(oon_crsg::Layer::Object),
    );
    if args.json {
        let out = serde_json::json!({
            "frames": summary.frames,
            "skipped": summary.skipped,
            "malformed": summary.malformed,
            "rooms": summary.graph.rooms.len(),
            "carriers": carriers,
            "objects": objects,
            "results": summary.results,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if !ctx.quiet {
        println!(
            "mapped {} frames ({} skipped, {} malformed messages); {} goals; graph: {} rooms, {} carriers, {} objects{}",
            summary.frames,
            summary.skipped,
            summary.malformed,
            summary.results.len(),
            summary.graph.rooms.len(),
            carriers,
            objects,
            args.graph_out
                .map(|p| format!(" -> {}", p.display()))
                .unwrap_or_default()
        );
        for r in &summary.results {
            println!(
                "  {}: {}{}",
                r.goal,
                r.reason,
                r.caption
                    .as_ref()
                    .map(|c| format!(" ({c})"))
                    .unwrap_or_default()
            );
        }
    }
    Ok(())
}
