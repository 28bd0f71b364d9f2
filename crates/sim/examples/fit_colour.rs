//! Fits the colour check of verification (`[nav] colour_*`) to the simulator's lighting, on
//! generated houses the benchmark never uses (seeds 501–520; the benchmark uses 1–10 and
//! 1–2).
//!
//! Run: `cargo run -p oon-sim --example fit_colour` (needs `scripts/fetch-assets.sh`).
//!
//! In every house, each coloured carried object is looked at by the robot's camera (level,
//! at its height) from up to two free places 1–2 m away that show at least 40 of its pixels,
//! under the default `[robot]` lighting (room lights and per-view exposure). Its pixels (the
//! instance mask — ground truth, used here only to say which pixels are the object, as the
//! perception model's mask does) are then checked against every colour word: the right word
//! should score above `nav.success_score`, the ten others at or below it. The grid search
//! picks the tolerance, the shading range and the white quantile with the best balanced
//! accuracy (the mean of the accept rate of the right word and the reject rate of the
//! others); the check itself sees only the frame's pixels.

use std::error::Error;

use glam::Vec2;
use oon_config::{AssetHome, Config};
use oon_geom::PinholeIntrinsics;
use oon_nav::verify::{ColourCheck, SeenView};
use oon_sim::attributes::{COLOURS, colour_name};
use oon_sim::{HouseGenerator, HousePriors, NavGrid, Renderer, camera_pose};

/// The houses fitted on: seeds the benchmark does not use.
const SEEDS: std::ops::RangeInclusive<u64> = 501..=520;
/// White quantiles tried (1.0: the brightest pixel).
const QUANTILES: [f32; 6] = [0.5, 0.8, 0.9, 0.95, 0.98, 1.0];
/// Fewest object pixels a view must show.
const MIN_PIXELS: usize = 40;

/// One view of an object: its colour word and its seen colour under each white quantile.
struct Sample {
    word: usize,
    seen: [[f32; 3]; QUANTILES.len()],
}

fn main() -> Result<(), Box<dyn Error>> {
    let cfg = Config::default();
    let priors = HousePriors::from_home(&AssetHome::resolve(None))?;
    let generator = HouseGenerator::new(&cfg.house, &priors);
    let k = PinholeIntrinsics::from_hfov(
        cfg.robot.image_width,
        cfg.robot.image_height,
        cfg.robot.hfov_deg,
    );
    let mut samples = Vec::new();
    for seed in SEEDS {
        let scene = generator.generate(seed, None)?;
        let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
        let renderer = Renderer::new(&scene, &cfg.robot);
        for (i, o) in scene.objects.iter().enumerate() {
            let Some(rgb) = o.color_rgb.filter(|_| o.pickupable) else {
                continue;
            };
            let word = COLOURS
                .iter()
                .position(|c| c.0 == colour_name(rgb))
                .ok_or("colour without a word")?;
            let at = o.bbox.center.truncate();
            let mut views = 0;
            'places: for dist in [1.2f32, 1.8] {
                for step in 0..8 {
                    let angle = std::f32::consts::TAU * step as f32 / 8.0;
                    let from = at + Vec2::from_angle(angle) * dist;
                    if !nav.grid.cell_at(from).is_some_and(|c| nav.grid.is_free(c)) {
                        continue;
                    }
                    let to = at - from;
                    let pose = camera_pose(from, to.y.atan2(to.x), cfg.robot.camera_height_m);
                    let frame = renderer.render(&k, &pose);
                    let mask: Vec<u32> = (0..frame.instance.len() as u32)
                        .filter(|&p| frame.instance[p as usize] == i as u32 + 1)
                        .collect();
                    if mask.len() < MIN_PIXELS {
                        continue;
                    }
                    let view = SeenView {
                        frame: &frame.rgbd,
                        mask: &mask,
                    };
                    let mut seen = [[0.0; 3]; QUANTILES.len()];
                    for (s, &q) in seen.iter_mut().zip(&QUANTILES) {
                        let check = ColourCheck {
                            white_quantile: q,
                            ..ColourCheck::new(&cfg.nav)
                        };
                        *s = check.seen_colour(&view).ok_or("no white")?;
                    }
                    samples.push(Sample { word, seen });
                    views += 1;
                    if views == 2 {
                        break 'places;
                    }
                }
            }
        }
    }
    let per_word: Vec<usize> = (0..COLOURS.len())
        .map(|w| samples.iter().filter(|s| s.word == w).count())
        .collect();
    println!(
        "{} views of coloured objects in houses {}-{}; per word: {}",
        samples.len(),
        SEEDS.start(),
        SEEDS.end(),
        COLOURS
            .iter()
            .zip(&per_word)
            .map(|(c, n)| format!("{} {n}", c.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let threshold = cfg.nav.success_score;
    let before = ColourCheck::new(&cfg.nav);
    let qi = QUANTILES
        .iter()
        .position(|&q| q == before.white_quantile)
        .unwrap_or(3);
    let (tpr, tnr) = rates(&samples, &before, qi, threshold);
    println!(
        "defaults (tolerance {}, shading {}-{}, white quantile {}): right word accepted {:.3}, \
         others rejected {:.3}, balanced {:.3}",
        before.tolerance,
        before.shading_min,
        before.shading_max,
        before.white_quantile,
        tpr,
        tnr,
        (tpr + tnr) / 2.0
    );
    let mut best = (f32::NEG_INFINITY, before, 0.0, 0.0);
    for (qi, &q) in QUANTILES.iter().enumerate() {
        for t in (2..=16).map(|i| i as f32 * 0.025) {
            for lo in (6..=18).map(|i| i as f32 * 0.05) {
                for hi in (10..=24).map(|i| i as f32 * 0.1) {
                    if hi < lo {
                        continue;
                    }
                    let check = ColourCheck {
                        tolerance: t,
                        shading_min: lo,
                        shading_max: hi,
                        white_quantile: q,
                    };
                    let (tpr, tnr) = rates(&samples, &check, qi, threshold);
                    let balanced = (tpr + tnr) / 2.0;
                    if balanced > best.0 {
                        best = (balanced, check, tpr, tnr);
                    }
                }
            }
        }
    }
    let (balanced, c, tpr, tnr) = best;
    println!(
        "best: tolerance {:.3}, shading {:.2}-{:.2}, white quantile {}: right word accepted \
         {tpr:.3}, others rejected {tnr:.3}, balanced {balanced:.3}",
        c.tolerance, c.shading_min, c.shading_max, c.white_quantile
    );
    let qi = QUANTILES
        .iter()
        .position(|&q| q == c.white_quantile)
        .unwrap_or(0);
    for (w, (name, _)) in COLOURS.iter().enumerate() {
        let mine: Vec<&Sample> = samples.iter().filter(|s| s.word == w).collect();
        let accepted = mine
            .iter()
            .filter(|s| c.score(COLOURS[w].1, s.seen[qi]) > threshold)
            .count();
        let confused = mine
            .iter()
            .map(|s| {
                COLOURS
                    .iter()
                    .enumerate()
                    .filter(|(o, g)| *o != w && c.score(g.1, s.seen[qi]) > threshold)
                    .count()
            })
            .sum::<usize>();
        println!(
            "  {name}: {accepted}/{} accepted as {name}, {confused} acceptances of other words",
            mine.len()
        );
    }
    Ok(())
}

/// The share of samples whose own word `check` accepts, and of (sample, other word) pairs
/// it rejects, with the seen colours of white quantile `qi`.
fn rates(samples: &[Sample], check: &ColourCheck, qi: usize, threshold: f32) -> (f32, f32) {
    let (mut tp, mut tn, mut negatives) = (0usize, 0usize, 0usize);
    for s in samples {
        for (w, (_, goal)) in COLOURS.iter().enumerate() {
            let accept = check.score(*goal, s.seen[qi]) > threshold;
            if w == s.word {
                tp += usize::from(accept);
            } else {
                negatives += 1;
                tn += usize::from(!accept);
            }
        }
    }
    (
        tp as f32 / samples.len().max(1) as f32,
        tn as f32 / negatives.max(1) as f32,
    )
}
