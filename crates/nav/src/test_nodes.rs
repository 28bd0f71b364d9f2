//! Hand-built graph nodes and a fake text encoder for this crate's unit tests.

use glam::Vec3;
use oon_core::{Commonsense, CommonsenseError, EmbedError, Embedding, TextEncoder};
use oon_crsg::{Layer, ObjectNode};
use oon_geom::Obb;
use oon_mapping::CaptionCount;

/// A node: a carrier when `carrier` is `None`, else an object on it; an upright box at
/// `center` of `size`, the SBERT `feature`, seen three times from 1.5 m.
pub fn node(
    id: u32,
    center: Vec3,
    size: Vec3,
    feature: Vec<f32>,
    carrier: Option<u32>,
) -> ObjectNode {
    ObjectNode {
        id,
        layer: if carrier.is_some() {
            Layer::Object
        } else {
            Layer::Carrier
        },
        captions: vec![CaptionCount {
            text: format!("object {id}"),
            count: 3,
        }],
        text_feature: feature,
        clip_feature: None,
        bbox: Obb::upright(center, size, 0.0),
        points_in_world: Vec::new(),
        room: None,
        carrier,
        support: None,
        detections: 3,
        mean_depth_m: 1.5,
        last_seen_s: 0.0,
        source_id: None,
        colour_rgb: None,
    }
}

/// A fake encoder for this crate's unit tests: one axis per known word, summed and normalised.
pub struct FakeEncoder;
pub const WORDS: [&str; 5] = ["mug", "cup", "book", "table", "red"];
impl TextEncoder for FakeEncoder {
    fn dim(&self) -> usize {
        WORDS.len() + 1
    }
    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        Ok(texts
            .iter()
            .map(|t| {
                let mut v = vec![0.0; WORDS.len() + 1];
                for w in t.split_whitespace() {
                    let i = WORDS.iter().position(|k| *k == w).unwrap_or(WORDS.len());
                    v[i] += if w == "cup" { 0.0 } else { 1.0 };
                    if w == "cup" {
                        v[0] += 0.8; // a cup is nearly a mug
                        v[1] += 0.6;
                    }
                }
                oon_core::normalize(&mut v);
                v
            })
            .collect())
    }
}

/// A fake encoder for this crate's unit tests: one dimension per word of a given vocabulary
/// (and one for the rest), so phrases sharing words are similar.
pub struct FakeVocabularyEncoder(pub &'static [&'static str]);
impl TextEncoder for FakeVocabularyEncoder {
    fn dim(&self) -> usize {
        self.0.len() + 1
    }
    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        Ok(texts
            .iter()
            .map(|t| {
                let mut v: Vec<f32> = self
                    .0
                    .iter()
                    .map(|w| f32::from(u8::from(t.split(' ').any(|x| x == *w))))
                    .collect();
                v.push(0.1);
                oon_core::normalize(&mut v);
                v
            })
            .collect())
    }
}

/// A fake commonsense backend for this crate's unit tests: answers `self.0` for every question, or fails.
pub struct FakeCommonsense(pub Result<usize, String>);
impl Commonsense for FakeCommonsense {
    fn name(&self) -> &str {
        "fake"
    }
    fn is_carrier(&self, _: &[&str]) -> Result<bool, CommonsenseError> {
        Ok(true)
    }
    fn rank_carriers_in_room(
        &self,
        _: &str,
        c: &[Vec<String>],
        _: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        Ok(vec![0.0; c.len()])
    }
    fn choose_carrier(&self, _: &str, _: &[Vec<String>]) -> Result<usize, CommonsenseError> {
        self.0.clone().map_err(CommonsenseError::InvalidQuestion)
    }
    fn room_type(&self, _: &[&str], _: &[String]) -> Result<usize, CommonsenseError> {
        Ok(0)
    }
}
