//! SR and SPL by goal level — category goals ("a mug": any mug counts) against instance
//! goals ("the white mug", relational, image: only that one), as the paper's semantic and
//! instance levels — and by goal kind, per method, each with its 95% bootstrap interval.

use oon_nav::Method;
use oon_sim::{GoalKind, GoalLevel};
use serde::Serialize;

use crate::{Estimate, GoalResult, RunRecord, estimate};

/// The goals of one level or kind that a method ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupRates {
    /// `category` or `instance` for a level; `category`, `text`, `relational`, `image` for a
    /// kind.
    pub group: &'static str,
    /// Goals in the group.
    pub goals: usize,
    /// Success rate.
    pub sr: Estimate,
    /// SPL.
    pub spl: Estimate,
}

/// One method's rates by goal level and by goal kind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelRates {
    /// The method.
    pub method: Method,
    /// By level, in [`GoalLevel::ALL`]'s order.
    pub levels: Vec<GroupRates>,
    /// By kind, in [`GoalKind::ALL`]'s order.
    pub kinds: Vec<GroupRates>,
}

impl LevelRates {
    /// The rates of `method` over every goal of `records` (its runs).
    pub fn new(method: Method, records: &[&RunRecord]) -> Self {
        let all: Vec<&GoalResult> = records.iter().flat_map(|r| r.goals.iter()).collect();
        let seed = 3000 + 20 * method as u64;
        let group = |group: &'static str, of: &dyn Fn(&GoalResult) -> bool, seed: u64| {
            let mine: Vec<&&GoalResult> = all.iter().filter(|g| of(g)).collect();
            let sr: Vec<f32> = mine
                .iter()
                .map(|g| f32::from(u8::from(g.success)))
                .collect();
            let spl: Vec<f32> = mine.iter().map(|g| g.spl).collect();
            GroupRates {
                group,
                goals: mine.len(),
                sr: estimate(&sr, seed),
                spl: estimate(&spl, seed + 1),
            }
        };
        let levels = GoalLevel::ALL
            .iter()
            .zip(0u64..)
            .map(|(&l, i)| group(l.name(), &|g| g.kind.level() == l, seed + 2 * i))
            .collect();
        let kinds = GoalKind::ALL
            .iter()
            .zip(0u64..)
            .map(|(&k, i)| group(k.name(), &|g| g.kind == k, seed + 10 + 2 * i))
            .collect();
        Self {
            method,
            levels,
            kinds,
        }
    }

    /// The level or kind called `name` (levels first).
    pub fn group(&self, name: &str) -> Option<&GroupRates> {
        self.levels
            .iter()
            .chain(&self.kinds)
            .find(|g| g.group == name)
    }
}

/// The header of [`level_rows`]' table.
pub fn level_header() -> Vec<String> {
    let mut h = vec!["method".to_owned()];
    for l in GoalLevel::ALL {
        h.push(format!("{} goals", l.name()));
        h.push(format!("{} SR [95% CI]", l.name()));
        h.push(format!("{} SPL [95% CI]", l.name()));
    }
    for k in GoalKind::ALL
        .iter()
        .filter(|k| k.level() == GoalLevel::Instance)
    {
        h.push(format!("{} SR / SPL (goals)", k.name()));
    }
    h
}

/// One row per method: goals, SR and SPL of each level with their intervals, then SR / SPL
/// of each instance kind (the category kind is the category level).
pub fn level_rows(rates: &[LevelRates]) -> Vec<Vec<String>> {
    rates
        .iter()
        .map(|r| {
            let mut row = vec![r.method.name().to_owned()];
            for g in &r.levels {
                row.push(g.goals.to_string());
                row.push(g.sr.cell(3));
                row.push(g.spl.cell(3));
            }
            for (k, g) in GoalKind::ALL.iter().zip(&r.kinds) {
                if k.level() == GoalLevel::Instance {
                    row.push(format!(
                        "{:.3} / {:.3} ({})",
                        g.sr.mean, g.spl.mean, g.goals
                    ));
                }
            }
            row
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(kind: GoalKind, success: bool) -> GoalResult {
        GoalResult {
            goal: "a mug".to_owned(),
            kind,
            success,
            instance_success: success,
            path_length: 2.0,
            shortest_path: 1.0,
            spl: if success { 0.5 } else { 0.0 },
            explorations: 0,
            actions: 1,
            stopped_at: [0.0, 0.0],
            target_true_id: "Mug|1".to_owned(),
            target_found_id: None,
            reached_id: None,
            ended: None,
            lookup: None,
            failure: None,
        }
    }

    #[test]
    fn goals_are_told_apart_by_level_and_kind() {
        let record = RunRecord {
            house: "h".to_owned(),
            sequence: 0,
            method: Method::Ours,
            goals: vec![
                goal(GoalKind::Category, true),
                goal(GoalKind::Category, true),
                goal(GoalKind::Text, false),
                goal(GoalKind::Image, true),
            ],
        };
        let r = LevelRates::new(Method::Ours, &[&record]);
        let category = r.group("category").expect("a level");
        assert_eq!(
            (category.goals, category.sr.mean, category.spl.mean),
            (2, 1.0, 0.5)
        );
        let instance = r.group("instance").expect("a level");
        assert_eq!((instance.goals, instance.sr.mean), (2, 0.5));
        assert_eq!(
            r.group("text").map(|g| (g.goals, g.sr.mean)),
            Some((1, 0.0))
        );
        assert_eq!(r.group("relational").map(|g| g.goals), Some(0));
        let rows = level_rows(&[r]);
        assert_eq!(rows[0].len(), level_header().len());
        assert_eq!(rows[0][1], "2");
    }
}
