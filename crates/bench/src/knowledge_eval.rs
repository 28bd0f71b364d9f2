//! Object knowledge, measured on questions the knowledge base was not built from
//! (leave-one-source-out): for each source, the objects only it knows are asked of a table
//! built from the other sources.
//!
//! - **Five-way**: which of five receptacles holds the object — the one the source puts it
//!   on most, among four the source never puts it on (drawn from the source's receptacles
//!   with a seeded generator, options shuffled). Chance 0.2.
//! - **Paired**: two objects and two receptacles, each the source's first for one object and
//!   never used for the other; each object is asked to rank the two (in shuffled order). A
//!   ranking that ignores the object ranks the pair alike for both, so gets exactly one of the
//!   two right: chance 0.5, and only object knowledge passes.
//!
//! How far a source agrees with itself and with the others bounds what such questions can
//! show: the same questions on a BEHAVIOR source's objects, built from half its activities
//! and asked of a table of the other half ([`agreement_questions`], the object known), and on
//! the objects a source shares with another ([`Objects::Shared`]).
//!
//! The simulator's people-moves data is not used here.

use std::collections::BTreeMap;
use std::time::Instant;

use oon_core::{Commonsense, CommonsenseError};
use oon_kb::{KnowledgeBase, Source};
use rand::SeedableRng;
use rand::seq::{IndexedRandom, SliceRandom};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::{CarrierQuestion, Cluster, Estimate, cluster_estimate};

/// Two objects, each with the receptacle right for it and wrong for the other.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairQuestion {
    /// The source asked about.
    pub source: String,
    /// The objects.
    pub objects: [String; 2],
    /// `receptacles[i]` is right for `objects[i]`, wrong for the other.
    pub receptacles: [String; 2],
    /// Per object, whether its receptacle is shown first.
    pub own_first: [bool; 2],
}

/// The held-out questions of one source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldOut {
    /// The source.
    pub source: Source,
    /// Five-way questions (`scene` is the source's name).
    pub five_way: Vec<CarrierQuestion>,
    /// Paired questions.
    pub paired: Vec<PairQuestion>,
}

/// Which held-out objects to ask about: all, or one of two fixed halves (by a hash of the
/// object's name), so that a backend's parameters can be chosen on one half and reported on
/// the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectSplit {
    /// Every held-out object.
    #[default]
    All,
    /// The development half.
    Dev,
    /// The other half, for reporting.
    Test,
}

impl ObjectSplit {
    /// Whether `object` is in this split (FNV-1a of its name, even for `Dev`).
    pub fn contains(self, object: &str) -> bool {
        let mut h = oon_core::hash::Fnv1a::new();
        h.bytes(object.as_bytes());
        let h = h.finish();
        match self {
            Self::All => true,
            Self::Dev => h.is_multiple_of(2),
            Self::Test => !h.is_multiple_of(2),
        }
    }

    /// `all`, `dev` or `test`.
    pub fn name(self) -> &'static str {
        match self {
            Self::All => "all",
            Self::Dev => "dev",
            Self::Test => "test",
        }
    }
}

/// Which of a source's objects are asked about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objects {
    /// Those only this source knows: held out of a table built from the others.
    OnlyHere,
    /// Those this source and another know.
    Shared,
}

/// The questions on the objects of `source` that `objects` says and `split` holds (by name),
/// at most `limit` of each kind, drawn with a generator seeded by `seed`.
pub fn source_questions(
    kb: &KnowledgeBase,
    source: Source,
    objects: Objects,
    split: ObjectSplit,
    limit: usize,
    seed: u64,
) -> HeldOut {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ source as u64);
    let own: BTreeMap<&str, &BTreeMap<String, f64>> = kb.objects_of(source).collect();
    let receptacles: Vec<&str> = {
        let mut r: Vec<&str> = own
            .values()
            .flat_map(|m| m.keys().map(String::as_str))
            .collect();
        r.sort_unstable();
        r.dedup();
        r
    };
    // The objects asked about, with their first receptacle (the largest share of its
    // placements; ties to the name first in order).
    let asked = |o: &str| match objects {
        Objects::OnlyHere => kb.sources_of(o) == [source],
        Objects::Shared => kb.sources_of(o).len() > 1,
    };
    let mut firsts: Vec<(&str, &str)> = own
        .iter()
        .filter(|(o, _)| asked(o) && split.contains(o))
        .filter_map(|(o, m)| {
            m.iter()
                .fold(None, |b: Option<(&str, f64)>, (r, c)| match b {
                    Some((_, bc)) if bc >= *c => b,
                    _ => Some((r.as_str(), *c)),
                })
                .map(|(r, _)| (*o, r))
        })
        .collect();
    firsts.shuffle(&mut rng);
    let mut five_way = Vec::new();
    for &(o, right) in &firsts {
        if five_way.len() == limit {
            break;
        }
        let wrong: Vec<&str> = receptacles
            .iter()
            .copied()
            .filter(|r| !own[o].contains_key(*r))
            .collect();
        if wrong.len() < 4 {
            continue;
        }
        let mut options: Vec<String> = wrong
            .choose_multiple(&mut rng, 4)
            .map(|r| (*r).to_owned())
            .collect();
        options.push(right.to_owned());
        options.shuffle(&mut rng);
        let answer = options.iter().position(|r| r == right).unwrap_or(0);
        five_way.push(CarrierQuestion {
            scene: source.name().to_owned(),
            object: o.to_owned(),
            options,
            answer,
            room: None,
        });
    }
    let mut paired = Vec::new();
    let mut used = vec![false; firsts.len()];
    for i in 0..firsts.len() {
        if paired.len() == limit {
            break;
        }
        if used[i] {
            continue;
        }
        let (o1, r1) = firsts[i];
        let partner = (i + 1..firsts.len()).find(|&j| {
            let (o2, r2) = firsts[j];
            !used[j] && r1 != r2 && !own[o2].contains_key(r1) && !own[o1].contains_key(r2)
        });
        if let Some(j) = partner {
            used[i] = true;
            used[j] = true;
            let (o2, r2) = firsts[j];
            paired.push(PairQuestion {
                source: source.name().to_owned(),
                objects: [o1.to_owned(), o2.to_owned()],
                receptacles: [r1.to_owned(), r2.to_owned()],
                own_first: [rand::Rng::random(&mut rng), rand::Rng::random(&mut rng)],
            });
        }
    }
    HeldOut {
        source,
        five_way,
        paired,
    }
}

/// The questions of [`source_questions`] on the objects only `source` knows, built from one
/// of its [halves](KnowledgeBase::halves) and narrowed to the objects the other half places
/// too, with that other half's table to ask them of; `None` when no object is in both.
pub fn agreement_questions(
    kb: &KnowledgeBase,
    source: Source,
    split: ObjectSplit,
    limit: usize,
    seed: u64,
) -> Option<(KnowledgeBase, HeldOut)> {
    let [answering, asking] = kb.halves(source);
    let known = answering.objects();
    let rows: Vec<oon_kb::Row> = asking
        .rows()
        .iter()
        .filter(|r| known.contains(r.object.as_str()) && kb.sources_of(&r.object) == [source])
        .cloned()
        .collect();
    let asking = KnowledgeBase::from_rows(rows, 1.0);
    let questions = source_questions(&asking, source, Objects::OnlyHere, split, limit, seed);
    (!questions.five_way.is_empty()).then_some((answering, questions))
}

/// A ranking by the table's `P(r | o)` of each carrier's first caption, read as a kind of
/// the table by name alone (no words, no neighbours: what the table itself says).
pub fn table_ranking(
    kb: &KnowledgeBase,
) -> impl Fn(&str, &[Vec<String>]) -> Result<Vec<f32>, CommonsenseError> + '_ {
    move |target, carriers| {
        Ok(carriers
            .iter()
            .map(|c| c.first().map_or(0.0, |r| kb.p_receptacle(target, r) as f32))
            .collect())
    }
}

/// A ranking of carriers for a target: one score per carrier, higher is likelier
/// ([`Commonsense::rank_carriers`], or [`table_ranking`]).
pub type Ranking<'a> = &'a dyn Fn(&str, &[Vec<String>]) -> Result<Vec<f32>, CommonsenseError>;

/// `backend`'s ranking.
pub fn ranking_of(
    backend: &dyn Commonsense,
) -> impl Fn(&str, &[Vec<String>]) -> Result<Vec<f32>, CommonsenseError> + '_ {
    move |target, carriers| backend.rank_carriers(target, carriers)
}

/// How a backend did on the paired questions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedScore {
    /// The backend.
    pub backend: String,
    /// Pairs asked.
    pub pairs: usize,
    /// Share of the objects whose own receptacle ranked first (a tie counts half), with a
    /// 95% bootstrap interval over pairs.
    pub accuracy: Estimate,
    /// Mean latency per ranking, milliseconds.
    pub latency_ms_mean: f32,
    /// Each pair's part of the accuracy (its source the stratum), for [`pooled_score`].
    #[serde(skip)]
    pub outcomes: Vec<Cluster>,
}

/// Asks each pair of `questions` of `rank`, a ranking called `backend`.
pub fn score_pairs(
    backend: &str,
    rank: Ranking<'_>,
    questions: &[PairQuestion],
    seed: u64,
) -> Result<PairedScore, CommonsenseError> {
    let mut clusters = Vec::with_capacity(questions.len());
    let mut latency = 0.0f64;
    for q in questions {
        let mut right = 0.0f32;
        for i in 0..2 {
            let own = vec![q.receptacles[i].clone()];
            let other = vec![q.receptacles[1 - i].clone()];
            let options = if q.own_first[i] {
                vec![own, other]
            } else {
                vec![other, own]
            };
            let t0 = Instant::now();
            let s = rank(&q.objects[i], &options)?;
            latency += t0.elapsed().as_secs_f64() * 1000.0;
            let (own_s, other_s) = if q.own_first[i] {
                (s[0], s[1])
            } else {
                (s[1], s[0])
            };
            tracing::debug!(
                object = %q.objects[i],
                own = %q.receptacles[i],
                other = %q.receptacles[1 - i],
                own_s,
                other_s,
                "pair asked"
            );
            right += if own_s > other_s {
                1.0
            } else if own_s == other_s {
                0.5
            } else {
                0.0
            };
        }
        clusters.push(Cluster {
            house: q.source.clone(),
            sum: f64::from(right),
            count: 2.0,
        });
    }
    Ok(PairedScore {
        backend: backend.to_owned(),
        pairs: questions.len(),
        accuracy: cluster_estimate(&clusters, seed),
        latency_ms_mean: (latency / (2 * questions.len()).max(1) as f64) as f32,
        outcomes: clusters,
    })
}

/// One backend's scores on one source's held-out questions.
#[derive(Debug, Clone, serde::Serialize)]
pub struct HeldOutScore {
    /// The source whose objects were held out.
    pub source: String,
    /// Five-way questions: the right receptacle among four wrong ones.
    pub five_way: FiveWayScore,
    /// Paired questions: two objects, two receptacles.
    pub paired: PairedScore,
}

/// How a backend did on five-way questions, with intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FiveWayScore {
    /// The backend.
    pub backend: String,
    /// Questions asked.
    pub questions: usize,
    /// Share right at rank 1 (ties to the option shown first), 95% bootstrap interval.
    pub top1: Estimate,
    /// Share with the right one in the top 3.
    pub top3: Estimate,
    /// Chance level of top-1 (mean of 1 / options).
    pub chance_top1: f32,
    /// Mean latency per question, milliseconds.
    pub latency_ms_mean: f32,
    /// Each question's part of top-1 and of top-3 (its source the stratum), for [`pooled_score`].
    #[serde(skip)]
    pub outcomes: [Vec<Cluster>; 2],
}

/// Asks each of `questions` of `rank`, a ranking called `backend`.
pub fn score_five_way(
    backend: &str,
    rank: Ranking<'_>,
    questions: &[CarrierQuestion],
    seed: u64,
) -> Result<FiveWayScore, CommonsenseError> {
    let (mut top1, mut top3) = (Vec::new(), Vec::new());
    let (mut chance, mut latency) = (0.0f64, 0.0f64);
    for q in questions {
        let options: Vec<Vec<String>> = q.options.iter().map(|o| vec![o.clone()]).collect();
        let t0 = Instant::now();
        let scores = rank(&q.object, &options)?;
        latency += t0.elapsed().as_secs_f64() * 1000.0;
        let own = scores.get(q.answer).copied().unwrap_or(f32::NEG_INFINITY);
        tracing::debug!(object = %q.object, options = ?q.options, answer = q.answer, ?scores, "five-way asked");
        // Options ranked above the right one: higher, or equal and shown before it.
        let above = scores
            .iter()
            .enumerate()
            .filter(|&(i, s)| *s > own || (*s == own && i < q.answer))
            .count();
        let cluster = |hit: bool| Cluster {
            house: q.scene.clone(),
            sum: f64::from(u8::from(hit)),
            count: 1.0,
        };
        top1.push(cluster(above == 0));
        top3.push(cluster(above < 3));
        chance += 1.0 / q.options.len().max(1) as f64;
    }
    let n = questions.len().max(1) as f64;
    Ok(FiveWayScore {
        backend: backend.to_owned(),
        questions: questions.len(),
        top1: cluster_estimate(&top1, seed),
        top3: cluster_estimate(&top3, seed ^ 1),
        chance_top1: (chance / n) as f32,
        latency_ms_mean: (latency / n) as f32,
        outcomes: [top1, top3],
    })
}

/// One backend's `scores` on several sources as one score of source `all`: every question
/// and pair together, the intervals resampled within each source (so each keeps its
/// count), chance and latency means over the questions; `None` for no scores.
pub fn pooled_score(scores: &[HeldOutScore], seed: u64) -> Option<HeldOutScore> {
    let first = scores.first()?;
    let questions: usize = scores.iter().map(|s| s.five_way.questions).sum();
    let pairs: usize = scores.iter().map(|s| s.paired.pairs).sum();
    let mean_over = |n: usize, part: &dyn Fn(&HeldOutScore) -> (usize, f32)| {
        let total: f64 = scores
            .iter()
            .map(|s| {
                let (k, v) = part(s);
                k as f64 * f64::from(v)
            })
            .sum();
        (total / n.max(1) as f64) as f32
    };
    let outcomes = |k: usize| -> Vec<Cluster> {
        scores
            .iter()
            .flat_map(|s| s.five_way.outcomes[k].iter().cloned())
            .collect()
    };
    let five_outcomes = [outcomes(0), outcomes(1)];
    let pair_outcomes: Vec<Cluster> = scores
        .iter()
        .flat_map(|s| s.paired.outcomes.iter().cloned())
        .collect();
    Some(HeldOutScore {
        source: "all".to_owned(),
        five_way: FiveWayScore {
            backend: first.five_way.backend.clone(),
            questions,
            top1: cluster_estimate(&five_outcomes[0], seed),
            top3: cluster_estimate(&five_outcomes[1], seed ^ 1),
            chance_top1: mean_over(questions, &|s| {
                (s.five_way.questions, s.five_way.chance_top1)
            }),
            latency_ms_mean: mean_over(questions, &|s| {
                (s.five_way.questions, s.five_way.latency_ms_mean)
            }),
            outcomes: five_outcomes,
        },
        paired: PairedScore {
            backend: first.paired.backend.clone(),
            pairs,
            accuracy: cluster_estimate(&pair_outcomes, seed),
            latency_ms_mean: mean_over(pairs, &|s| (s.paired.pairs, s.paired.latency_ms_mean)),
            outcomes: pair_outcomes,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_kb::{Relation, Row};

    fn row(object: &str, receptacle: &str, source: Source) -> Row {
        Row {
            object: object.into(),
            relation: Relation::On,
            receptacle: receptacle.into(),
            count: 1.0,
            source,
            origin: "test".into(),
            room: None,
            state: None,
        }
    }

    /// Source twc alone knows six objects, each on its own receptacle; procthor knows a mug.
    fn kb() -> KnowledgeBase {
        let mut rows: Vec<Row> = (0..6)
            .map(|i| row(&format!("thing {i}"), &format!("place {i}"), Source::Twc))
            .collect();
        rows.push(row("mug", "place 0", Source::Twc));
        rows.push(row("mug", "shelf", Source::Procthor));
        KnowledgeBase::from_rows(rows, 1.0)
    }

    /// A fake backend for these unit tests: knows nothing of objects, ranks receptacles by
    /// name (object-blind).
    struct ObjectBlind;
    impl Commonsense for ObjectBlind {
        fn name(&self) -> &str {
            "blind"
        }
        fn is_carrier(&self, _: &[&str]) -> Result<bool, CommonsenseError> {
            Ok(true)
        }
        fn rank_carriers_in_room(
            &self,
            _: &str,
            carriers: &[Vec<String>],
            _: Option<&str>,
        ) -> Result<Vec<f32>, CommonsenseError> {
            Ok(carriers
                .iter()
                .map(|c| f32::from(c[0].as_bytes().last().copied().unwrap_or(0)))
                .collect())
        }
        fn room_type(&self, _: &[&str], _: &[String]) -> Result<usize, CommonsenseError> {
            Ok(0)
        }
    }

    /// A fake backend for these unit tests: knows each thing's place from its number.
    struct Knows;
    impl Commonsense for Knows {
        fn name(&self) -> &str {
            "knows"
        }
        fn is_carrier(&self, _: &[&str]) -> Result<bool, CommonsenseError> {
            Ok(true)
        }
        fn rank_carriers_in_room(
            &self,
            target: &str,
            carriers: &[Vec<String>],
            _: Option<&str>,
        ) -> Result<Vec<f32>, CommonsenseError> {
            let n = target.rsplit(' ').next().unwrap_or("");
            Ok(carriers
                .iter()
                .map(|c| f32::from(u8::from(c[0].ends_with(n))))
                .collect())
        }
        fn room_type(&self, _: &[&str], _: &[String]) -> Result<usize, CommonsenseError> {
            Ok(0)
        }
    }

    #[test]
    fn the_two_halves_of_the_objects_part_them() {
        let names = [
            "pen",
            "mug",
            "stapler",
            "phone charger",
            "hairbrush",
            "sock",
            "ladle",
        ];
        for n in names {
            assert!(ObjectSplit::All.contains(n));
            assert_ne!(
                ObjectSplit::Dev.contains(n),
                ObjectSplit::Test.contains(n),
                "{n}"
            );
        }
        let dev = names
            .iter()
            .filter(|n| ObjectSplit::Dev.contains(n))
            .count();
        assert!(dev > 0 && dev < names.len(), "both halves hold some: {dev}");
        let kb = kb();
        let all = source_questions(
            &kb,
            Source::Twc,
            Objects::OnlyHere,
            ObjectSplit::All,
            100,
            7,
        );
        let dev = source_questions(
            &kb,
            Source::Twc,
            Objects::OnlyHere,
            ObjectSplit::Dev,
            100,
            7,
        );
        let test = source_questions(
            &kb,
            Source::Twc,
            Objects::OnlyHere,
            ObjectSplit::Test,
            100,
            7,
        );
        assert_eq!(dev.five_way.len() + test.five_way.len(), all.five_way.len());
        assert!(
            dev.five_way
                .iter()
                .all(|q| ObjectSplit::Dev.contains(&q.object))
        );
        assert!(
            test.five_way
                .iter()
                .all(|q| ObjectSplit::Test.contains(&q.object))
        );
    }

    #[test]
    fn held_out_objects_only_with_wrong_options_the_source_never_uses() {
        let kb = kb();
        let q = source_questions(&kb, Source::Twc, Objects::OnlyHere, ObjectSplit::All, 10, 7);
        // The mug is known to procthor too: not held out.
        assert_eq!(q.five_way.len(), 6);
        for f in &q.five_way {
            assert!(f.object.starts_with("thing"));
            assert_eq!(f.options.len(), 5);
            let n = f.object.rsplit(' ').next().expect("a number");
            assert!(f.options[f.answer].ends_with(n));
            assert_eq!(f.options.iter().filter(|o| o.ends_with(n)).count(), 1);
        }
        assert_eq!(q.paired.len(), 3);
        assert_eq!(
            q,
            source_questions(&kb, Source::Twc, Objects::OnlyHere, ObjectSplit::All, 10, 7),
            "seeded"
        );
    }

    #[test]
    fn an_object_blind_ranking_gets_half_the_pairs_and_knowledge_all() {
        let kb = kb();
        let q = source_questions(&kb, Source::Twc, Objects::OnlyHere, ObjectSplit::All, 10, 7);
        let blind = score_pairs("blind", &ranking_of(&ObjectBlind), &q.paired, 1).expect("scores");
        assert_eq!(blind.accuracy.mean, 0.5);
        let knows = score_pairs("knows", &ranking_of(&Knows), &q.paired, 1).expect("scores");
        assert_eq!(knows.accuracy.mean, 1.0);
        let five = score_five_way("knows", &ranking_of(&Knows), &q.five_way, 1).expect("scores");
        assert_eq!((five.top1.mean, five.top3.mean), (1.0, 1.0));
        assert!((five.chance_top1 - 0.2).abs() < 1e-6);
        let blind =
            score_five_way("blind", &ranking_of(&ObjectBlind), &q.five_way, 1).expect("scores");
        assert!(blind.top1.mean < 1.0);
    }

    #[test]
    fn shared_objects_are_those_another_source_knows_too() {
        let kb = kb();
        let q = source_questions(&kb, Source::Twc, Objects::Shared, ObjectSplit::All, 10, 7);
        assert_eq!(q.five_way.len(), 1);
        assert_eq!(q.five_way[0].object, "mug");
        assert_eq!(q.five_way[0].options[q.five_way[0].answer], "place 0");
        // Procthor's one receptacle leaves no four wrong ones.
        let q = source_questions(
            &kb,
            Source::Procthor,
            Objects::Shared,
            ObjectSplit::All,
            10,
            7,
        );
        assert!(q.five_way.is_empty());
    }

    #[test]
    fn agreement_asks_one_half_what_the_other_half_placed() {
        // Twelve activities each put thing i on place i (i < 6) and an apple on the fridge;
        // a pear only in activity 0; the apple is known to twc too.
        let at = |object: &str, receptacle: &str, activity: usize| Row {
            origin: format!("activity_{activity}:init"),
            ..row(object, receptacle, Source::Behavior1k)
        };
        let mut rows: Vec<Row> = (0..12)
            .flat_map(|a| {
                let mut r: Vec<Row> = (0..6)
                    .map(|i| at(&format!("thing {i}"), &format!("place {i}"), a))
                    .collect();
                r.push(at("apple", "fridge", a));
                r
            })
            .collect();
        rows.push(at("pear", "bowl", 0));
        rows.push(row("apple", "bowl", Source::Twc));
        let kb = KnowledgeBase::from_rows(rows, 1.0);
        let (half, q) = agreement_questions(&kb, Source::Behavior1k, ObjectSplit::All, 10, 7)
            .expect("questions");
        assert_eq!(
            q.five_way.len(),
            6,
            "the things: not the pear, not the shared apple"
        );
        assert!(q.five_way.iter().all(|f| f.object.starts_with("thing")));
        let five = score_five_way("half", &table_ranking(&half), &q.five_way, 1).expect("scores");
        assert_eq!(five.top1.mean, 1.0, "the halves agree");
        let pairs = score_pairs("half", &table_ranking(&half), &q.paired, 1).expect("scores");
        assert_eq!(pairs.accuracy.mean, 1.0);
        // A source of one origin has nothing to agree with.
        assert!(agreement_questions(&kb, Source::Twc, ObjectSplit::All, 10, 7).is_none());
    }

    #[test]
    fn pooled_scores_count_each_question_once() {
        let kb = kb();
        let q = source_questions(&kb, Source::Twc, Objects::OnlyHere, ObjectSplit::All, 10, 7);
        let score = |name: &str, rank: Ranking<'_>| HeldOutScore {
            source: "twc".into(),
            five_way: score_five_way(name, rank, &q.five_way, 1).expect("scores"),
            paired: score_pairs(name, rank, &q.paired, 1).expect("scores"),
        };
        let knows = score("knows", &ranking_of(&Knows));
        // The same questions as another source's, asked of a ranking by the place's number
        // backwards.
        let mut wrong = score("knows", &|_, c: &[Vec<String>]| {
            Ok(c.iter().map(|o| -f32::from(o[0].as_bytes()[6])).collect())
        });
        wrong.source = "other".into();
        for o in wrong
            .five_way
            .outcomes
            .iter_mut()
            .chain([&mut wrong.paired.outcomes])
        {
            for c in o.iter_mut() {
                c.house = "other".into();
            }
        }
        let all = pooled_score(&[knows.clone(), wrong.clone()], 1).expect("a pooled score");
        assert_eq!(all.source, "all");
        assert_eq!(all.five_way.questions, 2 * q.five_way.len());
        assert_eq!(all.paired.pairs, 2 * q.paired.len());
        let mean = |a: f32, b: f32| (a + b) / 2.0;
        assert!(
            (all.five_way.top1.mean - mean(knows.five_way.top1.mean, wrong.five_way.top1.mean))
                .abs()
                < 1e-6
        );
        assert!(
            (all.paired.accuracy.mean
                - mean(knows.paired.accuracy.mean, wrong.paired.accuracy.mean))
            .abs()
                < 1e-6
        );
        assert!(
            all.five_way.top1.lo < all.five_way.top1.hi,
            "{:?}",
            all.five_way.top1
        );
        assert!((all.five_way.chance_top1 - 0.2).abs() < 1e-6);
        assert_eq!(
            pooled_score(std::slice::from_ref(&knows), 1).map(|p| p.five_way.top1),
            Some(knows.five_way.top1)
        );
        assert!(pooled_score(&[], 1).is_none());
    }
}
