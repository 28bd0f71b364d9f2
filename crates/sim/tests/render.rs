//! The camera against geometry it can be checked on: the rasteriser (`forward`) and the
//! ray caster (`ray_cast`) each, and the two against each other in a generated house.

mod common;

use common::{house, scene};
use glam::{Vec2, Vec3};
use oon_geom::{PinholeIntrinsics, Pose};
use oon_sim::render::Frame;
use oon_sim::render::NO_INSTANCE;
use oon_sim::{Renderer, camera_pose};

type Render = fn(&Renderer, &PinholeIntrinsics, &Pose) -> Frame;

/// Both ways of rendering, named.
const RENDERERS: [(&str, Render); 2] = [
    ("raster", Renderer::render),
    ("ray cast", Renderer::ray_cast),
];

#[test]
fn depth_at_a_known_box_is_the_distance_along_the_axis() {
    for (name, render) in RENDERERS {
        eprintln!("{name}");
        known_box(render);
    }
}

fn known_box(render: Render) {
    let s = scene();
    let r = Renderer::new(&s, &depth_to(5.0));
    let k = PinholeIntrinsics::from_hfov(161, 121, 79.0);
    // Camera at (1, 3), 0.5 m high, looking along +x at the cube's face at x = 3.5.
    let pose = camera_pose(Vec2::new(1.0, 3.0), 0.0, 0.5);
    let f = render(&r, &k, &pose);
    let centre = (60 * 161 + 80) as usize;
    assert!(
        (f.rgbd.depth_m[centre] - 2.5).abs() < 1e-4,
        "{}",
        f.rgbd.depth_m[centre]
    );
    assert_eq!(f.instance[centre], 1, "the cube (object 0) is seen");
    // The box behind the cube is occluded everywhere.
    assert!(
        !f.instance.contains(&2),
        "the hidden box must not be visible"
    );
    // Every pixel that sees the cube has the depth of a point on its faces.
    for (i, &inst) in f.instance.iter().enumerate() {
        if inst == 1 {
            let (u, v) = ((i % 161) as f32, (i / 161) as f32);
            let p = pose.transform_point(k.unproject(u, v, f.rgbd.depth_m[i]));
            let local = (p - Vec3::new(4.0, 3.0, 0.5)).abs();
            assert!(
                local.max_element() < 0.5 + 1e-3 && (local - 0.5).abs().min_element() < 1e-3,
                "{p}"
            );
        }
    }
}

#[test]
fn walls_block_and_doors_open() {
    for (name, render) in RENDERERS {
        eprintln!("{name}");
        walls_and_doors(render);
    }
}

fn walls_and_doors(render: Render) {
    let s = scene();
    let r = Renderer::new(&s, &depth_to(8.0));
    let k = PinholeIntrinsics::from_hfov(81, 61, 60.0);
    // Looking east at the door from inside: through the hole the depth runs out of range (the
    // outside is empty), beside it the wall is 4.98 m away (6 m minus half its 4 cm).
    let at_door = render(&r, &k, &camera_pose(Vec2::new(1.0, 1.0), 0.0, 1.0));
    let centre = (30 * 81 + 40) as usize;
    assert_eq!(
        at_door.rgbd.depth_m[centre], 0.0,
        "through the doorway: no reading"
    );
    let beside = render(&r, &k, &camera_pose(Vec2::new(1.0, 4.0), 0.0, 1.0));
    assert!(
        (beside.rgbd.depth_m[centre] - 4.98).abs() < 1e-3,
        "{}",
        beside.rgbd.depth_m[centre]
    );
    assert_eq!(beside.instance[centre], NO_INSTANCE);
    // The floor is below the horizon: the bottom row sees the floor at depth h / tan(angle).
    let bottom = (60 * 81 + 40) as usize;
    let ray = k.pixel_ray(40.0, 60.0);
    assert!((beside.rgbd.depth_m[bottom] - 1.0 / ray.y).abs() < 1e-3);
}

/// The rasteriser and the ray caster are independent implementations of the same camera:
/// in a furnished house, from poses all over it, they see the same instance at every pixel
/// but a handful on box edges, at the same depth.
#[test]
fn raster_agrees_with_ray_casting_in_a_generated_house() {
    let s = house(7, Some(6));
    let r = Renderer::new(&s, &depth_to(5.0));
    let k = PinholeIntrinsics::from_hfov(160, 120, 79.0);
    let (lo, hi) = s.floor_bounds().expect("a house has floors");
    let (mut pixels, mut differ, mut worst_depth) = (0usize, 0usize, 0.0f32);
    let mut other_colour = 0usize;
    for i in 0..24 {
        let f = (i as f32 + 0.5) / 24.0;
        let at = lo + (hi - lo) * Vec2::new(f, (f * 7.3).fract());
        let pose = camera_pose(at, i as f32 * 1.1, 0.88);
        let a = r.render(&k, &pose);
        let b = r.ray_cast(&k, &pose);
        for j in 0..a.instance.len() {
            pixels += 1;
            if a.instance[j] != b.instance[j] {
                differ += 1;
            } else {
                worst_depth = worst_depth.max((a.rgbd.depth_m[j] - b.rgbd.depth_m[j]).abs());
                other_colour += usize::from(a.rgbd.rgb[j] != b.rgbd.rgb[j]);
            }
        }
    }
    assert!(
        differ * 1000 <= pixels,
        "{differ} of {pixels} pixels differ"
    );
    assert!(worst_depth < 1e-3, "depths differ by up to {worst_depth} m");
    // The same face, lit and exposed the same (but on edges between two faces).
    assert!(
        other_colour * 100 <= pixels,
        "{other_colour} of {pixels} pixels differ in colour"
    );
}

/// A book on the middle shelf of an open shelving unit is seen through the front; the same
/// book inside a closed dresser is not.
#[test]
fn things_on_open_shelves_are_seen_and_things_in_closed_furniture_are_not() {
    for (furniture, seen) in [("ShelvingUnit", true), ("Dresser", false)] {
        let mut s = scene();
        s.objects.truncate(0);
        let mut unit = common::object("unit", Vec3::new(3.0, 3.0, 0.8), Vec3::new(1.0, 0.4, 1.6));
        unit.object_type = "ShelvingUnit".to_owned();
        let board = oon_sim::furniture::surfaces(&unit)[1].z_m;
        unit.object_type = furniture.to_owned();
        let mut book = common::object(
            "book",
            Vec3::new(3.0, 3.0, board + 0.1),
            Vec3::new(0.2, 0.2, 0.2),
        );
        book.parent = Some("unit".to_owned());
        book.pickupable = true;
        s.objects = vec![unit, book];
        let r = Renderer::new(&s, &depth_to(5.0));
        let k = PinholeIntrinsics::from_hfov(120, 90, 79.0);
        // From 2 m in front, looking along +y at the unit's open side.
        let pose = Pose::new(
            camera_pose(
                Vec2::new(3.0, 1.0),
                std::f32::consts::FRAC_PI_2,
                board + 0.1,
            )
            .rotation,
            Vec3::new(3.0, 1.0, board + 0.1),
        );
        for render in [Renderer::render, Renderer::ray_cast] {
            let f = render(&r, &k, &pose);
            assert_eq!(f.instance.contains(&2), seen, "{furniture}");
            assert!(f.instance.contains(&1), "{furniture} itself is seen");
        }
    }
}

/// The default camera, seeing depths from 0.1 m to `max_m`.
fn depth_to(max_m: f32) -> oon_config::RobotConfig {
    oon_config::RobotConfig {
        depth_min_m: 0.1,
        depth_max_m: max_m,
        ..Default::default()
    }
}

/// Two 4 × 4 m rooms side by side (x in [0, 4] and [4, 8]), open to each other, with a box
/// of `colour` in the middle of each.
fn two_rooms(colour: [f32; 3]) -> oon_sim::Scene {
    let mut s = oon_sim::Scene::empty("two-rooms");
    for (id, x0) in [("a", 0.0), ("b", 4.0)] {
        s.rooms.push(oon_sim::Room {
            id: id.into(),
            room_type: "LivingRoom".into(),
            floor_polygon: vec![
                Vec2::new(x0, 0.0),
                Vec2::new(x0 + 4.0, 0.0),
                Vec2::new(x0 + 4.0, 4.0),
                Vec2::new(x0, 4.0),
            ],
        });
        let mut b = common::object(id, Vec3::new(x0 + 2.0, 2.5, 0.5), Vec3::ONE);
        b.color_rgb = Some(colour);
        s.objects.push(b);
    }
    s
}

/// The colour at the centre of a 64 × 48 frame from 2 m in front (−y) of the box of room
/// `x0`, looking along +y.
fn centre_colour(r: &Renderer, x0: f32, dx: f32) -> [u8; 3] {
    let k = PinholeIntrinsics::from_hfov(64, 48, 60.0);
    let f = r.render(
        &k,
        &camera_pose(
            Vec2::new(x0 + 2.0 + dx, 0.5),
            std::f32::consts::FRAC_PI_2,
            0.5,
        ),
    );
    assert_eq!(f.instance[24 * 64 + 32], if x0 < 4.0 { 1 } else { 2 });
    f.rgbd.rgb[24 * 64 + 32]
}

#[test]
fn two_rooms_of_one_scene_light_a_white_face_differently() {
    let s = two_rooms([0.95, 0.95, 0.95]);
    // No exposure changes: only the rooms' lights differ.
    let cfg = oon_config::RobotConfig {
        exposure_spread: 0.0,
        ..depth_to(5.0)
    };
    let r = Renderer::new(&s, &cfg);
    let (a, b) = (centre_colour(&r, 0.0, 0.0), centre_colour(&r, 4.0, 0.0));
    assert_ne!(a, b, "room a {a:?}, room b {b:?}");
    // With one light for every room (one temperature, one intensity) they look the same.
    let flat = oon_config::RobotConfig {
        light_kelvin_min: 6500.0,
        light_intensity_min: 1.0,
        light_intensity_max: 1.0,
        ..cfg
    };
    let r = Renderer::new(&s, &flat);
    assert_eq!(centre_colour(&r, 0.0, 0.0), centre_colour(&r, 4.0, 0.0));
}

#[test]
fn the_same_view_renders_bit_identically_and_exposure_changes_between_views() {
    let s = house(7, Some(4));
    let cfg = depth_to(5.0);
    let (r1, r2) = (Renderer::new(&s, &cfg), Renderer::new(&s, &cfg));
    let k = PinholeIntrinsics::from_hfov(96, 72, 79.0);
    let (lo, hi) = s.floor_bounds().expect("floors");
    let pose = camera_pose((lo + hi) * 0.5, 0.7, 0.88);
    let a = r1.render(&k, &pose);
    assert_eq!(a, r1.render(&k, &pose), "twice with one renderer");
    assert_eq!(
        a,
        r2.render(&k, &pose),
        "with another renderer of the scene"
    );
    // A grey box seen from two places: its face's colour follows each view's exposure.
    let s = two_rooms([0.4, 0.4, 0.4]);
    let r = Renderer::new(&s, &cfg);
    let gains: Vec<f32> = (0..6)
        .map(|i| {
            r.exposure(&camera_pose(
                Vec2::new(2.0 + 0.01 * i as f32, 0.5),
                std::f32::consts::FRAC_PI_2,
                0.5,
            ))
        })
        .collect();
    assert!(gains.iter().all(|g| (g - 1.0).abs() <= cfg.exposure_spread));
    let spread = gains
        .iter()
        .fold(0.0f32, |m, g| m.max((g - gains[0]).abs()));
    assert!(spread > 0.05, "gains {gains:?}");
    let colours: Vec<[u8; 3]> = (0..6)
        .map(|i| centre_colour(&r, 0.0, 0.01 * i as f32))
        .collect();
    for i in 1..6 {
        // Brighter exposure, brighter face (to rounding).
        let (ga, gb) = (gains[0], gains[i]);
        let (ca, cb) = (f32::from(colours[0][0]), f32::from(colours[i][0]));
        assert!(
            (cb / ca - gb / ga).abs() < 0.05,
            "gains {ga} → {gb}, colours {ca} → {cb}"
        );
    }
    assert!(colours.iter().any(|c| *c != colours[0]), "{colours:?}");
}

/// The colour check under the simulator's lights (houses 521–523, used neither by the
/// benchmark nor by the fit of its parameters): of every coloured carried object seen from a
/// free place 1.5 m away, the right colour word is mostly accepted and the others mostly
/// rejected, from the pixels alone.
#[test]
fn the_colour_check_accepts_the_right_colour_word_under_the_lights() {
    use oon_nav::ImageCheck;
    use oon_nav::verify::{ColourCheck, GoalLook, SeenView};
    use oon_sim::attributes::{COLOURS, colour_name};
    let cfg = oon_config::Config::default();
    let check = ColourCheck::new(&cfg.nav);
    let k = PinholeIntrinsics::from_hfov(
        cfg.robot.image_width,
        cfg.robot.image_height,
        cfg.robot.hfov_deg,
    );
    let (mut views, mut right, mut wrong, mut others) = (0usize, 0usize, 0usize, 0usize);
    for seed in 521..=523 {
        let s = house(seed, None);
        let nav = oon_sim::NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
        let r = Renderer::new(&s, &cfg.robot);
        for (i, o) in s.objects.iter().enumerate() {
            let Some(rgb) = o.color_rgb.filter(|_| o.pickupable) else {
                continue;
            };
            let at = o.bbox.center.truncate();
            let Some(from) = (0..8)
                .map(|j| at + Vec2::from_angle(j as f32 * 0.785) * 1.5)
                .find(|p| nav.grid.cell_at(*p).is_some_and(|c| nav.grid.is_free(c)))
            else {
                continue;
            };
            let to = at - from;
            let f = r.render(
                &k,
                &camera_pose(from, to.y.atan2(to.x), cfg.robot.camera_height_m),
            );
            let mask: Vec<u32> = (0..f.instance.len() as u32)
                .filter(|&p| f.instance[p as usize] == i as u32 + 1)
                .collect();
            if mask.len() < 40 {
                continue;
            }
            views += 1;
            let seen = SeenView {
                frame: &f.rgbd,
                mask: &mask,
            };
            for (name, _) in COLOURS {
                let goal = GoalLook::from_words(&format!("the {name} thing"), &[]);
                let score = check.score_view(&goal, &seen).expect("a colour word");
                let accepted = score > cfg.nav.success_score;
                if name == colour_name(rgb) {
                    right += usize::from(accepted);
                } else {
                    others += 1;
                    wrong += usize::from(accepted);
                }
            }
        }
    }
    assert!(views >= 30, "{views} views");
    assert!(
        right * 10 >= views * 7,
        "right word accepted {right} of {views}"
    );
    assert!(
        wrong * 10 <= others,
        "other words accepted {wrong} of {others}"
    );
}
