//! Target lookup (paper Sec. III-C): the goal (text, relational text, or image) against the
//! current CRSG gives `O_target`; its SBERT feature is the reference every candidate's `ss`
//! is measured against, and the objects on carriers that resemble it form `CT_0`.
//!
//! A text goal with an indefinite article ("a mug", "an apple", "any mug") asks for any
//! object of its category ([`category_of`]): its reference is the category's own SBERT
//! feature, so every object of the category is a candidate and passes verification alike,
//! whichever instance the lookup ranks first.
//!
//! Image goals use CLIP when an image encoder is configured; otherwise the goal image goes
//! through the segmenter + captioner that perceives the scene and is matched by its
//! captions. [`LookupPath`] says which ran.

use oon_config::QueryConfig;
use oon_crsg::query::ParsedQuery;
use oon_crsg::{Crsg, CrsgError, QueryEngine, QueryHit};
use oon_embed::{Embedding, TextEncoder, cosine};

use crate::policy::Candidate;

/// A navigation goal as the lookup takes it.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalInput {
    /// "the black mug", "the mug on the dining table".
    Text(String),
    /// An image goal's CLIP feature.
    ImageClip(Embedding),
    /// An image goal's captions, from the segmenter + captioner (most likely first).
    ImageCaptions(Vec<String>),
}

/// Which way the goal was matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LookupPath {
    /// SBERT of the goal text, relations scored with the carrier and room.
    Text,
    /// CLIP of the goal image against the objects' CLIP features.
    Clip,
    /// SBERT of the goal image's captions.
    Captions,
}

/// The result of a lookup.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// `O_target`, when the graph holds anything like the goal.
    pub object_id: Option<u32>,
    /// The reference feature for `ss`: `O_target`'s SBERT feature, or the goal's own when
    /// nothing matched.
    pub reference: Embedding,
    /// Which way the goal was matched.
    pub path: LookupPath,
    /// The ranked matches.
    pub hits: Vec<QueryHit>,
}

/// What the goal itself says, as verification checks a seen object against it: the object
/// it names.
///
/// `O_target` is the lookup's guess at which node of the graph the goal means; the goal's
/// own words are what the user asked. Verification measures a seen object against the
/// words, so a lookup that took the wrong node ("the white mug" matched to a white pillow
/// when the scan's graph holds no white mug) neither rejects the true target nor accepts the
/// wrong node's look-alikes. Relations are not checked at the object's new place: they say
/// where the object was when the house was scanned ("the mug on the tv stand" before it was
/// moved), which is how the lookup picked `O_target`, whose look (its colour) the image check
/// then compares.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalWords {
    /// SBERT features of the object phrase: "white mug" of "the white mug", "mug" of "the
    /// mug on the table" or "a mug", an image goal's caption. Empty when the goal has no
    /// words (an image goal with no caption).
    pub object: Vec<Embedding>,
}

impl GoalWords {
    /// The words of `goal`: a text goal's object phrase (split at `relation_words`, its
    /// article dropped), an image goal's `description` (the goal picture's caption).
    pub fn new(
        goal: &GoalInput,
        description: &str,
        encoder: &dyn TextEncoder,
        relation_words: &[String],
    ) -> Result<Self, oon_embed::EmbedError> {
        let object = match goal {
            GoalInput::Text(t) => object_phrase(t, relation_words),
            GoalInput::ImageClip(_) | GoalInput::ImageCaptions(_) => strip_article(description),
        };
        Ok(Self {
            object: if object.is_empty() {
                Vec::new()
            } else {
                vec![encoder.encode(&object)?]
            },
        })
    }
}

/// The object a text goal names, without its relations and article ("cell phone" of "the
/// cell phone in the sink").
pub fn object_phrase(text: &str, relation_words: &[String]) -> String {
    let q = ParsedQuery::parse(text, relation_words);
    if q.target.trim().is_empty() {
        strip_article(text)
    } else {
        strip_article(&q.target)
    }
}

/// `text`'s leading article ("the", "a", "an" or "any", in lower case) and the words after
/// it, when it starts with one followed by more.
fn leading_article(text: &str) -> Option<(String, &str)> {
    let (first, rest) = text.trim().split_once(char::is_whitespace)?;
    let first = first.to_lowercase();
    matches!(first.as_str(), "the" | "a" | "an" | "any").then(|| (first, rest.trim()))
}

/// `text` without a leading article ("the white mug" → "white mug").
fn strip_article(text: &str) -> String {
    leading_article(text)
        .map_or(text.trim(), |(_, rest)| rest)
        .to_owned()
}

/// The category a text goal asks for when it asks for any object of one: the words after
/// an indefinite article ("a mug" → "mug", "an apple" → "apple", "any mug" → "mug");
/// `None` for a goal naming one instance ("the white mug", "the mug on the table").
pub fn category_of(text: &str) -> Option<&str> {
    let (article, rest) = leading_article(text)?;
    (article != "the" && !rest.is_empty()).then_some(rest)
}

/// Looks goals up in a graph.
pub struct TargetLookup<'a> {
    graph: &'a Crsg,
    encoder: &'a dyn TextEncoder,
    cfg: QueryConfig,
    min_score: f32,
}

impl<'a> TargetLookup<'a> {
    /// A lookup over `graph` with `encoder` (SBERT); the best match is `O_target` only when
    /// its score reaches `min_score`.
    pub fn new(
        graph: &'a Crsg,
        encoder: &'a dyn TextEncoder,
        cfg: &QueryConfig,
        min_score: f32,
    ) -> Self {
        Self {
            graph,
            encoder,
            cfg: cfg.clone(),
            min_score,
        }
    }

    /// `O_target` for `goal`.
    pub fn forward(&self, goal: &GoalInput) -> Result<Target, CrsgError> {
        let engine = QueryEngine::new(self.graph, self.encoder, &self.cfg);
        let (hits, path, fallback) = match goal {
            GoalInput::Text(t) => {
                // With no match, the reference is the object the goal names, without its
                // relations ("cell phone" of "the cell phone in the sink").
                let object = object_phrase(t, &self.cfg.relation_words);
                (engine.text(t)?, LookupPath::Text, object)
            }
            GoalInput::ImageClip(f) => (engine.image(f), LookupPath::Clip, String::new()),
            GoalInput::ImageCaptions(c) => {
                let text = c.first().cloned().unwrap_or_default();
                (engine.text(&text)?, LookupPath::Captions, text)
            }
        };
        let object_id = hits
            .first()
            .filter(|h| h.score >= self.min_score)
            .map(|h| h.object_id);
        let category = match goal {
            GoalInput::Text(t) => category_of(t),
            _ => None,
        };
        let reference = match (category, object_id.and_then(|id| self.graph.object(id))) {
            // Any of the category: the category itself, not the instance ranked first.
            (Some(noun), _) => self.encoder.encode(noun)?,
            (None, Some(o)) => o.text_feature.clone(),
            (None, None) if !fallback.is_empty() => self.encoder.encode(&fallback)?,
            (None, None) => Vec::new(),
        };
        Ok(Target {
            object_id,
            reference,
            path,
            hits,
        })
    }

    /// `CT_0`: the carried objects whose SBERT similarity to the target's reference exceeds
    /// `sigma1`, with `O_target` itself always among them when it is carried.
    pub fn candidates(&self, target: &Target, sigma1: f32) -> Vec<Candidate> {
        self.graph
            .objects
            .iter()
            .filter_map(|o| {
                let carrier = o.carrier?;
                let ss = cosine(&o.text_feature, &target.reference);
                (ss > sigma1 || Some(o.id) == target.object_id).then_some(Candidate {
                    object: o.id,
                    carrier,
                    similarity: ss,
                    mean_depth_m: o.mean_depth_m,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_nodes::FakeEncoder;
    use oon_crsg::ObjectNode;

    fn node(id: u32, caption: &str, carrier: Option<u32>, clip: Option<Vec<f32>>) -> ObjectNode {
        let feature = FakeEncoder.encode(caption).expect("encodes");
        let mut n = crate::test_nodes::node(
            id,
            glam::Vec3::new(id as f32, 0.0, 0.5),
            glam::Vec3::splat(0.2),
            feature,
            carrier,
        );
        n.captions[0].text = caption.to_owned();
        n.clip_feature = clip;
        n
    }

    fn graph() -> Crsg {
        let mut g = Crsg::new("test");
        g.objects = vec![
            node(0, "table", None, None),
            node(1, "red mug", Some(0), Some(vec![1.0, 0.0])),
            node(2, "cup", Some(0), Some(vec![0.6, 0.8])),
            node(3, "book", Some(0), Some(vec![0.0, 1.0])),
        ];
        g
    }

    #[test]
    fn text_goals_pick_the_target_and_its_lookalikes() {
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .forward(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(1), LookupPath::Text));
        let ids: Vec<u32> = lookup
            .candidates(&t, 0.5)
            .iter()
            .map(|c| c.object)
            .collect();
        assert_eq!(ids, [1, 2], "the mug and the cup, not the book");
        let c = lookup.candidates(&t, 0.5)[0];
        assert!((c.similarity - 1.0).abs() < 1e-5 && c.carrier == 0 && c.mean_depth_m == 1.5);
        // Even above every threshold, the target itself stays a candidate.
        assert_eq!(lookup.candidates(&t, 0.999_999).len(), 1);
    }

    #[test]
    fn a_category_goal_takes_any_object_of_the_category() {
        assert_eq!(category_of("a mug"), Some("mug"));
        assert_eq!(category_of("An apple"), Some("apple"));
        assert_eq!(category_of("any alarm clock"), Some("alarm clock"));
        assert_eq!(category_of("the red mug"), None);
        assert_eq!(category_of("a"), None);
        let mut g = graph();
        g.objects
            .push(node(4, "mug", Some(0), Some(vec![1.0, 0.0])));
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .forward(&GoalInput::Text("a mug".into()))
            .expect("looks up");
        // The reference is "mug", not the first-ranked instance: the red mug and the plain
        // one score alike, and both are candidates.
        assert_eq!(t.reference, FakeEncoder.encode("mug").expect("encodes"));
        assert!(matches!(t.object_id, Some(1 | 4)), "{:?}", t.object_id);
        let ids: Vec<u32> = lookup
            .candidates(&t, 0.5)
            .iter()
            .map(|c| c.object)
            .collect();
        assert!(
            ids.contains(&1) && ids.contains(&4) && !ids.contains(&3),
            "{ids:?}"
        );
        // "the red mug" keeps the red mug's own feature.
        let t = lookup
            .forward(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!(t.object_id, Some(1));
        assert_ne!(t.reference, FakeEncoder.encode("mug").expect("encodes"));
    }

    #[test]
    fn image_goals_go_by_clip_or_by_captions() {
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .forward(&GoalInput::ImageClip(vec![0.1, 1.0]))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(3), LookupPath::Clip));
        let t = lookup
            .forward(&GoalInput::ImageCaptions(vec![
                "book".into(),
                "red book".into(),
            ]))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(3), LookupPath::Captions));
    }

    #[test]
    fn a_goal_that_matches_nothing_keeps_its_own_feature_and_has_no_candidates() {
        let g = Crsg::new("empty");
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .forward(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!(t.object_id, None);
        assert_eq!(t.reference, FakeEncoder.encode("red mug").expect("encodes"));
        assert!(lookup.candidates(&t, 0.5).is_empty());
    }

    #[test]
    fn a_weak_best_match_is_not_the_target() {
        // "giraffe" is none of the fake encoder's words: similar to nothing in the graph.
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .forward(&GoalInput::Text("giraffe".into()))
            .expect("looks up");
        assert!(!t.hits.is_empty(), "the query still ranks everything");
        assert_eq!(t.object_id, None);
        assert!(lookup.candidates(&t, 0.5).is_empty());
    }
}
