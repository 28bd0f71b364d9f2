//! `openobject-nav`: the command line of openobject-nav.
//!
//! Every subcommand lives in its own module, which parses its arguments, calls one library
//! function (most of them `oon_pipeline`'s) and prints what it returns; this file sets up
//! logging and turns errors into a message and a non-zero exit code.

mod commonsense_cmd;
mod compare_cmd;
mod demo_cmd;
mod embed_cmd;
mod export_cmd;
mod graph_cmd;
mod map_cmd;
mod models;
mod nav_cmd;
mod paper_cmd;
mod progress;
mod ros2_cmd;
mod scene_cmd;
mod sim_cmd;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use oon_config::{AssetHome, Config};

/// Find everyday objects that move around a home: Carrier-Relationship Scene Graphs and
/// navigation to displaced objects, on a laptop CPU.
#[derive(Parser)]
#[command(name = "openobject-nav", version, propagate_version = true)]
struct Cli {
    /// Asset home (models, ProcTHOR databases); default $OPENOBJECT_NAV_HOME or
    /// ~/.cache/openobject-nav. Fill it with scripts/fetch-assets.sh.
    #[arg(long, global = true, value_name = "DIR")]
    home: Option<PathBuf>,
    /// A TOML file overriding parameters (see `openobject-nav config show`).
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Only print results and errors.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// More log output (repeat for more).
    #[arg(long, short, global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job, end to end: a house (generated, or --procthor FILE) scanned into an RGB-D
    /// recording, an instance map fused from it, its scene graph, and a five-goal sequence
    /// navigated with that graph while objects move; pictures, graph, metrics and the
    /// decision trace in one folder.
    ///
    /// Example: openobject-nav demo --out out/demo --seed 17
    Demo(Box<demo_cmd::DemoArgs>),
    /// Import and inspect household scenes.
    ///
    /// Example: openobject-nav scene show house.json
    #[command(subcommand)]
    Scene(scene_cmd::SceneCommand),
    /// The household simulator: generate houses, draw them, record scans, make task sequences.
    ///
    /// Example: openobject-nav sim generate --seed 7 --rooms 6 --out house.json
    #[command(subcommand)]
    Sim(sim_cmd::SimCommand),
    /// Build, show and evaluate Carrier-Relationship Scene Graphs.
    ///
    /// Example: openobject-nav graph build --map map.json --out crsg.json
    #[command(subcommand)]
    Graph(graph_cmd::GraphCommand),
    /// Build an instance map from RGB-D frames and detections, or evaluate one.
    ///
    /// Example: openobject-nav map --frames rec --out map.json --stride 2
    Map(Box<map_cmd::MapArgs>),
    /// Find objects in a graph by text: "the black cup", "the kettle on the kitchen counter".
    ///
    /// Example: openobject-nav query --graph crsg.json "a watch on the dining table"
    Query(graph_cmd::QueryArgs),
    /// Navigate to goals in the simulator with the paper's method or a baseline, the house
    /// changing between goals; or run the navigation evaluation (`navigate bench`).
    ///
    /// Example: openobject-nav navigate --scene house.json --graph crsg.json --goal "the black mug" --goal "the book on the desk" --trace trace.jsonl --top-down paths.png
    Navigate(Box<nav_cmd::NavigateArgs>),
    /// Ask the commonsense backend which carrier holds an object, or measure a backend on
    /// AI2-THOR's hand-made scenes.
    ///
    /// Example: openobject-nav commonsense rank --object "a dirty plate" --carrier sink --carrier "dining table"
    #[command(subcommand)]
    Commonsense(commonsense_cmd::CommonsenseCommand),
    /// Export a graph, a map and a decision trace: PLY point cloud, Graphviz DOT, Rerun.
    ///
    /// Example: openobject-nav export ply --map out/demo/map.json --out cloud.ply
    #[command(subcommand)]
    Export(export_cmd::ExportCommand),
    /// Reproduce the paper's experiments (`bench paper`); compare two methods of a results
    /// file (`bench compare`).
    ///
    /// Example: openobject-nav bench paper --quick --out paper-quick
    #[command(subcommand)]
    Bench(BenchCommand),
    /// The live ROS 2 node: camera topics and tf in, the map and graph kept current, goals as
    /// text or pictures, Nav2 goal poses, JSON state and RViz markers out (docs/ros2.md).
    ///
    /// Example: openobject-nav ros2 --graph crsg.json --graph-out crsg-live.json
    Ros2(Box<ros2_cmd::Ros2Args>),
    /// Encode texts with SBERT and print their pairwise cosine similarities.
    ///
    /// Example: openobject-nav embed "black cup" "a dark mug" "white cup"
    Embed(embed_cmd::EmbedArgs),
    /// Show the configuration in effect.
    ///
    /// Example: openobject-nav config show > my.toml
    #[command(subcommand)]
    Config(ConfigCommand),
}

/// `bench` subcommands.
#[derive(Subcommand)]
enum BenchCommand {
    /// The paper's experiments: Table I (object queries on the offline map), Table II (long
    /// sequences), Fig. 5 (SPL by goal index) and Table III (single-object navigation), with
    /// 95% bootstrap intervals, as a Markdown and an HTML report in --out. Raw results go to
    /// results.jsonl as they are made; running the same command again resumes.
    ///
    /// Example: openobject-nav bench paper --out paper-run --quick
    Paper(paper_cmd::PaperArgs),
    /// Two methods of a results file (`bench paper`'s results.jsonl or `navigate bench
    /// --out`), per house and pooled: each method's SR, instance SR, SPL and Tasks_SR, and the
    /// paired differences B − A over the sequences both ran, with 95% cluster-bootstrap
    /// intervals. With --b-results, B's runs come from a second file: one method under two
    /// configs.
    ///
    /// Example: openobject-nav bench compare runs.jsonl --a nearest-unexplored --b ours
    Compare(compare_cmd::CompareArgs),
}

#[derive(Subcommand)]
enum ConfigCommand {
    /// Print every parameter with its value, as TOML (defaults unless --config is given).
    ///
    /// Example: openobject-nav config show > my.toml
    Show,
}

/// What every command gets: the parsed configuration and where the assets are.
pub struct AppContext {
    /// Parameters in effect.
    pub config: Config,
    /// The asset home.
    pub home: AssetHome,
    /// Whether to print only results.
    pub quiet: bool,
}

impl AppContext {
    /// ProcTHOR's priors from the asset home.
    pub fn priors(&self) -> anyhow::Result<oon_sim::HousePriors> {
        Ok(oon_sim::HousePriors::from_home(&self.home)?)
    }
}

fn init_logging(quiet: bool, verbose: u8) {
    let default = match (quiet, verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        _ => "trace",
    };
    // RustDDS and ros2-client log every resend and large datagram: their errors alone, unless
    // asked for more.
    let default = if verbose >= 2 {
        default.to_owned()
    } else {
        format!("{default},rustdds=error,ros2_client=error")
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_target(false)
        .try_init();
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let config = match &cli.config {
        Some(path) => Config::load(path)?,
        None => Config::default(),
    };
    let ctx = AppContext {
        config,
        home: AssetHome::resolve(cli.home.as_deref()),
        quiet: cli.quiet,
    };
    match cli.command {
        Command::Demo(args) => demo_cmd::run(*args, &ctx),
        Command::Export(cmd) => export_cmd::run(cmd, &ctx),
        Command::Scene(cmd) => scene_cmd::run(cmd, &ctx),
        Command::Embed(args) => embed_cmd::run(args, &ctx),
        Command::Graph(cmd) => graph_cmd::run(cmd, &ctx),
        Command::Sim(cmd) => sim_cmd::run(cmd, &ctx),
        Command::Map(args) => map_cmd::run(*args, &ctx),
        Command::Ros2(args) => ros2_cmd::run(*args, &ctx),
        Command::Query(args) => graph_cmd::query(args, &ctx),
        Command::Navigate(args) => nav_cmd::run(*args, &ctx),
        Command::Commonsense(cmd) => commonsense_cmd::run(cmd, &ctx),
        Command::Bench(BenchCommand::Paper(args)) => paper_cmd::paper(&ctx, &args),
        Command::Bench(BenchCommand::Compare(args)) => compare_cmd::run(&args),
        Command::Config(ConfigCommand::Show) => {
            print!("{}", ctx.config.to_toml_string());
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(cli.quiet, cli.verbose);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
