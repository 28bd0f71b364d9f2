//! The state a thing is in where a source places it — dirty clothes go in the laundry basket,
//! clean ones in the wardrobe, wet ones on the clothes line — and the lift a state gives each
//! receptacle.
//!
//! BEHAVIOR's definitions say states as facts: a thing `covered` by a stain, dust, dirt,
//! mud, … (`stained` or `dusty` in BEHAVIOR-100) is dirty, one `saturated` or `covered` by
//! water (`soaked`) is wet, and one the definition says is *not* so covered is clean.
//! TextWorld names the state in the object's words ("dirty white polo shirt"). A caption says
//! it the same way ("a wet towel").

use std::collections::BTreeMap;

use crate::{Row, Source};

/// A state a source places things in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Washed, not soiled.
    Clean,
    /// Stained, dusty, muddy, soiled.
    Dirty,
    /// Soaked with water.
    Wet,
    /// Gone bad.
    Rotten,
}

impl State {
    /// Every state, in order.
    pub const ALL: [State; 4] = [State::Clean, State::Dirty, State::Wet, State::Rotten];

    /// Its name: `clean`, `dirty`, `wet`, `rotten`.
    pub fn name(self) -> &'static str {
        match self {
            State::Clean => "clean",
            State::Dirty => "dirty",
            State::Wet => "wet",
            State::Rotten => "rotten",
        }
    }

    /// The state an adjective says, if any ("stained" → dirty, "soaked" → wet).
    pub fn of_word(word: &str) -> Option<State> {
        match word {
            "clean" | "washed" | "laundered" | "spotless" => Some(State::Clean),
            "dirty" | "stained" | "dusty" | "muddy" | "soiled" | "grimy" | "filthy" | "greasy" => {
                Some(State::Dirty)
            }
            "wet" | "damp" | "soaked" | "soggy" | "moist" | "soaking" => Some(State::Wet),
            "rotten" | "rotting" | "spoiled" | "spoilt" | "decayed" => Some(State::Rotten),
            _ => None,
        }
    }

    /// A caption's state and the words after it: the first word of `words` (lower case,
    /// single spaces) but for an article or determiner, when it says a state ("a dirty white
    /// shirt" → dirty, "white shirt").
    pub fn of_caption(words: &str) -> (Option<State>, &str) {
        let mut rest = words;
        loop {
            let (first, after) = rest.split_once(' ').unwrap_or((rest, ""));
            match first {
                "a" | "an" | "the" | "some" | "my" | "our" | "your" | "this" | "that" => {
                    rest = after;
                }
                _ => {
                    return match State::of_word(first) {
                        Some(s) if !after.is_empty() => (Some(s), after),
                        _ => (None, words),
                    };
                }
            }
        }
    }

    /// The state a thing `covered` by `substance` (in words) is in: dirty for dirt of any
    /// kind, wet for water, none for anything else (a sauce, a polish, a disinfectant).
    pub fn of_covering(substance: &str) -> Option<State> {
        match substance {
            "stain" | "dust" | "dirt" | "mud" | "sand" | "soil" | "crumb" | "breadcrumb"
            | "mold" | "mildew" | "lint" | "debris" | "tarnish" | "rust" | "fecal matter"
            | "grease" | "soot" | "ink" | "scum" | "grime" => Some(State::Dirty),
            "water" => Some(State::Wet),
            _ => None,
        }
    }
}

/// Per state, per source, the lift of each receptacle the source names:
/// `L_s(r | σ) = P'_s(r | σ) / π_s(r)`, with `π_s(r)` the mean over the source's objects of
/// `P_s(r | o)` (its own furniture prior) and `P'_s(r | σ) = (N_σ P_s(r | σ) + π_s(r)) /
/// (N_σ + 1)` the mean over the `N_σ` objects it places in state `σ` of their shares in that
/// state, smoothed by one object's worth of `π_s`. A receptacle the source never names has
/// no entry (lift 1).
pub type StateLifts = BTreeMap<State, BTreeMap<Source, BTreeMap<String, f64>>>;

/// The lifts of `rows` ([`StateLifts`]).
pub fn state_lifts(rows: &[Row]) -> StateLifts {
    // Per source, per object, counts per receptacle: all, and per state.
    type Counts = BTreeMap<Source, BTreeMap<String, BTreeMap<String, f64>>>;
    let mut all: Counts = BTreeMap::new();
    let mut stated: BTreeMap<State, Counts> = BTreeMap::new();
    for r in rows {
        let add = |c: &mut Counts| {
            *c.entry(r.source)
                .or_default()
                .entry(r.object.clone())
                .or_default()
                .entry(r.receptacle.clone())
                .or_default() += r.count;
        };
        add(&mut all);
        if let Some(s) = r.state {
            add(stated.entry(s).or_default());
        }
    }
    // The mean over objects of each object's shares.
    let mean_shares = |objects: &BTreeMap<String, BTreeMap<String, f64>>| {
        let mut m: BTreeMap<String, f64> = BTreeMap::new();
        for counts in objects.values() {
            let total: f64 = counts.values().sum::<f64>().max(f64::MIN_POSITIVE);
            for (r, c) in counts {
                *m.entry(r.clone()).or_default() += c / total;
            }
        }
        let n = objects.len().max(1) as f64;
        m.values_mut().for_each(|v| *v /= n);
        (m, objects.len() as f64)
    };
    let mut out: StateLifts = BTreeMap::new();
    for (state, per_source) in &stated {
        for (source, objects) in per_source {
            let Some(every) = all.get(source) else {
                continue;
            };
            let (prior, _) = mean_shares(every);
            let (here, n) = mean_shares(objects);
            let lifts = prior
                .iter()
                .filter(|(_, p)| **p > 0.0)
                .map(|(r, p)| {
                    let h = here.get(r).copied().unwrap_or(0.0);
                    (r.clone(), (n * h + p) / (n + 1.0) / p)
                })
                .collect();
            out.entry(*state).or_default().insert(*source, lifts);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Relation;

    fn row(object: &str, receptacle: &str, state: Option<State>) -> Row {
        Row {
            object: object.into(),
            relation: Relation::In,
            receptacle: receptacle.into(),
            count: 1.0,
            source: Source::Twc,
            origin: "test".into(),
            room: None,
            state,
        }
    }

    #[test]
    fn a_caption_says_its_state_by_its_first_word() {
        assert_eq!(
            State::of_caption("dirty white shirt"),
            (Some(State::Dirty), "white shirt")
        );
        assert_eq!(
            State::of_caption("soaked towel"),
            (Some(State::Wet), "towel")
        );
        assert_eq!(
            State::of_caption("a wet beach towel"),
            (Some(State::Wet), "beach towel")
        );
        assert_eq!(State::of_caption("the"), (None, "the"));
        assert_eq!(State::of_caption("white shirt"), (None, "white shirt"));
        // A state word alone names no thing.
        assert_eq!(State::of_caption("clean"), (None, "clean"));
        assert_eq!(State::of_covering("stain"), Some(State::Dirty));
        assert_eq!(State::of_covering("water"), Some(State::Wet));
        assert_eq!(State::of_covering("olive oil"), None);
    }

    #[test]
    fn a_state_lifts_the_receptacles_its_things_are_placed_in() {
        let rows = vec![
            row("shirt", "wardrobe", Some(State::Clean)),
            row("dress", "wardrobe", Some(State::Clean)),
            row("sock", "hamper", Some(State::Dirty)),
            row("plate", "sink", Some(State::Dirty)),
            row("plate", "cabinet", None),
            row("mug", "cabinet", None),
        ];
        let lifts = state_lifts(&rows);
        let dirty = &lifts[&State::Dirty][&Source::Twc];
        // π(hamper) = 1/5 (the sock's), P(hamper | dirty) = 1/2: (2·½ + ⅕) / 3 / ⅕ = 2.
        assert!((dirty["hamper"] - 2.0).abs() < 1e-9, "{dirty:?}");
        assert!(
            dirty["wardrobe"] < 1.0 && dirty["cabinet"] < 1.0,
            "{dirty:?}"
        );
        let clean = &lifts[&State::Clean][&Source::Twc];
        assert!(
            clean["wardrobe"] > 1.0 && clean["hamper"] < 1.0,
            "{clean:?}"
        );
        assert!(!lifts.contains_key(&State::Wet));
    }
}
