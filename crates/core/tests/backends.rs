//! The crates a robot programs against build without the model and HTTP backends: `cargo
//! tree` of `oon-core`, `oon-nav` and `oon-sim` lists no candle, tokenizers or ureq, while
//! `oon-embed` and `oon-llm`, which hold the backends, do; and every crate depends only along
//! ARCHITECTURE.md's arrows.

use std::process::Command;

const BACKENDS: [&str; 5] = [
    "candle-core",
    "candle-nn",
    "candle-transformers",
    "tokenizers",
    "ureq",
];

/// The names of every crate `cargo tree -p package` lists (normal, build and dev edges).
fn tree(package: &str) -> Vec<String> {
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml");
    let out = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "--locked", "--prefix", "none"])
        .args(["--manifest-path", manifest, "-p", package])
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect()
}

#[test]
fn navigation_and_the_simulator_build_without_model_or_http_backends() {
    for package in ["oon-core", "oon-nav", "oon-sim"] {
        let crates = tree(package);
        assert!(crates.iter().any(|c| c == package), "{package}: {crates:?}");
        for backend in BACKENDS {
            assert!(
                !crates.iter().any(|c| c == backend),
                "{package} depends on {backend}"
            );
        }
    }
    // The check sees a backend where there is one.
    assert!(tree("oon-embed").iter().any(|c| c == "candle-core"));
    assert!(tree("oon-llm").iter().any(|c| c == "ureq"));
}

/// The arrows of ARCHITECTURE.md's code map: each crate's `oon-*` dependencies (not its
/// dev-dependencies). A new arrow is a decision: make it here and in ARCHITECTURE.md.
const ARROWS: [(&str, &[&str]); 18] = [
    ("oon-config", &[]),
    ("oon-geom", &[]),
    ("oon-core", &["oon-config", "oon-geom"]),
    ("oon-mapping", &["oon-config", "oon-core", "oon-geom"]),
    (
        "oon-crsg",
        &["oon-config", "oon-core", "oon-geom", "oon-mapping"],
    ),
    (
        "oon-nav",
        &[
            "oon-config",
            "oon-core",
            "oon-crsg",
            "oon-geom",
            "oon-mapping",
        ],
    ),
    ("oon-kb", &["oon-config", "oon-core"]),
    (
        "oon-sim",
        &[
            "oon-config",
            "oon-core",
            "oon-geom",
            "oon-kb",
            "oon-mapping",
            "oon-nav",
        ],
    ),
    ("oon-embed", &["oon-config", "oon-core"]),
    ("oon-detect", &["oon-config", "oon-core"]),
    ("oon-rosbag", &["oon-config", "oon-geom", "oon-mapping"]),
    (
        "oon-ros2",
        &[
            "oon-config",
            "oon-core",
            "oon-crsg",
            "oon-geom",
            "oon-mapping",
            "oon-nav",
            "oon-rosbag",
        ],
    ),
    ("oon-llm", &["oon-config", "oon-core", "oon-kb"]),
    (
        "oon-bench",
        &[
            "oon-config",
            "oon-core",
            "oon-crsg",
            "oon-embed",
            "oon-geom",
            "oon-kb",
            "oon-llm",
            "oon-mapping",
            "oon-nav",
            "oon-sim",
        ],
    ),
    ("oon-export", &["oon-crsg", "oon-mapping", "oon-nav"]),
    (
        "oon-viz",
        &[
            "oon-bench",
            "oon-config",
            "oon-crsg",
            "oon-export",
            "oon-geom",
            "oon-mapping",
            "oon-nav",
            "oon-sim",
        ],
    ),
    (
        "oon-pipeline",
        &[
            "oon-bench",
            "oon-config",
            "oon-core",
            "oon-crsg",
            "oon-detect",
            "oon-embed",
            "oon-kb",
            "oon-llm",
            "oon-mapping",
            "oon-nav",
            "oon-ros2",
            "oon-rosbag",
            "oon-sim",
            "oon-viz",
        ],
    ),
    (
        "openobject-nav",
        &[
            "oon-bench",
            "oon-config",
            "oon-core",
            "oon-crsg",
            "oon-embed",
            "oon-export",
            "oon-geom",
            "oon-mapping",
            "oon-nav",
            "oon-pipeline",
            "oon-sim",
            "oon-viz",
        ],
    ),
];

/// A crate's `oon-*` dependencies as its manifest's `[dependencies]` table lists them.
fn manifest_dependencies(manifest: &str) -> (String, Vec<String>) {
    let mut name = String::new();
    let mut section = "";
    let mut deps = Vec::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line;
        } else if section == "[package]" && line.starts_with("name") {
            name = line.split('"').nth(1).unwrap_or_default().to_owned();
        } else if section == "[dependencies]" && line.starts_with("oon-") {
            let dep = line.split(['.', ' ', '=']).next().unwrap_or_default();
            deps.push(dep.to_owned());
        }
    }
    deps.sort();
    (name, deps)
}

#[test]
fn crates_depend_only_along_the_code_maps_arrows() {
    let crates = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut seen = Vec::new();
    for entry in std::fs::read_dir(&crates).expect("crates/") {
        let manifest = entry.expect("an entry").path().join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        let (name, deps) = manifest_dependencies(&text);
        let want = ARROWS
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("{name} ({}) is not on the code map", manifest.display()));
        assert_eq!(
            deps, want.1,
            "{name}'s dependencies are not the code map's arrows"
        );
        seen.push(name);
    }
    assert_eq!(seen.len(), ARROWS.len(), "crates on the code map: {seen:?}");
}
