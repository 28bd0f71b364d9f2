//! The crates a robot programs against build without the model and HTTP backends: `cargo
//! tree` of `oon-core`, `oon-nav` and `oon-sim` lists no candle, tokenizers or ureq
//! (ARCHITECTURE.md's arrows), while `oon-embed` and `oon-llm`, which hold the backends, do.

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
