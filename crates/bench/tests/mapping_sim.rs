//! The mapping experiment on simulated scans (issue 5's evidence): three generated houses and
//! the real ProcTHOR house, each scanned with perfect and with default perception, fused into
//! instance maps and compared with the ground truth. Prints the table; needs
//! `scripts/fetch-assets.sh` and `../shared/data`.

mod common;

use oon_bench::{MappingRun, map_scene, pooled};
use oon_config::Config;
use oon_sim::{HouseGenerator, procthor::import_house};

fn row(r: &MappingRun) -> String {
    format!(
        "{:<20} {:<8} {:>4} frames {:>3} true  P {:.3}  R {:.3}  centroid {:.3} m  edges P {:.3} R {:.3} F1 {:.3} ({} / {})  rooms {} / {} IoU {:.3}",
        r.house,
        if r.perfect { "perfect" } else { "noisy" },
        r.frames,
        r.eval.true_objects,
        r.eval.precision,
        r.eval.recall,
        r.eval.centroid_error_median_m,
        r.edges.precision,
        r.edges.recall,
        r.edges.f1,
        r.edges.right,
        r.edges.truth,
        r.rooms_found,
        r.rooms_true,
        r.room_iou_mean
    )
}

#[test]
fn scans_of_generated_and_procthor_houses_map_their_objects() {
    let cfg = Config::default();
    let m = common::models();
    let (encoder, prior, priors) = (&m.encoder, &m.prior, &m.priors);
    let mut scenes: Vec<_> = [1, 2, 3]
        .into_iter()
        .map(|seed| {
            HouseGenerator::new(&cfg.house, priors)
                .generate(seed, None)
                .expect("generates")
        })
        .collect();
    scenes.push(
        import_house(
            &oon_config::data_dir().join("procthor-houses/procthor_train_1.json"),
            &priors.assets,
        )
        .expect("imports"),
    );
    let mut runs = Vec::new();
    for scene in &scenes {
        for perfect in [true, false] {
            let r = map_scene(scene, &cfg, perfect, encoder.as_ref(), prior).expect("maps");
            println!("{}", row(&r));
            runs.push(r);
        }
    }
    for perfect in [true, false] {
        let rows: Vec<&MappingRun> = runs.iter().filter(|r| r.perfect == perfect).collect();
        let p = pooled(&rows);
        println!(
            "pooled {:<8} P {:.3} R {:.3} centroid {:.3} m edges P {:.3} R {:.3} F1 {:.3} rooms {} / {} IoU {:.3}",
            if perfect { "perfect" } else { "noisy" },
            p.precision,
            p.recall,
            p.centroid_error_median_m,
            p.edge_precision,
            p.edge_recall,
            p.edge_f1,
            p.rooms_found,
            p.rooms_true,
            p.room_iou_mean
        );
        assert!(p.edge_f1 >= 0.85, "pooled edge F1 {:.3}", p.edge_f1);
        assert!(p.centroid_error_median_m <= 0.05);
    }
    for r in &runs {
        let goal = if r.perfect { 0.9 } else { 0.75 };
        assert!(
            r.eval.precision >= goal && r.eval.recall >= goal,
            "{}: missed {:?}",
            row(r),
            r.eval.missed
        );
        assert!(r.eval.centroid_error_median_m <= 0.05, "{}", row(r));
        assert!(r.eval.true_objects >= 20, "{}", row(r));
        assert!(r.rooms_found >= 1, "{}", row(r));
    }
    // Same scan, same map, bit for bit.
    let again = map_scene(&scenes[1], &cfg, false, encoder.as_ref(), prior).expect("maps");
    assert_eq!(again.map, runs[3].map);
    // The scan's tilted look-around maps small things on low surfaces that the level one
    // misses: with perfect perception, the generated houses' carried objects found on their
    // carriers, tilted (the default) against level only.
    let level_cfg = Config {
        robot: oon_config::RobotConfig {
            scan_tilt_deg: 0.0,
            ..cfg.robot.clone()
        },
        ..cfg.clone()
    };
    let (mut tilted, mut level) = (0, 0);
    for (i, scene) in scenes.iter().take(3).enumerate() {
        let r = map_scene(scene, &level_cfg, true, encoder.as_ref(), prior).expect("maps");
        println!("{} (level scan)", row(&r));
        assert!(r.frames < runs[2 * i].frames, "the tilted ring adds frames");
        level += r.edges.right;
        tilted += runs[2 * i].edges.right;
    }
    assert!(
        tilted > level,
        "carried edges found: tilted scan {tilted}, level scan {level}"
    );
    // The ProcTHOR house's big rooms (up to 40 m²) seen from several standpoints each (the
    // default `scan_spacing_m`) against from their middles alone: more of its carried
    // objects found on their carriers, with perfect perception.
    let middle_cfg = Config {
        robot: oon_config::RobotConfig {
            scan_spacing_m: 100.0,
            ..cfg.robot.clone()
        },
        ..cfg.clone()
    };
    let middle = map_scene(&scenes[3], &middle_cfg, true, encoder.as_ref(), prior).expect("maps");
    println!("{} (one standpoint a room)", row(&middle));
    assert!(
        middle.frames < runs[6].frames,
        "more standpoints, more frames"
    );
    assert!(
        runs[6].edges.right > middle.edges.right,
        "carried edges found: {} standpoints at the default spacing, {} from the middles",
        runs[6].edges.right,
        middle.edges.right
    );
}
