//! `openobject-nav graph …` and `openobject-nav query`: build, show, evaluate and query a
//! Carrier-Relationship Scene Graph.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use oon_crsg::{Crsg, QueryEngine};
use oon_sim::Scene;

use crate::{AppContext, models};

/// Graph subcommands.
#[derive(Subcommand)]
pub enum GraphCommand {
    /// Build the graph from a scene's ground-truth instance map or from an instance map file.
    ///
    /// Example: openobject-nav graph build --scene house.json --out crsg.json
    Build {
        /// A scene file: the graph is built from its ground-truth instance map.
        #[arg(long, conflicts_with = "map", required_unless_present = "map")]
        scene: Option<PathBuf>,
        /// An instance map file.
        #[arg(long)]
        map: Option<PathBuf>,
        /// Where to write the graph (atomically).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Print the tree building → rooms → carriers → carried objects.
    ///
    /// Example: openobject-nav graph show crsg.json
    Show {
        /// The graph file.
        graph: PathBuf,
        /// Print the tree as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Compare a graph with the ground truth of the scene it was built from.
    ///
    /// Example: openobject-nav graph eval --scene house.json --graph crsg.json --json
    Eval {
        /// The scene file.
        #[arg(long)]
        scene: PathBuf,
        /// The graph file.
        #[arg(long)]
        graph: PathBuf,
        /// Print `{"edge_precision", "edge_recall", "carrier_recall", "room_iou_mean",
        /// "rooms_found", "rooms_true", …}`.
        #[arg(long)]
        json: bool,
    },
}

/// Arguments of `query`.
#[derive(Args)]
pub struct QueryArgs {
    /// The graph file.
    #[arg(long)]
    graph: PathBuf,
    /// The goal: "the black cup", "the kettle on the kitchen counter", "a book in the bedroom".
    text: String,
    /// How many results (default: query.top_k of the config).
    #[arg(long)]
    top: Option<usize>,
    /// Print `{"results": [{"object_id", "caption", "carrier_id", "carrier_caption", "room_id",
    /// "room_type", "score"}]}`.
    #[arg(long)]
    json: bool,
}

/// Runs a graph subcommand.
pub fn run(cmd: GraphCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        GraphCommand::Build { scene, map, out } => {
            let source = match (scene, map) {
                (Some(scene), _) => oon_pipeline::graph::GraphSource::Scene(scene),
                (None, Some(map)) => oon_pipeline::graph::GraphSource::Map(map),
                (None, None) => anyhow::bail!("give --scene or --map"),
            };
            let graph = oon_pipeline::graph::build_graph(&ctx.home, &ctx.config, &source, &out)?;
            if !ctx.quiet {
                println!(
                    "built {}: {} rooms, {} carriers, {} carried objects, {} objects in all -> {}",
                    graph.source,
                    graph.rooms.len(),
                    graph.carriers().count(),
                    graph.edge_count(),
                    graph.objects.len(),
                    out.display()
                );
            }
            Ok(())
        }
        GraphCommand::Show { graph, json } => {
            let graph = Crsg::load(&graph)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&graph.tree_json())?);
            } else {
                print!("{}", graph.render_tree());
            }
            Ok(())
        }
        GraphCommand::Eval { scene, graph, json } => {
            let scene = Scene::load(&scene)?;
            let graph_file = graph;
            let graph = Crsg::load(&graph_file)?;
            let eval = oon_bench::evaluate_graph(&scene, &graph)
                .with_context(|| format!("cannot evaluate {}", graph_file.display()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&eval)?);
                return Ok(());
            }
            print!("{}", oon_viz::tables::graph_eval_table(&eval));
            for (label, edges) in [
                ("missed", &eval.missed_edges),
                ("spurious", &eval.spurious_edges),
            ] {
                if !edges.is_empty() {
                    println!("\n{label} edges ({}):", edges.len());
                    for (child, parent) in edges.iter().take(20) {
                        println!("  {child} -> {parent}");
                    }
                }
            }
            Ok(())
        }
    }
}

/// Runs `query`.
pub fn query(args: QueryArgs, ctx: &AppContext) -> anyhow::Result<()> {
    let graph = Crsg::load(&args.graph)?;
    let encoder = models::text_encoder(ctx)?;
    let mut cfg = ctx.config.query.clone();
    if let Some(k) = args.top {
        cfg.top_k = k.max(1);
    }
    let hits = QueryEngine::new(&graph, encoder.as_ref(), &cfg).text(&args.text)?;
    if args.json {
        println!("{}", serde_json::json!({ "results": hits }));
        return Ok(());
    }
    print!("{}", oon_viz::tables::query_table(&hits));
    Ok(())
}
