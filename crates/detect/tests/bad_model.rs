//! The real NanoDet files, damaged: each fault is an error naming the file and the node.

use oon_config::{AssetHome, Config};
use oon_detect::{DetectError, NanoDet};
use std::path::{Path, PathBuf};

/// Copies the fetched model into `dir`, applying `edit` to the JSON text and `cut` to the
/// weights' length.
fn damaged(dir: &Path, edit: impl Fn(String) -> String, cut: usize) -> PathBuf {
    let cfg = Config::default();
    let home = AssetHome::resolve(None);
    let model = home
        .require(home.root().join(&cfg.detector.model))
        .unwrap_or_else(|e| panic!("{e}"));
    let json = std::fs::read_to_string(&model).expect("model.json");
    let bin = std::fs::read(model.with_file_name("nanodet.bin")).expect("nanodet.bin");
    let file = dir.join("nanodet.json");
    std::fs::write(&file, edit(json)).expect("write");
    std::fs::write(dir.join("nanodet.bin"), &bin[..bin.len() - cut]).expect("write");
    file
}

fn load(file: &Path) -> String {
    match NanoDet::new(&Config::default().detector, file) {
        Ok(_) => panic!("{} loaded", file.display()),
        Err(
            e @ (DetectError::File { .. } | DetectError::Node { .. } | DetectError::Run { .. }),
        ) => e.to_string(),
    }
}

#[test]
fn a_truncated_weight_file_is_named_with_its_byte_counts() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = load(&damaged(dir.path(), |j| j, 1000));
    assert!(
        e.contains("nanodet.bin") && e.contains("truncated") && e.contains("7573558 bytes"),
        "{e}"
    );
}

#[test]
fn a_manifest_naming_a_missing_weight_names_the_node() {
    let dir = tempfile::tempdir().expect("tmp");
    // The manifest's entry for the first convolution's filter renamed: its Const node has no
    // weight any more.
    let e = load(&damaged(
        dir.path(),
        |j| {
            let key = "\"name\":\"PartitionedCall/split\"";
            let at = j.rfind(key).expect("the manifest's entry");
            format!(
                "{}\"name\":\"PartitionedCall/split_gone\"{}",
                &j[..at],
                &j[at + key.len()..]
            )
        },
        0,
    ));
    assert!(
        e.contains("nanodet.json")
            && e.contains("PartitionedCall/split")
            && e.contains("not in the weights manifest"),
        "{e}"
    );
}

#[test]
fn an_unknown_op_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = load(&damaged(
        dir.path(),
        |j| j.replacen("\"op\":\"Sigmoid\"", "\"op\":\"Softplus\"", 1),
        0,
    ));
    assert!(
        e.contains("nanodet.json") && e.contains("unknown op Softplus") && e.contains("Sigmoid_"),
        "{e}"
    );
}
