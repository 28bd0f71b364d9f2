//! The cluster bootstrap the navigation numbers are reported with: a sequence's goals are not
//! independent (the robot starts each where it stopped the last, in the same house, with the
//! graph the earlier goals made), so intervals resample whole sequences, and they resample
//! them within each house (stratified), so every resample has as many sequences of each
//! house as the data. Every statistic is a ratio of sums over sequences — a rate over goals
//! is Σ successes / Σ goals, a rate over sequences Σ values / Σ 1 — so one routine serves all.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Estimate;

/// Resamples per interval.
pub const RESAMPLES: usize = 2000;

/// One sequence's part of a statistic: the house it ran in (the stratum), the sum of its
/// values and how many values it has (goals, or 1 for a per-sequence value).
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// The stratum: the house.
    pub house: String,
    /// Σ of the sequence's values.
    pub sum: f64,
    /// How many values (a weight ≥ 0; a cluster with none is left out).
    pub count: f64,
}

impl Cluster {
    /// A cluster of `values` in `house`.
    pub fn of(house: &str, values: impl IntoIterator<Item = f32>) -> Self {
        let (sum, count) = values
            .into_iter()
            .fold((0.0, 0.0), |(s, n), v| (s + f64::from(v), n + 1.0));
        Self {
            house: house.to_owned(),
            sum,
            count,
        }
    }
}

/// Σ sum / Σ count over `clusters` with a 95% percentile interval from [`RESAMPLES`]
/// stratified cluster-bootstrap resamples seeded by `seed`: per house, as many of its
/// clusters as it has, drawn with replacement. No clusters (or no values): all zero.
pub fn cluster_estimate(clusters: &[Cluster], seed: u64) -> Estimate {
    let kept: Vec<&Cluster> = clusters.iter().filter(|c| c.count > 0.0).collect();
    let total: f64 = kept.iter().map(|c| c.count).sum();
    if kept.is_empty() || total <= 0.0 {
        return Estimate {
            mean: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
    }
    let mean = (kept.iter().map(|c| c.sum).sum::<f64>() / total) as f32;
    // Houses in name order: the resamples do not depend on the order houses came in.
    let mut strata: BTreeMap<&str, Vec<(f64, f64)>> = BTreeMap::new();
    for c in &kept {
        strata
            .entry(c.house.as_str())
            .or_default()
            .push((c.sum, c.count));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut means: Vec<f32> = (0..RESAMPLES)
        .map(|_| {
            let (mut s, mut n) = (0.0, 0.0);
            for members in strata.values() {
                for _ in 0..members.len() {
                    let (cs, cn) = members[rng.random_range(0..members.len())];
                    s += cs;
                    n += cn;
                }
            }
            (s / n) as f32
        })
        .collect();
    means.sort_by(f32::total_cmp);
    Estimate {
        mean,
        lo: means[RESAMPLES * 25 / 1000],
        hi: means[RESAMPLES * 975 / 1000 - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate;

    /// 40 sequences of 5 goals in one house, half of all goals succeeding: `correlated`, a
    /// sequence's goals all succeed or all fail; otherwise every sequence has the same mix.
    fn sequences(correlated: bool) -> Vec<Vec<f32>> {
        (0..40)
            .map(|s| {
                (0..5)
                    .map(|g| {
                        let on = if correlated {
                            s % 2 == 0
                        } else {
                            (s + g) % 2 == 0
                        };
                        f32::from(u8::from(on))
                    })
                    .collect()
            })
            .collect()
    }

    fn clusters(seqs: &[Vec<f32>], house: &str) -> Vec<Cluster> {
        seqs.iter()
            .map(|v| Cluster::of(house, v.iter().copied()))
            .collect()
    }

    #[test]
    fn seeded_and_deterministic_and_brackets_the_mean() {
        let c = clusters(&sequences(true), "a");
        let e = cluster_estimate(&c, 5);
        assert_eq!(e, cluster_estimate(&c, 5));
        let varied: Vec<Cluster> = (0..30u16)
            .map(|i| Cluster::of("a", [f32::from(i * 7 % 11) / 10.0, f32::from(i % 3)]))
            .collect();
        let v = cluster_estimate(&varied, 5);
        assert_eq!(v, cluster_estimate(&varied, 5));
        assert_ne!(
            v,
            cluster_estimate(&varied, 6),
            "another seed, other resamples"
        );
        assert!(e.lo < e.mean && e.mean < e.hi, "{e:?}");
        let none = cluster_estimate(&[], 1);
        assert_eq!((none.mean, none.lo, none.hi), (0.0, 0.0, 0.0));
        let same = cluster_estimate(&clusters(&vec![vec![0.25; 3]; 10], "a"), 1);
        assert_eq!((same.lo, same.mean, same.hi), (0.25, 0.25, 0.25));
    }

    #[test]
    fn correlated_goals_within_a_sequence_widen_the_interval() {
        let correlated = sequences(true);
        let iid = sequences(false);
        let width = |e: Estimate| e.hi - e.lo;
        let clustered = cluster_estimate(&clusters(&correlated, "a"), 1);
        let mixed = cluster_estimate(&clusters(&iid, "a"), 1);
        assert_eq!(clustered.mean, 0.5);
        assert_eq!(mixed.mean, 0.5);
        // The plain per-goal bootstrap cannot tell the two apart; the cluster one can.
        let flat: Vec<f32> = correlated.iter().flatten().copied().collect();
        let per_goal = estimate(&flat, 1);
        assert!(
            width(clustered) > 1.8 * width(per_goal),
            "{clustered:?} vs per-goal {per_goal:?}"
        );
        assert!(
            width(clustered) > 3.0 * width(mixed),
            "{clustered:?} vs {mixed:?}"
        );
    }

    #[test]
    fn resamples_keep_each_house_s_share() {
        // House a always fails, house b always succeeds, 10 sequences each: stratified, every
        // resample has 10 of each, so the pooled rate is 0.5 in all of them.
        let mut c = clusters(&vec![vec![0.0; 4]; 10], "a");
        c.extend(clusters(&vec![vec![1.0; 4]; 10], "b"));
        let e = cluster_estimate(&c, 3);
        assert_eq!((e.lo, e.mean, e.hi), (0.5, 0.5, 0.5), "{e:?}");
        // Pooled without strata, the share of b varies and so does the rate.
        let one: Vec<Cluster> = c
            .iter()
            .map(|x| Cluster {
                house: "all".to_owned(),
                ..x.clone()
            })
            .collect();
        let e = cluster_estimate(&one, 3);
        assert!(e.hi - e.lo > 0.2, "{e:?}");
        // The order clusters come in does not matter across houses.
        let mut swapped = c[10..].to_vec();
        swapped.extend_from_slice(&c[..10]);
        assert_eq!(cluster_estimate(&c, 9), cluster_estimate(&swapped, 9));
    }
}
