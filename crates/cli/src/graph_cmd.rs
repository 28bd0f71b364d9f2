//! `openobject-nav graph …` and `openobject-nav query`: build, show, evaluate and query a
//! Carrier-Relationship Scene Graph.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use oon_crsg::{Crsg, CrsgBuilder, QueryEngine};
use oon_mapping::InstanceMap;
use oon_sim::{GtMapBuilder, Scene};
use serde::Serialize;

use crate::table::Table;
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
            let encoder = models::text_encoder(ctx)?;
            let commonsense = models::commonsense(ctx, encoder.clone())?;
            let map = match (scene, map) {
                (Some(scene), _) => {
                    let scene = Scene::load(&scene)?;
                    GtMapBuilder::new(&ctx.config.gt_map).build(&scene, encoder.as_ref())?
                }
                (None, Some(map)) => InstanceMap::load(&map)?,
                (None, None) => anyhow::bail!("give --scene or --map"),
            };
            let (graph, _report) =
                CrsgBuilder::new(&ctx.config.crsg).build(&map, encoder.as_ref(), &commonsense)?;
            graph.save(&out)?;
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
                println!("{}", serde_json::to_string_pretty(&tree_json(&graph))?);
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
            let mut t = Table::new(&["metric", "value"]).right(1);
            for (k, v) in [
                ("edge precision", format!("{:.3}", eval.edge_precision)),
                ("edge recall", format!("{:.3}", eval.edge_recall)),
                ("carrier recall", format!("{:.3}", eval.carrier_recall)),
                ("room IoU (mean)", format!("{:.3}", eval.room_iou_mean)),
                (
                    "room type accuracy",
                    format!("{:.3}", eval.room_type_accuracy),
                ),
                (
                    "rooms found / true",
                    format!("{} / {}", eval.rooms_found, eval.rooms_true),
                ),
                (
                    "edges found / true",
                    format!("{} / {}", eval.edges_found, eval.edges_true),
                ),
            ] {
                t.row(vec![k.to_owned(), v]);
            }
            print!("{}", t.render());
            let mut r = Table::new(&["room", "type", "found", "found type", "IoU"]).right(4);
            for m in &eval.rooms {
                r.row(vec![
                    m.true_id.clone(),
                    m.true_type.clone(),
                    m.found_id.map_or("-".into(), |i| i.to_string()),
                    m.found_type.clone().unwrap_or_else(|| "-".into()),
                    format!("{:.3}", m.iou),
                ]);
            }
            print!("\n{}", r.render());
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
    let mut t = Table::new(&["#", "object", "carrier", "room", "score"])
        .right(0)
        .right(4);
    for (i, h) in hits.iter().enumerate() {
        t.row(vec![
            (i + 1).to_string(),
            format!("{} #{}", h.caption, h.object_id),
            h.carrier_caption
                .as_ref()
                .zip(h.carrier_id)
                .map_or("-".into(), |(c, id)| format!("{c} #{id}")),
            h.room_type
                .as_ref()
                .zip(h.room_id)
                .map_or("-".into(), |(t, id)| format!("{t} #{id}")),
            format!("{:.3}", h.score),
        ]);
    }
    print!("{}", t.render());
    Ok(())
}

#[derive(Serialize)]
struct TreeObject<'a> {
    id: u32,
    caption: &'a str,
}

#[derive(Serialize)]
struct TreeCarrier<'a> {
    id: u32,
    caption: &'a str,
    carried: Vec<TreeObject<'a>>,
}

fn tree_json(g: &Crsg) -> serde_json::Value {
    let carrier = |c: &'_ oon_crsg::ObjectNode| -> serde_json::Value {
        serde_json::json!(TreeCarrier {
            id: c.id,
            caption: c.caption(),
            carried: g
                .carried_by(c.id)
                .map(|k| TreeObject {
                    id: k.id,
                    caption: k.caption()
                })
                .collect(),
        })
    };
    let mut rooms: Vec<serde_json::Value> = g
        .rooms
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id, "type": r.room_type, "area_m2": r.area_m2,
                "carriers": g.carriers().filter(|c| c.room == Some(r.id)).map(carrier).collect::<Vec<_>>(),
            })
        })
        .collect();
    let outside: Vec<serde_json::Value> = g
        .carriers()
        .filter(|c| c.room.is_none())
        .map(carrier)
        .collect();
    if !outside.is_empty() {
        rooms.push(
            serde_json::json!({ "id": null, "type": null, "area_m2": null, "carriers": outside }),
        );
    }
    serde_json::json!({ "source": g.source, "rooms": rooms })
}
