//! The methods the navigator runs: the paper's and its baselines, by name.

use serde::Serialize;

/// The methods the loop can run: the paper's and its baselines (same loop, same perception).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The paper's method: candidates by P_R, commonsense exploration, adaptation,
    /// verification by text and image.
    Ours,
    /// `ours` with verification by SBERT only.
    OursText,
    /// `ours` with verification by the image check only.
    OursLlm,
    /// No candidates: explore carriers in random order.
    OnlyCarriersRandom,
    /// No candidates: explore the carrier the commonsense backend picks.
    OnlyCarriersLlm,
    /// The paper's no-update: `ours` on the scan's graph throughout — the graph does not
    /// change, within or between goals (no adaptation). What a visit's frames show is
    /// matched against the scan's graph only to verify what the explored carrier holds.
    NoUpdate,
    /// `ours` with the graph restored to the scan's at every goal: it adapts within a goal,
    /// and what one goal learns is forgotten by the next.
    ResetEachGoal,
    /// GOAT-style: the target's last known place, then the nearest unexplored carrier.
    NearestUnexplored,
    /// The shortest path to the true location (needs the ground truth: the simulator's
    /// runner does it; the navigator refuses it).
    Oracle,
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Method; 9] = [
        Method::Ours,
        Method::OursText,
        Method::OursLlm,
        Method::OnlyCarriersRandom,
        Method::OnlyCarriersLlm,
        Method::NoUpdate,
        Method::ResetEachGoal,
        Method::NearestUnexplored,
        Method::Oracle,
    ];

    /// Its name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::Ours => "ours",
            Method::OursText => "ours-text",
            Method::OursLlm => "ours-llm",
            Method::OnlyCarriersRandom => "only-carriers-random",
            Method::OnlyCarriersLlm => "only-carriers-llm",
            Method::NoUpdate => "no-update",
            Method::ResetEachGoal => "reset-each-goal",
            Method::NearestUnexplored => "nearest-unexplored",
            Method::Oracle => "oracle",
        }
    }

    /// Whether it goes to candidates (rule 2; the only-carriers baselines explore carriers
    /// alone).
    pub fn uses_candidates(self) -> bool {
        !matches!(self, Method::OnlyCarriersRandom | Method::OnlyCarriersLlm)
    }

    /// Whether observations change the navigator's graph (all but the paper's no-update).
    pub fn adapts(self) -> bool {
        self != Method::NoUpdate
    }
}

/// A method name no method has ([`Method`]'s `FromStr`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown method {name:?}: use one of {}", Method::ALL.map(Method::name).join(", "))]
pub struct UnknownMethod {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for Method {
    type Err = UnknownMethod;

    /// The method called `name` ([`Method::name`]).
    fn from_str(name: &str) -> Result<Self, UnknownMethod> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| UnknownMethod {
                name: name.to_owned(),
            })
    }
}
