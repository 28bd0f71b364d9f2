//! The fixed-policy MDP of the paper (Sec. III-C): state `S_t = (L_t, CR_t, CT_t, F_t)`,
//! actions Stop / Explore(cr) / Goto(ct), the policy π and the transitions of Eq. 7–8.
//!
//! Pure: path lengths come from a [`PathLengths`] (a planner over the occupancy grid) and the
//! commonsense choice of a carrier from a [`CarrierPicker`]; nothing here moves a robot.
//!
//! π, given `S_t`:
//! 1. `F_t = 1` or `CR_t = ∅` → Stop.
//! 2. `CT_t ≠ ∅` → Goto the reachable candidate of highest
//!    `P_R = ω1·ss·exp(−α·d̃) / (1 + ω2·d)` (Eq. 6; `d` the planned path length).
//! 3. otherwise → Explore the unexplored carrier the commonsense picker names; if it names
//!    none, or one that is not an unexplored reachable carrier, the nearest reachable one.
//!
//! Candidates and carriers no path reaches are set aside (reported, never chosen); when
//! nothing reachable is left the policy stops.

use std::collections::BTreeSet;

use glam::Vec2;
use oon_config::NavConfig;
pub use oon_core::protocol::{Action, Candidate};
pub use oon_core::trace::Reason;

/// The MDP state `S_t`.
#[derive(Debug, Clone, PartialEq)]
pub struct MdpState {
    /// `L_t`: where the robot is, world x–y.
    pub robot_in_world: Vec2,
    /// `CR_t`: the unexplored carriers.
    pub unexplored: BTreeSet<u32>,
    /// `CT_t`: the candidates on unexplored carriers.
    pub candidates: Vec<Candidate>,
    /// `F_t`: the object found to be the target, if any.
    pub found: Option<u32>,
    /// Candidates already visited (Goto) and not found to be the target: they do not become
    /// candidates again this goal (a carrier kept unexplored for inspection still lists
    /// them, and seeing it again would bring them back).
    pub visited: BTreeSet<u32>,
}

impl MdpState {
    /// `S_0`: the robot at `robot_in_world`, every carrier unexplored, the target lookup's
    /// candidates (those on carriers) as `CT_0`.
    pub fn initial(
        robot_in_world: Vec2,
        carriers: impl IntoIterator<Item = u32>,
        candidates: Vec<Candidate>,
    ) -> Self {
        let unexplored: BTreeSet<u32> = carriers.into_iter().collect();
        let candidates = candidates
            .into_iter()
            .filter(|c| unexplored.contains(&c.carrier))
            .collect();
        Self {
            robot_in_world,
            unexplored,
            candidates,
            found: None,
            visited: BTreeSet::new(),
        }
    }
}

/// A candidate with its planned path length and priority.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranked {
    /// The candidate.
    pub candidate: Candidate,
    /// `d`: planned path length from the robot, metres.
    pub path_m: f32,
    /// `P_R` of Eq. 6.
    pub priority: f32,
}

/// One decision of the policy, with everything that went into it (for the trace).
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The action.
    pub action: Action,
    /// Why.
    pub reason: Reason,
    /// The reachable candidates, highest priority first.
    pub ranked: Vec<Ranked>,
    /// Candidates and carriers set aside because no path reaches them (object / carrier ids).
    pub unreachable: Vec<u32>,
}

/// Planned path lengths from a point to an object (its nearest reachable approach).
pub trait PathLengths {
    /// The length of the shortest path from `from` to within reach of `object`, metres, or
    /// `None` when no path reaches it.
    fn path_length_m(&self, from: Vec2, object: u32) -> Option<f32>;
}

/// The commonsense choice of rule 3: which unexplored carrier most likely holds the target.
pub trait CarrierPicker {
    /// One of `carriers` (ids), or `None` when it cannot say. Anything else it answers is
    /// treated as no answer.
    fn pick(&mut self, carriers: &[u32]) -> Option<u32>;
}

/// What the robot learned while carrying out an action: the inputs of Eq. 7–8.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepOutcome {
    /// Where it ended up, world x–y.
    pub robot_in_world: Vec2,
    /// `CR_observed`: carriers seen within `r` on the way holding no candidate.
    pub observed_without_candidates: BTreeSet<u32>,
    /// Objects seen on carriers on the way, with their similarity to the target; those above
    /// σ1 on unexplored carriers are `CT_new`.
    pub seen: Vec<Candidate>,
    /// The carried object whose verification score exceeded σ2, if any (`F_{t+1} = 1`).
    pub found: Option<u32>,
    /// Objects the adaptation removed from the graph on the way (seen not to be where the
    /// graph had them): candidates among them leave `CT_t`.
    pub gone: BTreeSet<u32>,
    /// The explored carrier when it stays unexplored: it was not inspected yet
    /// ([`crate::inspect::Inspection`]), so the robot comes back to see the rest of it.
    pub revisit: Option<u32>,
}

/// The policy π and the transitions.
pub struct Policy {
    cfg: NavConfig,
}

impl Policy {
    /// The policy with these parameters.
    pub fn new(cfg: &NavConfig) -> Self {
        Self { cfg: cfg.clone() }
    }

    /// `P_R` of Eq. 6 for similarity `ss`, mean seen depth `d̃` and path length `d`.
    pub fn priority(&self, similarity: f32, mean_depth_m: f32, path_m: f32) -> f32 {
        let c = &self.cfg;
        c.omega1 * similarity * (-c.alpha * mean_depth_m).exp() / (1.0 + c.omega2 * path_m)
    }

    /// `a_t = π(S_t)`.
    pub fn act(
        &self,
        s: &MdpState,
        paths: &dyn PathLengths,
        picker: &mut dyn CarrierPicker,
    ) -> Decision {
        let stop = |reason, unreachable| Decision {
            action: Action::Stop,
            reason,
            ranked: Vec::new(),
            unreachable,
        };
        if s.found.is_some() {
            return stop(Reason::Found, Vec::new());
        }
        if s.unexplored.is_empty() {
            return stop(Reason::NothingLeft, Vec::new());
        }
        let mut unreachable = Vec::new();
        let mut ranked: Vec<Ranked> = Vec::new();
        for c in &s.candidates {
            match paths.path_length_m(s.robot_in_world, c.object) {
                Some(d) => ranked.push(Ranked {
                    candidate: *c,
                    path_m: d,
                    priority: self.priority(c.similarity, c.mean_depth_m, d),
                }),
                None => unreachable.push(c.object),
            }
        }
        // Highest priority first; ties to the lower object id, so decisions are reproducible.
        ranked.sort_by(|a, b| {
            b.priority
                .total_cmp(&a.priority)
                .then(a.candidate.object.cmp(&b.candidate.object))
        });
        if let Some(best) = ranked.first() {
            return Decision {
                action: Action::Goto(best.candidate),
                reason: Reason::HighestPriority,
                ranked,
                unreachable,
            };
        }
        let mut reachable: Vec<(u32, f32)> = Vec::new();
        for &cr in &s.unexplored {
            match paths.path_length_m(s.robot_in_world, cr) {
                Some(d) => reachable.push((cr, d)),
                None => unreachable.push(cr),
            }
        }
        if reachable.is_empty() {
            return stop(Reason::NothingReachable, unreachable);
        }
        let ids: Vec<u32> = reachable.iter().map(|r| r.0).collect();
        let (carrier, reason) = match picker.pick(&ids) {
            Some(k) if ids.contains(&k) => (k, Reason::Commonsense),
            _ => {
                let nearest = reachable
                    .iter()
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
                    .map_or(ids[0], |r| r.0);
                (nearest, Reason::NearestFallback)
            }
        };
        Decision {
            action: Action::Explore(carrier),
            reason,
            ranked,
            unreachable,
        }
    }

    /// `S_{t+1}` after `action` with what was learned on the way (Eq. 7 for Explore, Eq. 8
    /// for Goto). `CR_observed` leaves `CR`, but for a carrier the step also saw a candidate
    /// on (in another frame); `CT_t*` drops the candidates carried by it; `CT_new` are the
    /// objects seen above σ1 on carriers still unexplored; a Goto removes the candidate and
    /// its carrier `cr1`. As `CT_t` holds candidates on unexplored carriers only, candidates
    /// on the explored carrier leave with it; so do candidates the graph no longer holds.
    pub fn transition(&self, s: &MdpState, action: &Action, outcome: &StepOutcome) -> MdpState {
        let Some(explored) = action.explored_carrier() else {
            return s.clone();
        };
        let mut unexplored = s.unexplored.clone();
        if outcome.revisit != Some(explored) {
            unexplored.remove(&explored);
        }
        // A carrier the step saw a candidate on is not one holding none, whichever of the
        // step's frames saw it first: a small thing on it may show only in a later frame of
        // the visit (once its detections are pooled), after a frame that saw the carrier bare.
        let showed_candidate = |cr: u32| {
            outcome.seen.iter().any(|c| {
                c.carrier == cr
                    && c.similarity > self.cfg.candidate_similarity
                    && !outcome.gone.contains(&c.object)
            })
        };
        for &cr in &outcome.observed_without_candidates {
            if !showed_candidate(cr) {
                unexplored.remove(&cr);
            }
        }
        let mut candidates: Vec<Candidate> = s
            .candidates
            .iter()
            .copied()
            .filter(|c| unexplored.contains(&c.carrier))
            .filter(|c| !matches!(action, Action::Goto(ct) if ct.object == c.object))
            .filter(|c| !outcome.gone.contains(&c.object))
            .collect();
        let mut visited = s.visited.clone();
        if let Action::Goto(ct) = action {
            visited.insert(ct.object);
        }
        for c in &outcome.seen {
            if c.similarity > self.cfg.candidate_similarity
                && unexplored.contains(&c.carrier)
                && !visited.contains(&c.object)
                && !candidates.iter().any(|k| k.object == c.object)
            {
                candidates.push(*c);
            }
        }
        MdpState {
            robot_in_world: outcome.robot_in_world,
            unexplored,
            candidates,
            found: outcome.found,
            visited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    /// A fake planner for these unit tests: straight-line distances to objects placed on a
    /// line; objects without a place are unreachable.
    struct FakePaths(BTreeMap<u32, f32>);
    impl PathLengths for FakePaths {
        fn path_length_m(&self, from: Vec2, object: u32) -> Option<f32> {
            self.0.get(&object).map(|x| (x - from.x).abs())
        }
    }

    /// A fake commonsense picker for these unit tests: always answers `self.0`.
    struct FakePicker(Option<u32>);
    impl CarrierPicker for FakePicker {
        fn pick(&mut self, _: &[u32]) -> Option<u32> {
            self.0
        }
    }

    fn cand(object: u32, carrier: u32, similarity: f32, mean_depth_m: f32) -> Candidate {
        Candidate {
            object,
            carrier,
            similarity,
            mean_depth_m,
        }
    }

    fn policy() -> Policy {
        Policy::new(&NavConfig::default())
    }

    /// Carriers 1, 2, 3 at x = 2, 5, 9; objects 11, 12 on 1, 21 on 2, 31 on 3 next to them.
    fn paths() -> FakePaths {
        FakePaths(BTreeMap::from([
            (1, 2.0),
            (2, 5.0),
            (3, 9.0),
            (11, 2.0),
            (12, 2.1),
            (21, 5.0),
            (31, 9.0),
        ]))
    }

    fn state(candidates: Vec<Candidate>) -> MdpState {
        MdpState::initial(Vec2::ZERO, [1, 2, 3], candidates)
    }

    #[test]
    fn eq6_priority() {
        let p = policy();
        let expected = 3.0 * 0.8 * (-0.1f32 * 2.0).exp() / (1.0 + 4.0);
        assert!((p.priority(0.8, 2.0, 4.0) - expected).abs() < 1e-6);
        assert!(
            p.priority(0.8, 2.0, 1.0) > p.priority(0.8, 2.0, 4.0),
            "nearer is better"
        );
        assert!(
            p.priority(0.8, 1.0, 4.0) > p.priority(0.8, 3.0, 4.0),
            "seen closer is surer"
        );
        assert!(p.priority(0.9, 2.0, 4.0) > p.priority(0.8, 2.0, 4.0));
    }

    #[test]
    fn rule_1_stops_when_found_or_nothing_is_left() {
        let mut s = state(vec![cand(21, 2, 0.9, 1.0)]);
        s.found = Some(21);
        let d = policy().act(&s, &paths(), &mut FakePicker(None));
        assert_eq!((d.action, d.reason), (Action::Stop, Reason::Found));
        let empty = MdpState::initial(Vec2::ZERO, [], vec![cand(21, 2, 0.9, 1.0)]);
        assert!(
            empty.candidates.is_empty(),
            "CT holds candidates on unexplored carriers only"
        );
        let d = policy().act(&empty, &paths(), &mut FakePicker(Some(1)));
        assert_eq!((d.action, d.reason), (Action::Stop, Reason::NothingLeft));
    }

    #[test]
    fn rule_2_goes_to_the_highest_priority_candidate() {
        // 21 is more similar but 3 m farther: P_R(11) = 3·0.7·e^-0.1/3 = 0.633,
        // P_R(21) = 3·0.9·e^-0.1/6 = 0.407.
        let s = state(vec![cand(21, 2, 0.9, 1.0), cand(11, 1, 0.7, 1.0)]);
        let d = policy().act(&s, &paths(), &mut FakePicker(Some(3)));
        assert_eq!(d.action, Action::Goto(cand(11, 1, 0.7, 1.0)));
        assert_eq!(d.reason, Reason::HighestPriority);
        assert_eq!(d.ranked.len(), 2);
        assert!(d.ranked[0].priority > d.ranked[1].priority);
        assert_eq!(d.ranked[1].path_m, 5.0);
        // Seen from far away, the same similarity counts for less.
        let s = state(vec![cand(21, 2, 0.9, 1.0), cand(11, 1, 0.7, 40.0)]);
        let d = policy().act(&s, &paths(), &mut FakePicker(None));
        assert_eq!(d.action, Action::Goto(cand(21, 2, 0.9, 1.0)));
    }

    #[test]
    fn rule_2_sets_unreachable_candidates_aside() {
        let s = state(vec![cand(99, 2, 0.99, 1.0), cand(21, 2, 0.6, 1.0)]);
        let d = policy().act(&s, &paths(), &mut FakePicker(None));
        assert_eq!(d.action, Action::Goto(cand(21, 2, 0.6, 1.0)));
        assert_eq!(d.unreachable, [99]);
        // Only unreachable candidates: rule 3 takes over.
        let s = state(vec![cand(99, 2, 0.99, 1.0)]);
        let d = policy().act(&s, &paths(), &mut FakePicker(Some(3)));
        assert_eq!(
            (d.action, d.reason),
            (Action::Explore(3), Reason::Commonsense)
        );
    }

    #[test]
    fn rule_3_explores_the_commonsense_carrier_or_the_nearest() {
        let s = state(Vec::new());
        let d = policy().act(&s, &paths(), &mut FakePicker(Some(3)));
        assert_eq!(
            (d.action, d.reason),
            (Action::Explore(3), Reason::Commonsense)
        );
        // An answer naming no unexplored carrier, or none at all: the nearest.
        for answer in [Some(77), None] {
            let d = policy().act(&s, &paths(), &mut FakePicker(answer));
            assert_eq!(
                (d.action, d.reason),
                (Action::Explore(1), Reason::NearestFallback)
            );
        }
        // An unreachable carrier is never offered nor taken.
        let mut s = state(Vec::new());
        s.unexplored.insert(8);
        let d = policy().act(&s, &paths(), &mut FakePicker(Some(8)));
        assert_eq!(d.action, Action::Explore(1));
        assert_eq!(d.unreachable, [8]);
        let only_far = MdpState::initial(Vec2::ZERO, [8], Vec::new());
        let d = policy().act(&only_far, &paths(), &mut FakePicker(Some(8)));
        assert_eq!(
            (d.action, d.reason),
            (Action::Stop, Reason::NothingReachable)
        );
    }

    #[test]
    fn eq7_explore_removes_the_carrier_and_the_observed_ones_and_adds_new_candidates() {
        let s = state(vec![cand(21, 2, 0.9, 1.0)]);
        let outcome = StepOutcome {
            robot_in_world: Vec2::new(9.0, 0.0),
            observed_without_candidates: BTreeSet::from([2]),
            seen: vec![
                cand(12, 1, 0.8, 2.0),
                cand(13, 1, 0.3, 2.0),
                cand(31, 3, 0.9, 2.0),
            ],
            found: None,
            gone: BTreeSet::new(),
            revisit: None,
        };
        let next = policy().transition(&s, &Action::Explore(3), &outcome);
        // Eq. 7a: CR = {1, 2, 3} \\ ({3} ∪ {2}).
        assert_eq!(next.unexplored, BTreeSet::from([1]));
        // Not inspected yet: 3 stays to be explored again.
        let again = StepOutcome {
            revisit: Some(3),
            ..outcome.clone()
        };
        let next_again = policy().transition(&s, &Action::Explore(3), &again);
        assert_eq!(next_again.unexplored, BTreeSet::from([1, 3]));
        // Eq. 7b: CT* drops 21 (on observed carrier 2); CT_new adds 12 (> σ1 on unexplored 1),
        // not 13 (below σ1) nor 31 (on the explored carrier).
        assert_eq!(next.candidates, vec![cand(12, 1, 0.8, 2.0)]);
        assert_eq!(next.robot_in_world, Vec2::new(9.0, 0.0));
        assert_eq!(next.found, None);
    }

    #[test]
    fn a_carrier_seen_bare_then_with_a_candidate_in_one_step_stays_unexplored() {
        // Carrier 2 was seen close by in an early frame with nothing on it (CR_observed), and
        // a later frame of the same step showed object 22 above σ1 on it (a pen whose
        // detections pooled into an object only then): 2 is not crossed off and 22 is a
        // candidate. Carrier 4, bare all along, is crossed off.
        let mut s = state(Vec::new());
        s.unexplored.insert(4);
        let outcome = StepOutcome {
            robot_in_world: Vec2::new(1.0, 0.0),
            observed_without_candidates: BTreeSet::from([2, 4]),
            seen: vec![cand(22, 2, 0.95, 0.8), cand(41, 4, 0.2, 0.8)],
            ..StepOutcome::default()
        };
        let next = policy().transition(&s, &Action::Explore(3), &outcome);
        assert!(next.unexplored.contains(&2), "{:?}", next.unexplored);
        assert!(!next.unexplored.contains(&4), "{:?}", next.unexplored);
        assert_eq!(next.candidates, vec![cand(22, 2, 0.95, 0.8)]);
        // Unless the adaptation removed that object again before the step ended.
        let gone = StepOutcome {
            gone: BTreeSet::from([22]),
            ..outcome
        };
        let next = policy().transition(&s, &Action::Explore(3), &gone);
        assert!(!next.unexplored.contains(&2));
    }

    #[test]
    fn eq8_goto_removes_the_candidate_and_its_carrier() {
        let s = state(vec![
            cand(11, 1, 0.7, 1.0),
            cand(12, 1, 0.6, 1.0),
            cand(21, 2, 0.9, 1.0),
        ]);
        let outcome = StepOutcome {
            robot_in_world: Vec2::new(2.0, 0.0),
            seen: vec![cand(21, 2, 0.95, 1.0)],
            ..StepOutcome::default()
        };
        let next = policy().transition(&s, &Action::Goto(cand(11, 1, 0.7, 1.0)), &outcome);
        // Eq. 8a: cr1 = 1 (11 ∈ C(1)) leaves CR.
        assert_eq!(next.unexplored, BTreeSet::from([2, 3]));
        // Eq. 8b: 11 leaves CT, and so does 12 with its explored carrier; 21 is not added twice.
        assert_eq!(next.candidates, vec![cand(21, 2, 0.9, 1.0)]);
        // Carrier 1 not inspected yet stays; seen again, it lists 11 and 12: 12 comes back
        // as a candidate, 11 (visited, not the target) does not.
        let kept = policy().transition(
            &s,
            &Action::Goto(cand(11, 1, 0.7, 1.0)),
            &StepOutcome {
                revisit: Some(1),
                seen: vec![cand(11, 1, 0.7, 1.0), cand(12, 1, 0.6, 1.0)],
                ..StepOutcome::default()
            },
        );
        assert_eq!(kept.visited, BTreeSet::from([11]));
        let objects: Vec<u32> = kept.candidates.iter().map(|c| c.object).collect();
        assert_eq!(objects, [12, 21]);
        // Found: F = 1, and the policy stops.
        let done = policy().transition(
            &s,
            &Action::Goto(cand(21, 2, 0.9, 1.0)),
            &StepOutcome {
                found: Some(21),
                ..StepOutcome::default()
            },
        );
        assert_eq!(done.found, Some(21));
        assert_eq!(
            policy().act(&done, &paths(), &mut FakePicker(None)).action,
            Action::Stop
        );
        // Stop changes nothing.
        assert_eq!(policy().transition(&s, &Action::Stop, &outcome), s);
    }

    #[test]
    fn candidates_the_adaptation_removed_leave_ct() {
        let s = state(vec![cand(11, 1, 0.7, 1.0), cand(21, 2, 0.9, 1.0)]);
        let outcome = StepOutcome {
            gone: BTreeSet::from([21]),
            ..StepOutcome::default()
        };
        let next = policy().transition(&s, &Action::Explore(3), &outcome);
        assert_eq!(next.candidates, vec![cand(11, 1, 0.7, 1.0)]);
        assert!(next.unexplored.contains(&2), "its carrier was not explored");
    }
}
