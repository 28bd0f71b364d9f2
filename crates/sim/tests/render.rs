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
    ("raster", Renderer::forward),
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
    let r = Renderer::new(&s, (0.1, 5.0));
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
    let r = Renderer::new(&s, (0.1, 8.0));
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
    let r = Renderer::new(&s, (0.1, 5.0));
    let k = PinholeIntrinsics::from_hfov(160, 120, 79.0);
    let (lo, hi) = s.floor_bounds().expect("a house has floors");
    let (mut pixels, mut differ, mut worst_depth) = (0usize, 0usize, 0.0f32);
    for i in 0..24 {
        let f = (i as f32 + 0.5) / 24.0;
        let at = lo + (hi - lo) * Vec2::new(f, (f * 7.3).fract());
        let pose = camera_pose(at, i as f32 * 1.1, 0.88);
        let a = r.forward(&k, &pose);
        let b = r.ray_cast(&k, &pose);
        for j in 0..a.instance.len() {
            pixels += 1;
            if a.instance[j] != b.instance[j] {
                differ += 1;
            } else {
                worst_depth = worst_depth.max((a.rgbd.depth_m[j] - b.rgbd.depth_m[j]).abs());
            }
        }
    }
    assert!(
        differ * 1000 <= pixels,
        "{differ} of {pixels} pixels differ"
    );
    assert!(worst_depth < 1e-3, "depths differ by up to {worst_depth} m");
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
        let r = Renderer::new(&s, (0.1, 5.0));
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
        for render in [Renderer::forward, Renderer::ray_cast] {
            let f = render(&r, &k, &pose);
            assert_eq!(f.instance.contains(&2), seen, "{furniture}");
            assert!(f.instance.contains(&1), "{furniture} itself is seen");
        }
    }
}
