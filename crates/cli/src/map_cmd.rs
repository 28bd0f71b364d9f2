//! `openobject-nav map …`: RGB-D frames + detections → an instance map, and its evaluation.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use crate::AppContext;

/// `map --frames DIR --out map.json`, or `map eval …`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct MapArgs {
    #[command(subcommand)]
    command: Option<MapCommand>,
    /// The RGB-D dataset: a simulator recording, a TUM RGB-D sequence, a Replica scene
    /// folder, or a folder like ../shared/data/rgbd-kinect-5frames.
    #[arg(
        long,
        required_unless_present = "bag",
        conflicts_with = "bag",
        value_name = "DIR"
    )]
    frames: Option<PathBuf>,
    /// A rosbag2 recording (MCAP): colour and depth `sensor_msgs/msg/Image`, `CameraInfo` and
    /// `tf` (topics found by type unless named; see docs/ros2.md). Detections: --detector,
    /// --detections DIR, or RUN.detections/ beside the file.
    #[arg(long, value_name = "RUN.mcap")]
    bag: Option<PathBuf>,
    /// The bag's colour image topic (default: found by type and encoding; ros.rgb_topic).
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    rgb_topic: Option<String>,
    /// The bag's depth image topic (16UC1 mm or 32FC1 m, registered to colour).
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    depth_topic: Option<String>,
    /// The bag's camera-info topic.
    #[arg(long, value_name = "TOPIC", requires = "bag")]
    camera_info_topic: Option<String>,
    /// The camera's optical frame in tf (default: the colour images' frame_id).
    #[arg(long, value_name = "FRAME", requires = "bag")]
    frame_id: Option<String>,
    /// The world frame poses are taken in (default: the root of the camera's tf tree).
    #[arg(long, value_name = "FRAME", requires = "bag")]
    world_frame: Option<String>,
    /// The detection files (NNNNNN.png + NNNNNN.json per frame, see docs/mapping.md);
    /// default DIR/detections.
    #[arg(long, value_name = "DIR", conflicts_with = "detector")]
    detections: Option<PathBuf>,
    /// Run a real object detector on the frames instead of reading detection files:
    /// `nanodet` (NanoDet-g, COCO's 80 classes, through candle; its boxes are cut to the
    /// object's surface with depth; fetched by scripts/fetch-assets.sh). For a dataset whose
    /// world is not z up, set `mapping.world_up` in the config (about [0, -1, 0] for the
    /// Kinect sample).
    #[arg(long, value_name = "NAME")]
    detector: Option<String>,
    /// Also write pictures into DIR: each frame with the detections the map received
    /// (detections-NNNNNN.png) and the map from above (map-from-above.png).
    #[arg(long, value_name = "DIR")]
    pictures: Option<PathBuf>,
    /// Where to write the instance map (atomically).
    #[arg(long, short, required = true)]
    out: Option<PathBuf>,
    /// Use every n-th frame (default mapping.frame_stride).
    #[arg(long)]
    stride: Option<usize>,
    /// Also give every object a CLIP feature of its image crops, from this OpenAI-CLIP
    /// folder (config.json, model.safetensors, tokenizer.json; see docs/clip.md).
    #[arg(long, value_name = "DIR")]
    clip: Option<PathBuf>,
}

#[derive(Subcommand)]
enum MapCommand {
    /// Compare an instance map with a scene's ground truth: instance precision and recall
    /// (objects larger than map_eval.min_size_m; a match is the same instance, most of its
    /// points in the object's box, within map_eval.match_radius_m) and centroid error.
    ///
    /// Example: openobject-nav map eval --map map.json --scene house.json --frames rec --json
    Eval {
        /// The instance map.
        #[arg(long)]
        map: PathBuf,
        /// The scene it was made of.
        #[arg(long)]
        scene: PathBuf,
        /// The simulator recording the map was made from: then only objects it shows
        /// (map_eval.visible_min_pixels in map_eval.visible_min_frames frames) count.
        #[arg(long, value_name = "DIR")]
        frames: Option<PathBuf>,
        /// Print `{"precision", "recall", "centroid_error_median_m", "matched",
        /// "true_objects", …}`.
        #[arg(long)]
        json: bool,
    },
    /// The mapping experiment: scan generated houses and the real ProcTHOR house with the
    /// simulated robot, with perfect and with default perception, fuse each scan, and print
    /// instance precision / recall, centroid error and the graph's edge F1 against the truth.
    ///
    /// Example: openobject-nav map bench --seeds 1,2,3
    Bench {
        /// Seeds of the generated houses.
        #[arg(long, value_delimiter = ',', default_values_t = [1u64, 2, 3])]
        seeds: Vec<u64>,
        /// Leave out the ProcTHOR house (../shared/data/procthor-houses/procthor_train_1.json).
        #[arg(long)]
        no_procthor: bool,
        /// Print the rows as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Opens `dir` as a simulator recording (it has `intrinsics.json`) or any other dataset.
/// Runs `map`.
pub fn run(args: MapArgs, ctx: &AppContext) -> anyhow::Result<()> {
    if let Some(MapCommand::Eval {
        map,
        scene,
        frames,
        json,
    }) = args.command
    {
        return eval(ctx, &map, &scene, frames.as_deref(), json);
    }
    if let Some(MapCommand::Bench {
        seeds,
        no_procthor,
        json,
    }) = args.command
    {
        return bench(ctx, &seeds, !no_procthor, json);
    }
    let (Some(frames), Some(out)) = (args.frames.or(args.bag.clone()), args.out) else {
        anyhow::bail!("give --frames DIR (or --bag RUN.mcap) and --out FILE");
    };
    let mut config = ctx.config.clone();
    for (value, field) in [
        (args.rgb_topic, &mut config.ros.rgb_topic),
        (args.depth_topic, &mut config.ros.depth_topic),
        (args.camera_info_topic, &mut config.ros.camera_info_topic),
        (args.frame_id, &mut config.ros.camera_frame),
        (args.world_frame, &mut config.ros.world_frame),
    ] {
        if let Some(v) = value {
            *field = v;
        }
    }
    let options = oon_pipeline::mapping::MapFramesOptions {
        bag: args.bag.is_some(),
        frames,
        detections: args.detections,
        out: out.clone(),
        stride: args.stride,
        clip: args.clip,
        detector: args.detector,
        pictures: args.pictures,
    };
    let bars = crate::progress::Bars::new(ctx.quiet);
    let (map, report) = oon_pipeline::mapping::map_frames(&ctx.home, &config, &options, &bars)?;
    if !ctx.quiet {
        let s = report.stats;
        println!(
            "mapped {} of {} frames ({} skipped): {} detections ({} too small, {} too large), \
             {} objects, {} wall and {} floor points -> {}",
            report.fused,
            report.frames,
            report.skipped.len(),
            s.detections,
            s.too_small,
            s.too_large,
            report.objects,
            map.structure.wall_points_in_world.len(),
            map.structure.floor_points_in_world.len(),
            out.display()
        );
    }
    Ok(())
}

fn eval(
    ctx: &AppContext,
    map_file: &Path,
    scene: &Path,
    frames: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let eval = oon_pipeline::mapping::evaluate_map_file(&ctx.config, map_file, scene, frames)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&eval)?);
        return Ok(());
    }
    print!("{}", oon_viz::tables::map_eval_table(&eval));
    Ok(())
}

fn bench(ctx: &AppContext, seeds: &[u64], procthor: bool, json: bool) -> anyhow::Result<()> {
    let bars = crate::progress::Bars::new(ctx.quiet || json);
    let runs =
        oon_pipeline::mapping::run_map_bench(&ctx.home, &ctx.config, seeds, procthor, &bars)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&runs)?);
        return Ok(());
    }
    print!("{}", oon_viz::tables::map_bench_table(&runs));
    Ok(())
}
