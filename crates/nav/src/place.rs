//! Where a relational goal says its target is: "the pen on the side table", "the fork in the
//! kitchen". The relation is the goal's own word on where to look, so the search begins with
//! the carriers at that place ([`GoalPlace::carriers`]) before any other, and it also tells
//! which objects of the goal's kind are others ([`crate::target::OthersOfKind`]).
//!
//! A place holds for a carrier (and for an object, by its carrier and room) when, for every
//! anchor of the goal, the carrier's caption feature or one of its top captions — or, for
//! "in", "inside", "at" and "from", also its room's type as words — is within
//! `nav.relation_margin` of the best match any carrier (or room) of the graph has with the
//! anchor. The margin is relative, so "the counter top" picks the graph's counter tops
//! whatever their captions' colour and material words; a place the graph has nothing like
//! picks its nearest likeness, as the lookup would.

use std::collections::BTreeSet;

use oon_config::QueryConfig;
use oon_core::{EmbedError, Embedding, TextEncoder, cosine};
use oon_crsg::Crsg;
use oon_crsg::query::{ParsedQuery, is_on, room_features};

/// One anchor of the goal: its SBERT feature, whether a room can satisfy it, and the score a
/// carrier or room must reach.
#[derive(Debug, Clone, PartialEq)]
struct Anchor {
    feature: Embedding,
    by_room: bool,
    bar: f32,
}

/// The anchors of a relational goal, measured against one graph's carriers and rooms.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalPlace {
    anchors: Vec<Anchor>,
    /// Each carrier's caption feature and its top captions' features.
    carriers: Vec<(u32, Vec<Embedding>)>,
    /// Each room's type feature.
    rooms: Vec<(u32, Embedding)>,
}

impl GoalPlace {
    /// The place `text` names in `graph` (no anchors: no place). Carriers are described by
    /// their caption feature and their `top_captions` most frequent captions ("side table"
    /// beside "glass side table", which is only 0.75 from "the side table").
    pub fn new(
        text: &str,
        graph: &Crsg,
        encoder: &dyn TextEncoder,
        query: &QueryConfig,
        margin: f32,
        top_captions: usize,
    ) -> Result<Self, EmbedError> {
        let q = ParsedQuery::parse(text, &query.relation_words);
        if q.anchors.is_empty() {
            return Ok(Self::default());
        }
        let rooms = room_features(graph, encoder)?;
        let mut carriers: Vec<(u32, Vec<Embedding>)> = Vec::new();
        for c in graph.carriers() {
            let captions = c.top_captions(top_captions);
            let mut f = vec![c.text_feature.clone()];
            if !captions.is_empty() {
                f.extend(encoder.encode_batch(&captions)?);
            }
            carriers.push((c.id, f));
        }
        let mut place = Self {
            anchors: Vec::new(),
            carriers,
            rooms,
        };
        for (relation, anchor) in &q.anchors {
            let feature = encoder.encode(anchor)?;
            let by_room = !is_on(relation);
            let best_carrier = place
                .carriers
                .iter()
                .map(|(id, _)| place.carrier_score(&feature, *id))
                .fold(f32::NEG_INFINITY, f32::max);
            let best_room = if by_room {
                place
                    .rooms
                    .iter()
                    .map(|(_, f)| cosine(&feature, f))
                    .fold(f32::NEG_INFINITY, f32::max)
            } else {
                f32::NEG_INFINITY
            };
            place.anchors.push(Anchor {
                feature,
                by_room,
                bar: best_carrier.max(best_room) - margin,
            });
        }
        Ok(place)
    }

    /// Whether the goal names a place at all.
    pub fn is_empty(&self) -> bool {
        self.anchors.is_empty()
    }

    /// Whether the place holds for something on `carrier` in `room` (ids of the graph the
    /// place was measured in); never for no anchors.
    pub fn holds(&self, carrier: Option<u32>, room: Option<u32>) -> bool {
        !self.anchors.is_empty()
            && self.anchors.iter().all(|a| {
                let via_carrier =
                    carrier.map_or(f32::NEG_INFINITY, |c| self.carrier_score(&a.feature, c));
                let via_room = if a.by_room {
                    self.rooms
                        .iter()
                        .find(|(id, _)| Some(*id) == room)
                        .map_or(f32::NEG_INFINITY, |(_, f)| cosine(&a.feature, f))
                } else {
                    f32::NEG_INFINITY
                };
                via_carrier.max(via_room) >= a.bar
            })
    }

    /// The carriers of `graph` (the graph the place was measured in) at the place.
    pub fn carriers(&self, graph: &Crsg) -> BTreeSet<u32> {
        graph
            .carriers()
            .filter(|c| self.holds(Some(c.id), c.room))
            .map(|c| c.id)
            .collect()
    }

    /// The best of carrier `id`'s features against `anchor` (−∞ for a carrier the graph
    /// does not have).
    fn carrier_score(&self, anchor: &Embedding, id: u32) -> f32 {
        self.carriers
            .iter()
            .find(|(c, _)| *c == id)
            .map_or(f32::NEG_INFINITY, |(_, f)| {
                f.iter()
                    .map(|f| cosine(anchor, f))
                    .fold(f32::NEG_INFINITY, f32::max)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_crsg::RoomNode;

    /// The words these tests' phrases are made of.
    const WORDS: &[&str] = &[
        "side", "table", "counter", "top", "sofa", "kitchen", "bedroom", "living",
    ];
    const ENCODER: crate::test_nodes::FakeVocabularyEncoder =
        crate::test_nodes::FakeVocabularyEncoder(WORDS);

    /// Side tables 1 (living room) and 2 (bedroom), counter top 3 (kitchen), sofa 4 (living
    /// room), and a pen (5) on the sofa.
    fn graph() -> Crsg {
        let e = ENCODER;
        let mut g = Crsg::new("test");
        let mut add = |id: u32, caption: &str, room: u32, carrier: Option<u32>| {
            let f = e.encode(caption).unwrap_or_default();
            let mut n = crate::test_nodes::node(id, glam::Vec3::ZERO, glam::Vec3::ONE, f, carrier);
            n.captions[0].text = caption.into();
            n.room = Some(room);
            g.objects.push(n);
        };
        add(1, "wooden side table", 0, None);
        add(2, "side table", 1, None);
        add(3, "counter top", 2, None);
        add(4, "sofa", 0, None);
        add(5, "pen", 0, Some(4));
        g.rooms = [(0, "LivingRoom"), (1, "Bedroom"), (2, "Kitchen")]
            .into_iter()
            .map(|(id, t)| RoomNode {
                id,
                room_type: t.into(),
                polygon_in_world: Vec::new(),
                area_m2: 10.0,
            })
            .collect();
        g
    }

    fn place(text: &str) -> BTreeSet<u32> {
        let g = graph();
        GoalPlace::new(text, &g, &ENCODER, &QueryConfig::default(), 0.1, 3)
            .map(|p| p.carriers(&g))
            .unwrap_or_default()
    }

    #[test]
    fn a_carrier_anchor_names_every_carrier_of_its_kind_and_no_other() {
        assert_eq!(place("the pen on the side table"), BTreeSet::from([1, 2]));
        assert_eq!(place("the pen on the counter top"), BTreeSet::from([3]));
    }

    #[test]
    fn an_in_anchor_names_the_carriers_of_its_room_and_anchors_combine() {
        assert_eq!(place("the fork in the kitchen"), BTreeSet::from([3]));
        assert_eq!(place("the pen in the living room"), BTreeSet::from([1, 4]));
        assert_eq!(
            place("the pen on the side table in the bedroom"),
            BTreeSet::from([2])
        );
    }

    #[test]
    fn a_goal_without_a_relation_names_no_place() {
        let g = graph();
        let p = GoalPlace::new("the red pen", &g, &ENCODER, &QueryConfig::default(), 0.1, 3);
        assert!(p.as_ref().is_ok_and(GoalPlace::is_empty));
        assert!(p.is_ok_and(|p| p.carriers(&g).is_empty() && !p.holds(Some(1), Some(0))));
    }

    #[test]
    fn an_object_is_at_the_place_by_its_carrier_or_its_room() {
        let g = graph();
        let on = GoalPlace::new(
            "the pen on the sofa",
            &g,
            &ENCODER,
            &QueryConfig::default(),
            0.1,
            3,
        );
        assert!(on.as_ref().is_ok_and(|p| p.holds(Some(4), Some(1))));
        assert!(on.as_ref().is_ok_and(|p| !p.holds(Some(1), Some(0))));
        // "on" is never satisfied by a room.
        assert!(on.is_ok_and(|p| !p.holds(None, Some(0))));
        let room = GoalPlace::new(
            "the pen in the living room",
            &g,
            &ENCODER,
            &QueryConfig::default(),
            0.1,
            3,
        );
        assert!(room.is_ok_and(|p| p.holds(None, Some(0)) && !p.holds(Some(3), Some(2))));
    }
}
