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
    }
}
