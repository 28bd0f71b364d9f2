//! Scenes shared by the simulator's tests: hand-made ones, and generated houses (which need
//! ProcTHOR's databases: `scripts/fetch-assets.sh`).
#![allow(dead_code)] // each test binary uses its own part

use std::sync::OnceLock;

use glam::{Vec2, Vec3};
use oon_config::{AssetHome, Config};
use oon_geom::Obb;
use oon_sim::{HouseGenerator, HousePriors, Opening, Room, Scene, SceneObject, Wall};

pub fn object(id: &str, center: Vec3, size: Vec3) -> SceneObject {
    SceneObject {
        id: id.to_owned(),
        object_type: "Box".to_owned(),
        asset_id: None,
        bbox: Obb::upright(center, size, 0.0),
        parent: None,
        room: Some("r".to_owned()),
        pickupable: false,
        color_rgb: Some([0.8, 0.1, 0.1]),
        materials: Vec::new(),
        openness: None,
    }
}

/// A 6 × 6 m room, a 1 m cube at (4, 3), a taller box hidden behind it, a door in the east
/// wall.
pub fn scene() -> Scene {
    let mut s = Scene::empty("render-test");
    let c = [
        Vec2::new(0.0, 0.0),
        Vec2::new(6.0, 0.0),
        Vec2::new(6.0, 6.0),
        Vec2::new(0.0, 6.0),
    ];
    s.rooms.push(Room {
        id: "r".into(),
        room_type: "LivingRoom".into(),
        floor_polygon: c.to_vec(),
    });
    for i in 0..4 {
        s.walls.push(Wall {
            id: format!("w{i}"),
            room: Some("r".into()),
            start: c[i],
            end: c[(i + 1) % 4],
            height_m: 2.5,
        });
    }
    s.doors.push(Opening {
        id: "d".into(),
        asset_id: None,
        rooms: ["r".into(), "r".into()],
        wall: "w1".into(),
        start: Vec2::new(6.0, 0.5),
        end: Vec2::new(6.0, 1.5),
        bottom_m: 0.0,
        top_m: 2.1,
    });
    s.objects
        .push(object("cube", Vec3::new(4.0, 3.0, 0.5), Vec3::ONE));
    s.objects.push(object(
        "hidden",
        Vec3::new(5.5, 3.0, 0.4),
        Vec3::new(0.4, 0.4, 0.8),
    ));
    s
}

/// ProcTHOR's priors, loaded once per test binary.
pub fn priors() -> &'static HousePriors {
    static P: OnceLock<HousePriors> = OnceLock::new();
    P.get_or_init(|| {
        let home = AssetHome::resolve(None);
        HousePriors::from_home(&home).unwrap_or_else(|e| panic!("{e}"))
    })
}

/// The generated house of `seed`.
pub fn house(seed: u64, rooms: Option<usize>) -> Scene {
    HouseGenerator::new(&Config::default().house, priors())
        .generate(seed, rooms)
        .expect("generates")
}
