//! From what one step showed to the inputs of the transition (Eq. 7–8): which carriers were
//! seen close by with no candidate on them (`CR_observed`), what was seen on carriers (the
//! source of `CT_new`), and whether the explored carrier holds the target (`F_{t+1}`).
//!
//! The graph has already been adapted to the step's observations
//! ([`oon_crsg::Adapter`]); its report says which carriers were seen.

use glam::Vec2;
use oon_config::NavConfig;
use oon_crsg::{AdaptReport, Crsg};
use oon_embed::cosine;

use crate::policy::{Candidate, MdpState, StepOutcome};
use crate::target::Target;

/// Builds [`StepOutcome`]s.
pub struct StepJudge {
    cfg: NavConfig,
}

impl StepJudge {
    /// A judge with the σ1, σ2 and r of `cfg`.
    pub fn new(cfg: &NavConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// The verification score of a carried object against the target: the SBERT similarity
    /// of its captions to the target's reference (the image comparison joins it when there
    /// is one).
    pub fn score(&self, graph: &Crsg, object: u32, target: &Target) -> f32 {
        graph.object(object).map_or(f32::NEG_INFINITY, |o| {
            cosine(&o.text_feature, &target.reference)
        })
    }

    /// The outcome of a step that ended at `robot_in_world`, having explored `explored`
    /// (the carrier of an Explore, or the candidate's carrier of a Goto), in `graph` as
    /// adapted by `report`.
    pub fn forward(
        &self,
        graph: &Crsg,
        report: &AdaptReport,
        state: &MdpState,
        target: &Target,
        explored: u32,
        robot_in_world: Vec2,
    ) -> StepOutcome {
        let c = &self.cfg;
        let mut outcome = StepOutcome {
            robot_in_world,
            ..StepOutcome::default()
        };
        for &(_, carrier) in &report.matched_carriers {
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
            let near = node.bbox.center.truncate().distance(robot_in_world) <= c.observe_radius_m;
            if near && !holds_candidate && state.unexplored.contains(&carrier) {
                outcome.observed_without_candidates.insert(carrier);
            }
            outcome.seen.extend(carried);
        }
        outcome.found = graph
            .carried_by(explored)
            .map(|o| (o.id, self.score(graph, o.id, target)))
            .filter(|(_, s)| *s > c.success_score)
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
            .map(|(id, _)| id);
        outcome
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
            matched_carriers: vec![(0, 1), (1, 2), (2, 3)],
            ..AdaptReport::default()
        };
        let judge = StepJudge::new(&NavConfig::default());
        let o = judge.forward(&g, &report, &state, &target, 2, Vec2::ZERO);
        // 1 is near and holds only a book: observed. 2 holds a candidate (0.6 > σ1). 3 is far.
        assert_eq!(
            o.observed_without_candidates
                .into_iter()
                .collect::<Vec<_>>(),
            [1]
        );
        assert_eq!(o.seen.len(), 3);
        assert_eq!(o.found, None, "0.6 on the explored carrier 2 is below σ2");
        let o = judge.forward(&g, &report, &state, &target, 3, Vec2::new(7.5, 0.0));
        assert_eq!(o.found, Some(6));
        assert!(
            o.observed_without_candidates.is_empty(),
            "1 and 2 are far from x = 7.5; 3 holds the mug"
        );
    }
}
