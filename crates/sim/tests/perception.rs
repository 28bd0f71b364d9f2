//! The perception model: perfect when asked, noisier with distance, seeded.

mod common;

use common::{object, scene};
use glam::{Vec2, Vec3};
use oon_config::PerceptionConfig;
use oon_geom::PinholeIntrinsics;
use oon_sim::{Perception, Renderer, camera_pose};

fn frame_at(s: &oon_sim::Scene, x: f32) -> oon_sim::Frame {
    let r = Renderer::new(s, &depth_to(5.0));
    let k = PinholeIntrinsics::from_hfov(160, 120, 79.0);
    r.render(&k, &camera_pose(Vec2::new(x, 3.0), 0.0, 0.88))
}

fn with_mug() -> oon_sim::Scene {
    let mut s = scene();
    let mut mug = object("mug", Vec3::new(3.0, 2.6, 0.76), Vec3::new(0.1, 0.1, 0.12));
    mug.object_type = "Mug".into();
    mug.pickupable = true;
    mug.color_rgb = Some([0.05, 0.05, 0.05]);
    s.objects.push(mug);
    s
}

#[test]
fn perfect_perception_reports_every_visible_object_truthfully() {
    let s = with_mug();
    let f = frame_at(&s, 1.0);
    let cfg = PerceptionConfig {
        perfect: true,
        ..PerceptionConfig::default()
    };
    let dets = Perception::new(&cfg).detect(&s, &f, 0);
    let ids: Vec<&str> = dets.iter().filter_map(|d| d.source_id.as_deref()).collect();
    assert_eq!(ids, ["cube", "mug"], "{dets:?}");
    let mug = &dets[1];
    assert_eq!(mug.captions[0], "black mug");
    for &p in &mug.mask {
        assert_eq!(f.instance[p as usize], 3, "mask pixels belong to the mug");
    }
    let depth: f32 = mug
        .mask
        .iter()
        .map(|&p| f.rgbd.depth_m[p as usize])
        .sum::<f32>()
        / mug.mask.len() as f32;
    assert!((depth - 2.0).abs() < 0.1, "{depth}");
    assert!(dets.iter().all(|d| d.confidence == 1.0));
}

#[test]
fn misses_and_caption_errors_grow_with_distance() {
    let s = with_mug();
    let p = Perception::new(&PerceptionConfig::default());
    let rate = |x: f32| {
        let f = frame_at(&s, x);
        let (mut seen, mut right) = (0, 0);
        for i in 0..300 {
            if let Some(d) = p
                .detect(&s, &f, i)
                .into_iter()
                .find(|d| d.source_id.as_deref() == Some("mug"))
            {
                seen += 1;
                right += usize::from(d.captions[0] == "black mug");
            }
        }
        (seen as f32 / 300.0, right as f32 / seen.max(1) as f32)
    };
    let (near_seen, near_right) = rate(2.2);
    let (far_seen, far_right) = rate(0.1);
    assert!(
        near_seen > far_seen + 0.05,
        "near {near_seen} vs far {far_seen}"
    );
    assert!(
        near_right > far_right + 0.05,
        "near {near_right} vs far {far_right}"
    );
    assert!(
        near_seen > 0.85 && near_right > 0.85,
        "{near_seen} {near_right}"
    );
}

#[test]
fn same_seed_same_detections_and_false_positives_carry_no_id() {
    let s = with_mug();
    let f = frame_at(&s, 1.0);
    let mut cfg = PerceptionConfig {
        false_positive_rate: 1.0,
        ..PerceptionConfig::default()
    };
    let p = Perception::new(&cfg);
    assert_eq!(p.detect(&s, &f, 7), p.detect(&s, &f, 7));
    let mut fp = 0;
    for i in 0..50 {
        fp += p
            .detect(&s, &f, i)
            .iter()
            .filter(|d| d.source_id.is_none())
            .count();
    }
    assert!(fp > 10, "{fp} false positives in 50 frames at rate 1");
    cfg.seed = 1;
    let other = Perception::new(&cfg);
    assert!((0..20).any(|i| other.detect(&s, &f, i) != p.detect(&s, &f, i)));
}

/// The default camera, seeing depths from 0.1 m to `max_m`.
fn depth_to(max_m: f32) -> oon_config::RobotConfig {
    oon_config::RobotConfig {
        depth_min_m: 0.1,
        depth_max_m: max_m,
        ..Default::default()
    }
}
