//! Rule 3's commonsense choice through the [`Commonsense`] interface: the unexplored carriers
//! are described by their most frequent captions and the backend (ProcTHOR statistics, or an
//! LLM) names the one most likely to hold the target. A failed or out-of-range answer is no
//! answer, so the policy falls back to the nearest carrier; the reason is kept for the trace.
//! A relational goal's place ("the pen on the side table") comes first: while any carrier
//! offered is at it ([`crate::place::GoalPlace`]), the backend chooses among those alone.

use std::collections::BTreeSet;

use oon_core::Commonsense;
use oon_crsg::Crsg;

use crate::policy::CarrierPicker;

/// Asks a commonsense backend which carrier holds the target.
pub struct CommonsensePicker<'a> {
    commonsense: &'a dyn Commonsense,
    graph: &'a Crsg,
    target: String,
    top_captions: usize,
    /// The carriers at the goal's place, offered first.
    place: BTreeSet<u32>,
    /// Why the last question got no usable answer, if it did not.
    pub last_failure: Option<String>,
}

impl<'a> CommonsensePicker<'a> {
    /// Asks `commonsense` about `target` (the goal's caption), describing each carrier of
    /// `graph` by its `top_captions` most frequent captions.
    pub fn new(
        commonsense: &'a dyn Commonsense,
        graph: &'a Crsg,
        target: impl Into<String>,
        top_captions: usize,
    ) -> Self {
        Self {
            commonsense,
            graph,
            target: target.into(),
            top_captions,
            place: BTreeSet::new(),
            last_failure: None,
        }
    }

    /// Offers only the carriers of `place` while any of them is offered.
    pub fn at_place(mut self, place: BTreeSet<u32>) -> Self {
        self.place = place;
        self
    }
}

impl CarrierPicker for CommonsensePicker<'_> {
    fn pick(&mut self, offered: &[u32]) -> Option<u32> {
        let at_place: Vec<u32> = offered
            .iter()
            .copied()
            .filter(|c| self.place.contains(c))
            .collect();
        let carriers = if at_place.is_empty() {
            offered
        } else {
            &at_place
        };
        let described: Vec<Vec<String>> = carriers
            .iter()
            .map(|id| {
                self.graph.object(*id).map_or_else(Vec::new, |o| {
                    o.top_captions(self.top_captions)
                        .into_iter()
                        .map(str::to_owned)
                        .collect()
                })
            })
            .collect();
        self.last_failure = None;
        match self.commonsense.choose_carrier(&self.target, &described) {
            Ok(i) if i < carriers.len() => Some(carriers[i]),
            Ok(i) => {
                self.last_failure = Some(format!(
                    "{} named carrier {i} of {}",
                    self.commonsense.name(),
                    carriers.len()
                ));
                None
            }
            Err(e) => {
                tracing::warn!(backend = self.commonsense.name(), %e, "no carrier choice");
                self.last_failure = Some(e.to_string());
                None
            }
        }
    }
}

/// Rule 3 by chance (the `only-carriers-random` baseline): a uniformly drawn carrier, from
/// a seeded generator.
pub struct RandomPicker {
    rng: rand_chacha::ChaCha8Rng,
}

impl RandomPicker {
    /// Draws from a generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        use rand::SeedableRng;
        Self {
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl CarrierPicker for RandomPicker {
    fn pick(&mut self, carriers: &[u32]) -> Option<u32> {
        use rand::seq::IndexedRandom;
        carriers.choose(&mut self.rng).copied()
    }
}

/// No choice at all: the policy takes the nearest unexplored carrier (the GOAT-style
/// `nearest-unexplored` baseline).
pub struct NearestPicker;

impl CarrierPicker for NearestPicker {
    fn pick(&mut self, _: &[u32]) -> Option<u32> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_nodes::FakeCommonsense;
    use oon_core::CommonsenseError;

    #[test]
    fn the_random_picker_is_seeded_and_picks_among_the_carriers() {
        let carriers = [4, 8, 15, 16, 23, 42];
        let draws = |seed| {
            let mut p = RandomPicker::new(seed);
            (0..20).map(|_| p.pick(&carriers)).collect::<Vec<_>>()
        };
        assert_eq!(draws(7), draws(7));
        assert_ne!(draws(7), draws(8));
        assert!(
            draws(7)
                .iter()
                .all(|c| c.is_some_and(|c| carriers.contains(&c)))
        );
        assert_eq!(RandomPicker::new(1).pick(&[]), None);
        assert_eq!(NearestPicker.pick(&carriers), None);
    }

    /// Carriers 1 and 2 described by their captions; records what it was shown.
    struct Recorder(std::sync::Mutex<Vec<Vec<String>>>);
    impl Commonsense for Recorder {
        fn name(&self) -> &str {
            "recorder"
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
            if let Ok(mut seen) = self.0.lock() {
                *seen = c.to_vec();
            }
            Ok((0..c.len()).map(|i| i as f32).collect())
        }
        fn room_type(&self, _: &[&str], _: &[String]) -> Result<usize, CommonsenseError> {
            Ok(0)
        }
    }

    fn graph() -> Crsg {
        let mut g = Crsg::new("test");
        let mut a = crate::test_nodes::node(1, glam::Vec3::ZERO, glam::Vec3::ONE, vec![1.0], None);
        a.captions[0].text = "dining table".into();
        let mut b = crate::test_nodes::node(2, glam::Vec3::X, glam::Vec3::ONE, vec![1.0], None);
        b.captions[0].text = "sofa".into();
        g.objects = vec![a, b];
        g
    }

    #[test]
    fn answers_become_carrier_ids_and_bad_answers_none() {
        let g = graph();
        let backend = FakeCommonsense(Ok(1));
        let mut p = CommonsensePicker::new(&backend, &g, "a mug", 3);
        assert_eq!(p.pick(&[1, 2]), Some(2));
        assert_eq!(p.last_failure, None);
        let nonsense = FakeCommonsense(Ok(7));
        let mut p = CommonsensePicker::new(&nonsense, &g, "a mug", 3);
        assert_eq!(p.pick(&[1, 2]), None);
        assert!(
            p.last_failure
                .as_deref()
                .is_some_and(|f| f.contains("carrier 7 of 2"))
        );
        let failing = FakeCommonsense(Err("timed out".into()));
        let mut p = CommonsensePicker::new(&failing, &g, "a mug", 3);
        assert_eq!(p.pick(&[1, 2]), None);
        assert!(
            p.last_failure
                .as_deref()
                .is_some_and(|f| f.contains("timed out"))
        );
    }

    #[test]
    fn carriers_are_described_by_their_captions() {
        let g = graph();
        let backend = Recorder(std::sync::Mutex::new(Vec::new()));
        let mut p = CommonsensePicker::new(&backend, &g, "a mug", 3);
        assert_eq!(
            p.pick(&[2, 1]),
            Some(1),
            "the higher score: the second offered"
        );
        let shown = backend.0.lock().map(|s| s.clone()).unwrap_or_default();
        assert_eq!(
            shown,
            vec![vec!["sofa".to_owned()], vec!["dining table".to_owned()]]
        );
    }

    #[test]
    fn the_goals_place_is_chosen_from_first_while_any_of_it_is_offered() {
        let g = graph();
        let first = FakeCommonsense(Ok(0));
        let mut anywhere = CommonsensePicker::new(&first, &g, "a mug", 3);
        assert_eq!(anywhere.pick(&[1, 2]), Some(1));
        let mut p = CommonsensePicker::new(&first, &g, "a mug", 3).at_place(BTreeSet::from([2]));
        assert_eq!(p.pick(&[1, 2]), Some(2), "only the place is offered");
        assert_eq!(p.pick(&[1]), Some(1), "the place explored: everything else");
    }
}
