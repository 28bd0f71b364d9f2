//! The ray-casting camera against geometry it can be checked on.

mod common;

use common::scene;
use glam::{Vec2, Vec3};
use oon_geom::PinholeIntrinsics;
use oon_sim::render::NO_INSTANCE;
use oon_sim::{Renderer, camera_pose};

#[test]
fn depth_at_a_known_box_is_the_distance_along_the_axis() {
    let s = scene();
    let r = Renderer::new(&s, (0.1, 5.0));
    let k = PinholeIntrinsics::from_hfov(161, 121, 79.0);
    // Camera at (1, 3), 0.5 m high, looking along +x at the cube's face at x = 3.5.
    let pose = camera_pose(Vec2::new(1.0, 3.0), 0.0, 0.5);
    let f = r.forward(&k, &pose);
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
    let s = scene();
    let r = Renderer::new(&s, (0.1, 8.0));
    let k = PinholeIntrinsics::from_hfov(81, 61, 60.0);
    // Looking east at the door from inside: through the hole the depth runs out of range (the
    // outside is empty), beside it the wall is 4.98 m away (6 m minus half its 4 cm).
    let at_door = r.forward(&k, &camera_pose(Vec2::new(1.0, 1.0), 0.0, 1.0));
    let centre = (30 * 81 + 40) as usize;
    assert_eq!(
        at_door.rgbd.depth_m[centre], 0.0,
        "through the doorway: no reading"
    );
    let beside = r.forward(&k, &camera_pose(Vec2::new(1.0, 4.0), 0.0, 1.0));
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
