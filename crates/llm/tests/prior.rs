//! The offline commonsense backend on ProcTHOR's real data with the real SBERT.
//! Needs `scripts/fetch-assets.sh`.

use std::sync::Arc;

use oon_config::{AssetHome, CommonsenseConfig, EmbedConfig};
use oon_core::Commonsense;
use oon_embed::{CachedEncoder, SbertEncoder};
use oon_llm::ProcthorPrior;

fn prior() -> ProcthorPrior {
    let home = AssetHome::resolve(None);
    let need = |p| home.require(p).unwrap_or_else(|e| panic!("{e}"));
    let dir = home.sbert_dir();
    need(dir.join("model.safetensors"));
    let enc = SbertEncoder::new(&dir, &EmbedConfig::default()).expect("model loads");
    ProcthorPrior::load(
        &need(home.procthor_db("receptacles.json")),
        &need(home.procthor_db("placement-annotations.json")),
        Arc::new(CachedEncoder::new(enc)),
        &CommonsenseConfig::default(),
    )
    .expect("prior loads")
}

#[test]
fn resolves_captions_to_types() {
    let p = prior();
    assert!(p.known_types() > 100, "{}", p.known_types());
    assert_eq!(
        p.resolve("wooden counter top").expect("ok"),
        Some("CounterTop")
    );
    assert_eq!(p.resolve("black cups").expect("ok"), Some("Cup"));
    assert_eq!(
        p.resolve("a toilet paper roll").expect("ok"),
        Some("ToiletPaper")
    );
    assert_eq!(
        p.resolve("couch").expect("ok"),
        Some("Sofa"),
        "SBERT back-off"
    );
    assert_eq!(p.resolve("quantum flux").expect("ok"), None);
}

#[test]
fn knows_carriers() {
    let p = prior();
    for yes in [
        "dining table",
        "wooden bed",
        "kitchen counter top",
        "fridge",
        "sofa",
        "toilet",
    ] {
        assert!(p.is_carrier(&[yes]).expect("ok"), "{yes} is a carrier");
    }
    for no in [
        "red apple",
        "black cup",
        "television",
        "floor lamp",
        "painting",
    ] {
        assert!(!p.is_carrier(&[no]).expect("ok"), "{no} is not a carrier");
    }
}

#[test]
fn ranks_likely_carriers_first() {
    let p = prior();
    let carriers: Vec<Vec<String>> = ["toilet", "counter top", "bed"]
        .iter()
        .map(|c| vec![(*c).to_owned()])
        .collect();
    assert_eq!(p.choose_carrier("a mug", &carriers).expect("ok"), 1);
    assert_eq!(p.choose_carrier("pillow", &carriers).expect("ok"), 2);
    assert_eq!(p.choose_carrier("toilet paper", &carriers).expect("ok"), 0);
    let scores = p
        .rank_carriers("something to drink from", &carriers)
        .expect("ok");
    assert!(scores.iter().all(|s| *s > 0.0 && s.is_finite()));
    assert!(p.choose_carrier("mug", &[]).is_err());
}

#[test]
fn names_rooms_from_their_objects() {
    let p = prior();
    let types: Vec<String> = ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"]
        .map(String::from)
        .to_vec();
    let room = |caps: &[&str]| types[p.room_type(caps, &types).expect("ok")].clone();
    assert_eq!(
        room(&["fridge", "toaster", "counter top", "pan"]),
        "Kitchen"
    );
    assert_eq!(room(&["bed", "pillow", "alarm clock"]), "Bedroom");
    assert_eq!(room(&["toilet", "soap bar", "sink"]), "Bathroom");
    assert_eq!(room(&["sofa", "television", "tv stand"]), "LivingRoom");
}

#[test]
fn bad_data_file_names_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("receptacles.json");
    std::fs::write(&bad, r#"{"Bed": {"Pillow": {"count": "many"}}}"#).expect("writes");
    let home = AssetHome::resolve(None);
    let enc = SbertEncoder::new(&home.sbert_dir(), &EmbedConfig::default()).expect("model loads");
    let err = ProcthorPrior::load(
        &bad,
        &home.procthor_db("placement-annotations.json"),
        Arc::new(enc),
        &CommonsenseConfig::default(),
    )
    .err()
    .expect("fails");
    let msg = err.to_string();
    assert!(
        msg.contains("receptacles.json") && msg.contains("Bed.Pillow.count"),
        "{msg}"
    );
}
