//! Where things are kept: one table of object kind → receptacle kind → evidence, built from
//! real sources — BEHAVIOR-1K's and BEHAVIOR-100's activity definitions ([`bddl`]),
//! TextWorld Commonsense's object locations ([`twc`]) and ProcTHOR's receptacle counts
//! ([`procthor`]) — each row saying where it came from.
//!
//! Two parts of an answer are kept apart ([`KnowledgeBase::p_receptacle`]):
//! - the **evidence** for an object: each source that knows the object spreads one vote over
//!   the receptacles it puts the object on or in, `P_s(r | o) = n_s(o, r) / n_s(o)`;
//! - the **furniture prior** `π(r)`: the mean of `P_s(r | o)` over every (source, object)
//!   pair, how likely any small thing is on `r`.
//!
//! Combined as `P(r | o) = (Σ_s P_s(r | o) + β π(r)) / (K(o) + β)`, `K(o)` the number of
//! sources knowing `o`, `β` = `kb.prior_weight`: an object no source knows gets the prior,
//! a well-known one its own evidence. Pure: files in, numbers out; name matching (which
//! needs a text encoder) is the backend's.

pub mod bddl;
pub mod procthor;
pub mod procthor_data;
pub mod sexpr;
pub mod state;
pub mod twc;
pub mod words;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use oon_config::files::FileError;

pub use state::State;
use state::StateLifts;

/// How an object relates to its receptacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Relation {
    /// On top of it.
    On,
    /// Inside it.
    In,
    /// Under it.
    Under,
    /// At it, the source does not say how (TextWorld's locations).
    At,
}

impl Relation {
    /// The relation a BDDL predicate names, if it says where a thing is kept.
    pub fn from_bddl(predicate: &str) -> Option<Self> {
        match predicate {
            "ontop" | "onfloor" => Some(Self::On),
            "inside" => Some(Self::In),
            "under" => Some(Self::Under),
            _ => None,
        }
    }
}

/// A source of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Source {
    /// BEHAVIOR-1K's activity definitions (`bddl==3.6.0`, MIT).
    Behavior1k,
    /// BEHAVIOR-100's activity definitions (`bddl==1.0.1`, MIT).
    Behavior100,
    /// TextWorld Commonsense's object locations (`textworld-express==1.1.0`, Apache-2.0).
    Twc,
    /// ProcTHOR's receptacle counts (`procthor==0.0.1.dev2`, Apache-2.0).
    Procthor,
}

impl Source {
    /// Every source, in order.
    pub const ALL: [Source; 4] = [
        Source::Behavior1k,
        Source::Behavior100,
        Source::Twc,
        Source::Procthor,
    ];

    /// The source named `name` ([`Source::name`]).
    pub fn from_name(name: &str) -> Option<Source> {
        Source::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Its name on the command line and in reports: `behavior-1k`, `behavior-100`, `twc`,
    /// `procthor`.
    pub fn name(self) -> &'static str {
        match self {
            Source::Behavior1k => "behavior-1k",
            Source::Behavior100 => "behavior-100",
            Source::Twc => "twc",
            Source::Procthor => "procthor",
        }
    }
}

/// One row: `object` is `relation` `receptacle`, `count` times, per `source` at `origin` (an
/// activity, a fold, a file).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    /// The object kind, in words.
    pub object: String,
    /// How.
    pub relation: Relation,
    /// The receptacle kind, in words.
    pub receptacle: String,
    /// How many times the origin says so.
    pub count: f64,
    /// Which source.
    pub source: Source,
    /// Where in it: a BEHAVIOR activity (`putting_shopping_away`, with `:init` or `:goal`),
    /// a TextWorld fold, ProcTHOR's file.
    pub origin: String,
    /// The room the receptacle is in (`kitchen`, `living_room`), when the source says
    /// (BEHAVIOR's `inroom` facts).
    pub room: Option<String>,
    /// The state the object is in there (dirty, clean, wet, rotten), when the source says
    /// ([`state`]).
    pub state: Option<State>,
}

/// What can go wrong building the table.
#[derive(Debug, thiserror::Error)]
pub enum KbError {
    /// A JSON source file.
    #[error(transparent)]
    File(#[from] FileError),
    /// A BDDL file that is not an activity definition.
    #[error("{file}: {error}")]
    Syntax {
        /// The file.
        file: PathBuf,
        /// Where and why.
        error: sexpr::SyntaxError,
    },
    /// A source folder missing or empty.
    #[error("{dir}: {reason} (run scripts/fetch-assets.sh)")]
    Missing {
        /// The folder.
        dir: PathBuf,
        /// What is missing.
        reason: String,
    },
}

/// Per source, per object, how its vote spreads over receptacles (`P_s(r | o)`).
type Votes = BTreeMap<Source, BTreeMap<String, BTreeMap<String, f64>>>;

/// Per source, per (object, room), a number per receptacle: counts, or the room's lift.
type RoomVotes = BTreeMap<Source, BTreeMap<(String, String), BTreeMap<String, f64>>>;

/// Adds `row`'s count to `table` under its source, `key` and receptacle.
fn tally<K: Ord>(
    table: &mut BTreeMap<Source, BTreeMap<K, BTreeMap<String, f64>>>,
    row: &Row,
    key: K,
) {
    *table
        .entry(row.source)
        .or_default()
        .entry(key)
        .or_default()
        .entry(row.receptacle.clone())
        .or_default() += row.count;
}

/// The lift of each receptacle in each room, per source and object:
/// `L_s(r | o, m) = P'_s(r | o, m) / P^R_s(r | o)`, `P^R_s` the source's placements of `o`
/// that say a room (any), `P'_s(r | o, m) = (n_s(o, r, m) + P^R_s(r | o)) / (n_s(o, m) + 1)`
/// the room's, with one placement's worth spread as `P^R_s`. A lift reweights the room-blind
/// evidence, which other sources without rooms share in, rather than standing in for it.
fn room_lifts(roomed: &Votes, room_counts: &RoomVotes) -> RoomVotes {
    let mut out: RoomVotes = BTreeMap::new();
    for (source, per) in room_counts {
        for ((object, room), counts) in per {
            let Some(any) = roomed.get(source).and_then(|o| o.get(object)) else {
                continue;
            };
            let total_any: f64 = any.values().sum::<f64>().max(f64::MIN_POSITIVE);
            let n: f64 = counts.values().sum();
            // A receptacle of no weight keeps lift 1 (no entry).
            let lifts = any
                .iter()
                .filter(|(_, c)| **c > 0.0)
                .map(|(r, c)| {
                    let p_any = c / total_any;
                    let here = counts.get(r).copied().unwrap_or(0.0);
                    (r.clone(), (here + p_any) / (n + 1.0) / p_any)
                })
                .collect();
            out.entry(*source)
                .or_default()
                .insert((object.clone(), room.clone()), lifts);
        }
    }
    out
}

/// `scale` times the lifts of the `K` sources that give one, pooled with `weight` more of
/// lift 1: `scale · (Σ L + weight) / (K + weight)`; `None` when no source gives one.
fn pooled_lift(scale: f64, lifts: impl Iterator<Item = f64>, weight: f64) -> Option<f64> {
    let (k, sum) = lifts.fold((0.0, 0.0), |(k, s), l| (k + 1.0, s + l));
    (k > 0.0).then(|| scale * (sum + weight) / (k + weight))
}

/// The table, with its votes and prior.
#[derive(Debug, Clone)]
pub struct KnowledgeBase {
    rows: Vec<Row>,
    votes: Votes,
    room_lift: RoomVotes,
    prior: BTreeMap<String, f64>,
    prior_floor: f64,
    prior_weight: f64,
    room_weight: f64,
    state_lift: StateLifts,
    state_weight: f64,
}

impl KnowledgeBase {
    /// The table of `rows`, with prior weight `β` = `prior_weight`. Kinds are named as the
    /// table names them: [`words::SYNONYMS`] by their canonical name, and kinds spelled alike
    /// but for spaces ("counter top", "countertop") by the spelling most rows use.
    pub fn from_rows(mut rows: Vec<Row>, prior_weight: f64) -> Self {
        canonicalize(&mut rows);
        let mut counts: Votes = BTreeMap::new();
        // Per source, per object, the placements that say a room (any room) …
        let mut roomed: Votes = BTreeMap::new();
        // … and per room.
        let mut room_counts: RoomVotes = BTreeMap::new();
        for r in &rows {
            tally(&mut counts, r, r.object.clone());
            if let Some(room) = &r.room {
                tally(&mut roomed, r, r.object.clone());
                tally(
                    &mut room_counts,
                    r,
                    (r.object.clone(), words::room_kind(room)),
                );
            }
        }
        let room_lift = room_lifts(&roomed, &room_counts);
        let state_lift = state::state_lifts(&rows);
        let mut votes = counts;
        let mut prior: BTreeMap<String, f64> = BTreeMap::new();
        let mut pairs = 0usize;
        for objects in votes.values_mut() {
            for receptacles in objects.values_mut() {
                let total: f64 = receptacles.values().sum();
                for (r, v) in receptacles.iter_mut() {
                    *v /= total.max(f64::MIN_POSITIVE);
                    *prior.entry(r.clone()).or_default() += *v;
                }
                pairs += 1;
            }
        }
        for v in prior.values_mut() {
            *v /= pairs.max(1) as f64;
        }
        // A receptacle no source names: half the least-named one's share.
        let prior_floor = prior.values().copied().fold(f64::INFINITY, f64::min);
        let prior_floor = if prior_floor.is_finite() {
            prior_floor / 2.0
        } else {
            1.0
        };
        Self {
            rows,
            votes,
            room_lift,
            prior,
            prior_floor,
            prior_weight,
            room_weight: 1.0,
            state_lift,
            state_weight: 1.0,
        }
    }

    /// The same table with state weight `γ_σ` = `state_weight` ([`KnowledgeBase::state_lift`]).
    pub fn with_state_weight(mut self, state_weight: f64) -> Self {
        self.state_weight = state_weight;
        self
    }

    /// The same table with room weight `γ` = `room_weight` ([`KnowledgeBase::p_receptacle_in`]).
    pub fn with_room_weight(mut self, room_weight: f64) -> Self {
        self.room_weight = room_weight;
        self
    }

    /// Every source found under the asset home `home`.
    pub fn load(home: &Path, prior_weight: f64) -> Result<Self, KbError> {
        let mut rows = Vec::new();
        for s in Source::ALL {
            rows.extend(load_source(home, s)?);
        }
        Ok(Self::from_rows(rows, prior_weight))
    }

    /// The same table without `source`'s rows (to ask about what it alone knows).
    pub fn without(&self, source: Source) -> Self {
        let rows = self
            .rows
            .iter()
            .filter(|r| r.source != source)
            .cloned()
            .collect();
        self.with_rows(rows)
    }

    /// A table of `rows` with this one's weights.
    fn with_rows(&self, rows: Vec<Row>) -> Self {
        Self::from_rows(rows, self.prior_weight)
            .with_room_weight(self.room_weight)
            .with_state_weight(self.state_weight)
    }

    /// `source`'s rows parted in two by activity — a row's origin up to its `:`
    /// (`putting_shopping_away:goal` → `putting_shopping_away`), by the parity of its FNV-1a —
    /// as two tables with this one's weights: how one half of a source's activities places an
    /// object can then be asked of the other half. A source of one origin (ProcTHOR's file)
    /// leaves the second half empty; one whose objects each have one origin (TextWorld's
    /// folds) gives halves that share no object.
    pub fn halves(&self, source: Source) -> [Self; 2] {
        let (odd, even): (Vec<Row>, Vec<Row>) = self
            .rows
            .iter()
            .filter(|r| r.source == source)
            .cloned()
            .partition(|r| {
                let activity = r.origin.split(':').next().unwrap_or_default();
                oon_core::hash::fnv1a_parts(&[activity]) % 2 == 1
            });
        [even, odd].map(|rows| self.with_rows(rows))
    }

    /// Every row.
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// The object kinds some source knows, sorted.
    pub fn objects(&self) -> BTreeSet<&str> {
        self.votes
            .values()
            .flat_map(|o| o.keys().map(String::as_str))
            .collect()
    }

    /// The receptacle kinds some source names, sorted.
    pub fn receptacles(&self) -> BTreeSet<&str> {
        self.prior.keys().map(String::as_str).collect()
    }

    /// Each object `source` knows with `P_s(r | o)` over its receptacles, objects in name
    /// order.
    pub fn objects_of(
        &self,
        source: Source,
    ) -> impl Iterator<Item = (&str, &BTreeMap<String, f64>)> {
        self.votes
            .get(&source)
            .into_iter()
            .flat_map(|o| o.iter().map(|(k, r)| (k.as_str(), r)))
    }

    /// The sources that know `object`.
    pub fn sources_of(&self, object: &str) -> Vec<Source> {
        self.votes
            .iter()
            .filter(|(_, o)| o.contains_key(object))
            .map(|(s, _)| *s)
            .collect()
    }

    /// `P_s(r | o)` for each source knowing `object` that puts it on `receptacle`.
    pub fn votes(&self, object: &str, receptacle: &str) -> Vec<(Source, f64)> {
        self.votes
            .iter()
            .filter_map(|(s, o)| {
                o.get(object)
                    .map(|r| (*s, r.get(receptacle).copied().unwrap_or(0.0)))
            })
            .collect()
    }

    /// `π(r)`: how likely any small thing is on `receptacle`.
    pub fn prior(&self, receptacle: &str) -> f64 {
        self.prior
            .get(receptacle)
            .copied()
            .unwrap_or(self.prior_floor)
    }

    /// `P(r | o) = (Σ_s P_s(r | o) + β π(r)) / (K(o) + β)`.
    pub fn p_receptacle(&self, object: &str, receptacle: &str) -> f64 {
        let votes = self.votes(object, receptacle);
        let k = votes.len() as f64;
        let evidence: f64 = votes.iter().map(|v| v.1).sum();
        (evidence + self.prior_weight * self.prior(receptacle)) / (k + self.prior_weight)
    }

    /// `P(r | o, m)`, for a receptacle in a room of kind `room` ([`words::room_kind`]): the
    /// room-blind `P(r | o)` times the mean lift of the room over the `K_m(o)` sources that
    /// place `o` in a room `m` (BEHAVIOR's `inroom` facts), with `γ` (the room weight) more
    /// of lift 1: `P(r | o) · (Σ_s L_s(r | o, m) + γ) / (K_m(o) + γ)` (`room_lifts`; a
    /// receptacle a source never places `o` on in any room has lift 1). The room-blind answer
    /// where no source places the object in that room, or no room is given.
    pub fn p_receptacle_in(&self, object: &str, receptacle: &str, room: Option<&str>) -> f64 {
        let blind = self.p_receptacle(object, receptacle);
        let Some(room) = room else {
            return blind;
        };
        let key = (object.to_owned(), words::room_kind(room));
        let lifts = self
            .room_lift
            .values()
            .filter_map(|o| o.get(&key))
            .map(|r| r.get(receptacle).copied().unwrap_or(1.0));
        pooled_lift(blind, lifts, self.room_weight).unwrap_or(blind)
    }

    /// How much a thing in state `state` is likelier on `receptacle` than a thing in any:
    /// `Λ(r | σ) = (Σ_s L_s(r | σ) + γ_σ) / (K_σ(r) + γ_σ)` over the `K_σ(r)` sources that
    /// place things in that state and name `r` ([`state::StateLifts`]), `γ_σ` the state
    /// weight. 1 when no such source names `r`.
    pub fn state_lift(&self, receptacle: &str, state: State) -> f64 {
        let Some(per_source) = self.state_lift.get(&state) else {
            return 1.0;
        };
        let lifts = per_source
            .values()
            .filter_map(|l| l.get(receptacle).copied());
        pooled_lift(1.0, lifts, self.state_weight).unwrap_or(1.0)
    }

    /// The rows that say a state, per source.
    pub fn rows_with_state(&self, source: Source) -> usize {
        self.rows
            .iter()
            .filter(|r| r.source == source && r.state.is_some())
            .count()
    }

    /// The rows saying `object` is on `receptacle`.
    pub fn rows_for(&self, object: &str, receptacle: &str) -> Vec<&Row> {
        self.rows
            .iter()
            .filter(|r| r.object == object && r.receptacle == receptacle)
            .collect()
    }
}

/// Renames `rows`' kinds as [`KnowledgeBase::from_rows`] says.
fn canonicalize(rows: &mut [Row]) {
    let mut uses: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    for r in rows.iter_mut() {
        r.object = words::canonical(&r.object).to_owned();
        r.receptacle = words::canonical(&r.receptacle).to_owned();
        for k in [&r.object, &r.receptacle] {
            *uses
                .entry(words::spelling_key(k))
                .or_default()
                .entry(k.clone())
                .or_default() += 1;
        }
    }
    // Per spelling key, the form most used (ties to the first in name order).
    let spelled: BTreeMap<String, String> = uses
        .into_iter()
        .map(|(key, forms)| {
            let best = forms
                .iter()
                .fold(None, |b: Option<(&String, usize)>, (f, n)| match b {
                    Some((_, bn)) if bn >= *n => b,
                    _ => Some((f, *n)),
                })
                .map(|b| b.0.clone())
                .unwrap_or_default();
            (key, best)
        })
        .collect();
    for r in rows.iter_mut() {
        for k in [&mut r.object, &mut r.receptacle] {
            if let Some(c) = spelled.get(&words::spelling_key(k)) {
                k.clone_from(c);
            }
        }
    }
}

/// The rows of one source under `home`.
pub fn load_source(home: &Path, source: Source) -> Result<Vec<Row>, KbError> {
    let knowledge = home.join("knowledge");
    match source {
        Source::Behavior1k => load_bddl(&knowledge.join("behavior-1k"), source),
        Source::Behavior100 => load_bddl(&knowledge.join("behavior-100"), source),
        Source::Twc => {
            let file = knowledge.join("twc/twc_objects.folds.json");
            let mut rows = Vec::new();
            for l in twc::load(&file)? {
                for r in &l.locations {
                    rows.push(Row {
                        object: l.object.clone(),
                        relation: Relation::At,
                        receptacle: r.clone(),
                        count: 1.0,
                        source,
                        origin: l.fold.clone(),
                        room: None,
                        state: l.object.split(' ').next().and_then(State::of_word),
                    });
                }
            }
            Ok(rows)
        }
        Source::Procthor => {
            let file = home.join("procthor/receptacles.json");
            Ok(procthor::load(&file)?
                .into_iter()
                .map(|p| Row {
                    object: p.object,
                    relation: Relation::On,
                    receptacle: p.receptacle,
                    count: p.count,
                    source,
                    origin: "receptacles.json".into(),
                    room: None,
                    state: None,
                })
                .collect())
        }
    }
}

/// One row per distinct placement per activity of the folder `dir`
/// (`<activity>/problem0.bddl`), activities in name order.
fn load_bddl(dir: &Path, source: Source) -> Result<Vec<Row>, KbError> {
    let missing = |reason: &str| KbError::Missing {
        dir: dir.to_owned(),
        reason: reason.into(),
    };
    let entries = std::fs::read_dir(dir).map_err(|e| missing(&e.to_string()))?;
    let mut activities: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path().join("problem0.bddl"))
        .filter(|p| p.is_file())
        .collect();
    activities.sort();
    if activities.is_empty() {
        return Err(missing("no <activity>/problem0.bddl in it"));
    }
    let mut rows = Vec::new();
    for file in activities {
        let text = std::fs::read_to_string(&file).map_err(|cause| FileError::Read {
            file: file.clone(),
            cause,
        })?;
        let placements = bddl::placements(&text).map_err(|error| KbError::Syntax {
            file: file.clone(),
            error,
        })?;
        let activity = file
            .parent()
            .and_then(|p| p.file_name())
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        // Once per activity and part, in the room and state first said.
        type Said = (Option<String>, Option<State>);
        let mut distinct: BTreeMap<(String, Relation, String, bddl::Part), Said> = BTreeMap::new();
        for p in placements {
            let (room, state) = distinct
                .entry((p.object, p.relation, p.receptacle, p.part))
                .or_default();
            if room.is_none() {
                *room = p.room;
            }
            if state.is_none() {
                *state = p.state;
            }
        }
        for ((object, relation, receptacle, part), (room, state)) in distinct {
            let part = match part {
                bddl::Part::Init => "init",
                bddl::Part::Goal => "goal",
            };
            rows.push(Row {
                object,
                relation,
                receptacle,
                count: 1.0,
                source,
                origin: format!("{activity}:{part}"),
                room,
                state,
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(object: &str, receptacle: &str, count: f64, source: Source) -> Row {
        Row {
            object: object.into(),
            relation: Relation::On,
            receptacle: receptacle.into(),
            count,
            source,
            origin: "test".into(),
            room: None,
            state: None,
        }
    }

    fn table() -> KnowledgeBase {
        KnowledgeBase::from_rows(
            vec![
                row("mug", "shelf", 3.0, Source::Procthor),
                row("mug", "table", 1.0, Source::Procthor),
                row("mug", "table", 1.0, Source::Twc),
                row("pen", "desk", 1.0, Source::Twc),
            ],
            1.0,
        )
    }

    #[test]
    fn votes_per_source_and_the_prior_over_every_source_object_pair() {
        let kb = table();
        assert_eq!(
            kb.votes("mug", "table"),
            [(Source::Twc, 1.0), (Source::Procthor, 0.25)]
        );
        // π over the pairs (procthor, mug), (twc, mug), (twc, pen).
        assert!((kb.prior("shelf") - 0.75 / 3.0).abs() < 1e-12);
        assert!((kb.prior("table") - 1.25 / 3.0).abs() < 1e-12);
        assert!((kb.prior("desk") - 1.0 / 3.0).abs() < 1e-12);
        assert!((kb.prior("sofa") - 0.125).abs() < 1e-12, "half the least");
        let total: f64 = ["shelf", "table", "desk"].iter().map(|r| kb.prior(r)).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_known_object_gets_its_evidence_an_unknown_one_the_prior() {
        let kb = table();
        // P(table | mug) = (1 + 0.25 + π(table)) / (2 + 1).
        let want = (1.25 + 1.25 / 3.0) / 3.0;
        assert!((kb.p_receptacle("mug", "table") - want).abs() < 1e-12);
        assert!(kb.p_receptacle("mug", "table") > kb.p_receptacle("mug", "desk"));
        assert!(kb.p_receptacle("pen", "desk") > kb.p_receptacle("pen", "table"));
        for r in ["shelf", "table", "desk"] {
            assert_eq!(kb.p_receptacle("stapler", r), kb.prior(r));
        }
        assert_eq!(kb.sources_of("mug"), [Source::Twc, Source::Procthor]);
        assert_eq!(kb.without(Source::Twc).sources_of("pen"), []);
        assert_eq!(kb.rows_for("mug", "table").len(), 2);
    }

    #[test]
    fn a_source_halves_by_activity_and_keeps_the_weights() {
        let at = |object: &str, receptacle: &str, origin: &str| Row {
            origin: origin.into(),
            ..row(object, receptacle, 1.0, Source::Behavior1k)
        };
        let activities: Vec<String> = (0..12).map(|i| format!("activity_{i}")).collect();
        let mut rows: Vec<Row> = activities
            .iter()
            .flat_map(|a| {
                [
                    at("apple", "fridge", &format!("{a}:init")),
                    at("apple", "countertop", &format!("{a}:goal")),
                ]
            })
            .collect();
        rows.push(row("mug", "shelf", 1.0, Source::Procthor));
        let kb = KnowledgeBase::from_rows(rows, 2.0).with_room_weight(3.0);
        let [a, b] = kb.halves(Source::Behavior1k);
        // Every row of the source in one half or the other, an activity's rows together, no
        // other source's.
        assert_eq!(a.rows().len() + b.rows().len(), 24);
        assert!(
            !a.rows().is_empty() && !b.rows().is_empty(),
            "both halves hold some"
        );
        for half in [&a, &b] {
            assert!(half.rows().iter().all(|r| r.source == Source::Behavior1k));
            assert_eq!(half.rows().len() % 2, 0, "init and goal together");
            assert_eq!((half.prior_weight, half.room_weight), (2.0, 3.0));
        }
        assert_eq!(
            kb.halves(Source::Behavior1k)[0].rows(),
            a.rows(),
            "the same parting"
        );
        let [all, none] = kb.halves(Source::Procthor);
        assert_eq!(all.rows().len() + none.rows().len(), 1);
    }

    #[test]
    fn a_room_weighs_the_placements_said_in_it() {
        let in_room = |receptacle: &str, room: &str| Row {
            room: Some(room.into()),
            ..row("towel", receptacle, 1.0, Source::Behavior1k)
        };
        let kb = KnowledgeBase::from_rows(
            vec![
                in_room("countertop", "kitchen"),
                in_room("countertop", "kitchen"),
                in_room("rack", "bathroom"),
                row("towel", "countertop", 1.0, Source::Twc),
            ],
            1.0,
        );
        let blind = kb.p_receptacle("towel", "rack");
        assert_eq!(kb.p_receptacle_in("towel", "rack", None), blind);
        // BEHAVIOR puts towels in rooms on the countertop 2/3, the rack 1/3; in bathrooms
        // (one placement) P' = (1 + 1/3) / 2 for the rack: lift 2, and (2 + γ) / (1 + γ).
        let bath = kb.p_receptacle_in("towel", "rack", Some("Bathroom"));
        assert!((bath - blind * 1.5).abs() < 1e-12, "{bath} {blind}");
        let counter = kb.p_receptacle("towel", "countertop");
        let bath_counter = kb.p_receptacle_in("towel", "countertop", Some("bathroom"));
        assert!(
            (bath_counter - counter * 0.75).abs() < 1e-12,
            "{bath_counter}"
        );
        assert!(kb.p_receptacle_in("towel", "rack", Some("kitchen")) < blind);
        // A receptacle never placed on in a room keeps its room-blind evidence.
        assert_eq!(
            kb.p_receptacle_in("towel", "shelf", Some("bathroom")),
            kb.p_receptacle("towel", "shelf")
        );
        // A room no source places the towel in: the room-blind answer.
        assert_eq!(kb.p_receptacle_in("towel", "rack", Some("garage")), blind);
        let heavier = kb.clone().with_room_weight(3.0);
        let b3 = heavier.p_receptacle_in("towel", "rack", Some("bathroom"));
        assert!(b3 < bath && b3 > blind, "{b3}");
    }

    #[test]
    fn a_states_lift_is_the_mean_over_the_sources_naming_the_receptacle() {
        let dirty = |object: &str, receptacle: &str, source| Row {
            state: Some(State::Dirty),
            ..row(object, receptacle, 1.0, source)
        };
        let rows = vec![
            dirty("sock", "bin", Source::Twc),
            row("shirt", "wardrobe", 1.0, Source::Twc),
            dirty("plate", "sink", Source::Behavior1k),
            dirty("cup", "bin", Source::Behavior1k),
            row("plate", "shelf", 1.0, Source::Behavior1k),
            row("mug", "bin", 1.0, Source::Behavior1k),
        ];
        let kb = KnowledgeBase::from_rows(rows.clone(), 1.0);
        let lifts = state::state_lifts(kb.rows());
        let l = |s: Source, r: &str| lifts[&State::Dirty][&s][r];
        // The bin is named by both sources, the wardrobe by TextWorld alone; γ = 1.
        let both = (l(Source::Twc, "bin") + l(Source::Behavior1k, "bin") + 1.0) / 3.0;
        assert!((kb.state_lift("bin", State::Dirty) - both).abs() < 1e-12);
        let one = (l(Source::Twc, "wardrobe") + 1.0) / 2.0;
        assert!((kb.state_lift("wardrobe", State::Dirty) - one).abs() < 1e-12);
        assert!(kb.state_lift("bin", State::Dirty) > 1.0);
        assert!(kb.state_lift("wardrobe", State::Dirty) < 1.0);
        // No source names the sofa, none says a thing wet: lift 1.
        assert_eq!(kb.state_lift("sofa", State::Dirty), 1.0);
        assert_eq!(kb.state_lift("bin", State::Wet), 1.0);
        // A heavier weight pulls the lift towards 1; the table without a source keeps it.
        let heavy = KnowledgeBase::from_rows(rows, 1.0).with_state_weight(10.0);
        let h = heavy.state_lift("bin", State::Dirty);
        assert!(h > 1.0 && h < both, "{h}");
        assert_eq!(
            heavy
                .without(Source::Procthor)
                .state_lift("bin", State::Dirty),
            h
        );
        assert_eq!(kb.rows_with_state(Source::Twc), 1);
    }

    #[test]
    fn synonyms_and_spellings_of_a_kind_are_one_kind() {
        let kb = KnowledgeBase::from_rows(
            vec![
                row("milk", "electric refrigerator", 1.0, Source::Behavior1k),
                row("milk", "fridge", 1.0, Source::Twc),
                row("mug", "counter top", 2.0, Source::Procthor),
                row("cup", "countertop", 1.0, Source::Behavior1k),
                row("plate", "countertop", 1.0, Source::Behavior1k),
            ],
            1.0,
        );
        assert_eq!(
            kb.receptacles().into_iter().collect::<Vec<_>>(),
            ["countertop", "fridge"]
        );
        assert_eq!(
            kb.votes("milk", "fridge"),
            [(Source::Behavior1k, 1.0), (Source::Twc, 1.0)]
        );
        assert_eq!(kb.votes("mug", "countertop"), [(Source::Procthor, 1.0)]);
    }

    #[test]
    fn a_missing_source_folder_says_how_to_fetch_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let err = load_source(dir.path(), Source::Behavior1k)
            .expect_err("missing")
            .to_string();
        assert!(
            err.contains("behavior-1k") && err.contains("fetch-assets"),
            "{err}"
        );
        std::fs::create_dir_all(dir.path().join("knowledge/behavior-100/a")).expect("mkdir");
        std::fs::write(
            dir.path().join("knowledge/behavior-100/a/problem0.bddl"),
            "(define (problem a)\n(:init (ontop a.n.01_1 b.n.01_1)\n",
        )
        .expect("writes");
        let err = load_source(dir.path(), Source::Behavior100)
            .expect_err("bad bddl")
            .to_string();
        assert!(
            err.contains("problem0.bddl") && err.contains("never closed"),
            "{err}"
        );
    }
}
