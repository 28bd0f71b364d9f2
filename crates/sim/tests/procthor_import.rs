//! Import of the real ProcTHOR house in `../shared/data/procthor-houses/`.
//! Needs ProcTHOR's asset database in the asset home: `scripts/fetch-assets.sh`.

use std::path::PathBuf;

use oon_config::AssetHome;
use oon_sim::procthor::{AssetDatabase, import_house};
use oon_sim::{Scene, SceneError};

fn house() -> PathBuf {
    oon_config::data_dir().join("procthor-houses/procthor_train_1.json")
}

fn assets() -> AssetDatabase {
    let home = AssetHome::resolve(None);
    let path = home
        .require(home.procthor_db("asset-database.json"))
        .unwrap_or_else(|e| panic!("{e}"));
    AssetDatabase::load(&path).expect("asset database loads")
}

#[test]
fn imports_the_ten_room_house() {
    let scene = import_house(&house(), &assets()).expect("imports");
    let types: Vec<&str> = scene.rooms.iter().map(|r| r.room_type.as_str()).collect();
    assert_eq!(
        types,
        [
            "Kitchen",
            "LivingRoom",
            "LivingRoom",
            "LivingRoom",
            "Bedroom",
            "Bathroom",
            "Bedroom",
            "Bathroom",
            "Bedroom",
            "Bathroom"
        ]
    );
    // 82 walls in the file, 4 of them ProcTHOR's invisible open-plan boundaries.
    assert_eq!(scene.walls.len(), 78);
    assert!(
        !scene
            .walls
            .iter()
            .any(|w| w.id == "wall|3|8.77|5.26|8.77|8.77")
    );
    assert_eq!(scene.doors.len(), 8);
    assert_eq!(scene.windows.len(), 8);
    assert_eq!(
        scene.objects.iter().filter(|o| o.parent.is_none()).count(),
        68
    );
    let carriers = scene.children_by_parent();
    assert_eq!(carriers.len(), 26);
    assert_eq!(carriers.iter().map(|(_, c)| c.len()).sum::<usize>(), 109);
    // Kitchen: 8.767 × 5.26 minus a 1.753 × 3.507 notch... computed from its polygon.
    let kitchen = &scene.rooms[0];
    assert!(
        (kitchen.area_m2() - (7.014 * 5.26 - 1.753 * 1.753)).abs() < 0.05,
        "{}",
        kitchen.area_m2()
    );
    let total: f32 = scene.rooms.iter().map(|r| r.area_m2()).sum();
    assert!(total > 100.0 && total < 300.0, "{total}");
}

#[test]
fn carried_objects_stand_on_their_carriers() {
    // Checks the axis swap and the yaw sign: every child's centre lies over its parent's
    // footprint, and its bottom sits near or inside the parent's box height.
    let scene = import_house(&house(), &assets()).expect("imports");
    let mut over = 0;
    let mut total = 0;
    for (parent, kids) in scene.children_by_parent() {
        let fp = parent.bbox.footprint();
        let (_, parent_top) = parent.bbox.z_interval();
        for k in kids {
            total += 1;
            let (bottom, _) = k.bbox.z_interval();
            if oon_geom::polygon::contains(&fp, k.bbox.center.truncate())
                && bottom <= parent_top + 0.07
            {
                over += 1;
            }
        }
    }
    assert_eq!(
        over, total,
        "{over} of {total} children over their carriers"
    );
    // Every object's centre is inside some room.
    assert!(scene.objects.iter().all(|o| o.room.is_some()));
}

#[test]
fn scene_round_trips_through_its_json_format() {
    let scene = import_house(&house(), &assets()).expect("imports");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("scene.json");
    scene.save(&out).expect("saves");
    let back = Scene::load(&out).expect("loads");
    assert_eq!(scene, back);
}

/// Writes the house with `edit` applied and returns the import error.
fn import_edited(
    edit: impl FnOnce(&mut serde_json::Value),
) -> (PathBuf, String, tempfile::TempDir) {
    let text = std::fs::read_to_string(house()).expect("reads");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    edit(&mut v);
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("bad_house.json");
    std::fs::write(&file, serde_json::to_string(&v).expect("json")).expect("writes");
    let err = import_house(&file, &assets()).expect_err("must fail");
    (file, err.to_string(), dir)
}

#[test]
fn missing_field_names_file_and_path() {
    let (file, msg, _d) = import_edited(|v| {
        v["objects"][3]
            .as_object_mut()
            .expect("object")
            .remove("position");
    });
    assert!(msg.contains(&file.display().to_string()), "{msg}");
    assert!(
        msg.contains("objects[3]") && msg.contains("position"),
        "{msg}"
    );
}

#[test]
fn wrong_type_names_file_and_path() {
    let (_, msg, _d) = import_edited(|v| {
        v["rooms"][1]["floorPolygon"][0]["x"] = serde_json::json!("three");
    });
    assert!(msg.contains("rooms[1].floorPolygon[0].x"), "{msg}");
}

#[test]
fn unknown_asset_names_file_and_path() {
    let (_, msg, _d) = import_edited(|v| {
        v["objects"][0]["children"][2]["assetId"] = serde_json::json!("Mug_DoesNotExist");
    });
    assert!(
        msg.contains("objects[0].children[2].assetId") && msg.contains("Mug_DoesNotExist"),
        "{msg}"
    );
}

#[test]
fn non_closed_polygon_names_file_and_path() {
    let (_, msg, _d) = import_edited(|v| {
        let poly = v["rooms"][4]["floorPolygon"].as_array_mut().expect("array");
        poly.truncate(2);
    });
    assert!(
        msg.contains("rooms[4].floorPolygon") && msg.contains("at least 3"),
        "{msg}"
    );
}

#[test]
fn malformed_json_is_a_parse_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("truncated.json");
    let text = std::fs::read_to_string(house()).expect("reads");
    std::fs::write(&file, &text[..text.len() / 2]).expect("writes");
    let err = import_house(&file, &assets()).expect_err("must fail");
    assert!(matches!(err, SceneError::Parse { .. }), "{err}");
    assert!(err.to_string().contains("truncated.json"));
}

#[test]
fn the_laptop_variant_moves_two_items() {
    let a = import_house(&house(), &assets()).expect("imports");
    let b = import_house(
        &oon_config::data_dir().join("procthor-houses/procthor_train_1_laptop.json"),
        &assets(),
    )
    .expect("imports");
    let moved: Vec<&str> = a
        .objects
        .iter()
        .filter(|o| {
            b.object(&o.id).is_none_or(|p| {
                p.parent != o.parent || p.bbox.center.distance(o.bbox.center) > 0.05
            })
        })
        .map(|o| o.id.as_str())
        .collect();
    assert!(!moved.is_empty() && moved.len() <= 4, "{moved:?}");
}

#[test]
fn doors_and_windows_are_not_blocked_by_furniture() {
    // ProcTHOR keeps the floor in front of doors and windows clear. With holes measured
    // along `wall0` from its first floor corner, none is blocked; measured the other way
    // round, five are. This pins the opening convention.
    use glam::Vec2;
    let scene = import_house(&house(), &assets()).expect("imports");
    for o in scene.doors.iter().chain(&scene.windows) {
        let along = (o.end - o.start).normalize();
        let normal = Vec2::new(-along.y, along.x) * 0.6;
        let mut zone = vec![
            o.start - normal,
            o.end - normal,
            o.end + normal,
            o.start + normal,
        ];
        if oon_geom::polygon::signed_area(&zone) < 0.0 {
            zone.reverse();
        }
        for f in scene
            .objects
            .iter()
            .filter(|f| f.parent.is_none() && f.object_type != "Painting")
        {
            let overlap = oon_geom::polygon::clip_convex(&f.bbox.footprint(), &zone);
            let area = oon_geom::polygon::area(&overlap);
            assert!(area < 1e-3, "{} blocks {} ({area:.3} m²)", f.id, o.id);
        }
    }
}

#[test]
fn small_objects_get_colours_deterministically_from_their_assets_or_the_file() {
    /// The objects `procthor_train_1.json` gives a `color` of its own.
    const FILE_COLOURED: [&str; 3] = [
        "Vase|surface|3|22",
        "Statue|surface|4|41",
        "Statue|surface|8|73",
    ];
    let db = assets();
    let a = import_house(&house(), &db).expect("imports");
    let b = import_house(&house(), &db).expect("imports");
    let small: Vec<_> = a.objects.iter().filter(|o| o.pickupable).collect();
    assert!(small.len() > 50, "{} small objects", small.len());
    for o in &small {
        let rgb = o
            .color_rgb
            .unwrap_or_else(|| panic!("{} has no colour", o.id));
        let name = oon_sim::attributes::colour_name(rgb);
        assert!(
            oon_sim::attributes::COLOURS
                .iter()
                .any(|(n, c)| *n == name && *c == rgb)
                || FILE_COLOURED.contains(&o.id.as_str()),
            "{}: {rgb:?} is neither the file's nor in the colour vocabulary",
            o.id
        );
        let again = b.object(&o.id).expect("same objects");
        assert_eq!(again.color_rgb, o.color_rgb, "{}", o.id);
        assert_eq!(again.materials, o.materials, "{}", o.id);
    }
    // The asset's colour variant: Vase_Tall_… / Mug_1 are named by their material.
    let by_asset = |asset: &str| {
        a.objects
            .iter()
            .find(|o| o.asset_id.as_deref() == Some(asset))
            .and_then(|o| o.color_rgb.map(oon_sim::attributes::colour_name))
    };
    assert_eq!(by_asset("Ladle_3"), Some("blue"), "LightBlueRubber");
    assert_eq!(
        by_asset("Wine_Bottle_1"),
        Some("green"),
        "Glass_Detailed_Green_Mat"
    );
    // The file's own colour wins: (0.54, 0.11, 0.40) is purple.
    let vase = a.object("Vase|surface|3|22").expect("the vase");
    assert_eq!(
        vase.color_rgb.map(oon_sim::attributes::colour_name),
        Some("purple")
    );
    // Furniture keeps what the file says (nothing).
    let table = a.object("DiningTable|3|0|0").expect("the table");
    assert_eq!(table.color_rgb, None);
    // Colours vary: more than three names among the small objects.
    let names: std::collections::BTreeSet<&str> = small
        .iter()
        .filter_map(|o| o.color_rgb.map(oon_sim::attributes::colour_name))
        .collect();
    assert!(names.len() > 3, "{names:?}");
}
