//! `openobject-nav export …`: the graph, the map and the decision trace in other tools'
//! formats (PLY point clouds, Graphviz DOT, Rerun recordings).

use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;
use oon_crsg::Crsg;
use oon_mapping::InstanceMap;

use crate::AppContext;

/// Export subcommands.
#[derive(Subcommand)]
pub enum ExportCommand {
    /// The fused point cloud as binary PLY (x y z, red green blue, instance), coloured by
    /// instance, walls and floor in grey; from an instance map, or a graph's object points.
    ///
    /// Example: openobject-nav export ply --map out/demo/map.json --out cloud.ply
    Ply {
        /// An instance map (`map`, `demo`).
        #[arg(long, conflicts_with = "graph", required_unless_present = "graph")]
        map: Option<PathBuf>,
        /// A graph (`graph build`, `demo`): its objects' points, carriers brown, carried
        /// objects red.
        #[arg(long)]
        graph: Option<PathBuf>,
        /// Leave out the map's wall and floor points.
        #[arg(long)]
        objects_only: bool,
        /// Where to write the PLY file (atomically).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// The graph as Graphviz DOT: building → rooms (clusters) → carriers → carried objects.
    /// Draw it with `dot -Tsvg crsg.dot -o crsg.svg`.
    ///
    /// Example: openobject-nav export dot --graph out/demo/crsg.json --out crsg.dot
    Dot {
        /// The graph file.
        #[arg(long)]
        graph: PathBuf,
        /// Where to write the DOT file (atomically).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// The graph (rooms, boxes, points, edges), optionally the fused map and the robot's
    /// decisions over time, as a Rerun recording (.rrd) to open in the Rerun viewer
    /// (`rerun x.rrd`). Needs a build with `--features rerun`.
    ///
    /// Example: openobject-nav export rerun --graph out/demo/crsg.json --map out/demo/map.json --trace out/demo/trace.jsonl --out demo.rrd
    Rerun {
        /// The graph file.
        #[arg(long)]
        graph: PathBuf,
        /// The instance map it was built from: its fused cloud.
        #[arg(long)]
        map: Option<PathBuf>,
        /// A decision trace (`navigate --trace`, `demo`): the robot's positions and choices
        /// on the `step` timeline.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Where to write the recording.
        #[arg(long, short)]
        out: PathBuf,
    },
}

/// Runs an export subcommand.
pub fn run(cmd: ExportCommand, ctx: &AppContext) -> anyhow::Result<()> {
    match cmd {
        ExportCommand::Ply {
            map,
            graph,
            objects_only,
            out,
        } => {
            let (points, source) = match (map, graph) {
                (Some(file), _) => {
                    let map = InstanceMap::load(&file)?;
                    (oon_export::ply::map_cloud(&map, !objects_only), map.source)
                }
                (None, Some(file)) => {
                    let graph = Crsg::load(&file)?;
                    (oon_export::ply::graph_cloud(&graph), graph.source)
                }
                (None, None) => anyhow::bail!("give --map FILE or --graph FILE"),
            };
            let mut bytes = Vec::new();
            oon_export::ply::write_ply(&points, &source, &mut bytes)?;
            write(&out, &bytes)?;
            if !ctx.quiet {
                println!("{} points of {source} -> {}", points.len(), out.display());
            }
            Ok(())
        }
        ExportCommand::Dot { graph, out } => {
            let g = Crsg::load(&graph)?;
            write(&out, oon_export::dot::to_dot(&g).as_bytes())?;
            if !ctx.quiet {
                println!(
                    "{} rooms, {} carriers, {} carried objects -> {} (draw it: dot -Tsvg {} -o crsg.svg)",
                    g.rooms.len(),
                    g.carriers().count(),
                    g.edge_count(),
                    out.display(),
                    out.display()
                );
            }
            Ok(())
        }
        ExportCommand::Rerun {
            graph,
            map,
            trace,
            out,
        } => rerun(ctx, &graph, map.as_deref(), trace.as_deref(), &out),
    }
}

fn write(out: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    oon_config::files::write_atomic(out, bytes)
        .with_context(|| format!("cannot write {}", out.display()))
}

/// Reads and parses a decision trace file.
fn read_trace(file: &std::path::Path) -> anyhow::Result<oon_export::trace::Trace> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read the trace {}", file.display()))?;
    oon_export::trace::parse_trace(&text).with_context(|| {
        format!(
            "{}: not a decision trace (written by `navigate --trace` or `demo`)",
            file.display()
        )
    })
}

#[cfg(feature = "rerun")]
fn rerun(
    ctx: &AppContext,
    graph: &std::path::Path,
    map: Option<&std::path::Path>,
    trace: Option<&std::path::Path>,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let g = Crsg::load(graph)?;
    let m = map.map(InstanceMap::load).transpose()?;
    let t = trace.map(read_trace).transpose()?;
    let stats = oon_export::rerun_file::save(&g, m.as_ref(), t.as_ref(), out)
        .with_context(|| format!("cannot write the recording {}", out.display()))?;
    if !ctx.quiet {
        println!(
            "{} rooms, {} objects, {} points, {} decisions -> {} (open it: rerun {})",
            stats.rooms,
            stats.objects,
            stats.points,
            stats.decisions,
            out.display(),
            out.display()
        );
    }
    Ok(())
}

#[cfg(not(feature = "rerun"))]
fn rerun(
    _ctx: &AppContext,
    graph: &std::path::Path,
    _map: Option<&std::path::Path>,
    trace: Option<&std::path::Path>,
    _out: &std::path::Path,
) -> anyhow::Result<()> {
    // Check the inputs first, so a bad file is reported as such.
    Crsg::load(graph)?;
    if let Some(t) = trace {
        read_trace(t)?;
    }
    anyhow::bail!(
        "this build has no Rerun exporter: rebuild with \
         `cargo build --release -p openobject-nav --features rerun` (adds the Rerun SDK), \
         or use `export ply` / `export dot`"
    )
}
