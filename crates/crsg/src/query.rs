//! Queries against the graph: text goals, relational goals, image goals.
//!
//! A text goal is split at relation words into a target and anchors: "the cup on the dining
//! table in the kitchen" → target "the cup", anchors "the dining table" and "the kitchen".
//! Each object scores the SBERT cosine of the target against its caption feature T_F; each
//! anchor multiplies that by its best match among the object's carrier (caption feature) and
//! the object's room (its type as words) — an "on" anchor by the carrier's alone: "the
//! statue on the bed" is not the one on the bedroom's dresser. The CRSG is what makes the anchors answerable.
//! Image goals rank objects by the cosine of a CLIP feature against their V_F.

use oon_config::QueryConfig;
use oon_core::{TextEncoder, cosine, names::type_phrase};

use crate::{Crsg, CrsgError, Layer, ObjectNode};

/// A text goal split into its target and anchors.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParsedQuery {
    /// What is sought: "the cup".
    pub target: String,
    /// What it relates to, in order: ("on", "the dining table"), ("in", "the kitchen").
    pub anchors: Vec<(String, String)>,
}

impl ParsedQuery {
    /// Splits `text` at the relation words (whole words, longest first at each position).
    /// A relation word with nothing after it stays part of the text ("something to drink
    /// from").
    pub fn parse(text: &str, relation_words: &[String]) -> Self {
        let words: Vec<&str> = text.split_whitespace().collect();
        let lower: Vec<String> = words.iter().map(|w| w.to_lowercase()).collect();
        let mut relations: Vec<Vec<&str>> = relation_words
            .iter()
            .map(|r| r.split_whitespace().collect())
            .collect();
        relations.sort_by_key(|r| std::cmp::Reverse(r.len()));
        let mut pieces: Vec<(Option<String>, Vec<&str>)> = vec![(None, Vec::new())];
        let mut i = 0;
        while i < words.len() {
            let hit = relations.iter().find(|r| {
                !r.is_empty()
                    && i + r.len() < words.len()
                    && r.iter().enumerate().all(|(k, w)| lower[i + k] == *w)
            });
            match hit {
                Some(r) if !pieces.last().is_some_and(|p| p.1.is_empty()) => {
                    pieces.push((Some(r.join(" ")), Vec::new()));
                    i += r.len();
                }
                _ => {
                    if let Some(p) = pieces.last_mut() {
                        p.1.push(words[i]);
                    }
                    i += 1;
                }
            }
        }
        let mut it = pieces.into_iter();
        let target = it.next().map(|p| p.1.join(" ")).unwrap_or_default();
        let anchors = it
            .filter(|p| !p.1.is_empty())
            .map(|(r, w)| (r.unwrap_or_default(), w.join(" ")))
            .collect();
        Self { target, anchors }
    }
}

/// Whether relation word `r` puts the object on a carrier ("on", "on top of"), which a room
/// cannot be.
pub fn is_on(r: &str) -> bool {
    matches!(r, "on" | "on top of")
}

/// Each room of `graph` with the SBERT feature of its type as words ("living room").
pub fn room_features(
    graph: &Crsg,
    encoder: &dyn TextEncoder,
) -> Result<Vec<(u32, Vec<f32>)>, oon_core::EmbedError> {
    if graph.rooms.is_empty() {
        return Ok(Vec::new());
    }
    let phrases: Vec<String> = graph
        .rooms
        .iter()
        .map(|r| type_phrase(&r.room_type))
        .collect();
    let refs: Vec<&str> = phrases.iter().map(String::as_str).collect();
    let f = encoder.encode_batch(&refs)?;
    Ok(graph.rooms.iter().map(|r| r.id).zip(f).collect())
}

pub use oon_core::trace::QueryHit;

/// Answers goals against one graph.
pub struct QueryEngine<'a> {
    graph: &'a Crsg,
    encoder: &'a dyn TextEncoder,
    cfg: QueryConfig,
}

impl<'a> QueryEngine<'a> {
    /// An engine over `graph`, encoding goals with `encoder`.
    pub fn new(graph: &'a Crsg, encoder: &'a dyn TextEncoder, cfg: &QueryConfig) -> Self {
        Self {
            graph,
            encoder,
            cfg: cfg.clone(),
        }
    }

    /// The best `top_k` objects for a text goal, best first (ties by id).
    pub fn text(&self, goal: &str) -> Result<Vec<QueryHit>, CrsgError> {
        let q = ParsedQuery::parse(goal, &self.cfg.relation_words);
        let target = self
            .encoder
            .encode(if q.target.is_empty() { goal } else { &q.target })?;
        // An "on" anchor is a carrier; any other ("in", "at", …) a carrier or a room.
        let anchors: Vec<(bool, Vec<f32>)> = q
            .anchors
            .iter()
            .map(|(r, a)| Ok((!is_on(r), self.encoder.encode(a)?)))
            .collect::<Result<_, CrsgError>>()?;
        let room_features = if anchors.is_empty() {
            Vec::new()
        } else {
            room_features(self.graph, self.encoder)?
        };
        let scored = self.candidates().map(|o| {
            let mut score = cosine(&target, &o.text_feature);
            for (by_room, a) in &anchors {
                let via_carrier = o
                    .carrier
                    .and_then(|c| self.graph.object(c))
                    .map_or(0.0, |c| cosine(a, &c.text_feature));
                let via_room = o
                    .room
                    .filter(|_| *by_room)
                    .and_then(|r| room_features.iter().find(|(id, _)| *id == r))
                    .map_or(0.0, |(_, f)| cosine(a, f));
                score *= via_carrier.max(via_room).max(0.0);
            }
            (o, score)
        });
        Ok(self.rank(scored))
    }

    /// The best `top_k` objects for a CLIP image feature, among objects that have one.
    pub fn image(&self, clip_feature: &[f32]) -> Vec<QueryHit> {
        let scored = self.candidates().filter_map(|o| {
            o.clip_feature
                .as_ref()
                .map(|v| (o, cosine(clip_feature, v)))
        });
        self.rank(scored)
    }

    fn candidates(&self) -> impl Iterator<Item = &'a ObjectNode> + 'a {
        self.graph.objects.iter().filter(|o| o.layer != Layer::Door)
    }

    fn rank(&self, scored: impl Iterator<Item = (&'a ObjectNode, f32)>) -> Vec<QueryHit> {
        let mut all: Vec<(&ObjectNode, f32)> = scored.collect();
        all.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.id.cmp(&b.0.id)));
        all.truncate(self.cfg.top_k);
        all.into_iter()
            .map(|(o, score)| {
                let carrier = o.carrier.and_then(|c| self.graph.object(c));
                let room = o.room.and_then(|r| self.graph.room(r));
                QueryHit {
                    object_id: o.id,
                    caption: o.caption().to_owned(),
                    carrier_id: carrier.map(|c| c.id),
                    carrier_caption: carrier.map(|c| c.caption().to_owned()),
                    room_id: room.map(|r| r.id),
                    room_type: room.map(|r| r.room_type.clone()),
                    score,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words() -> Vec<String> {
        QueryConfig::default().relation_words
    }

    /// A fake text encoder for this unit test only: image queries never call it.
    struct FakeUnusedEncoder;

    impl TextEncoder for FakeUnusedEncoder {
        fn dim(&self) -> usize {
            2
        }
        fn encode_batch(
            &self,
            _: &[&str],
        ) -> Result<Vec<oon_core::Embedding>, oon_core::EmbedError> {
            Err(oon_core::EmbedError::Tokenizer(
                "not used by image queries".into(),
            ))
        }
    }

    #[test]
    fn image_goals_rank_by_clip_feature_among_objects_that_have_one() {
        use crate::graph::test_node;
        use glam::Vec3;
        let mut g = Crsg::new("test");
        for (id, clip) in [
            (0, Some(vec![1.0, 0.0])),
            (1, None),
            (2, Some(vec![0.6, 0.8])),
            (3, Some(vec![0.0, 1.0])),
        ] {
            let mut n = test_node(id, Vec3::new(id as f32, 0.0, 0.5), Vec3::splat(0.2));
            n.clip_feature = clip;
            g.objects.push(n);
        }
        let engine = QueryEngine::new(&g, &FakeUnusedEncoder, &QueryConfig::default());
        let hits = engine.image(&[0.0, 1.0]);
        let ids: Vec<u32> = hits.iter().map(|h| h.object_id).collect();
        assert_eq!(ids, [3, 2, 0], "object 1 has no CLIP feature");
        assert!((hits[0].score - 1.0).abs() < 1e-6 && (hits[1].score - 0.8).abs() < 1e-6);
        assert!(engine.text("a cup").is_err(), "encoder errors surface");
    }

    #[test]
    fn splits_relational_goals() {
        let q = ParsedQuery::parse("the cup on the dining table in the kitchen", &words());
        assert_eq!(q.target, "the cup");
        assert_eq!(
            q.anchors,
            [
                ("on".to_owned(), "the dining table".to_owned()),
                ("in".to_owned(), "the kitchen".to_owned())
            ]
        );
        let q = ParsedQuery::parse("a book on top of the bed", &words());
        assert_eq!(q.anchors, [("on top of".to_owned(), "the bed".to_owned())]);
        let q = ParsedQuery::parse("something to drink from", &words());
        assert_eq!(q.target, "something to drink from");
        assert!(q.anchors.is_empty());
        let q = ParsedQuery::parse("black cup", &words());
        assert_eq!((q.target.as_str(), q.anchors.len()), ("black cup", 0));
    }

    /// A fake text encoder for this unit test only: an axis per word of "statue", "bed",
    /// "dresser", "gray" and one for every other word; "bedroom" is mostly "bed".
    struct FakeWordEncoder;

    impl TextEncoder for FakeWordEncoder {
        fn dim(&self) -> usize {
            6
        }
        fn encode_batch(
            &self,
            texts: &[&str],
        ) -> Result<Vec<oon_core::Embedding>, oon_core::EmbedError> {
            Ok(texts
                .iter()
                .map(|t| {
                    let mut v = vec![0.0f32; 6];
                    for w in t.split_whitespace() {
                        match w {
                            "statue" => v[0] += 1.0,
                            "bed" => v[1] += 1.0,
                            "bedroom" => {
                                v[1] += 0.9;
                                v[4] += 0.44;
                            }
                            "dresser" => v[2] += 1.0,
                            "gray" => v[3] += 1.0,
                            _ => v[5] += 1.0,
                        }
                    }
                    oon_core::normalize(&mut v);
                    v
                })
                .collect())
        }
    }

    #[test]
    fn an_on_anchor_is_the_carrier_not_the_room() {
        use crate::graph::test_node;
        use glam::Vec3;
        let f = |t: &str| FakeWordEncoder.encode(t).expect("encodes");
        let mut g = Crsg::new("test");
        g.rooms.push(crate::RoomNode {
            id: 0,
            room_type: "Bedroom".to_owned(),
            polygon_in_world: Vec::new(),
            area_m2: 12.0,
        });
        for (id, caption, carrier) in [
            (1, "bed", None),
            (2, "dresser", None),
            (3, "gray statue", Some(1)),
            (4, "statue", Some(2)),
        ] {
            let mut n = test_node(id, Vec3::new(id as f32, 0.0, 0.5), Vec3::splat(0.2));
            n.captions = vec![oon_mapping::CaptionCount {
                text: caption.to_owned(),
                count: 1,
            }];
            n.text_feature = f(caption);
            n.carrier = carrier;
            n.room = Some(0);
            g.objects.push(n);
        }
        let engine = QueryEngine::new(&g, &FakeWordEncoder, &QueryConfig::default());
        // The dresser's statue is in the bedroom, and "bedroom" is close to "bed": by the
        // room it would outrank the bed's, whose caption is further from "the statue".
        let best = |goal: &str| engine.text(goal).expect("answers")[0].object_id;
        assert_eq!(best("the statue on the bed"), 3);
        assert_eq!(best("the statue in the bed"), 4, "\"in\" may be the room");
    }
}
