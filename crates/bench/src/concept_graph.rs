//! The ConceptGraphs-style baseline of Table I (Gu et al., 2024): an object list — each map
//! object with its caption feature and 3D box — queried with the same parser as ours, its
//! relations answered from the boxes' geometry.
//!
//! What it has of the map: `graph.objects` (captions, `text_feature`, `bbox`), nothing else —
//! neither the carrier edges (`carrier`, `support`, `layer`) nor the room layer. A query is
//! split by [`ParsedQuery`] exactly as ours splits it; an object scores the SBERT cosine of
//! the target against its caption feature, times, for each anchor, the better of two
//! readings of the anchor (as ours takes the better of carrier and room):
//!
//! - **an object** ("on the dining table", "in the fridge"): the best caption match of the
//!   anchor among the objects whose box the object rests on or in — its box centre within
//!   `relation_m` of their box's footprint, its bottom between their bottom and top (each
//!   widened by `relation_m`);
//! - **a place** ("in the kitchen"; ConceptGraphs has no rooms): the mean match of the anchor
//!   with the caption features of the objects within `room_radius_m` (box centres, x–y) of the
//!   object, itself included — the room is where kitchen-like objects are, which is what a
//!   planner reading the object list's captions and positions has to go on.

use glam::Vec3;
use oon_config::QueryConfig;
use oon_core::{TextEncoder, cosine};
use oon_crsg::query::ParsedQuery;
use oon_crsg::{Crsg, CrsgError, ObjectNode};
use oon_sim::NavGrid;

/// The ConceptGraphs-style object-list query over one map.
pub struct ObjectListQuery<'a> {
    graph: &'a Crsg,
    encoder: &'a dyn TextEncoder,
    relation_words: Vec<String>,
    relation_m: f32,
    room_radius_m: f32,
}

impl<'a> ObjectListQuery<'a> {
    /// A query over `graph`'s objects, split at `cfg`'s relation words; `relation_m` and
    /// `room_radius_m` as in the module doc (`paper.baseline_relation_m`,
    /// `paper.baseline_room_radius_m`).
    pub fn new(
        graph: &'a Crsg,
        encoder: &'a dyn TextEncoder,
        cfg: &QueryConfig,
        relation_m: f32,
        room_radius_m: f32,
    ) -> Self {
        Self {
            graph,
            encoder,
            relation_words: cfg.relation_words.clone(),
            relation_m,
            room_radius_m,
        }
    }

    /// Every object with its score for `text`, best first (ties by id).
    pub fn ranked(&self, text: &str) -> Result<Vec<(u32, f32)>, CrsgError> {
        let q = ParsedQuery::parse(text, &self.relation_words);
        let target = self
            .encoder
            .encode(if q.target.is_empty() { text } else { &q.target })?;
        let anchors: Vec<Vec<f32>> = q
            .anchors
            .iter()
            .map(|(_, a)| self.encoder.encode(a))
            .collect::<Result<_, _>>()?;
        let objects = &self.graph.objects;
        let mut scored: Vec<(u32, f32)> = objects
            .iter()
            .map(|o| {
                let mut score = cosine(&target, &o.text_feature);
                for a in &anchors {
                    let as_object = objects
                        .iter()
                        .filter(|x| x.id != o.id && self.rests_on_or_in(o, x))
                        .map(|x| cosine(a, &x.text_feature))
                        .fold(0.0f32, f32::max);
                    let as_place = self.place_match(o, a);
                    score *= as_object.max(as_place).max(0.0);
                }
                (o.id, score)
            })
            .collect();
        scored.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        Ok(scored)
    }

    /// The best object for `text`, if the map has any.
    pub fn best(&self, text: &str) -> Result<Option<u32>, CrsgError> {
        Ok(self.ranked(text)?.first().map(|&(id, _)| id))
    }

    /// Whether `o` rests on or in `anchor` by their boxes: its centre within `relation_m` of
    /// the anchor's footprint, its bottom within the anchor's height span widened by
    /// `relation_m`.
    pub fn rests_on_or_in(&self, o: &ObjectNode, anchor: &ObjectNode) -> bool {
        let d = self.relation_m;
        let (bottom, _) = o.bbox.z_interval();
        let (a_bottom, a_top) = anchor.bbox.z_interval();
        bottom >= a_bottom - d
            && bottom <= a_top + d
            && NavGrid::footprint_distance(&anchor.bbox, o.bbox.center.truncate()) <= d
    }

    /// The mean match of `anchor` with the objects around `o` (within `room_radius_m`,
    /// itself included).
    fn place_match(&self, o: &ObjectNode, anchor: &[f32]) -> f32 {
        let at = flat(o.bbox.center);
        let (sum, n) = self
            .graph
            .objects
            .iter()
            .filter(|x| flat(x.bbox.center).distance(at) <= self.room_radius_m)
            .fold((0.0f32, 0usize), |(s, n), x| {
                (s + cosine(anchor, &x.text_feature), n + 1)
            });
        if n == 0 { 0.0 } else { sum / n as f32 }
    }
}

fn flat(p: Vec3) -> glam::Vec2 {
    p.truncate()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline_test_util::{FakeBagOfWordsEncoder, node};

    fn ask(g: &Crsg, text: &str, relation_m: f32) -> Option<u32> {
        ObjectListQuery::new(
            g,
            &FakeBagOfWordsEncoder,
            &QueryConfig::default(),
            relation_m,
            1.0,
        )
        .best(text)
        .expect("answers")
    }

    fn graph(nodes: Vec<ObjectNode>) -> Crsg {
        let mut g = Crsg::new("test");
        g.objects = nodes;
        g.objects.sort_by_key(|o| o.id);
        g
    }

    #[test]
    fn semantic_and_requirement_queries_match_captions() {
        let g = graph(vec![
            node(1, "book", Vec3::new(0.0, 0.0, 0.1), Vec3::splat(0.2)),
            node(2, "mug", Vec3::new(3.0, 0.0, 0.05), Vec3::splat(0.1)),
            node(3, "table", Vec3::new(6.0, 0.0, 0.4), Vec3::splat(0.8)),
        ]);
        assert_eq!(ask(&g, "a mug", 0.15), Some(2));
        assert_eq!(ask(&g, "a book", 0.15), Some(1));
        assert_eq!(ask(&g, "something to drink from", 0.15), Some(2));
        assert_eq!(ask(&Crsg::new("empty"), "a mug", 0.15), None);
    }

    #[test]
    fn instance_queries_match_attributes() {
        let g = graph(vec![
            node(1, "red mug", Vec3::new(0.0, 0.0, 0.05), Vec3::splat(0.1)),
            node(2, "black mug", Vec3::new(3.0, 0.0, 0.05), Vec3::splat(0.1)),
        ]);
        assert_eq!(ask(&g, "the black mug", 0.15), Some(2));
        assert_eq!(ask(&g, "the red mug", 0.15), Some(1));
    }

    #[test]
    fn on_means_resting_on_the_anchor_box_within_the_stated_distance() {
        // A table 0.75 m high; the right mug stands on it (id 5, the highest: a tie would
        // lose). Wrong mugs: on the floor beside it, hanging 1 m above it, and 0.2 m off its
        // edge at table height.
        let g = graph(vec![
            node(
                1,
                "table",
                Vec3::new(0.0, 0.0, 0.375),
                Vec3::new(1.0, 1.0, 0.75),
            ),
            node(2, "mug", Vec3::new(1.5, 0.0, 0.05), Vec3::splat(0.1)),
            node(3, "mug", Vec3::new(0.0, 0.0, 1.8), Vec3::splat(0.1)),
            node(4, "mug", Vec3::new(0.7, 0.0, 0.8), Vec3::splat(0.1)),
            node(5, "mug", Vec3::new(0.2, 0.1, 0.8), Vec3::splat(0.1)),
        ]);
        assert_eq!(ask(&g, "the mug on the table", 0.15), Some(5));
        // With a looser distance the mug 0.2 m off the edge counts as on it too (and wins the
        // tie by id): the distance is what decides.
        assert_eq!(ask(&g, "the mug on the table", 0.25), Some(4));
        assert!(g.objects.iter().all(|o| o.carrier.is_none()), "no edges");
    }

    #[test]
    fn in_a_carrier_means_inside_its_box() {
        // The right mug (3) is inside the fridge's box; the wrong one (2) stands by the stove
        // and has more kitchen around it, so only the box geometry tells them apart.
        let g = graph(vec![
            node(
                1,
                "fridge",
                Vec3::new(0.0, 0.0, 0.9),
                Vec3::new(0.8, 0.8, 1.8),
            ),
            node(2, "mug", Vec3::new(0.9, 0.0, 0.05), Vec3::splat(0.1)),
            node(3, "mug", Vec3::new(0.0, 0.1, 1.0), Vec3::splat(0.1)),
            node(
                4,
                "stove",
                Vec3::new(1.5, 0.0, 0.45),
                Vec3::new(0.6, 0.6, 0.9),
            ),
        ]);
        assert_eq!(ask(&g, "the mug in the fridge", 0.15), Some(3));
    }

    #[test]
    fn in_a_room_means_among_objects_of_that_room() {
        // No room layer: the right mug (3) stands among kitchen things, the wrong one (2)
        // among bedroom things, 5 m apart; neither rests on anything.
        let mut g = graph(vec![
            node(
                1,
                "stove",
                Vec3::new(0.6, 0.0, 0.45),
                Vec3::new(0.6, 0.6, 0.9),
            ),
            node(2, "mug", Vec3::new(5.0, 0.0, 0.05), Vec3::splat(0.1)),
            node(3, "mug", Vec3::new(0.0, 0.0, 0.05), Vec3::splat(0.1)),
            node(4, "bed", Vec3::new(5.0, 0.8, 0.3), Vec3::new(1.0, 1.0, 0.6)),
            node(
                5,
                "sink",
                Vec3::new(0.0, -0.6, 0.45),
                Vec3::new(0.6, 0.6, 0.9),
            ),
        ]);
        assert_eq!(ask(&g, "the mug in the kitchen", 0.15), Some(3));
        assert_eq!(ask(&g, "the mug in the bedroom", 0.15), Some(2));
        // A room layer the baseline must not read: it would say the opposite.
        g.rooms.push(oon_crsg::RoomNode {
            id: 0,
            room_type: "Kitchen".into(),
            polygon_in_world: Vec::new(),
            area_m2: 1.0,
        });
        g.objects[1].room = Some(0);
        assert_eq!(ask(&g, "the mug in the kitchen", 0.15), Some(3));
    }
}
