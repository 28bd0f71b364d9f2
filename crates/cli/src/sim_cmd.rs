//! `openobject-nav sim …`: the household simulator.

use std::path::PathBuf;

use clap::Subcommand;
use oon_sim::{HouseGenerator, HousePriors};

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

/// Runs a simulator subcommand.
pub fn run(cmd: SimCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Generate { seed, rooms, out } => {
            let need = |f: &str| ctx.home.require(ctx.home.procthor_db(f));
            let priors = HousePriors::load(
                &need("asset-database.json")?,
                &need("placement-annotations.json")?,
                &need("receptacles.json")?,
            )?;
            let scene = HouseGenerator::new(&ctx.config.house, &priors).forward(seed, rooms)?;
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
        SimCommand::Map { scene, scale, out } => {
            let scene = oon_sim::Scene::load(&scene)?;
            let nav = oon_sim::NavGrid::from_scene(
                &scene,
                ctx.config.grid.cell_m,
                ctx.config.robot.radius_m,
            );
            crate::pictures::save_top_down(&scene, &nav, scale.clamp(5.0, 200.0), &out)?;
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
            let renderer = oon_sim::Renderer::new(&scene, (robot.depth_min_m, robot.depth_max_m));
            let height = (width * 3 / 4).max(1);
            let k = oon_geom::PinholeIntrinsics::from_hfov(width.max(1), height, robot.hfov_deg);
            let pose = oon_sim::camera_pose(
                glam::Vec2::new(x, y),
                yaw.to_radians(),
                robot.camera_height_m,
            );
            let frame = renderer.forward(&k, &pose);
            let seen: std::collections::BTreeSet<u32> =
                frame.instance.iter().copied().filter(|i| *i > 0).collect();
            crate::pictures::save_rgb_depth(&frame, robot.depth_max_m, &out)?;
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
