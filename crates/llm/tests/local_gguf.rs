//! The local backend with the real SmolLM2-135M-Instruct GGUF: loading, scoring,
//! determinism, the cache, and clear errors for files it cannot run.
//! Needs the model in the asset home: `scripts/fetch-assets.sh`.

use std::path::PathBuf;

use oon_config::{AssetHome, LlmConfig};
use oon_llm::{CacheMode, Commonsense, LocalLlm, LocalModelError, ResponseCache};

fn model_file() -> PathBuf {
    let home = AssetHome::resolve(None);
    let file = LocalLlm::model_path(&LlmConfig::default(), home.root());
    match home.require(file) {
        Ok(f) => f,
        Err(e) => panic!("{e}"),
    }
}

fn carriers(names: &[&str]) -> Vec<Vec<String>> {
    names.iter().map(|n| vec![(*n).to_owned()]).collect()
}

#[test]
fn loads_scores_and_chooses_sensible_carriers_deterministically() {
    let llm = LocalLlm::new(&model_file(), None).expect("the GGUF loads");
    assert!(llm.name().starts_with("local:SmolLM2"), "{}", llm.name());
    let options = carriers(&["bed", "sink", "sofa"]);
    let scores = llm
        .rank_carriers("a dirty plate", &options)
        .expect("scores");
    assert_eq!(scores.len(), 3);
    assert!(scores.iter().all(|s| *s > 0.0 && *s <= 1.0), "{scores:?}");
    let again = LocalLlm::new(&model_file(), None)
        .expect("loads")
        .rank_carriers("a dirty plate", &options)
        .expect("scores");
    assert_eq!(scores, again, "bit for bit across loads");
    // Easy questions a small model should get right.
    let best = |target: &str, names: &[&str]| {
        llm.choose_carrier(target, &carriers(names))
            .expect("a choice")
    };
    assert_eq!(
        best("a pillow", &["bed", "toilet", "stove burner"]),
        0,
        "pillow"
    );
    assert_eq!(
        best("a toilet paper roll", &["fridge", "toilet", "dining table"]),
        1,
        "toilet paper"
    );
    assert!(llm.is_carrier(&["dining table"]).expect("answers"));
    let rooms: Vec<String> = ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    assert_eq!(
        llm.room_type(&["toilet", "sink", "shower"], &rooms)
            .expect("a room"),
        3
    );
}

#[test]
fn options_sharing_a_prefix_score_as_if_alone() {
    // The token trie shares the forward passes of common prefixes; each option's score must
    // not depend on which other options were asked with it.
    let llm = LocalLlm::new(&model_file(), None).expect("loads");
    let prompt = llm.prompt("Where do people sleep?", "On the");
    let both = llm
        .score_options(&prompt, &[" bed.".to_owned(), " bedside table.".to_owned()])
        .expect("scores");
    let alone = llm
        .score_options(&prompt, &[" bedside table.".to_owned()])
        .expect("scores");
    assert!(
        (both[1] - alone[0]).abs() < 1e-5,
        "{} vs {}",
        both[1],
        alone[0]
    );
    assert!(both.iter().all(|s| *s > 0.0 && *s <= 1.0), "{both:?}");
}

#[test]
fn scores_are_cached_on_disk() {
    let dir = tempfile::tempdir().expect("temp dir");
    let cache = ResponseCache::new(dir.path(), CacheMode::Write);
    let llm = LocalLlm::new(&model_file(), Some(cache)).expect("loads");
    let options = carriers(&["desk", "bathtub"]);
    let first = llm.rank_carriers("a laptop", &options).expect("scores");
    let files = std::fs::read_dir(dir.path()).expect("cache dir").count();
    assert_eq!(files, 1, "one entry per question");
    // A fresh backend reading the cache gets the same scores.
    let cache = ResponseCache::new(dir.path(), CacheMode::Read);
    let llm = LocalLlm::new(&model_file(), Some(cache)).expect("loads");
    assert_eq!(
        llm.rank_carriers("a laptop", &options).expect("scores"),
        first
    );
}

#[test]
fn files_it_cannot_run_get_clear_errors() {
    let dir = tempfile::tempdir().expect("temp dir");
    let missing = dir.path().join("nothing.gguf");
    let e = LocalLlm::new(&missing, None).err().expect("no file");
    assert!(matches!(e, LocalModelError::Io { .. }), "{e}");
    assert!(e.to_string().contains("nothing.gguf"), "{e}");
    let junk = dir.path().join("junk.gguf");
    std::fs::write(&junk, b"not a gguf file at all").expect("write");
    let e = LocalLlm::new(&junk, None).err().expect("not a GGUF");
    let text = e.to_string();
    assert!(
        text.contains("junk.gguf") && text.contains("header"),
        "{text}"
    );
}
