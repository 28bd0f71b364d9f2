//! Sightings logs: what a robot's frames show and perception detects of chosen objects,
//! against the seen log (an independent count from the same instance images), and the same
//! through a frame cache as without one. Needs ProcTHOR's databases:
//! `scripts/fetch-assets.sh`.

mod common;

use std::collections::BTreeSet;

use common::house;
use oon_config::Config;
use oon_nav::{Robot, RobotPose};
use oon_sim::{FrameCache, NavGrid, Scene, Sightings, SimRobot};

/// Looks around at the scan's start, walks to the reachable cell farthest from it and looks
/// around again; returns the robot's sightings of `ids` when given, and its seen log when
/// `seen`.
fn walk(
    scene: &Scene,
    nav: &NavGrid,
    cache: Option<&FrameCache<'_>>,
    ids: Option<&[&str]>,
    seen: bool,
) -> (Option<Sightings>, Option<BTreeSet<usize>>) {
    let cfg = Config::default();
    let start = oon_sim::scan_start(scene, nav).expect("a start");
    let mut robot = SimRobot::new(
        scene,
        nav,
        &cfg.robot,
        &cfg.perception,
        RobotPose {
            position_in_world: start,
            yaw: 0.0,
        },
    )
    .expect("placed");
    if let Some(c) = cache {
        robot = robot.with_frame_cache(c);
    }
    if seen {
        robot.keep_seen_log(0.05);
    }
    if let Some(ids) = ids {
        robot.log_sightings(ids);
    }
    robot.look_around(8).expect("looks");
    let from = nav.grid.cell_at(start).expect("on the grid");
    let field = oon_geom::plan::GeodesicField::new(&nav.grid, from);
    let goal = (0..nav.grid.len())
        .map(|i| nav.grid.cell_of_index(i))
        .filter(|&c| nav.grid.is_free(c) && field.reachable(c))
        .max_by(|a, b| field.distance_m(*a).total_cmp(&field.distance_m(*b)))
        .map(|c| nav.grid.cell_center(c))
        .expect("reachable cells");
    let path = nav
        .path(start, goal)
        .expect("a path")
        .points_in_world(&nav.grid);
    robot.move_along(&path).expect("walks");
    robot.look_around(8).expect("looks");
    let seen = robot.seen_log().map(|l| l.visible(1, 1));
    (robot.sightings().cloned(), seen)
}

#[test]
fn sightings_count_what_the_frames_show_with_or_without_a_frame_cache() {
    let scene = house(3, Some(6));
    let cfg = Config::default();
    let nav = NavGrid::from_scene(&scene, cfg.grid.cell_m, cfg.robot.radius_m);
    let ids: Vec<&str> = scene
        .objects
        .iter()
        .filter(|o| o.pickupable)
        .map(|o| o.id.as_str())
        .collect();
    assert!(ids.len() >= 10, "{} carried objects", ids.len());
    let (plain, seen) = walk(&scene, &nav, None, Some(&ids), true);
    let (plain, seen) = (plain.expect("logging"), seen.expect("seen log"));
    // In view at least once exactly when the seen log (the same instance images, counted
    // its own way) saw any pixel of it.
    let mut in_view = 0;
    for (i, o) in scene.objects.iter().enumerate() {
        let Some(s) = plain.get(&o.id) else { continue };
        assert_eq!(s.frames_in_view > 0, seen.contains(&i), "{}", o.id);
        in_view += usize::from(s.frames_in_view > 0);
        assert!(s.frames_detected <= s.frames_in_view, "{}: {s:?}", o.id);
        assert_eq!(s.first_in_view.is_some(), s.frames_in_view > 0);
        assert_eq!(s.nearest_m.is_some(), s.frames_in_view > 0);
        if s.frames_detected > 0 {
            assert!(s.first_detected >= s.first_in_view, "{}: {s:?}", o.id);
        }
    }
    assert!(in_view >= 3, "only {in_view} carried objects in view");
    assert!(
        plain.iter().any(|(_, s)| s.frames_detected > 0),
        "something is detected"
    );
    // Through a cache first filled by a robot that logs nothing (its views hold no record
    // of what they showed), then by one that logs, then read by another: the same log.
    let cache = FrameCache::new(&scene, 4096);
    let (none, _) = walk(&scene, &nav, Some(&cache), None, false);
    assert!(none.is_none());
    assert!(!cache.is_empty());
    let (first, _) = walk(&scene, &nav, Some(&cache), Some(&ids), false);
    let (second, _) = walk(&scene, &nav, Some(&cache), Some(&ids), false);
    assert_eq!(first.as_ref(), Some(&plain));
    assert_eq!(second.as_ref(), Some(&plain));
}
