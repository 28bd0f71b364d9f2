//! The local backend with the real SmolLM2-135M-Instruct GGUF: loading, scoring (batched,
//! and equal to candle's own decoder), determinism, the cache, and clear errors for files
//! it cannot run.
//! Needs the model in the asset home: `scripts/fetch-assets.sh`.

mod common;

use std::path::PathBuf;

use oon_config::{AssetHome, LlmConfig};
use oon_core::Commonsense;
use oon_llm::{CacheMode, LocalLlm, LocalModelError, ResponseCache};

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
fn batched_scores_agree_with_candles_decoder_one_token_at_a_time() {
    // The options run as the rows of one batch after the prompt's keys and values; each
    // score must be what candle's own quantized llama gives feeding the option token by
    // token, whatever the other options are.
    use candle_core::quantized::gguf_file;
    use candle_core::{Device, Tensor};
    use candle_transformers::models::quantized_llama::ModelWeights;
    let llm = LocalLlm::new(&model_file(), None).expect("loads");
    let prompt = "Question: Where do people sleep?\nAnswer: On the";
    let options: Vec<String> = [" bed.", " bedside table.", " sofa", " kitchen counter."]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let batched = llm.score_options(prompt, &options).expect("scores");
    let alone = llm.score_options(prompt, &options[1..2]).expect("scores");
    assert!(
        (batched[1] - alone[0]).abs() <= 1e-5 * alone[0],
        "in company {} vs alone {}",
        batched[1],
        alone[0]
    );
    let prompt_ids = llm.encode(prompt).expect("ids");
    let mut file = std::fs::File::open(model_file()).expect("open");
    let content = gguf_file::Content::read(&mut file).expect("read");
    let mut model = ModelWeights::from_gguf(content, &mut file, &Device::Cpu).expect("candle");
    let reference: Vec<f32> = options
        .iter()
        .map(|o| {
            model.clear_kv_cache();
            let step = |ids: &[u32], pos: usize| {
                let x = Tensor::new(ids, &Device::Cpu)
                    .and_then(|t| t.unsqueeze(0))
                    .expect("ids");
                model
                    .forward(&x, pos)
                    .and_then(|l| l.squeeze(0))
                    .and_then(|l| l.to_vec1())
                    .expect("logits")
            };
            common::reference_score(step, &prompt_ids, &llm.encode(o).expect("ids"))
        })
        .collect();
    // Every matmul quantizes its input rows to 8 bits, so float rounding that differs with
    // the shapes of a pass (one token at a time, or rows of a batch) can move a value across
    // a quantization step: the likelihoods agree closely, not bit for bit (the small
    // synthetic models of `llama_forward.rs`, far from such steps, agree to 1e-4). Same
    // order, and each mean token log-likelihood within 0.2 nats.
    for (i, o) in options.iter().enumerate() {
        let nats = (batched[i] / reference[i]).ln().abs();
        assert!(
            nats < 0.2,
            "{o:?}: batched {} vs candle {}",
            batched[i],
            reference[i]
        );
    }
    let order = |s: &[f32]| {
        let mut i: Vec<usize> = (0..s.len()).collect();
        i.sort_by(|a, b| s[*b].total_cmp(&s[*a]));
        i
    };
    assert_eq!(
        order(&batched),
        order(&reference),
        "{batched:?} vs {reference:?}"
    );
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

#[test]
fn pmi_divides_each_option_by_one_object_blind_likelihood() {
    let plain = LocalLlm::new(&model_file(), None).expect("the GGUF loads");
    let pmi = LocalLlm::new(&model_file(), None)
        .expect("the GGUF loads")
        .with_pmi(true);
    assert!(pmi.name().ends_with("+pmi"), "{}", pmi.name());
    let options = carriers(&["bed", "sink", "sofa", "bookshelf"]);
    // For any two objects, PMI / likelihood is the same per option: one denominator, the
    // option's likelihood after the question about "something", that does not depend on
    // the object.
    let ratio = |target: &str| -> Vec<f32> {
        let s = plain.rank_carriers(target, &options).expect("scores");
        let p = pmi.rank_carriers(target, &options).expect("scores");
        s.iter().zip(&p).map(|(s, p)| p / s).collect()
    };
    let (a, b) = (ratio("a dirty plate"), ratio("a paperback novel"));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-4 * x.abs(), "{a:?} against {b:?}");
    }
    // The denominator is not the same for every option (else PMI would change nothing).
    assert!(a.iter().any(|x| (x - a[0]).abs() > 1e-3 * a[0]), "{a:?}");
}
