//! `openobject-nav ros2` against a ROS 2 peer we did not write the middleware of: a small
//! Eclipse Cyclone DDS program (crates/ros2/tests/cyclone/peer.c, Debian's `cyclonedds-dev`
//! and its IDL compiler `idlc` from `cyclonedds-tools`) publishes a robot's topics with the
//! ROS 2 type names on `rt/…` topics (map, tf, colour, depth, camera info, a text goal) and
//! checks the node's markers, goal pose and state; a second one (broken.c) sends goals of the
//! wrong type, which the node must survive and count. Everything runs in a network namespace
//! of its own (`unshare -n`) with only the loopback device: no packet leaves the machine.
//!
//! `scripts/test.sh` installs the Debian packages when they are missing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_openobject-nav"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn on_path(tool: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join(tool).is_file()))
}

/// The tools the test needs, or a message saying which is missing and where it comes from.
fn require_tools() {
    let mut missing = Vec::new();
    for (tool, package) in [
        ("idlc", "cyclonedds-tools"),
        ("cc", "gcc"),
        ("unshare", "util-linux"),
        ("ip", "iproute2"),
    ] {
        if !on_path(tool) {
            missing.push(format!("{tool} (Debian package {package})"));
        }
    }
    if !Path::new("/usr/include/dds/dds.h").is_file() {
        missing.push("/usr/include/dds/dds.h (Debian package cyclonedds-dev)".to_owned());
    }
    assert!(
        missing.is_empty(),
        "the ROS 2 interop test needs {}; scripts/test.sh installs them with apt-get",
        missing.join(", ")
    );
}

fn check(cmd: &mut Command, what: &str) {
    let o = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        o.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr(&o)
    );
}

/// Compiles `name.c` with the code `idlc` generates from `idl` into `dir`/`name`.
fn build_peer(dir: &Path, idl: &str, name: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ros2/tests/cyclone");
    let generated = dir.join(format!("{name}-idl"));
    std::fs::create_dir_all(&generated).expect("mkdir");
    check(
        Command::new("idlc")
            .args(["-x", "final", "-o"])
            .arg(&generated)
            .arg(src.join(idl)),
        &format!("idlc {idl}"),
    );
    let stem = idl.trim_end_matches(".idl");
    let exe = dir.join(name);
    check(
        Command::new("cc")
            .args(["-O1", "-Wall", "-I"])
            .arg(&generated)
            .arg("-o")
            .arg(&exe)
            .arg(src.join(format!("{name}.c")))
            .arg(generated.join(format!("{stem}.c")))
            .args(["-lddsc", "-lm"]),
        &format!("cc {name}.c"),
    );
    exe
}

/// The bounds of the graph's rooms, and the caption of a carried object in it.
fn extent_and_goal(graph: &Path) -> ([f64; 4], String) {
    let text = std::fs::read_to_string(graph).expect("graph");
    let v: serde_json::Value = serde_json::from_str(&text).expect("graph json");
    let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
    for room in v["rooms"].as_array().expect("rooms") {
        for p in room["polygon_in_world"].as_array().expect("polygon") {
            let (x, y) = (p[0].as_f64().expect("x"), p[1].as_f64().expect("y"));
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
    }
    let goal = v["objects"]
        .as_array()
        .expect("objects")
        .iter()
        .find(|o| o["layer"] == "object" && o["carrier"].is_u64())
        .and_then(|o| o["captions"][0]["text"].as_str())
        .expect("a carried object")
        .to_owned();
    (b, goal)
}

#[test]
fn live_node_talks_ros2_with_a_cyclone_dds_peer_and_survives_undecodable_goals() {
    require_tools();
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let peer = build_peer(d, "ros2.idl", "peer");
    let broken = build_peer(d, "broken.idl", "broken");

    let scene = d.join("house.json");
    check(
        bin()
            .args(["sim", "generate", "--seed", "21", "--rooms", "3", "--out"])
            .arg(&scene),
        "sim generate",
    );
    let graph = d.join("crsg.json");
    check(
        bin()
            .args(["graph", "build", "--scene"])
            .arg(&scene)
            .arg("--out")
            .arg(&graph),
        "graph build",
    );
    let ([lo_x, lo_y, hi_x, hi_y], goal) = extent_and_goal(&graph);
    // A short wait at each place: the peer's camera never moves, as Nav2 would move it.
    std::fs::write(d.join("cfg.toml"), "[ros]\nplace_timeout_s = 3.0\n").expect("cfg");

    // The broken peer first (it waits for the node's goal readers, sends 5 undecodable goals
    // of each kind and waits for them to be acknowledged), then the peer (it gives up after
    // 60 s), then Ctrl-C: the node must have survived the first to pass the second, and
    // stop cleanly on the third. --max-seconds is only a safety net.
    let script = format!(
        r#"set -u
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
"{bin}" --config cfg.toml ros2 --graph crsg.json --graph-out crsg-out.json --domain-id 42 \
  --max-seconds 150 --json > node.json 2> node.log &
node=$!
"{broken}" 42 5 60 > broken.out 2>&1
echo $? > broken.rc
"{peer}" 42 "{goal}" {lo_x} {lo_y} {hi_x} {hi_y} 60 > peer.out 2>&1
echo $? > peer.rc
kill -INT $node
wait $node
echo $? > node.rc
"#,
        bin = env!("CARGO_BIN_EXE_openobject-nav"),
        broken = broken.display(),
        peer = peer.display(),
    );
    std::fs::write(d.join("run.sh"), script).expect("script");
    let o = Command::new("unshare")
        .args(["-n", "sh", "run.sh"])
        .current_dir(d)
        .output()
        .expect("unshare runs");
    let read = |f: &str| std::fs::read_to_string(d.join(f)).unwrap_or_default();
    let report = format!(
        "unshare: {}\n-- peer:\n{}\n-- broken:\n{}\n-- node stdout:\n{}\n-- node log (tail):\n{}",
        stderr(&o),
        read("peer.out"),
        read("broken.out"),
        read("node.json"),
        read("node.log")
            .lines()
            .rev()
            .take(40)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n"),
    );
    assert!(o.status.success(), "{report}");
    assert_eq!(read("node.rc").trim(), "0", "the node failed\n{report}");
    assert_eq!(
        read("peer.rc").trim(),
        "0",
        "the peer's checks failed\n{report}"
    );
    assert!(
        read("peer.out").contains("interop: every check passed"),
        "{report}"
    );
    assert_eq!(
        read("broken.rc").trim(),
        "0",
        "the broken peer failed\n{report}"
    );

    let node: serde_json::Value = serde_json::from_str(&read("node.json")).expect("node json");
    assert!(node["frames"].as_u64().unwrap_or(0) >= 1, "{report}");
    assert_eq!(
        node["malformed"].as_u64(),
        Some(10),
        "the 10 undecodable goals were not counted\n{report}"
    );
    let results = node["results"].as_array().expect("results");
    assert!(
        results.iter().any(|r| r["goal"] == goal.as_str()),
        "no result for {goal:?}\n{report}"
    );
    assert!(
        read("node.log").contains("does not decode"),
        "the node's log does not say it dropped a message\n{report}"
    );
    // Shown with --nocapture.
    println!("{report}");
    // The graph it kept is a graph the other commands read.
    check(
        bin().args(["graph", "show"]).arg(d.join("crsg-out.json")),
        "graph show of --graph-out",
    );
}
