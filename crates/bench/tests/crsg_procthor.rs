//! The CRSG built on the real ProcTHOR house against the house's own ground truth.
//! Needs `scripts/fetch-assets.sh` and `../shared/data`.

use std::path::PathBuf;

use oon_bench::evaluate_graph;
use oon_config::Config;
use oon_crsg::{Crsg, CrsgBuilder, CrsgError, QueryEngine};
use oon_sim::procthor::import_house;
use oon_sim::{GtMapBuilder, Scene};

mod common;

use common::models;

fn house(name: &str) -> PathBuf {
    oon_config::data_dir().join("procthor-houses").join(name)
}

/// The rooms joined by ProcTHOR's invisible (`"empty": true`) walls, read from the raw file.
fn open_plan_rooms(file: &std::path::Path) -> std::collections::BTreeSet<String> {
    let text = std::fs::read_to_string(file).expect("reads");
    let raw: serde_json::Value = serde_json::from_str(&text).expect("json");
    raw["walls"]
        .as_array()
        .expect("walls")
        .iter()
        .filter(|w| w["empty"].as_bool() == Some(true))
        .filter_map(|w| w["roomId"].as_str().map(str::to_owned))
        .collect()
}

fn build(scene: &Scene) -> Crsg {
    let m = models();
    let cfg = Config::default();
    let map = GtMapBuilder::new(&cfg.gt_map)
        .build(scene, m.encoder.as_ref())
        .expect("map");
    CrsgBuilder::new(&cfg.crsg)
        .build(&map, m.encoder.as_ref(), &m.prior)
        .expect("graph")
        .0
}

#[test]
fn graph_matches_the_house_ground_truth() {
    for name in ["procthor_train_1.json", "procthor_train_1_laptop.json"] {
        let scene = import_house(&house(name), &models().priors.assets).expect("imports");
        let graph = build(&scene);
        let e = evaluate_graph(&scene, &graph).expect("evaluates");
        println!(
            "{name}: edges P {:.3} R {:.3} ({} / {}), carrier recall {:.3}, room IoU {:.3}, rooms {} / {}, room types {:.3}",
            e.edge_precision,
            e.edge_recall,
            e.edges_found,
            e.edges_true,
            e.carrier_recall,
            e.room_iou_mean,
            e.rooms_found,
            e.rooms_true,
            e.room_type_accuracy
        );
        assert!(e.edge_precision >= 0.9, "{name}: {:?}", e.spurious_edges);
        assert!(e.edge_recall >= 0.9, "{name}: {:?}", e.missed_edges);
        assert!(e.carrier_recall >= 0.95, "{name}");
        assert!(e.room_type_accuracy >= 0.8, "{name}: {:?}", e.rooms);
        // Rooms of an open plan (only ProcTHOR's invisible "empty" walls between them) are
        // one room to any segmentation from what can be seen; every walled room is found.
        let open_plan = open_plan_rooms(&house(name));
        assert!(
            open_plan.len() >= 2,
            "this house has an open plan: {open_plan:?}"
        );
        for r in e.rooms.iter().filter(|r| !open_plan.contains(&r.true_id)) {
            assert!(r.iou >= 0.9, "{name}: {r:?}");
        }
        let holding: std::collections::BTreeSet<Option<u32>> = open_plan
            .iter()
            .map(|id| {
                let room = scene.rooms.iter().find(|r| &r.id == id).expect("room");
                let n = room.floor_polygon.len() as f32;
                let centre = room.floor_polygon.iter().copied().sum::<glam::Vec2>() / n;
                graph
                    .rooms
                    .iter()
                    .find(|g| oon_geom::polygon::contains(&g.polygon_in_world, centre))
                    .map(|g| g.id)
            })
            .collect();
        assert_eq!(
            holding.len(),
            1,
            "{name}: the open plan is one graph room: {holding:?}"
        );
        assert!(holding.iter().all(Option::is_some), "{name}: {holding:?}");
        assert_eq!(
            e.rooms_found,
            e.rooms_true - (open_plan.len() - 1),
            "{name}"
        );
    }
}

#[test]
fn relational_queries_find_the_right_kind_of_object_on_the_right_kind_of_carrier() {
    let scene =
        import_house(&house("procthor_train_1.json"), &models().priors.assets).expect("imports");
    let graph = build(&scene);
    let engine = QueryEngine::new(&graph, models().encoder.as_ref(), &Config::default().query);
    let scene_type = |graph_id: u32| {
        let source = graph
            .object(graph_id)
            .and_then(|o| o.source_id.clone())
            .expect("source");
        scene
            .object(&source)
            .map(|o| o.object_type.clone())
            .expect("in scene")
    };
    for (goal, object_type, carrier_type) in [
        ("the kettle on the kitchen counter", "Kettle", "CounterTop"),
        ("a watch on the dining table", "Watch", "DiningTable"),
        ("the laptop on the bed", "Laptop", "Bed"),
        ("a pillow on the sofa", "Pillow", "Sofa"),
        ("an apple in the fridge", "Apple", "Fridge"),
        (
            "the remote control on the tv stand",
            "RemoteControl",
            "TVStand",
        ),
    ] {
        let hits = engine.text(goal).expect("query");
        let top = hits.first().expect("a result");
        assert_eq!(scene_type(top.object_id), object_type, "{goal}: {hits:?}");
        let carrier = top.carrier_id.expect("carried");
        assert_eq!(scene_type(carrier), carrier_type, "{goal}: {hits:?}");
    }
    // A room anchor: every book the top results name is in a bedroom.
    let hits = engine.text("a book in the bedroom").expect("query");
    assert!(hits.iter().take(3).all(|h| h.room_type.as_deref() == Some("Bedroom")
        && scene_type(h.object_id) == "Book"), "{hits:?}");
}

#[test]
fn builds_are_deterministic_and_round_trip() {
    let scene =
        import_house(&house("procthor_train_1.json"), &models().priors.assets).expect("imports");
    let a = build(&scene);
    let b = build(&scene);
    let dir = tempfile::tempdir().expect("tempdir");
    let (fa, fb) = (dir.path().join("a.json"), dir.path().join("b.json"));
    a.save(&fa).expect("saves");
    b.save(&fb).expect("saves");
    assert_eq!(
        std::fs::read(&fa).expect("reads"),
        std::fs::read(&fb).expect("reads"),
        "bit for bit"
    );
    assert_eq!(Crsg::load(&fa).expect("loads"), a);

    // A newer version and a corrupt file are clear errors.
    let text = std::fs::read_to_string(&fa).expect("reads");
    std::fs::write(&fb, text.replacen("\"version\":1", "\"version\":2", 1)).expect("writes");
    let err = Crsg::load(&fb).expect_err("newer version");
    assert!(err.to_string().contains("version 2"), "{err}");
    std::fs::write(&fb, &text[..text.len() / 3]).expect("writes");
    let err = Crsg::load(&fb).expect_err("corrupt");
    assert!(
        matches!(
            err,
            CrsgError::File(oon_config::files::FileError::Parse { .. })
        ),
        "{err}"
    );
    assert!(err.to_string().contains("b.json"), "{err}");
}

#[test]
fn builds_from_a_saved_instance_map_too() {
    let m = models();
    let scene = import_house(&house("procthor_train_1.json"), &m.priors.assets).expect("imports");
    let cfg = Config::default();
    let map = GtMapBuilder::new(&cfg.gt_map)
        .build(&scene, m.encoder.as_ref())
        .expect("map");
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("map.json");
    map.save(&file).expect("saves");
    let loaded = oon_mapping::InstanceMap::load(&file).expect("loads");
    let (g1, _) = CrsgBuilder::new(&cfg.crsg)
        .build(&map, m.encoder.as_ref(), &m.prior)
        .expect("graph");
    let (g2, _) = CrsgBuilder::new(&cfg.crsg)
        .build(&loaded, m.encoder.as_ref(), &m.prior)
        .expect("graph");
    assert_eq!(g1, g2);
}
