//! Procedurally generated houses: valid, connected, non-overlapping, items on surfaces,
//! distractors, deterministic. Needs ProcTHOR's databases: `scripts/fetch-assets.sh`.

mod common;

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use common::{house, priors};
use glam::Vec2;
use oon_config::Config;
use oon_geom::polygon;
use oon_sim::attributes::colour_name;
use oon_sim::furniture::surfaces;
use oon_sim::{NavGrid, Scene};

/// The free cell at the middle of the house's first doorway (free by construction).
fn doorway(s: &Scene, nav: &NavGrid) -> Vec2 {
    let d = &s.doors[0];
    nav.grid.cell_center(
        nav.nearest_free((d.start + d.end) * 0.5, 0.5)
            .expect("doorway is free"),
    )
}

#[test]
fn houses_are_valid_and_have_the_rooms_asked_for() {
    for (seed, k) in [(1, 3), (2, 5), (3, 8), (4, 12)] {
        let s = house(seed, Some(k));
        s.validate(std::path::Path::new("generated"))
            .expect("valid scene");
        assert_eq!(s.rooms.len(), k, "seed {seed}");
        let types: BTreeSet<&str> = s.rooms.iter().map(|r| r.room_type.as_str()).collect();
        assert!(
            types.contains("Kitchen") && types.contains("LivingRoom"),
            "{types:?}"
        );
        for r in &s.rooms {
            let a = r.area_m2();
            assert!((3.0..40.0).contains(&a), "{} {} m²", r.room_type, a);
        }
    }
    let s = house(9, None);
    assert!((3..=12).contains(&s.rooms.len()));
}

#[test]
fn every_room_is_reachable_by_the_robot() {
    for seed in 0..12 {
        let s = house(seed, None);
        // Doors connect the room graph.
        let mut adj: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for d in &s.doors {
            adj.entry(&d.rooms[0]).or_default().push(&d.rooms[1]);
            adj.entry(&d.rooms[1]).or_default().push(&d.rooms[0]);
        }
        let mut seen = BTreeSet::from([s.rooms[0].id.as_str()]);
        let mut q = VecDeque::from([s.rooms[0].id.as_str()]);
        while let Some(r) = q.pop_front() {
            for n in adj.get(r).into_iter().flatten() {
                if seen.insert(n) {
                    q.push_back(n);
                }
            }
        }
        assert_eq!(
            seen.len(),
            s.rooms.len(),
            "seed {seed}: doors leave rooms unconnected"
        );
        // And the robot fits through: one free region of the navigable grid touches every room.
        let nav = NavGrid::from_scene(&s, 0.05, 0.18);
        // From the middle of a doorway (free by construction; a free cell picked at random
        // could be a pocket behind furniture).
        let d = &s.doors[0];
        let field = nav
            .field_from((d.start + d.end) * 0.5)
            .expect("doorway is free");
        for r in &s.rooms {
            let reachable = (0..nav.grid.len())
                .map(|i| nav.grid.cell_of_index(i))
                .any(|c| {
                    field.reachable(c)
                        && polygon::contains(&r.floor_polygon, nav.grid.cell_center(c))
                });
            assert!(
                reachable,
                "seed {seed}: {} ({}) unreachable",
                r.id, r.room_type
            );
        }
        // Every piece of furniture can be reached within 1 m.
        for o in s.objects.iter().filter(|o| o.parent.is_none()) {
            assert!(
                nav.reach_cell(&o.bbox, 1.0, &field).is_some(),
                "seed {seed}: {} unreachable",
                o.id
            );
        }
    }
}

#[test]
fn furniture_never_overlaps_and_items_rest_on_surfaces() {
    let mut on_shelves = 0;
    for seed in 0..12 {
        let s = house(seed, None);
        let furniture: Vec<_> = s.objects.iter().filter(|o| o.parent.is_none()).collect();
        assert!(
            furniture.len() >= 2 * s.rooms.len(),
            "seed {seed}: {} pieces",
            furniture.len()
        );
        for (i, a) in furniture.iter().enumerate() {
            for b in &furniture[i + 1..] {
                let inter = polygon::clip_convex(&a.bbox.footprint(), &b.bbox.footprint());
                assert!(
                    polygon::area(&inter) < 1e-4,
                    "seed {seed}: {} overlaps {}",
                    a.id,
                    b.id
                );
            }
            let room = s
                .rooms
                .iter()
                .find(|r| Some(&r.id) == a.room.as_ref())
                .expect("room");
            for p in a.bbox.footprint() {
                assert!(
                    polygon::contains(&room.floor_polygon, p),
                    "seed {seed}: {} leaves its room",
                    a.id
                );
            }
        }
        let items: Vec<_> = s.objects.iter().filter(|o| o.parent.is_some()).collect();
        assert!(
            items.len() >= s.rooms.len(),
            "seed {seed}: only {} items",
            items.len()
        );
        for o in &items {
            let p = s
                .object(o.parent.as_deref().expect("parent"))
                .expect("parent exists");
            let (bottom, _) = o.bbox.z_interval();
            let levels: Vec<f32> = surfaces(p).iter().map(|s| s.z_m).collect();
            assert!(
                levels.iter().any(|z| (bottom - z).abs() < 0.01),
                "seed {seed}: {} floats ({bottom} vs {levels:?})",
                o.id
            );
            if bottom < p.bbox.z_interval().1 - 0.01 {
                on_shelves += 1;
            }
            assert!(polygon::contains(
                &p.bbox.footprint(),
                o.bbox.center.truncate()
            ));
            assert!(o.pickupable && o.color_rgb.is_some());
        }
    }
    assert!(
        on_shelves >= 5,
        "only {on_shelves} items on shelves or seats"
    );
}

#[test]
fn same_category_distractors_of_other_colours_exist() {
    for seed in 0..6 {
        let s = house(seed, Some(6));
        let mut colours: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
        for o in s.objects.iter().filter(|o| o.parent.is_some()) {
            colours
                .entry(&o.object_type)
                .or_default()
                .insert(colour_name(o.color_rgb.expect("colour")));
        }
        let with_distractors = colours.values().filter(|c| c.len() >= 2).count();
        assert!(with_distractors >= 2, "seed {seed}: {colours:?}");
    }
}

#[test]
fn same_seed_same_house_bit_for_bit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    house(42, Some(7)).save(&a).expect("saves");
    house(42, Some(7)).save(&b).expect("saves");
    assert_eq!(
        std::fs::read(&a).expect("reads"),
        std::fs::read(&b).expect("reads")
    );
    assert_ne!(house(42, Some(7)), house(43, Some(7)));
    assert_eq!(Scene::load(&a).expect("loads"), house(42, Some(7)));
}

#[test]
fn items_move_to_other_carriers_and_rest_on_them() {
    use oon_sim::{Dynamics, MovePolicy};
    for policy in [MovePolicy::Uniform, MovePolicy::Prior, MovePolicy::People] {
        let mut s = house(5, Some(6));
        let before = s.clone();
        let dynamics = Dynamics::new(priors());
        let log = dynamics.move_items(&mut s, 4, policy, &mut Dynamics::rng(5, 0));
        assert!(!log.is_empty() && log.len() <= 4, "{log:?}");
        for c in &log {
            assert_ne!(c.from, c.to, "{c:?}");
            let o = s.object(&c.object_id).expect("still there");
            let p = s
                .object(o.parent.as_deref().expect("carried"))
                .expect("carrier");
            let bottom = o.bbox.z_interval().0;
            assert!(surfaces(p).iter().any(|s| (bottom - s.z_m).abs() < 0.01));
            assert!(polygon::contains(
                &p.bbox.footprint(),
                o.bbox.center.truncate()
            ));
            for other in s
                .objects
                .iter()
                .filter(|x| x.parent == o.parent && x.id != o.id)
            {
                let inter = polygon::clip_convex(&o.bbox.footprint(), &other.bbox.footprint());
                assert!(
                    polygon::area(&inter) < 1e-5,
                    "{} lands on {}",
                    o.id,
                    other.id
                );
            }
        }
        // Everything else stayed put; the same seed moves the same way.
        let moved: BTreeSet<&str> = log.iter().map(|c| c.object_id.as_str()).collect();
        for (a, b) in before.objects.iter().zip(&s.objects) {
            if !moved.contains(a.id.as_str()) {
                assert_eq!(a, b);
            }
        }
        let mut again = before.clone();
        assert_eq!(
            dynamics.move_items(&mut again, 4, policy, &mut Dynamics::rng(5, 0)),
            log
        );
        assert_eq!(again, s);

        let gone = log[0].object_id.clone();
        let removed = dynamics.remove_item(&mut s, &gone).expect("removes");
        assert!(s.object(&gone).is_none() && removed.to.is_none());
        let mut back = before.object(&gone).expect("was there").clone();
        back.id = format!("{gone}|new");
        let added = dynamics
            .add_item(&mut s, back, policy, &mut Dynamics::rng(5, 1))
            .expect("adds");
        assert!(added.to.is_some());
        s.validate(std::path::Path::new("moved"))
            .expect("still a valid scene");
    }
}

#[test]
fn the_simulated_robot_walks_planned_paths_and_sees_things() {
    use oon_nav::{Robot, RobotPose};
    let cfg = Config::default();
    let s = house(3, Some(5));
    let nav = NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
    let start = doorway(&s, &nav);
    let field = nav.field_from(start).expect("field");
    let target = s
        .objects
        .iter()
        .rfind(|o| o.parent.is_none())
        .expect("furniture");
    let goal = nav
        .reach_cell(&target.bbox, 1.0, &field)
        .expect("reachable");
    let path = oon_geom::plan::astar(&nav.grid, nav.nearest_free(start, 0.1).expect("free"), goal)
        .expect("path");
    let waypoints = path.points_in_world(&nav.grid);
    let mut robot = oon_sim::SimRobot::new(
        &s,
        &nav,
        &cfg.robot,
        &cfg.perception,
        RobotPose {
            position_in_world: start,
            yaw: 0.0,
        },
    )
    .expect("starts on free floor");
    let t = robot.move_along(&waypoints).expect("moves");
    assert!(t.reached);
    assert!(
        (f64::from(t.distance_m) - path.length_m).abs() < 0.05,
        "{} vs {}",
        t.distance_m,
        path.length_m
    );
    let expected = (t.distance_m / cfg.robot.observe_every_m).floor() as usize;
    assert!(
        t.observations.len().abs_diff(expected) <= 1,
        "{} observations over {} m",
        t.observations.len(),
        t.distance_m
    );
    assert!(
        robot
            .pose()
            .position_in_world
            .distance(*waypoints.last().expect("end"))
            < 1e-3
    );
    let around = robot.look_around(8).expect("looks");
    assert_eq!(around.len(), 8);
    let seen: BTreeSet<&str> = around
        .iter()
        .flat_map(|o| o.detections.iter().filter_map(|d| d.source_id.as_deref()))
        .collect();
    assert!(!seen.is_empty(), "a look-around sees something");
    assert!(
        around
            .windows(2)
            .all(|w| w[0].frame.time_s <= w[1].frame.time_s)
    );
    // Looking at a point on the floor 1 m ahead turns and tilts the camera at it, and the
    // robot ends as it was: level, facing where it faced.
    let before = robot.pose();
    let ahead = Vec2::new(before.yaw.sin(), -before.yaw.cos()) + before.position_in_world;
    let look = robot.look_at(ahead.extend(0.0)).expect("looks");
    let pose = look.frame.world_from_camera;
    let forward = pose.rotation * glam::Vec3::Z;
    let to = (ahead.extend(0.0) - pose.translation).normalize();
    assert!(forward.dot(to) > 0.999, "{forward} vs {to}");
    let tilt = (cfg.robot.camera_height_m).atan2(1.0);
    assert!(
        (forward.z + tilt.sin()).abs() < 1e-4,
        "tilted down {forward}"
    );
    assert_eq!(robot.pose(), before);
    let level = robot.observe().expect("observes").frame.world_from_camera;
    assert!(
        (level.rotation * glam::Vec3::Z).z.abs() < 1e-5,
        "level again"
    );
    // A path into a wall stops short, and the start must be free floor.
    let into_wall = [start + Vec2::new(0.0, 50.0)];
    let stopped = robot.move_along(&into_wall).expect("moves");
    assert!(!stopped.reached);
    assert!(
        oon_sim::SimRobot::new(
            &s,
            &nav,
            &cfg.robot,
            &cfg.perception,
            RobotPose {
                position_in_world: Vec2::new(-5.0, -5.0),
                yaw: 0.0
            }
        )
        .is_err()
    );
}

#[test]
fn recordings_round_trip_through_their_loader() {
    use oon_nav::{Robot, RobotPose};
    let mut cfg = Config::default();
    cfg.robot.image_width = 80;
    cfg.robot.image_height = 60;
    let s = house(2, Some(4));
    let nav = NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
    let start = doorway(&s, &nav);
    let dir = tempfile::tempdir().expect("tempdir");
    let rec_dir = dir.path().join("rec");
    let k = oon_geom::PinholeIntrinsics::from_hfov(80, 60, cfg.robot.hfov_deg);
    let mut robot = oon_sim::SimRobot::new(
        &s,
        &nav,
        &cfg.robot,
        &cfg.perception,
        RobotPose {
            position_in_world: start,
            yaw: 0.0,
        },
    )
    .expect("starts");
    robot.record_into(oon_sim::RecordingWriter::create(&rec_dir, &k).expect("creates"));
    let tour = oon_sim::recording::coverage_tour(&s, &nav, start, cfg.robot.scan_spacing_m);
    assert_eq!(tour.len(), 4, "every room is visited");
    let mut taken = Vec::new();
    for (_, legs) in tour.iter().take(2) {
        taken.extend(robot.move_along(&legs[0]).expect("moves").observations);
        taken.extend(robot.look_around(4).expect("looks"));
    }
    assert_eq!(robot.take_recorder().expect("recorder").len(), taken.len());

    let rec = oon_sim::Recording::open(&rec_dir).expect("opens");
    assert_eq!(rec.len(), taken.len());
    for (i, obs) in taken.iter().enumerate() {
        let (frame, detections) = rec.frame(i).expect("frame loads");
        assert_eq!(frame.rgb, obs.frame.rgb);
        for (a, b) in frame.depth_m.iter().zip(obs.frame.depth_m.iter()) {
            assert!((a - b).abs() <= 0.0005 + 1e-6, "{a} vs {b}");
        }
        let (p, q) = (frame.world_from_camera, obs.frame.world_from_camera);
        assert!(
            (p.translation - q.translation).length() < 1e-5
                && p.rotation.dot(q.rotation).abs() > 1.0 - 1e-6
        );
        assert!((frame.time_s - obs.frame.time_s).abs() < 1e-5);
        assert_eq!(detections[..], obs.detections[..]);
    }
    // The perception model as a segmenter over the recorded frames gives what was recorded.
    let mut segmenter = oon_sim::SimSegmenter::new(&s, &cfg.perception, &cfg.robot);
    let mut same = 0;
    for (i, obs) in taken.iter().enumerate() {
        let (frame, _) = rec.frame(i).expect("frame loads");
        let again = oon_mapping::Segmenter::segment(&mut segmenter, i, &frame).expect("segments");
        same += usize::from(again[..] == obs.detections[..]);
    }
    assert!(
        same * 10 >= taken.len() * 9,
        "{same} of {} frames",
        taken.len()
    );

    // Bad recordings: a pose that is not a rotation, a missing image.
    let poses = rec_dir.join("poses.txt");
    let text = std::fs::read_to_string(&poses).expect("reads");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[1] = "0.5 1.0 1.0 0.88 0.0 0.0 0.0 2.0";
    std::fs::write(&poses, lines.join("\n")).expect("writes");
    // Line 1 is the header: line 2 is frame 0.
    let rec = oon_sim::Recording::open(&rec_dir).expect("the other frames still load");
    rec.frame(1).expect("frame 1 is fine");
    let Err(err) = rec.frame(0) else {
        panic!("a quaternion of norm 2 must be rejected")
    };
    assert!(
        err.to_string().contains("poses.txt")
            && err.to_string().contains("line 2")
            && err.to_string().contains("norm"),
        "{err}"
    );
    std::fs::write(&poses, &text).expect("writes");
    std::fs::remove_file(rec_dir.join("rgb/000001.png")).expect("removes");
    let Err(err) = oon_sim::Recording::open(&rec_dir).expect("opens").frame(1) else {
        panic!("a missing image must be an error")
    };
    assert!(err.to_string().contains("000001.png"), "{err}");
}

#[test]
fn a_frame_cache_hands_later_robots_the_views_earlier_ones_saw() {
    use oon_nav::{Robot, RobotPose};
    let mut cfg = Config::default();
    cfg.robot.image_width = 80;
    cfg.robot.image_height = 60;
    let s = house(2, Some(4));
    let nav = NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
    let start = RobotPose {
        position_in_world: doorway(&s, &nav),
        yaw: 0.0,
    };
    let tour = oon_sim::recording::coverage_tour(
        &s,
        &nav,
        start.position_in_world,
        cfg.robot.scan_spacing_m,
    );
    let walk = |robot: &mut oon_sim::SimRobot<'_>| {
        let mut seen = robot.look_around(4).expect("looks");
        seen.extend(robot.move_along(&tour[0].1[0]).expect("moves").observations);
        seen
    };
    let robot = || oon_sim::SimRobot::new(&s, &nav, &cfg.robot, &cfg.perception, start);
    let alone = walk(&mut robot().expect("starts"));
    assert!(alone.len() > 4 && alone.iter().any(|o| !o.detections.is_empty()));

    let cache = oon_sim::FrameCache::new(&s, 1000);
    let first = walk(&mut robot().expect("starts").with_frame_cache(&cache));
    assert_eq!(cache.len(), alone.len(), "every view is kept");
    assert_eq!(first, alone, "a cache changes no observation");
    let mut later = robot().expect("starts").with_frame_cache(&cache);
    assert_eq!(walk(&mut later), alone);
    assert_eq!(cache.len(), alone.len(), "nothing new was rendered");
    // Back to the start and along the path again: the same views, at later times.
    let back: Vec<Vec2> = tour[0].1[0]
        .iter()
        .rev()
        .copied()
        .chain([start.position_in_world])
        .collect();
    later.move_along(&back).expect("moves back");
    let again = later.move_along(&tour[0].1[0]).expect("moves").observations;
    assert_eq!(again.len(), alone.len() - 4);
    for (a, b) in alone[4..].iter().zip(&again) {
        assert_eq!(a.detections, b.detections);
        assert_eq!(a.frame.depth_m, b.frame.depth_m);
        assert_eq!(a.frame.world_from_camera, b.frame.world_from_camera);
        assert!(b.frame.time_s > a.frame.time_s, "its own time stamps");
    }
    // Noise follows the view: the same pose seen again is perceived the same way.
    let again = walk(&mut robot().expect("starts"));
    assert_eq!(again, alone);
    // A full cache keeps what it has and still hands out new views.
    let small = oon_sim::FrameCache::new(&s, 2);
    let capped = walk(&mut robot().expect("starts").with_frame_cache(&small));
    assert_eq!((small.len(), &capped), (2, &alone));
    // A cache of another scene (even an equal one) is not used.
    let copy = s.clone();
    let elsewhere = oon_sim::FrameCache::new(&copy, 1000);
    let apart = walk(&mut robot().expect("starts").with_frame_cache(&elsewhere));
    assert_eq!((elsewhere.len(), apart), (0, alone));
}

#[test]
fn a_big_room_is_scanned_from_standpoints_that_cover_its_floor() {
    let cfg = Config::default();
    let s = house(2, Some(4));
    let nav = NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
    let spacing = 2.5;
    let (mut several, mut uncovered_by_one) = (0, 0);
    for room in &s.rooms {
        let points = oon_sim::recording::room_standpoints(room, &nav, spacing);
        // A room that fits in the spacing: one standpoint, the free cell nearest its centre.
        let one = oon_sim::recording::room_standpoints(room, &nav, 100.0);
        assert!(one.len() <= 1, "{}: {one:?}", room.id);
        assert!(!points.is_empty(), "{}", room.id);
        for p in &points {
            let c = nav.grid.cell_at(*p).expect("on the grid");
            assert!(nav.grid.is_free(c), "{}: {p} is not free", room.id);
        }
        if points.len() < 2 {
            continue;
        }
        several += 1;
        // Every free cell of the room's floor is within the spacing of a standpoint, which
        // one standpoint in the middle does not always give.
        let farthest = |standpoints: &[glam::Vec2]| {
            let (lo, hi) = polygon::bounds(room.floor_polygon.iter().copied()).expect("a floor");
            let mut worst = 0.0f32;
            let mut p = lo;
            while p.y <= hi.y {
                while p.x <= hi.x {
                    let free = nav.grid.cell_at(p).is_some_and(|c| nav.grid.is_free(c));
                    if free && polygon::contains(&room.floor_polygon, p) {
                        let d = standpoints
                            .iter()
                            .map(|s| s.distance(p))
                            .fold(f32::MAX, f32::min);
                        worst = worst.max(d);
                    }
                    p.x += 0.1;
                }
                p = glam::Vec2::new(lo.x, p.y + 0.1);
            }
            worst
        };
        assert!(
            farthest(&points) <= spacing,
            "{}: {}",
            room.id,
            farthest(&points)
        );
        uncovered_by_one += usize::from(farthest(&one) > spacing);
    }
    assert!(several >= 1, "a room bigger than {spacing} m");
    assert!(
        uncovered_by_one >= 1,
        "a room its middle alone does not cover"
    );
    // The tour stands at every standpoint of every room it reaches.
    let start = doorway(&s, &nav);
    let tour = oon_sim::recording::coverage_tour(&s, &nav, start, spacing);
    let legs: usize = tour.iter().map(|(_, l)| l.len()).sum();
    let standpoints: usize = s
        .rooms
        .iter()
        .map(|r| oon_sim::recording::room_standpoints(r, &nav, spacing).len())
        .sum();
    assert_eq!(legs, standpoints);
}
