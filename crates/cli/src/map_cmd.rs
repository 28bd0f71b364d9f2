//! `openobject-nav map …`: RGB-D frames + detections → an instance map, and its evaluation.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Subcommand};
use oon_mapping::{FileSegmenter, Mapper, RgbdDataset, RgbdSource};

use crate::table::Table;
use crate::{AppContext, models};

/// `map --frames DIR --out map.json`, or `map eval …`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct MapArgs {
    #[command(subcommand)]
    command: Option<MapCommand>,
    /// The RGB-D dataset: a simulator recording, a TUM RGB-D sequence, a Replica scene
    /// folder, or a folder like ../shared/data/rgbd-kinect-5frames.
    #[arg(long, required = true, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// The detection files (NNNNNN.png + NNNNNN.json per frame, see docs/mapping.md);
    /// default DIR/detections.
    #[arg(long, value_name = "DIR")]
    detections: Option<PathBuf>,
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
fn open_source(dir: &Path) -> anyhow::Result<Box<dyn RgbdSource>> {
    Ok(if dir.join("intrinsics.json").is_file() {
        Box::new(oon_sim::Recording::open(dir)?)
    } else {
        Box::new(RgbdDataset::open(dir)?)
    })
}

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
    let (Some(frames), Some(out)) = (args.frames, args.out) else {
        anyhow::bail!("give --frames DIR and --out FILE");
    };
    let source = open_source(&frames)?;
    let det_dir = args.detections.unwrap_or_else(|| frames.join("detections"));
    if !det_dir.is_dir() {
        anyhow::bail!(
            "no detections at {}: give --detections DIR (per frame NNNNNN.png + NNNNNN.json, \
             see docs/mapping.md)",
            det_dir.display()
        );
    }
    let mut segmenter = FileSegmenter::new(&det_dir);
    let encoder = models::text_encoder(ctx)?;
    let stride = args
        .stride
        .unwrap_or(ctx.config.mapping.frame_stride)
        .max(1);
    let todo = source.len().div_ceil(stride);
    let bar = crate::progress::bar(
        todo as u64,
        "{bar:30} {pos}/{len} frames {per_sec} {eta}",
        ctx.quiet,
    );
    let clip = match &args.clip {
        Some(dir) => Some(oon_embed::ClipEncoder::load(dir)?),
        None => None,
    };
    let mut mapper = Mapper::new(&ctx.config.mapping, encoder.as_ref());
    if let Some(clip) = &clip {
        mapper = mapper.with_image_encoder(clip);
    }
    let name = frames.display().to_string();
    let (map, report) = mapper.run(
        source.as_ref(),
        &mut segmenter,
        Some(stride),
        &name,
        |done| bar.set_position(done as u64),
    )?;
    bar.finish_and_clear();
    map.save(&out)?;
    if !report.skipped.is_empty() {
        tracing::warn!(
            skipped = report.skipped.len(),
            first = %report.skipped[0].reason,
            "frames skipped"
        );
    }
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
    let map = oon_mapping::InstanceMap::load(map_file)?;
    let scene = oon_sim::Scene::load(scene)?;
    let cfg = &ctx.config.map_eval;
    let seen = match frames {
        Some(dir) => {
            let rec = oon_sim::Recording::open(dir)
                .with_context(|| format!("{} is not a simulator recording", dir.display()))?;
            let (seen, skipped) =
                oon_bench::recording_seen(&rec, &scene, ctx.config.mapping.voxel_m);
            if let Some(first) = skipped.first() {
                tracing::warn!(skipped = skipped.len(), %first, "unreadable frames left out");
            }
            Some(seen)
        }
        None => None,
    };
    let eval = oon_bench::evaluate_map(&map, &scene, seen.as_ref(), cfg);
    if json {
        println!("{}", serde_json::to_string_pretty(&eval)?);
        return Ok(());
    }
    let mut t = Table::new(&["metric", "value"]).right(1);
    for (k, v) in [
        ("precision", format!("{:.3}", eval.precision)),
        ("recall", format!("{:.3}", eval.recall)),
        (
            "centroid error, median (m)",
            format!("{:.3}", eval.centroid_error_median_m),
        ),
        ("matched", eval.matched.to_string()),
        ("true objects", eval.true_objects.to_string()),
        ("map objects counted", eval.map_objects.to_string()),
    ] {
        t.row(vec![k.to_owned(), v]);
    }
    print!("{}", t.render());
    Ok(())
}

fn bench(ctx: &AppContext, seeds: &[u64], procthor: bool, json: bool) -> anyhow::Result<()> {
    let priors = ctx.priors()?;
    let mut scenes = Vec::new();
    for &seed in seeds {
        scenes.push(oon_sim::HouseGenerator::new(&ctx.config.house, &priors).generate(seed, None)?);
    }
    if procthor {
        let file = oon_config::data_dir().join("procthor-houses/procthor_train_1.json");
        scenes.push(oon_sim::procthor::import_house(&file, &priors.assets)?);
    }
    let encoder = models::text_encoder(ctx)?;
    let commonsense = models::commonsense(ctx, encoder.clone())?;
    let bar = crate::progress::bar(
        2 * scenes.len() as u64,
        "{bar:30} {pos}/{len} scans {msg} {elapsed}",
        ctx.quiet || json,
    );
    let mut runs = Vec::new();
    for scene in &scenes {
        for perfect in [true, false] {
            bar.set_message(scene.name.clone());
            runs.push(oon_bench::map_scene(
                scene,
                &ctx.config,
                perfect,
                encoder.as_ref(),
                &commonsense,
            )?);
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    if json {
        println!("{}", serde_json::to_string_pretty(&runs)?);
        return Ok(());
    }
    let mut t = Table::new(&[
        "house",
        "perception",
        "frames",
        "true objects",
        "precision",
        "recall",
        "centroid median (m)",
        "edge P",
        "edge R",
        "edge F1",
        "rooms found / true",
        "room IoU",
    ]);
    for i in 2..12 {
        t = t.right(i);
    }
    for r in &runs {
        t.row(vec![
            r.house.clone(),
            if r.perfect {
                "perfect"
            } else {
                "default noise"
            }
            .to_owned(),
            r.frames.to_string(),
            r.eval.true_objects.to_string(),
            format!("{:.3}", r.eval.precision),
            format!("{:.3}", r.eval.recall),
            format!("{:.3}", r.eval.centroid_error_median_m),
            format!("{:.3}", r.edges.precision),
            format!("{:.3}", r.edges.recall),
            format!("{:.3}", r.edges.f1),
            format!("{} / {}", r.rooms_found, r.rooms_true),
            format!("{:.3}", r.room_iou_mean),
        ]);
    }
    for perfect in [true, false] {
        let rows: Vec<&oon_bench::MappingRun> =
            runs.iter().filter(|r| r.perfect == perfect).collect();
        let p = oon_bench::pooled(&rows);
        t.row(vec![
            "all, pooled".to_owned(),
            if perfect { "perfect" } else { "default noise" }.to_owned(),
            p.frames.to_string(),
            p.true_objects.to_string(),
            format!("{:.3}", p.precision),
            format!("{:.3}", p.recall),
            format!("{:.3}", p.centroid_error_median_m),
            format!("{:.3}", p.edge_precision),
            format!("{:.3}", p.edge_recall),
            format!("{:.3}", p.edge_f1),
            format!("{} / {}", p.rooms_found, p.rooms_true),
            format!("{:.3}", p.room_iou_mean),
        ]);
    }
    print!("{}", t.render());
    Ok(())
}
