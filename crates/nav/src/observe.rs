//! From what one step showed to the inputs of the transition (Eq. 7–8): which carriers were
//! seen close by with no candidate on them (`CR_observed`), what was seen on carriers (the
//! source of `CT_new`), and whether the explored carrier holds the target (`F_{t+1}`).
//!
//! The graph has already been adapted to each observation ([`oon_crsg::Adapter`]); its
//! report says which carriers were seen. Observations are folded in one at a time
//! ([`StepJudge::observe`]); at the end of the step [`StepJudge::best`] of
//! [`StepJudge::verification_scores`] decides `F_{t+1}`.

use glam::Vec2;
use oon_config::NavConfig;
use oon_core::{EmbedError, TextEncoder, cosine};
use oon_crsg::{AdaptReport, Crsg};

use crate::policy::{Candidate, MdpState, StepOutcome};
use crate::target::{GoalWords, Target};
use crate::verify::Verification;

/// Builds [`StepOutcome`]s.
pub struct StepJudge {
    cfg: NavConfig,
}

impl StepJudge {
    /// A judge with the σ1, σ2 and r of `cfg`.
    pub fn new(cfg: &NavConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// The text check of a carried object against the target: the SBERT similarity of its
    /// captions to the target's reference.
    pub fn score(&self, graph: &Crsg, object: u32, target: &Target) -> f32 {
        graph.object(object).map_or(f32::NEG_INFINITY, |o| {
            cosine(&o.text_feature, &target.reference)
        })
    }

    /// Folds one observation into `outcome`: the graph was just adapted to it (`report`),
    /// the camera stood at `camera_in_world`. Carriers it saw within r that hold no
    /// candidate join `CR_observed`; what it saw on carriers joins `seen` (once per object);
    /// objects it removed from the graph join `gone`.
    pub fn observe(
        &self,
        graph: &Crsg,
        report: &AdaptReport,
        state: &MdpState,
        target: &Target,
        camera_in_world: Vec2,
        outcome: &mut StepOutcome,
    ) {
        let c = &self.cfg;
        outcome.gone.extend(report.removed.iter().map(|r| r.0));
        for &carrier in &report.seen_carriers {
            let Some(node) = graph.object(carrier) else {
                continue;
            };
            let carried: Vec<Candidate> = graph
                .carried_by(carrier)
                .map(|o| Candidate {
                    object: o.id,
                    carrier,
                    similarity: cosine(&o.text_feature, &target.reference),
                    mean_depth_m: o.mean_depth_m,
                })
                .collect();
            let holds_candidate = carried
                .iter()
                .any(|k| k.similarity > c.candidate_similarity);
            let near = node.bbox.center.truncate().distance(camera_in_world) <= c.observe_radius_m;
            if near && !holds_candidate && state.unexplored.contains(&carrier) {
                outcome.observed_without_candidates.insert(carrier);
            }
            for k in carried {
                match outcome.seen.iter_mut().find(|s| s.object == k.object) {
                    Some(s) => *s = k,
                    None => outcome.seen.push(k),
                }
            }
        }
    }

    /// The text check of verification: how well `object` fits the goal's own `words` — the
    /// best SBERT similarity to them of the object's feature and of its `top` most frequent
    /// captions, each encoded by `encoder` — or its similarity to the target's reference
    /// when the goal has no words. A captioner names an object's category beside its full
    /// description ("bottle" beside "black glass bottle", which is only 0.73 from "bottle"
    /// with MiniLM), and a goal may name only the category ("the bottle in the bedroom", "a
    /// bottle").
    pub fn text_check(
        &self,
        graph: &Crsg,
        object: u32,
        target: &Target,
        words: &GoalWords,
        encoder: &dyn TextEncoder,
        top: usize,
    ) -> Result<f32, EmbedError> {
        let Some(o) = graph.object(object) else {
            return Ok(f32::NEG_INFINITY);
        };
        if words.object.is_empty() {
            return Ok(self.score(graph, object, target));
        }
        words.similarity(o, encoder, top)
    }

    /// The verification scores of the objects `checked` this step (id and image-check
    /// score, if any) that are carried by `explored`: [`StepJudge::text_check`] and the
    /// image check combined by `mode`.
    #[allow(clippy::too_many_arguments)]
    pub fn verification_scores(
        &self,
        graph: &Crsg,
        explored: u32,
        checked: &[(u32, Option<f32>)],
        target: &Target,
        words: &GoalWords,
        mode: Verification,
        encoder: &dyn TextEncoder,
        top: usize,
    ) -> Result<Vec<(u32, f32)>, EmbedError> {
        carried_by(graph, explored, checked)
            .map(|&(id, image)| {
                let text = self.text_check(graph, id, target, words, encoder, top)?;
                Ok((id, mode.score(text, image)))
            })
            .collect()
    }

    /// `F_{t+1}` from verification scores: the object of highest score above σ2, with it.
    pub fn best(&self, scores: &[(u32, f32)]) -> Option<(u32, f32)> {
        scores
            .iter()
            .copied()
            .filter(|(_, s)| *s > self.cfg.success_score)
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    }
}

/// The objects of `checked` (id, image score) that `explored` carries in `graph`.
fn carried_by<'c>(
    graph: &Crsg,
    explored: u32,
    checked: &'c [(u32, Option<f32>)],
) -> impl Iterator<Item = &'c (u32, Option<f32>)> {
    checked.iter().filter(move |(id, _)| {
        graph
            .object(*id)
            .is_some_and(|o| o.carrier == Some(explored))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::StepOutcome;
    use crate::target::LookupPath;
    use oon_crsg::ObjectNode;

    fn node(id: u32, x: f32, feature: [f32; 2], carrier: Option<u32>) -> ObjectNode {
        let mut n = crate::test_nodes::node(
            id,
            glam::Vec3::new(x, 0.0, 0.5),
            glam::Vec3::splat(0.5),
            feature.to_vec(),
            carrier,
        );
        n.mean_depth_m = 2.0;
        n
    }

    #[test]
    fn near_empty_carriers_are_observed_and_the_target_on_the_explored_one_is_found() {
        let mut g = Crsg::new("test");
        // Carriers 1 (x = 1), 2 (x = 1.5), 3 (x = 8); a book on 1, a mug-like thing on 2,
        // the mug itself on 3.
        g.objects = vec![
            node(1, 1.0, [0.0, 1.0], None),
            node(2, 1.5, [0.0, 1.0], None),
            node(3, 8.0, [0.0, 1.0], None),
            node(4, 1.0, [0.0, 1.0], Some(1)),
            node(5, 1.5, [0.6, 0.8], Some(2)),
            node(6, 8.0, [1.0, 0.0], Some(3)),
        ];
        let target = Target {
            object_id: Some(6),
            reference: vec![1.0, 0.0],
            path: LookupPath::Text,
            hits: Vec::new(),
        };
        let state = MdpState::initial(Vec2::ZERO, [1, 2, 3], Vec::new());
        let report = AdaptReport {
            matched_carriers: (0..3)
                .map(|i| oon_crsg::CarrierMatch {
                    observed: i,
                    carrier: i as u32 + 1,
                })
                .collect(),
            seen_carriers: vec![1, 2, 3],
            ..AdaptReport::default()
        };
        let judge = StepJudge::new(&NavConfig::default());
        // `F_{t+1}` as the navigator takes it: the best of the verification scores.
        let no_words = GoalWords::default();
        let enc = crate::test_nodes::FakeEncoder;
        let verify = |explored, checked: &[(u32, Option<f32>)], mode| {
            let scores = judge
                .verification_scores(&g, explored, checked, &target, &no_words, mode, &enc, 3)
                .expect("scores");
            judge.best(&scores)
        };
        let mut o = StepOutcome::default();
        judge.observe(&g, &report, &state, &target, Vec2::ZERO, &mut o);
        // 1 is near and holds only a book: observed. 2 holds a candidate (0.6 > σ1). 3 is far.
        assert_eq!(
            o.observed_without_candidates
                .iter()
                .copied()
                .collect::<Vec<_>>(),
            [1]
        );
        assert_eq!(o.seen.len(), 3);
        // Seen again: not listed twice.
        judge.observe(&g, &report, &state, &target, Vec2::ZERO, &mut o);
        assert_eq!(o.seen.len(), 3);
        let checked = [(4, None), (5, None), (6, None)];
        let text = Verification::TextOnly;
        assert_eq!(
            verify(2, &checked, text),
            None,
            "0.6 on the explored carrier 2 is below σ2"
        );
        assert_eq!(verify(3, &checked, text), Some((6, 1.0)));
        assert_eq!(
            verify(3, &[(4, None), (5, None)], text),
            None,
            "the mug was not seen this step"
        );
        // The colour check says the mug on 3 is the wrong colour: combined min(1, 0.1).
        let combined = Verification::Combined;
        assert_eq!(verify(3, &[(6, Some(0.1))], combined), None);
        assert_eq!(verify(3, &[(6, Some(0.9))], combined), Some((6, 0.9)));
        // The goal's words ("mug": "a mug", "the mug on the table") go by the best of the
        // object's feature and captions: the thing on 2 (0.6 by its feature) was also
        // captioned the category itself.
        let mut g2 = g.clone();
        let k = g2.objects.iter().position(|o| o.id == 5).expect("node 5");
        g2.objects[k].captions = vec![
            oon_mapping::CaptionCount {
                text: "red mug".to_owned(),
                count: 2,
            },
            oon_mapping::CaptionCount {
                text: "mug".to_owned(),
                count: 1,
            },
        ];
        let mug = GoalWords::new(
            &crate::target::GoalInput::Text("the mug on the table".into()),
            "the mug on the table",
            &enc,
            &oon_config::QueryConfig::default().relation_words,
        )
        .expect("encodes");
        assert_eq!(mug.object, [enc.encode("mug").expect("encodes")]);
        let check = |g: &Crsg, words: &GoalWords| {
            judge
                .text_check(g, 5, &target, words, &enc, 3)
                .expect("scores")
        };
        let (by_feature, by_captions) = (check(&g, &mug), check(&g2, &mug));
        assert!(
            by_feature < 0.75 && (by_captions - 1.0).abs() < 1e-5,
            "{by_feature} {by_captions}"
        );
        // Without words, the target's reference (the mug on 3) decides.
        assert!((check(&g2, &no_words) - 0.6).abs() < 1e-5);
        let scores = judge
            .verification_scores(
                &g2,
                2,
                &[(4, None), (5, None)],
                &target,
                &mug,
                text,
                &enc,
                3,
            )
            .expect("scores");
        assert_eq!(judge.best(&scores).map(|f| f.0), Some(5));
        let mut far = StepOutcome::default();
        judge.observe(&g, &report, &state, &target, Vec2::new(7.5, 0.0), &mut far);
        assert!(
            far.observed_without_candidates.is_empty(),
            "1 and 2 are far from x = 7.5; 3 holds the mug"
        );
    }

    #[test]
    fn verification_goes_by_the_goals_words_not_by_a_wrong_lookup() {
        // The scan's graph held no red mug, so "the red mug" was looked up as the red book
        // (they share "red"); the red mug and the red book now both lie on table 1.
        let enc = crate::test_nodes::FakeEncoder;
        let f = |t: &str| enc.encode(t).expect("encodes");
        let mut g = Crsg::new("test");
        g.objects = vec![
            node(1, 1.0, [0.0, 1.0], None),
            crate::test_nodes::node(
                2,
                glam::Vec3::ZERO,
                glam::Vec3::splat(0.1),
                f("red mug"),
                Some(1),
            ),
            crate::test_nodes::node(
                3,
                glam::Vec3::ZERO,
                glam::Vec3::splat(0.1),
                f("red book"),
                Some(1),
            ),
        ];
        g.objects[1].captions[0].text = "red mug".to_owned();
        g.objects[2].captions[0].text = "red book".to_owned();
        let target = Target {
            object_id: Some(3),
            reference: f("red book"),
            path: LookupPath::Text,
            hits: Vec::new(),
        };
        let words = GoalWords::new(
            &crate::target::GoalInput::Text("the red mug".into()),
            "the red mug",
            &enc,
            &oon_config::QueryConfig::default().relation_words,
        )
        .expect("encodes");
        let judge = StepJudge::new(&NavConfig::default());
        let found = |words: &GoalWords| {
            let scores = judge
                .verification_scores(
                    &g,
                    1,
                    &[(2, None), (3, None)],
                    &target,
                    words,
                    Verification::TextOnly,
                    &enc,
                    3,
                )
                .expect("scores");
            judge.best(&scores).map(|b| b.0)
        };
        assert_eq!(found(&words), Some(2), "the mug the goal names");
        // Measured against the lookup's node, the wrong object would pass and the target not.
        assert_eq!(found(&GoalWords::default()), Some(3));
    }
}
