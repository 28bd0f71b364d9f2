//! `openobject-nav sim …`: the household simulator.

use std::path::PathBuf;

use clap::Subcommand;
use oon_sim::HouseGenerator;

use crate::AppContext;

/// Simulator subcommands.
#[derive(Subcommand)]
pub enum SimCommand {
    /// Generate a furnished house from a seed, with ProcTHOR's priors.
    ///
    /// Example: openobject-nav sim generate --seed 7 --rooms 6 --out house.json
    Generate {
        /// The seed: the same seed gives the same house, bit for bit.
        #[arg(long)]
        seed: u64,
        /// Number of rooms (default: drawn from house.rooms_min..=house.rooms_max).
        #[arg(long)]
        rooms: Option<usize>,
        /// Where to write the scene (atomically).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Draw a scene from above: rooms by type, navigable area, furniture, small objects,
    /// walls and doors (PNG).
    ///
    /// Example: openobject-nav sim map --scene house.json --out top.png
    Map {
        /// The scene file.
        #[arg(long)]
        scene: PathBuf,
        /// Pixels per metre.
        #[arg(long, default_value_t = 40.0)]
        scale: f32,
        /// Where to write the PNG.
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Record a coverage tour of every room: the "pre-collected RGB-D data" of the paper.
    ///
    /// Writes rgb/, depth/ (16-bit mm), instance/, detections/, poses.txt (TUM) and
    /// intrinsics.json; see docs/simulator.md.
    ///
    /// Example: openobject-nav sim record --scene house.json --out rec/ --perfect
    Record {
        /// The scene file.
        #[arg(long)]
        scene: PathBuf,
        /// The recording folder (created).
        #[arg(long, short)]
        out: PathBuf,
        /// Turn every perception error off.
        #[arg(long)]
        perfect: bool,
        /// Also write the recording as a rosbag2 MCAP file (colour, registered depth, camera
        /// info and tf, as a ROS 2 camera publishes them; [ros] record_*); map it with
        /// `map --bag OUT.mcap --detections DIR/detections` or `--detector nanodet`; see
        /// docs/ros2.md.
        #[arg(long, value_name = "OUT.mcap")]
        bag: Option<PathBuf>,
    },
    /// Make task sequences: 4–5 goals (text, relational, image) with the targets moved after
    /// the scan and more objects moved before every goal ([tasks] in the config).
    ///
    /// Prints the goals; with --out writes tasks.json, each image goal's picture
    /// (goal-S-G.png) and its detections (goal-S-G/000000.png + .json, for
    /// `navigate --image-goal`).
    ///
    /// Example: openobject-nav sim tasks --scene house.json --seed 1 --sequences 3 --out tasks/
    Tasks {
        /// The scene file (as scanned).
        #[arg(long)]
        scene: PathBuf,
        /// Seed of the first sequence; the others take the next seeds.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// How many sequences.
        #[arg(long, default_value_t = 1)]
        sequences: u64,
        /// Folder for tasks.json and the goal pictures (created).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Print the sequences as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Render what the robot's camera sees from a pose: RGB and depth side by side (PNG).
    ///
    /// Example: openobject-nav sim view --scene house.json --x 9.0 --y 3.0 --yaw 90 --out view.png
    View {
        /// The scene file.
        #[arg(long)]
        scene: PathBuf,
        /// Robot position x, metres (world frame).
        #[arg(long)]
        x: f32,
        /// Robot position y, metres.
        #[arg(long)]
        y: f32,
        /// Heading, degrees counter-clockwise from +x.
        #[arg(long, default_value_t = 0.0)]
        yaw: f32,
        /// Image width in pixels (height is 3/4 of it).
        #[arg(long, default_value_t = 320)]
        width: u32,
        /// Where to write the PNG.
        #[arg(long, short)]
        out: PathBuf,
    },
}

/// `sim tasks`: sequences, printed and optionally written with their goal pictures.
fn tasks(
    ctx: &AppContext,
    scene_file: &std::path::Path,
    seed: u64,
    sequences: u64,
    out: Option<&std::path::Path>,
    json: bool,
) -> anyhow::Result<()> {
    let oon_pipeline::sim::TaskFiles {
        sequences: seqs,
        document: doc,
    } = oon_pipeline::sim::make_tasks(&ctx.home, &ctx.config, scene_file, seed, sequences, out)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else if !ctx.quiet {
        print!("{}", oon_viz::tables::tasks_table(&seqs));
        if let Some(dir) = out {
            println!("-> {}", dir.join("tasks.json").display());
        }
    }
    Ok(())
}

/// Runs a simulator subcommand.
pub fn run(cmd: SimCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Generate { seed, rooms, out } => {
            let priors = ctx.priors()?;
            let scene = HouseGenerator::new(&ctx.config.house, &priors).generate(seed, rooms)?;
            scene.save(&out)?;
            if !ctx.quiet {
                let carried = scene.objects.iter().filter(|o| o.parent.is_some()).count();
                println!(
                    "generated {}: {} rooms, {} doors, {} furniture, {} small objects -> {}",
                    scene.name,
                    scene.rooms.len(),
                    scene.doors.len(),
                    scene.objects.len() - carried,
                    carried,
                    out.display()
                );
            }
            Ok(())
        }
        SimCommand::Record {
            scene,
            out,
            perfect,
            bag,
        } => {
            let scene = oon_sim::Scene::load(&scene)?;
            let cfg = &ctx.config;
            let nav = oon_sim::NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
            let options = oon_bench::ScanOptions {
                perfect,
                keep_seen: false,
                record_to: Some(&out),
            };
            let recorded = crate::progress::scan_with_bar(&scene, &nav, cfg, options, ctx.quiet)?;
            let (frames, scan) = (recorded.frames, recorded.scan);
            if !ctx.quiet {
                println!(
                    "recorded {frames} frames of {} ({} rooms) -> {}",
                    scene.name,
                    scan.rooms_visited,
                    out.display()
                );
            }
            if let Some(bag) = bag {
                let bars = crate::progress::Bars::new(ctx.quiet);
                let written = oon_pipeline::mapping::write_recording_bag(cfg, &out, &bag, &bars)?;
                if !ctx.quiet {
                    println!(
                        "wrote {} frames ({} skipped) -> {}",
                        written.frames,
                        written.skipped,
                        bag.display()
                    );
                }
            }
            Ok(())
        }
        SimCommand::Tasks {
            scene,
            seed,
            sequences,
            out,
            json,
        } => tasks(ctx, &scene, seed, sequences, out.as_deref(), json),
        SimCommand::Map { scene, scale, out } => {
            let scene = oon_sim::Scene::load(&scene)?;
            let nav = oon_sim::NavGrid::from_scene(
                &scene,
                ctx.config.grid.cell_m,
                ctx.config.robot.radius_m,
            );
            oon_viz::pictures::save_top_down(&scene, &nav, scale.clamp(5.0, 200.0), &out)?;
            if !ctx.quiet {
                println!("top-down map of {} -> {}", scene.name, out.display());
            }
            Ok(())
        }
        SimCommand::View {
            scene,
            x,
            y,
            yaw,
            width,
            out,
        } => {
            let scene = oon_sim::Scene::load(&scene)?;
            let robot = &ctx.config.robot;
            let renderer = oon_sim::Renderer::new(&scene, robot);
            let height = (width * 3 / 4).max(1);
            let k = oon_geom::PinholeIntrinsics::from_hfov(width.max(1), height, robot.hfov_deg);
            let pose = oon_sim::camera_pose(
                glam::Vec2::new(x, y),
                yaw.to_radians(),
                robot.camera_height_m,
            );
            let frame = renderer.render(&k, &pose);
            let seen: std::collections::BTreeSet<u32> =
                frame.instance.iter().copied().filter(|i| *i > 0).collect();
            oon_viz::pictures::save_rgb_depth(&frame, robot.depth_max_m, &out)?;
            if !ctx.quiet {
                let names: Vec<&str> = seen
                    .iter()
                    .filter_map(|i| {
                        scene
                            .objects
                            .get(*i as usize - 1)
                            .map(|o| o.object_type.as_str())
                    })
                    .collect();
                println!(
                    "{} objects in view: {} -> {}",
                    names.len(),
                    names.join(", "),
                    out.display()
                );
            }
            Ok(())
        }
    }
}
