//! `openobject-nav scene …`: import ProcTHOR houses, show scenes.

use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;
use oon_sim::Scene;
use oon_sim::procthor::{AssetDatabase, import_house};

use crate::AppContext;

/// Scene subcommands.
#[derive(Subcommand)]
pub enum SceneCommand {
    /// Convert a ProcTHOR house JSON into an openobject-nav scene file.
    ///
    /// Object sizes come from ProcTHOR's asset database in the asset home.
    ///
    /// Example: openobject-nav scene import-procthor ../shared/data/procthor-houses/procthor_train_1.json --out house.json
    ImportProcthor {
        /// The ProcTHOR house file.
        house: PathBuf,
        /// Where to write the scene (written atomically; nothing is written on error).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Print a scene's rooms, counts, and what each carrier holds.
    ///
    /// Example: openobject-nav scene show house.json --json
    Show {
        /// A scene file (from `scene import-procthor` or `sim generate`).
        scene: PathBuf,
        /// Print JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a scene subcommand.
pub fn run(cmd: SceneCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        SceneCommand::ImportProcthor { house, out } => {
            let db_path = ctx
                .home
                .require(ctx.home.procthor_db("asset-database.json"))?;
            let assets = AssetDatabase::load(&db_path)?;
            let scene = import_house(&house, &assets)?;
            scene.save(&out)?;
            if !ctx.quiet {
                let carried = scene.objects.iter().filter(|o| o.parent.is_some()).count();
                println!(
                    "imported {}: {} rooms, {} objects ({} carried) -> {}",
                    house.display(),
                    scene.rooms.len(),
                    scene.objects.len(),
                    carried,
                    out.display()
                );
            }
            Ok(())
        }
        SceneCommand::Show { scene, json } => {
            let loaded = Scene::load(&scene).map_err(anyhow::Error::from).with_context(|| {
                if looks_like_procthor(&scene) {
                    format!(
                        "{} looks like a ProcTHOR house, not a scene file: convert it first with \
                         `openobject-nav scene import-procthor {} --out scene.json`",
                        scene.display(),
                        scene.display()
                    )
                } else {
                    format!("cannot load scene {}", scene.display())
                }
            })?;
            let summary = loaded.summary();
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                print!("{}", oon_viz::tables::scene_summary(&loaded, &summary));
            }
            Ok(())
        }
    }
}

fn looks_like_procthor(path: &std::path::Path) -> bool {
    std::fs::read(path)
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .is_some_and(|v| v.get("format").is_none() && v.get("proceduralParameters").is_some())
}
