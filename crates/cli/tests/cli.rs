//! The command line, run as a user runs it. Needs the asset home filled by
//! `scripts/fetch-assets.sh` and `../shared/data` beside the repository.

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_openobject-nav"))
}

fn house() -> PathBuf {
    oon_config::data_dir().join("procthor-houses/procthor_train_1.json")
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Imports the real house into `dir` and returns the scene file.
fn import_house(dir: &std::path::Path) -> PathBuf {
    let scene = dir.join("house.json");
    let o = run(bin()
        .args(["scene", "import-procthor"])
        .arg(house())
        .arg("--out")
        .arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    scene
}

/// Generates a house of `rooms` rooms from `seed` into `dir` and returns the scene file.
fn generate(dir: &std::path::Path, seed: u64, rooms: u32) -> PathBuf {
    let scene = dir.join("house.json");
    let o = run(bin()
        .args([
            "sim",
            "generate",
            "--seed",
            &seed.to_string(),
            "--rooms",
            &rooms.to_string(),
        ])
        .arg("--out")
        .arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    scene
}

#[test]
fn import_then_show_lists_rooms_and_carriers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = import_house(dir.path());
    let o = run(bin().args(["scene", "show"]).arg(&scene).arg("--json"));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let rooms = v["rooms"].as_array().expect("rooms");
    assert_eq!(rooms.len(), 10);
    let count = |t: &str| rooms.iter().filter(|r| r["type"] == t).count();
    assert_eq!(
        (
            count("Kitchen"),
            count("LivingRoom"),
            count("Bedroom"),
            count("Bathroom")
        ),
        (1, 3, 3, 3)
    );
    assert!(
        rooms
            .iter()
            .all(|r| r["area_m2"].as_f64().is_some_and(|a| a > 5.0))
    );
    let carriers = v["carriers"].as_array().expect("carriers");
    assert_eq!(carriers.len(), 26);
    let children: usize = carriers
        .iter()
        .map(|c| c["children"].as_array().map_or(0, Vec::len))
        .sum();
    assert_eq!(children, 109);
    let objects = v["objects"].as_array().expect("objects");
    assert_eq!(
        objects.iter().filter(|o| !o["parent"].is_null()).count(),
        109
    );
    assert!(
        objects
            .iter()
            .all(|o| o["id"].is_string() && o["type"].is_string())
    );

    let o = run(bin().args(["scene", "show"]).arg(&scene));
    let text = stdout(&o);
    assert!(
        text.contains("10 rooms") && text.contains("26 carriers hold 109 objects"),
        "{text}"
    );
}

#[test]
fn bad_house_fails_names_the_path_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(house()).expect("reads")).expect("json");
    v["objects"][5]["assetId"] = serde_json::json!("NoSuchAsset_1");
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, v.to_string()).expect("writes");
    let out = dir.path().join("scene.json");
    let o = run(bin()
        .args(["scene", "import-procthor"])
        .arg(&bad)
        .arg("--out")
        .arg(&out));
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("bad.json") && err.contains("objects[5].assetId"),
        "{err}"
    );
    assert!(!out.exists(), "nothing may be written on error");
    let leftovers = std::fs::read_dir(dir.path()).expect("lists").count();
    assert_eq!(leftovers, 1, "only the input file remains");
}

#[test]
fn show_on_a_procthor_file_says_what_to_do() {
    let o = run(bin().args(["scene", "show"]).arg(house()));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("import-procthor"), "{}", stderr(&o));
}

#[test]
fn missing_assets_name_the_fetch_script() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = run(bin().arg("--home").arg(dir.path()).args(["embed", "cup"]));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("scripts/fetch-assets.sh"),
        "{}",
        stderr(&o)
    );
    let o = run(bin()
        .arg("--home")
        .arg(dir.path())
        .args(["scene", "import-procthor"])
        .arg(house())
        .args(["--out", "x.json"]));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("asset-database.json"), "{}", stderr(&o));
}

#[test]
fn embed_json_reproduces_reference_values() {
    let o = run(bin().args(["embed", "--json", "black cup", "a dark mug", "white cup"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["dim"], 384);
    let pairs = v["pairs"].as_array().expect("pairs");
    assert_eq!(pairs.len(), 3);
    let cos = |a: &str, b: &str| {
        pairs
            .iter()
            .find(|p| p["a"] == a && p["b"] == b)
            .and_then(|p| p["cosine"].as_f64())
            .expect("pair present")
    };
    assert!((cos("black cup", "a dark mug") - 0.597).abs() < 0.01);
    assert!((cos("black cup", "white cup") - 0.815).abs() < 0.01);
}

#[test]
fn bad_config_is_rejected_with_its_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[robot]\nradius_m = -3.0\n").expect("writes");
    let o = run(bin().arg("--config").arg(&cfg).args(["config", "show"]));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("robot.radius_m") && stderr(&o).contains("bad.toml"),
        "{}",
        stderr(&o)
    );
    let o = run(bin().args(["config", "show"]));
    assert!(stdout(&o).contains("radius_m = 0.18"), "{}", stdout(&o));
}

#[test]
fn graph_build_show_eval_and_query() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = import_house(dir.path());
    let graph = dir.path().join("crsg.json");
    let o = run(bin()
        .args(["graph", "build", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&graph));
    assert!(o.status.success(), "{}", stderr(&o));
    // 10 rooms in the house, three of them one open plan without walls: 8 segmented rooms.
    assert!(stdout(&o).contains("8 rooms"), "{}", stdout(&o));

    let o = run(bin().args(["graph", "show"]).arg(&graph));
    let tree = stdout(&o);
    assert!(tree.starts_with("building (8 rooms"), "{tree}");
    assert!(
        tree.contains("Kitchen") && tree.contains("kettle"),
        "{tree}"
    );
    let o = run(bin().args(["graph", "show", "--json"]).arg(&graph));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["rooms"].as_array().map(Vec::len), Some(8));

    let o = run(bin()
        .args(["graph", "eval", "--json", "--scene"])
        .arg(&scene)
        .arg("--graph")
        .arg(&graph));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    for key in [
        "edge_precision",
        "edge_recall",
        "carrier_recall",
        "room_iou_mean",
        "rooms_found",
        "rooms_true",
    ] {
        assert!(v.get(key).is_some(), "{key} missing");
    }
    assert!(v["edge_precision"].as_f64() >= Some(0.9));
    assert_eq!(v["rooms_true"], 10);

    let o = run(bin()
        .args(["query", "--json", "--graph"])
        .arg(&graph)
        .arg("the kettle on the kitchen counter"));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let top = &v["results"][0];
    for key in [
        "object_id",
        "caption",
        "carrier_id",
        "carrier_caption",
        "room_id",
        "room_type",
        "score",
    ] {
        assert!(top.get(key).is_some(), "{key} missing in {top}");
    }
    assert!(
        top["caption"]
            .as_str()
            .is_some_and(|c| c.contains("kettle")),
        "{top}"
    );
    assert!(
        top["carrier_caption"]
            .as_str()
            .is_some_and(|c| c.contains("counter")),
        "{top}"
    );
    assert_eq!(top["room_type"], "Kitchen");
}

#[test]
fn graph_build_on_a_bad_scene_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = dir.path().join("scene.json");
    std::fs::write(
        &scene,
        r#"{"format": "openobject-nav-scene", "version": 1, "name": "x"}"#,
    )
    .expect("writes");
    let out = dir.path().join("crsg.json");
    let o = run(bin()
        .args(["graph", "build", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("scene.json") && stderr(&o).contains("rooms"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn sim_generate_is_deterministic_and_view_writes_a_picture() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    for out in [&a, &b] {
        let o = run(bin()
            .args(["sim", "generate", "--seed", "11", "--rooms", "5", "--out"])
            .arg(out));
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stdout(&o).contains("5 rooms"), "{}", stdout(&o));
    }
    assert_eq!(
        std::fs::read(&a).expect("reads"),
        std::fs::read(&b).expect("reads")
    );

    let scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&a).expect("reads")).expect("json");
    let door = &scene["doors"][0];
    let (x, y) = (
        (door["start"][0].as_f64().expect("x") + door["end"][0].as_f64().expect("x")) / 2.0,
        (door["start"][1].as_f64().expect("y") + door["end"][1].as_f64().expect("y")) / 2.0,
    );
    let png = dir.path().join("view.png");
    let o = run(bin()
        .args(["sim", "view", "--scene"])
        .arg(&a)
        .args([
            "--x",
            &x.to_string(),
            "--y",
            &y.to_string(),
            "--yaw",
            "30",
            "--width",
            "160",
            "--out",
        ])
        .arg(&png));
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&png).expect("png written");
    assert_eq!(&bytes[1..4], b"PNG");
    let top = dir.path().join("top.png");
    let o = run(bin()
        .args(["sim", "map", "--scene"])
        .arg(&a)
        .arg("--out")
        .arg(&top));
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(&std::fs::read(&top).expect("png written")[1..4], b"PNG");

    // A bad scene file: a clear error naming it, and no picture.
    let bad = dir.path().join("bad.json");
    std::fs::write(
        &bad,
        "{\"format\": \"openobject-nav-scene\", \"version\": 99}",
    )
    .expect("writes");
    let png2 = dir.path().join("none.png");
    let o = run(bin()
        .args(["sim", "view", "--scene"])
        .arg(&bad)
        .args(["--x", "1", "--y", "1", "--out"])
        .arg(&png2));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.json"), "{}", stderr(&o));
    assert!(!png2.exists());
}

#[test]
fn sim_tasks_writes_sequences_and_goal_pictures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scene = generate(dir.path(), 4, 6);
    let out = dir.path().join("tasks");
    let o = run(bin()
        .args(["sim", "tasks", "--scene"])
        .arg(&scene)
        .args(["--seed", "2", "--sequences", "2", "--json", "--out"])
        .arg(&out));
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json on stdout");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tasks.json")).expect("written"))
            .expect("json");
    assert_eq!(doc, written);
    let seqs = doc["sequences"].as_array().expect("sequences");
    assert_eq!(seqs.len(), 2);
    for s in seqs {
        let goals = s["goals"].as_array().expect("goals");
        assert!((4..=5).contains(&goals.len()));
        for (i, g) in goals.iter().enumerate() {
            let picture = out.join(format!("goal-{}-{i}.png", s["seed"]));
            assert_eq!(g["kind"] == "image", picture.exists(), "{g}");
            assert_eq!(g["kind"] == "image", g["text"].is_null(), "{g}");
        }
    }
    // A scene that is not one: the error names the file.
    let o = run(bin()
        .args(["sim", "tasks", "--scene"])
        .arg(dir.path().join("missing.json")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.json"), "{}", stderr(&o));
}

#[test]
fn map_from_a_recording_skips_broken_frames_then_evaluates_and_builds_a_graph() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (scene, rec) = (dir.path().join("h.json"), dir.path().join("rec"));
    let o = run(bin()
        .args([
            "-q", "sim", "generate", "--seed", "3", "--rooms", "3", "--out",
        ])
        .arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin()
        .args(["-q", "sim", "record", "--perfect", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&rec));
    assert!(o.status.success(), "{}", stderr(&o));
    // Break three frames the way real logs break: a NaN pose, a missing depth image, a
    // malformed detections file; and blank a fourth frame's depth (a sensor dropout).
    let poses = rec.join("poses.txt");
    let text = std::fs::read_to_string(&poses).expect("reads");
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[3] = "0.9 NaN 1.0 0.88 0.0 0.0 0.0 1.0".to_owned(); // frame 2 (line 1 is a header)
    std::fs::write(&poses, lines.join("\n") + "\n").expect("writes");
    std::fs::remove_file(rec.join("depth/000004.png")).expect("removes");
    std::fs::write(rec.join("detections/000006.json"), "{\"detections\": [").expect("writes");
    let blank: image::ImageBuffer<image::Luma<u16>, Vec<u16>> = {
        let d = image::open(rec.join("depth/000008.png")).expect("depth");
        image::ImageBuffer::new(d.width(), d.height())
    };
    blank.save(rec.join("depth/000008.png")).expect("saves");

    let map = dir.path().join("map.json");
    let o = run(bin()
        .args(["map", "--frames"])
        .arg(&rec)
        .arg("--out")
        .arg(&map));
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("(3 skipped)"), "{out}");
    let err = stderr(&o);
    assert!(err.contains("frames skipped"), "{err}");

    let o = run(bin()
        .args(["map", "eval", "--json", "--map"])
        .arg(&map)
        .arg("--scene")
        .arg(&scene)
        .arg("--frames")
        .arg(&rec));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    for key in [
        "precision",
        "recall",
        "centroid_error_median_m",
        "matched",
        "true_objects",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    assert!(v["precision"].as_f64().expect("number") >= 0.75, "{v}");
    assert!(v["recall"].as_f64().expect("number") >= 0.75, "{v}");
    assert!(v["true_objects"].as_u64().expect("number") >= 5, "{v}");

    let graph = dir.path().join("g.json");
    let o = run(bin()
        .args(["-q", "graph", "build", "--map"])
        .arg(&map)
        .arg("--out")
        .arg(&graph));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin().args(["graph", "show", "--json"]).arg(&graph));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert!(
        !v["rooms"].as_array().expect("rooms").is_empty(),
        "rooms from the map's walls and floor"
    );

    // No detections: a clear error, nothing written.
    let none = dir.path().join("none.json");
    let o = run(bin()
        .args(["map", "--detections"])
        .arg(dir.path().join("nowhere"))
        .arg("--frames")
        .arg(&rec)
        .arg("--out")
        .arg(&none));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--detections"), "{}", stderr(&o));
    assert!(!none.exists());
}

/// House 4 (5 rooms) generated into `dir` and its graph built: (scene file, graph file).
fn generated_with_graph(dir: &std::path::Path) -> (PathBuf, PathBuf) {
    let scene = generate(dir, 4, 5);
    let graph = dir.join("crsg.json");
    let o = run(bin()
        .args(["graph", "build", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&graph));
    assert!(o.status.success(), "{}", stderr(&o));
    (scene, graph)
}

/// `sim tasks` for `scene` into `dir/tasks`: the folder, and every goal as (sequence seed,
/// index, goal).
fn task_goals(
    dir: &std::path::Path,
    scene: &std::path::Path,
) -> (PathBuf, Vec<(u64, usize, serde_json::Value)>) {
    let tasks = dir.join("tasks");
    let o = run(bin()
        .args([
            "sim",
            "tasks",
            "--seed",
            "3",
            "--sequences",
            "3",
            "--json",
            "--scene",
        ])
        .arg(scene)
        .arg("--out")
        .arg(&tasks));
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let goals: Vec<(u64, usize, serde_json::Value)> = doc["sequences"]
        .as_array()
        .expect("sequences")
        .iter()
        .flat_map(|s| {
            let seed = s["seed"].as_u64().expect("seed");
            s["goals"]
                .as_array()
                .expect("goals")
                .iter()
                .cloned()
                .enumerate()
                .map(move |(i, g)| (seed, i, g))
        })
        .collect();
    (tasks, goals)
}

#[test]
fn navigate_runs_text_and_image_goals_with_trace_and_picture() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (scene, graph) = generated_with_graph(dir.path());
    let (tasks, goals) = task_goals(dir.path(), &scene);
    let text = goals
        .iter()
        .find_map(|(_, _, g)| g["text"].as_str().map(str::to_owned))
        .expect("a text goal");
    let (seed, i, _) = goals
        .iter()
        .find(|(_, _, g)| g["kind"] == "image")
        .expect("an image goal");
    let picture = tasks.join(format!("goal-{seed}-{i}.png"));
    assert!(tasks.join(format!("goal-{seed}-{i}/000000.json")).exists());
    let trace = dir.path().join("trace.jsonl");
    let top = dir.path().join("paths.png");
    let o = run(bin()
        .args(["navigate", "--json", "--seed", "1", "--scene"])
        .arg(&scene)
        .arg("--graph")
        .arg(&graph)
        .args(["--goal", &text, "--image-goal"])
        .arg(&picture)
        .arg("--trace")
        .arg(&trace)
        .arg("--top-down")
        .arg(&top));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let results = v["goals"].as_array().expect("goals");
    assert_eq!(results.len(), 2);
    for g in results {
        for key in [
            "goal",
            "success",
            "path_length",
            "shortest_path",
            "spl",
            "explorations",
            "stopped_at",
            "target_true_id",
            "target_found_id",
        ] {
            assert!(g.get(key).is_some(), "{key} missing in {g}");
        }
        let spl = g["spl"].as_f64().expect("spl");
        assert!((0.0..=1.0).contains(&spl), "{g}");
    }
    assert!(v["sr"].as_f64().is_some() && v["spl"].as_f64().is_some());
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
        .expect("trace written")
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect();
    assert!(
        lines
            .iter()
            .any(|l| l["event"] == "decision" && l["reason"].is_string())
    );
    let lookups: Vec<&str> = lines
        .iter()
        .filter(|l| l["event"] == "goal")
        .filter_map(|l| l["lookup"].as_str())
        .collect();
    assert_eq!(
        lookups,
        ["text", "captions"],
        "the image goal went by its captions"
    );
    assert_eq!(lines.iter().filter(|l| l["event"] == "end").count(), 2);
    let img = image::open(&top).expect("a picture").to_rgb8();
    assert!(img.width() > 100 && img.height() > 100);
    // The same run again: the same result, bit for bit.
    let again = run(bin()
        .args(["navigate", "--json", "--seed", "1", "--scene"])
        .arg(&scene)
        .arg("--graph")
        .arg(&graph)
        .args(["--goal", &text, "--image-goal"])
        .arg(&picture));
    assert_eq!(stdout(&again), stdout(&o));
    // A goal the house has nothing like, and an unknown method: clear errors.
    let o = run(bin()
        .args(["navigate", "--scene"])
        .arg(&scene)
        .arg("--graph")
        .arg(&graph)
        .args(["--goal", "the saxophone"]));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("saxophone"), "{}", stderr(&o));
    let o = run(bin()
        .args(["navigate", "--method", "best", "--scene"])
        .arg(&scene)
        .arg("--graph")
        .arg(&graph)
        .args(["--goal", &text]));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("only-carriers-random"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn commonsense_rank_and_eval_answer_and_an_unreachable_server_falls_back() {
    let rank = |extra: &[&str]| {
        let o = run(bin()
            .args(["commonsense", "rank", "--object", "a dirty plate", "--json"])
            .args([
                "--carrier",
                "sink",
                "--carrier",
                "bed",
                "--carrier",
                "dining table",
            ])
            .args(extra)
            .env("OPENAI_BASE_URL", "http://127.0.0.1:9/v1")
            .env_remove("OPENAI_API_KEY"));
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o)).expect("json")
    };
    assert_eq!(rank(&[])["backend"], "kb", "the default backend");
    let v = rank(&["--llm", "prior"]);
    assert_eq!(v["backend"], "prior");
    let ranking = v["ranking"].as_array().expect("ranking");
    assert_eq!(ranking.len(), 3);
    assert_eq!(ranking[0]["carrier"], "dining table");
    assert!(ranking[0]["score"].as_f64() >= ranking[1]["score"].as_f64());
    assert!(v["latency_ms"].as_f64().is_some());
    // Nothing listens on port 9: every retry fails, the prior answers.
    let dir = tempfile::tempdir().expect("tempdir");
    let quick = dir.path().join("quick.toml");
    std::fs::write(
        &quick,
        "[llm]\nmax_retries = 1\nbackoff_s = 0.01\ntimeout_s = 1.0\n",
    )
    .expect("writes");
    let v = rank(&[
        "--llm",
        "openai",
        "--llm-cache",
        "off",
        "--config",
        quick.to_str().expect("utf-8"),
    ]);
    assert_eq!(v["backend"], "openai:gpt-4o");
    assert_eq!(
        v["ranking"][0]["carrier"], "dining table",
        "the prior's answer"
    );

    let o = run(bin().args([
        "commonsense",
        "eval",
        "--limit",
        "200",
        "--held-out",
        "20",
        "--rooms",
        "--agreement",
        "--json",
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let ai2thor = v["ai2thor"].as_array().expect("ai2thor scores");
    let names: Vec<&str> = ai2thor
        .iter()
        .filter_map(|s| s["backend"].as_str())
        .collect();
    assert_eq!(names, ["kb", "kb+rooms", "prior", "prior+rooms"]);
    // The kb's rooms change its answers (BEHAVIOR says rooms); the prior has none to use.
    assert_ne!(ai2thor[0]["top1"], ai2thor[1]["top1"], "{ai2thor:?}");
    assert_eq!(ai2thor[2]["top1"], ai2thor[3]["top1"]);
    for s in ai2thor {
        assert_eq!(s["questions"], 200);
        assert!(s["top1"].as_f64() > s["chance_top1"].as_f64(), "{s}");
        assert!(s["top3"].as_f64() >= s["top1"].as_f64());
    }
    // Each backend on each of the four sources' held-out questions, then on all together.
    let held = v["held_out"].as_array().expect("held-out scores");
    let sources: Vec<&str> = held.iter().filter_map(|h| h["source"].as_str()).collect();
    let each = ["behavior-1k", "behavior-100", "twc", "procthor", "all"];
    assert_eq!(sources, [each, each].concat());
    let questions = |h: &serde_json::Value| h["five_way"]["questions"].as_u64().unwrap_or(0);
    assert_eq!(
        questions(&held[4]),
        held[..4].iter().map(questions).sum::<u64>()
    );
    for h in held {
        let f = &h["five_way"];
        assert!(
            f["questions"]
                .as_u64()
                .is_some_and(|n| n > 0 && n <= 20 * 4),
            "{h}"
        );
        assert!((f["chance_top1"].as_f64().expect("chance") - 0.2).abs() < 1e-6);
        let a = &h["paired"]["accuracy"];
        assert!(a["lo"].as_f64() <= a["mean"].as_f64() && a["mean"].as_f64() <= a["hi"].as_f64());
    }
    // How far the sources agree: BEHAVIOR's halves (TextWorld's objects have one fold each,
    // ProcTHOR one file: no half to ask), and each source's shared objects asked of the kb.
    let agreement: Vec<(&str, &str)> = v["agreement"]
        .as_array()
        .expect("agreement scores")
        .iter()
        .filter_map(|a| Some((a["five_way"]["backend"].as_str()?, a["source"].as_str()?)))
        .collect();
    assert_eq!(
        agreement,
        [
            ("half", "behavior-1k"),
            ("kb", "behavior-1k"),
            ("half", "behavior-100"),
            ("kb", "behavior-100"),
            ("kb", "twc"),
            ("kb", "procthor"),
        ]
    );
    let half = &v["agreement"][0];
    assert_eq!(half["five_way"]["questions"], 20);
    assert!(
        half["five_way"]["top1"]["mean"].as_f64() > Some(0.2),
        "{half}"
    );
    // The sources say how many of their rows name a room: BEHAVIOR's do, the others not.
    let o = run(bin().args(["commonsense", "sources", "--json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let with_room = |source: &str| {
        v.as_array()
            .and_then(|a| a.iter().find(|r| r["source"] == source))
            .and_then(|r| r["rows_with_room"].as_u64())
    };
    assert!(with_room("behavior-1k") > Some(1000), "{v}");
    assert_eq!(with_room("twc"), Some(0));
    // … and of their states: BEHAVIOR's stained things, TextWorld's "dirty …"; ProcTHOR none.
    let with_state = |source: &str| {
        v.as_array()
            .and_then(|a| a.iter().find(|r| r["source"] == source))
            .and_then(|r| r["rows_with_state"].as_u64())
    };
    assert!(with_state("behavior-1k") > Some(10), "{v}");
    assert!(with_state("twc") > Some(10), "{v}");
    assert_eq!(with_state("procthor"), Some(0));
    // The kb backend explains its ranking.
    let kb_rank = |object: &str, carriers: &[&str], extra: &[&str]| {
        let mut args = vec![
            "commonsense",
            "rank",
            "--llm",
            "kb",
            "--explain",
            "--json",
            "--object",
            object,
        ];
        for c in carriers {
            args.extend(["--carrier", c]);
        }
        args.extend_from_slice(extra);
        let o = run(bin().args(&args));
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_str::<serde_json::Value>(&stdout(&o)).expect("json")
    };
    let v = kb_rank("a glass of milk", &["sofa", "electric refrigerator"], &[]);
    assert_eq!(v["backend"], "kb");
    let first = &v["ranking"][0];
    assert_eq!(first["carrier"], "electric refrigerator");
    let e = &first["explanation"];
    assert_eq!(e["carrier"]["kind"], "fridge", "a synonym: {e}");
    assert!(e["row_count"].as_u64() > Some(0), "{e}");
    assert!(!e["rows"].as_array().expect("rows").is_empty());
    // "a glass of milk" is of no kind of the table: the learned relatedness weighs, and the
    // fridge's share of it is above the sofa's.
    assert_eq!(e["relatedness"]["by"], "learned", "{e}");
    assert!(e["relatedness"]["weight"].as_f64() > Some(0.0), "{e}");
    let sofa = &v["ranking"][1]["explanation"]["relatedness"]["share"];
    assert!(e["relatedness"]["share"].as_f64() > sofa.as_f64(), "{v}");
    // A caption's state lifts where things in it are kept; built without TextWorld, the kb
    // reads TextWorld's "dirty white polo shirt" as a thing it knows in a state.
    let shirt = ["laundry basket", "wardrobe"];
    let all = kb_rank("dirty white polo shirt", &shirt, &[]);
    let e = &all["ranking"][0]["explanation"];
    assert_eq!(e["target"]["how"], "exact", "TextWorld names it: {e}");
    assert!(e["state"].is_null(), "{e}");
    let held_out = kb_rank("dirty white polo shirt", &shirt, &["--kb-without", "twc"]);
    let e = &held_out["ranking"][0]["explanation"];
    assert_ne!(e["target"]["how"], "exact", "{e}");
    assert_eq!(e["state"], "dirty", "{e}");
    // Bad choices: an unknown source, a source for a backend that has none, an explanation
    // from a backend that gives none, an unknown backend.
    for (bad, says) in [
        (&["--kb-without", "nope"][..], "behavior-1k"),
        (&["--llm", "prior", "--kb-without", "twc"][..], "kb backend"),
        (&["--llm", "prior", "--explain"][..], "--llm kb"),
        (&["--llm", "gpt"][..], "kb, prior, local or openai"),
    ] {
        let mut args = vec![
            "commonsense",
            "rank",
            "--object",
            "mug",
            "--carrier",
            "sink",
        ];
        args.extend_from_slice(bad);
        let o = run(bin().args(&args));
        assert!(!o.status.success(), "{bad:?}");
        assert!(stderr(&o).contains(says), "{bad:?}: {}", stderr(&o));
    }
}

/// A test-only OpenAI-compatible endpoint on 127.0.0.1: answers every chat completion with
/// one JSON object that fits each question the backend asks (a ranking, a carrier, a room,
/// an image match), and records the request bodies.
fn answering_server() -> (String, std::sync::Arc<std::sync::Mutex<Vec<String>>>) {
    use std::io::{BufRead, BufReader, Read, Write};
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("binds");
    let url = format!("http://{}/v1", listener.local_addr().expect("address"));
    let bodies = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = bodies.clone();
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(mut stream) = stream else { return };
            let mut reader = BufReader::new(stream.try_clone().expect("clones"));
            let mut length = 0;
            loop {
                let mut line = String::new();
                if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
                    break;
                }
                if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                    length = v.trim().parse().unwrap_or(0);
                }
            }
            let mut body = vec![0; length];
            if reader.read_exact(&mut body).is_err() {
                continue;
            }
            seen.lock()
                .expect("lock")
                .push(String::from_utf8_lossy(&body).into_owned());
            let answer = r#"{"ranking": [0], "carrier": 0, "room": 0, "match": 0.9}"#;
            let reply = serde_json::json!({
                "choices": [{"message": {"role": "assistant", "content": answer}}]
            })
            .to_string();
            let _ = write!(
                stream,
                "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{reply}",
                reply.len()
            );
        }
    });
    (url, bodies)
}

#[test]
fn navigate_works_with_each_commonsense_backend() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (scene, graph) = generated_with_graph(dir.path());
    // A goal of the task generator, sought by exploring the carriers the backend chooses
    // (only-carriers-llm: no candidates to go to first), verified with the image check.
    let (_, goals) = task_goals(dir.path(), &scene);
    let goal = goals
        .iter()
        .find_map(|(_, _, g)| g["text"].as_str().map(str::to_owned))
        .expect("a text goal");
    let (url, bodies) = answering_server();
    for backend in ["kb", "prior", "local", "openai"] {
        let trace = dir.path().join(format!("trace-{backend}.jsonl"));
        let o = run(bin()
            .args([
                "navigate",
                "--json",
                "--seed",
                "2",
                "--method",
                "only-carriers-llm",
                "--llm",
                backend,
                "--scene",
            ])
            .arg(&scene)
            .arg("--graph")
            .arg(&graph)
            .args(["--goal", &goal, "--llm-cache", "off", "--trace"])
            .arg(&trace)
            .env("OPENAI_BASE_URL", &url)
            .env_remove("OPENAI_API_KEY"));
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        assert_eq!(
            v["goals"].as_array().map(Vec::len),
            Some(1),
            "{backend}: {v}"
        );
        let pickers: Vec<String> = std::fs::read_to_string(&trace)
            .expect("trace")
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter_map(|l| l["picker"].as_str().map(str::to_owned))
            .collect();
        let want = match backend {
            "kb" => "kb",
            "prior" => "prior",
            "local" => "local:SmolLM2",
            _ => "openai:",
        };
        assert!(
            !pickers.is_empty() && pickers.iter().all(|p| p.starts_with(want)),
            "{backend}: {pickers:?}"
        );
    }
    // The HTTP backend was asked, and the image check sent pictures.
    let bodies = bodies.lock().expect("lock");
    assert!(!bodies.is_empty(), "the server was asked");
    assert!(
        bodies.iter().any(|b| b.contains("data:image/png;base64,")),
        "an image comparison was sent"
    );
}

#[test]
fn bench_paper_quick_writes_the_report_resumes_and_refuses_other_settings() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("paper");
    let paper = |extra: &[&str]| {
        run(bin()
            .args(["bench", "paper", "--quick", "--json", "--out"])
            .arg(&out)
            .args(extra))
    };
    let traces = dir.path().join("traces");
    let o = paper(&["--traces", traces.to_str().expect("utf-8")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let headline: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON headline");
    for key in ["table1", "table2", "table3", "spl_by_goal"] {
        assert!(headline.get(key).is_some(), "{key}: {headline}");
    }
    let ours = &headline["table3"]["ours"];
    assert!(
        ours["spl"]
            .as_f64()
            .is_some_and(|s| (0.0..=1.0).contains(&s)),
        "{headline}"
    );
    let oracle = headline["spl_by_goal"]["oracle"][0].as_f64();
    assert!(oracle.is_some_and(|s| s > 0.999), "{headline}");
    assert!(
        headline["table1"]["vlmap"]["sr"].as_f64().is_some(),
        "{headline}"
    );
    for f in [
        "report.md",
        "report.html",
        "fig5-spl-by-goal.png",
        "results.jsonl",
        "config.toml",
        "run.json",
        "paths-ours.png",
        "paths-oracle.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let md = std::fs::read_to_string(out.join("report.md")).expect("report");
    for title in [
        "Table I",
        "Table II",
        "Table III",
        "Fig. 5",
        "Why goals failed",
    ] {
        assert!(md.contains(title), "{title} missing:\n{md}");
    }
    let first = std::fs::read_to_string(out.join("results.jsonl")).expect("results");
    assert!(first.lines().count() > 8, "{first}");
    // One decision trace per sequence run, named by house, sequence and method, opening
    // with its first goal.
    let runs: Vec<serde_json::Value> = first
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .filter(|r: &serde_json::Value| r["experiment"] == "sequence")
        .collect();
    assert!(!runs.is_empty());
    assert_eq!(
        std::fs::read_dir(&traces).expect("traces").count(),
        runs.len()
    );
    for r in &runs {
        let name = format!(
            "{}-seq{}-{}.jsonl",
            r["house"].as_str().expect("house"),
            r["sequence"],
            r["method"].as_str().expect("method")
        );
        let text = std::fs::read_to_string(traces.join(&name)).expect(&name);
        // The oracle walks the shortest paths and decides nothing.
        if r["method"] == "oracle" {
            continue;
        }
        let opening: serde_json::Value =
            serde_json::from_str(text.lines().next().expect(&name)).expect("JSON");
        assert_eq!(opening["event"], "goal", "{name}: {opening}");
    }
    // Every goal's record says why it failed, and a success has no stage.
    for line in first.lines() {
        let r: serde_json::Value = serde_json::from_str(line).expect("JSON");
        for g in r["goals"].as_array().into_iter().flatten() {
            let failed = g["success"] == false && r["method"] != "oracle";
            assert_eq!(g["failure"]["stage"].is_string(), failed, "{g}");
        }
    }
    // A run stopped while writing its last line: the line is dropped and its job run again,
    // and the results come out the same.
    let cut = &first[..first.len() - first.lines().last().map_or(0, |l| l.len() / 2 + 1)];
    std::fs::write(out.join("results.jsonl"), cut).expect("cut");
    let o = paper(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = std::fs::read_to_string(out.join("results.jsonl")).expect("results");
    assert_eq!(first, again, "resumed results equal a run in one go");
    // Other settings in the same folder are refused, naming the folder.
    let o = paper(&["--seed", "2"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("other settings"), "{}", stderr(&o));
    // A broken line in the middle is an error naming the file and line.
    let mut lines: Vec<&str> = first.lines().collect();
    lines[1] = "{not json";
    std::fs::write(out.join("results.jsonl"), lines.join("\n") + "\n").expect("break");
    let o = paper(&[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("results.jsonl:2"), "{}", stderr(&o));
}

#[test]
fn bench_paper_with_an_openai_server_asks_it_and_sends_the_image_check_pictures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (url, bodies) = answering_server();
    let o = run(bin()
        .args(["bench", "paper", "--quick", "--json", "--llm", "openai"])
        .args(["--llm-cache", "off", "--out"])
        .arg(dir.path().join("paper"))
        .env("OPENAI_BASE_URL", &url)
        .env_remove("OPENAI_API_KEY"));
    assert!(o.status.success(), "{}", stderr(&o));
    let headline: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON headline");
    assert!(
        headline["table3"]["ours"]["spl"].as_f64().is_some(),
        "{headline}"
    );
    let run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("paper/run.json")).expect("run.json"),
    )
    .expect("json");
    assert!(
        run["backend"]
            .as_str()
            .is_some_and(|b| b.starts_with("openai:")),
        "{run}"
    );
    let bodies = bodies.lock().expect("lock");
    assert!(
        bodies.iter().any(|b| b.contains("data:image/png;base64,")),
        "verification's image check went to the server"
    );
}

/// Runs `demo` on a small generated house into `dir`.
fn small_demo(dir: &std::path::Path, seed: u64) -> Output {
    run(bin()
        .args(["demo", "--rooms", "3", "--goals", "2", "--json", "--seed"])
        .arg(seed.to_string())
        .arg("--out")
        .arg(dir))
}

#[test]
fn demo_writes_its_folder_and_is_deterministic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = small_demo(&a, 3);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON summary");
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(a.join("metrics.json")).expect("metrics.json"),
    )
    .expect("metrics JSON");
    assert_eq!(printed, metrics, "--json prints metrics.json");
    let goals = metrics["navigation"]["goals"].as_array().expect("goals");
    assert_eq!(goals.len(), 2);
    for g in goals {
        let spl = g["spl"].as_f64().expect("spl");
        assert!((0.0..=1.0).contains(&spl), "{g}");
    }
    assert!(metrics["map"]["objects"].as_u64().expect("objects") > 5);
    assert!(metrics["graph"]["carriers"].as_u64().expect("carriers") > 0);
    // The recording is a dataset `map` reads; the graph and map load.
    assert!(a.join("scan/intrinsics.json").is_file());
    assert!(a.join("scan/poses.txt").is_file());
    let frames = metrics["frames_recorded"].as_u64().expect("frames") as usize;
    assert_eq!(
        std::fs::read_dir(a.join("scan/rgb")).expect("rgb/").count(),
        frames
    );
    let tree = std::fs::read_to_string(a.join("crsg.txt")).expect("crsg.txt");
    assert!(tree.starts_with("building ("), "{tree}");
    // Pictures: the graph's and one per goal, under a title bar and beside a legend.
    for name in ["crsg.png", "goal-1.png", "goal-2.png"] {
        let img = image::open(a.join(name)).expect(name).to_rgb8();
        assert!(img.width() > 600 && img.height() > 500, "{name}");
        let distinct: std::collections::BTreeSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(distinct.len() > 20, "{name} is drawn, not blank");
    }
    // Every trace line is a record the exporters read.
    let trace = std::fs::read_to_string(a.join("trace.jsonl")).expect("trace");
    assert!(trace.lines().count() >= 4);
    assert!(trace.lines().all(|l| l.starts_with("{\"event\":")));
    // Same seed, same files, bit for bit (but the timing).
    let o = small_demo(&b, 3);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in [
        "scene.json",
        "map.json",
        "crsg.json",
        "crsg.txt",
        "trace.jsonl",
        "tasks.json",
        "crsg.png",
        "goal-1.png",
        "goal-2.png",
    ] {
        let (x, y) = (
            std::fs::read(a.join(name)).expect(name),
            std::fs::read(b.join(name)).expect(name),
        );
        assert!(x == y, "{name} differs between two runs of one seed");
    }
}

#[test]
fn demo_reports_bad_input_and_what_to_do() {
    let dir = tempfile::tempdir().expect("tempdir");
    let missing = dir.path().join("no-such-house.json");
    let o = run(bin()
        .args(["demo", "--procthor"])
        .arg(&missing)
        .arg("--out")
        .arg(dir.path().join("out")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no-such-house.json"), "{}", stderr(&o));
    let o = run(bin()
        .args(["demo", "--method", "teleport", "--out"])
        .arg(dir.path()));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("use one of ours"), "{}", stderr(&o));
    let o = run(bin()
        .args(["demo", "--out"])
        .arg(dir.path())
        .arg("--home")
        .arg(dir.path().join("empty-home")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("fetch-assets.sh"), "{}", stderr(&o));
    // People's moves without the data folder: refused before the scan, naming the file and
    // what to do; an unknown policy names the three.
    let o = run(bin()
        .args(["demo", "--out"])
        .arg(dir.path().join("no-people"))
        .env("OPENOBJECT_NAV_DATA", dir.path().join("no-data")));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("placements.csv") && stderr(&o).contains("OPENOBJECT_NAV_DATA"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("no-people/scan").exists());
    let o = run(bin()
        .args(["demo", "--move-policy", "tidy", "--out"])
        .arg(dir.path()));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("\"people\", \"uniform\" or \"prior\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn export_ply_dot_and_rerun_from_a_demo() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demo = dir.path().join("demo");
    let o = small_demo(&demo, 4);
    assert!(o.status.success(), "{}", stderr(&o));
    let map: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(demo.join("map.json")).expect("map"))
            .expect("map JSON");
    let count = |v: &serde_json::Value| v.as_array().map_or(0, Vec::len);
    let object_points: usize = map["objects"]
        .as_array()
        .expect("objects")
        .iter()
        .map(|o| count(&o["points_in_world"]))
        .sum();
    let structure = count(&map["structure"]["wall_points_in_world"])
        + count(&map["structure"]["floor_points_in_world"]);
    for (extra, points) in [
        (None, object_points + structure),
        (Some("--objects-only"), object_points),
    ] {
        let ply = dir.path().join("cloud.ply");
        let mut cmd = bin();
        cmd.args(["export", "ply", "--map"])
            .arg(demo.join("map.json"))
            .arg("--out")
            .arg(&ply);
        if let Some(flag) = extra {
            cmd.arg(flag);
        }
        let o = run(&mut cmd);
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(&ply).expect("ply");
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("ply\nformat binary_little_endian 1.0\n"));
        assert!(
            text.contains(&format!("element vertex {points}\n")),
            "{extra:?}"
        );
        let header = text.find("end_header\n").expect("header end") + "end_header\n".len();
        assert_eq!(bytes.len() - header, points * 19, "19 bytes per vertex");
    }
    let dot = dir.path().join("crsg.dot");
    let o = run(bin()
        .args(["export", "dot", "--graph"])
        .arg(demo.join("crsg.json"))
        .arg("--out")
        .arg(&dot));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&dot).expect("dot");
    assert!(text.starts_with("digraph crsg {") && text.ends_with("}\n"));
    assert!(text.contains("building -> room_"));
    assert!(text.contains("[label=\"carries\"]"));
    // A malformed trace is refused with its line, whatever the build.
    let bad = dir.path().join("bad.jsonl");
    // The demo's first record, then a line that is none.
    let written = std::fs::read_to_string(demo.join("trace.jsonl")).expect("the demo's trace");
    let first = written.lines().next().expect("a first record");
    std::fs::write(&bad, format!("{first}\nnot json\n")).expect("write");
    let rrd = dir.path().join("x.rrd");
    let o = run(bin()
        .args(["export", "rerun", "--graph"])
        .arg(demo.join("crsg.json"))
        .arg("--trace")
        .arg(&bad)
        .arg("--out")
        .arg(&rrd));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("bad.jsonl"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("line 2: not a trace record"),
        "{}",
        stderr(&o)
    );
    assert!(!rrd.exists());
    let o = run(bin()
        .args(["export", "rerun", "--graph"])
        .arg(demo.join("crsg.json"))
        .arg("--map")
        .arg(demo.join("map.json"))
        .arg("--trace")
        .arg(demo.join("trace.jsonl"))
        .arg("--out")
        .arg(&rrd));
    if cfg!(feature = "rerun") {
        assert!(o.status.success(), "{}", stderr(&o));
        let bytes = std::fs::read(&rrd).expect("rrd");
        assert_eq!(&bytes[..4], b"RRF2");
    } else {
        assert!(!o.status.success());
        assert!(stderr(&o).contains("--features rerun"), "{}", stderr(&o));
        assert!(!rrd.exists());
    }
    // A map file that is not one names itself.
    let o = run(bin()
        .args(["export", "ply", "--map"])
        .arg(demo.join("crsg.json"))
        .arg("--out")
        .arg(dir.path().join("y.ply")));
    assert!(!o.status.success());
    assert!(stderr(&o).contains("crsg.json"), "{}", stderr(&o));
}

/// The subcommands `--help` lists for `path`.
fn subcommands(path: &[&str]) -> Vec<String> {
    let o = run(bin().args(path).arg("--help"));
    let text = stdout(&o);
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        // A command's line is indented by two; wrapped descriptions by more.
        .filter(|l| l.starts_with("  ") && !l[2..].starts_with(' '))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn every_command_has_an_example_in_its_help() {
    let mut todo: Vec<Vec<String>> = subcommands(&[]).into_iter().map(|c| vec![c]).collect();
    assert!(todo.len() >= 10, "{todo:?}");
    let mut checked = 0;
    while let Some(path) = todo.pop() {
        let args: Vec<&str> = path.iter().map(String::as_str).collect();
        let o = run(bin().args(&args).arg("--help"));
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(
            stdout(&o).contains("Example: openobject-nav "),
            "`openobject-nav {} --help` shows no example",
            args.join(" ")
        );
        checked += 1;
        for sub in subcommands(&args) {
            let mut next = path.clone();
            next.push(sub);
            todo.push(next);
        }
    }
    assert!(checked >= 30, "{checked} commands");
}

/// A `navigate bench --out` file written by hand: house h1, sequences 1 and 2, ours and
/// nearest-unexplored, and `extra` lines after them.
fn small_runs(dir: &std::path::Path, extra: &[&str]) -> PathBuf {
    let goal = |s: bool, spl: f32| {
        format!(
            r#"{{"goal":"the mug","kind":"text","success":{s},"instance_success":{s},"path_length":2.0,"shortest_path":1.0,"spl":{spl},"explorations":1,"actions":3,"stopped_at":[0.0,0.0],"target_true_id":"mug","target_found_id":null,"ended":null,"lookup":null}}"#
        )
    };
    let line = |seq: u64, method: &str, a: (bool, f32), b: (bool, f32)| {
        format!(
            r#"{{"house":"h1","sequence":{seq},"method":"{method}","goals":[{},{}]}}"#,
            goal(a.0, a.1),
            goal(b.0, b.1)
        )
    };
    let mut lines = vec![
        line(1, "ours", (true, 0.5), (true, 0.5)),
        line(1, "nearest-unexplored", (true, 0.25), (false, 0.0)),
        line(2, "ours", (true, 1.0), (false, 0.0)),
        line(2, "nearest-unexplored", (true, 0.5), (false, 0.0)),
    ];
    lines.extend(extra.iter().map(|s| (*s).to_owned()));
    let file = dir.join("runs.jsonl");
    std::fs::write(&file, lines.join("\n") + "\n").expect("write");
    file
}

#[test]
fn bench_compare_prints_the_paired_difference_and_refuses_bad_input() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = small_runs(dir.path(), &[]);
    let compare = |file: &std::path::Path, a: &str, b: &str, json: bool| {
        let mut cmd = bin();
        cmd.args(["bench", "compare"])
            .arg(file)
            .args(["--a", a, "--b", b]);
        if json {
            cmd.arg("--json");
        }
        run(&mut cmd)
    };
    let o = compare(&file, "nearest-unexplored", "ours", true);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert_eq!(doc["difference"], "b - a");
    let spl = doc["pooled"]["difference"]["spl"]["all"]["mean"]
        .as_f64()
        .expect("spl");
    // SPL: ours 2.0 / 4 goals, nearest-unexplored 0.75 / 4.
    assert!((spl - 0.3125).abs() < 1e-6, "{doc}");
    assert_eq!(doc["houses"][0]["house"], "h1");
    let o = compare(&file, "nearest-unexplored", "ours", false);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("Difference ours - nearest-unexplored"),
        "{text}"
    );
    assert!(text.contains("+0.250"), "SR ours − n-u: {text}");
    // Bad input: each says what and where, and exits non-zero.
    let fails = |o: &Output, what: &str| {
        assert!(!o.status.success(), "{what}: should fail");
        assert!(stderr(o).contains(what), "{what}: {}", stderr(o));
    };
    let missing = dir.path().join("missing.jsonl");
    fails(
        &compare(&missing, "ours", "oracle", false),
        "missing.jsonl: cannot read",
    );
    let broken = small_runs(dir.path(), &["{not json"]);
    fails(
        &compare(&broken, "nearest-unexplored", "ours", false),
        "runs.jsonl:5: not JSON",
    );
    let file = small_runs(dir.path(), &[]);
    fails(
        &compare(&file, "bogus", "ours", false),
        "unknown method \"bogus\"",
    );
    fails(
        &compare(&file, "oracle", "ours", false),
        "no sequence run by oracle",
    );
    let apart = small_runs(
        dir.path(),
        &[r#"{"house":"h2","sequence":9,"method":"oracle","goals":[]}"#],
    );
    fails(
        &compare(&apart, "oracle", "ours", false),
        "no sequence in common",
    );
    // One method across two files: nearest-unexplored's runs relabelled ours in a second
    // file give the same paired difference as the two methods of one file.
    let text = std::fs::read_to_string(&file).expect("read");
    let other = dir.path().join("other.jsonl");
    let relabelled: Vec<String> = text
        .lines()
        .filter(|l| l.contains("nearest-unexplored"))
        .map(|l| l.replace("nearest-unexplored", "ours"))
        .collect();
    std::fs::write(&other, relabelled.join("\n") + "\n").expect("write");
    let o = run(bin()
        .args(["bench", "compare"])
        .arg(&other)
        .args(["--a", "ours", "--b", "ours", "--json", "--b-results"])
        .arg(&file));
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    let across = doc["pooled"]["difference"]["spl"]["all"]["mean"]
        .as_f64()
        .expect("spl");
    assert!((across - 0.3125).abs() < 1e-6, "{doc}");
    assert!(
        doc["b"].as_str().is_some_and(|b| b.contains("runs.jsonl")),
        "{doc}"
    );
    fails(
        &run(bin()
            .args(["bench", "compare"])
            .arg(&other)
            .args(["--a", "ours", "--b", "ours", "--b-results"])
            .arg(&missing)),
        "missing.jsonl: cannot read",
    );
}

/// The real Kinect frames mapped with the real detector, as docs/mapping.md says to: the
/// dining table (its top about 0.70 m above the floor) and at least four chairs, plausibly
/// sized; the graph built from the map has the room and the table as a carrier. And the
/// detector's bad input: an unknown detector, a missing model, both with what to do.
#[test]
fn real_kinect_frames_map_with_nanodet_and_build_a_graph() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/kinect-sample.toml");
    let frames = oon_config::data_dir().join("rgbd-kinect-5frames");
    let (map, pictures, graph) = (
        dir.path().join("map.json"),
        dir.path().join("pictures"),
        dir.path().join("crsg.json"),
    );
    let o = run(bin()
        .arg("--config")
        .arg(&config)
        .arg("map")
        .arg("--frames")
        .arg(&frames)
        .args(["--detector", "nanodet", "--out"])
        .arg(&map)
        .arg("--pictures")
        .arg(&pictures));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("mapped 5 of 5 frames"),
        "{}",
        stdout(&o)
    );
    for f in [
        "detections-000000.png",
        "detections-000004.png",
        "map-from-above.png",
    ] {
        assert!(pictures.join(f).is_file(), "{f}");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&map).expect("map")).expect("json");
    let objects = m["objects"].as_array().expect("objects");
    let caption =
        |o: &serde_json::Value| o["captions"][0]["text"].as_str().unwrap_or("").to_owned();
    // Heights above the floor (the map's floor is at z = 0) of an object's points.
    let heights = |o: &serde_json::Value| -> Vec<f64> {
        let mut z: Vec<f64> = o["points_in_world"]
            .as_array()
            .expect("points")
            .iter()
            .map(|p| p[2].as_f64().expect("z"))
            .collect();
        z.sort_by(f64::total_cmp);
        z
    };
    let tables: Vec<&serde_json::Value> = objects
        .iter()
        .filter(|o| caption(o).ends_with("dining table"))
        .collect();
    let table = tables
        .iter()
        .max_by_key(|o| o["points_in_world"].as_array().map_or(0, Vec::len))
        .expect("a dining table");
    let z = heights(table);
    let top = z[z.len() / 2];
    assert!(
        (0.62..=0.80).contains(&top),
        "the table's top is {top:.3} m above the floor"
    );
    let chairs: Vec<&serde_json::Value> = objects
        .iter()
        .filter(|o| caption(o).ends_with("chair"))
        .collect();
    assert!(
        chairs.len() >= 4,
        "{} chairs: {:?}",
        chairs.len(),
        objects.iter().map(caption).collect::<Vec<_>>()
    );
    for c in &chairs {
        let z = heights(c);
        let top = z[z.len() * 9 / 10];
        assert!((0.3..=1.3).contains(&top), "a chair's top at {top:.2} m");
    }
    // Chair-sized: at least three have both horizontal sides under a metre (the armchair's
    // box takes in carpet beside its legs, docs/mapping.md).
    let side = |o: &&serde_json::Value, k: usize| {
        2.0 * o["box"]["half_extents"][k].as_f64().expect("extent")
    };
    let sized = chairs
        .iter()
        .filter(|c| side(c, 0) <= 1.0 && side(c, 1) <= 1.0)
        .count();
    assert!(sized >= 3, "{sized} chair-sized chairs");
    let length = side(table, 0).max(side(table, 1));
    assert!(
        (1.0..=3.0).contains(&length),
        "the table is {length:.2} m long"
    );
    // The graph: a room, and the table among its carriers.
    let o = run(bin()
        .arg("--config")
        .arg(&config)
        .args(["graph", "build", "--map"])
        .arg(&map)
        .arg("--out")
        .arg(&graph));
    assert!(o.status.success(), "{}", stderr(&o));
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&graph).expect("graph")).expect("json");
    assert!(!g["rooms"].as_array().expect("rooms").is_empty());
    let carriers: Vec<String> = g["objects"]
        .as_array()
        .expect("objects")
        .iter()
        .filter(|o| o["layer"] == "carrier")
        .map(caption)
        .collect();
    assert!(
        carriers.iter().any(|c| c.ends_with("dining table")),
        "carriers {carriers:?}"
    );

    // Bad input: an unknown detector, and a home without the model.
    let o = run(bin()
        .arg("map")
        .arg("--frames")
        .arg(&frames)
        .args(["--detector", "yolo", "--out"])
        .arg(dir.path().join("x.json")));
    assert!(
        !o.status.success()
            && stderr(&o).contains("--detector yolo")
            && stderr(&o).contains("nanodet"),
        "{}",
        stderr(&o)
    );
    let empty = dir.path().join("empty-home");
    let o = run(bin()
        .arg("--home")
        .arg(&empty)
        .arg("map")
        .arg("--frames")
        .arg(&frames)
        .args(["--detector", "nanodet", "--out"])
        .arg(dir.path().join("x.json")));
    assert!(
        !o.status.success()
            && stderr(&o).contains("nanodet.json")
            && stderr(&o).contains("scripts/fetch-assets.sh"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("x.json").exists());

    // The simulator's recordings go through the same detector (every 8th frame).
    let (scene, rec) = (dir.path().join("h.json"), dir.path().join("rec"));
    let o = run(bin()
        .args([
            "-q", "sim", "generate", "--seed", "5", "--rooms", "2", "--out",
        ])
        .arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin()
        .args(["-q", "sim", "record", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&rec));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin()
        .arg("map")
        .arg("--frames")
        .arg(&rec)
        .args(["--detector", "nanodet", "--stride", "8", "--out"])
        .arg(dir.path().join("sim-map.json")));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(0 skipped)"), "{}", stdout(&o));
}

/// `sim record --bag` then `map --bag` gives the map `map --frames` gives on the same
/// recording: the same objects, points, boxes, captions and structure, bit for bit; only the
/// map's `source` (the file's name) and the last-seen times of objects last seen in a
/// look-around differ, by nanoseconds (tf holds one pose of a frame per stamp, so frames the
/// simulator takes at one time are stamped 1 ns apart).
#[test]
fn a_recording_maps_the_same_through_a_bag() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (scene, rec, bag) = (
        dir.path().join("h.json"),
        dir.path().join("rec"),
        dir.path().join("rec.mcap"),
    );
    let o = run(bin()
        .args([
            "-q", "sim", "generate", "--seed", "4", "--rooms", "2", "--out",
        ])
        .arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin()
        .args(["sim", "record", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&rec)
        .arg("--bag")
        .arg(&bag));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(0 skipped) -> "), "{}", stdout(&o));
    let (m1, m2) = (dir.path().join("m1.json"), dir.path().join("m2.json"));
    let o = run(bin()
        .args(["-q", "map", "--frames"])
        .arg(&rec)
        .arg("--out")
        .arg(&m1));
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(bin()
        .args(["map", "--bag"])
        .arg(&bag)
        .arg("--detections")
        .arg(rec.join("detections"))
        .arg("--out")
        .arg(&m2));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("(0 skipped)"), "{}", stdout(&o));
    let read = |f: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(f).expect("map")).expect("json")
    };
    let (mut a, mut b) = (read(&m1), read(&m2));
    let mut moved = 0;
    for (x, y) in a["objects"]
        .as_array_mut()
        .expect("objects")
        .iter_mut()
        .zip(b["objects"].as_array_mut().expect("objects"))
    {
        let (s, t) = (
            x["last_seen_s"].as_f64().expect("t"),
            y["last_seen_s"].as_f64().expect("t"),
        );
        assert!((s - t).abs() < 1e-6, "last seen {s} against {t}");
        moved += usize::from(s != t);
        x["last_seen_s"] = serde_json::Value::Null;
        y["last_seen_s"] = serde_json::Value::Null;
    }
    a["source"] = serde_json::Value::Null;
    b["source"] = serde_json::Value::Null;
    assert!(a == b, "the maps differ beyond source and last-seen times");
    eprintln!("{moved} objects last seen nanoseconds later through the bag");
    // A bag named with --frames is not a folder; a topic the bag lacks is named.
    let o = run(bin()
        .args(["map", "--bag"])
        .arg(&bag)
        .args(["--depth-topic", "/nope", "--detections"])
        .arg(rec.join("detections"))
        .arg("--out")
        .arg(dir.path().join("x.json")));
    assert!(
        !o.status.success() && stderr(&o).contains("no topic /nope"),
        "{}",
        stderr(&o)
    );
}
