//! The decision trace: one [`TraceRecord`] per goal looked up, decision made, outcome
//! verified and goal ended (JSON lines, written and read back by the same types).

use serde::{Deserialize, Serialize};

use crate::method::Method;
use crate::protocol::{GoalEnd, LookupPath};

/// One ranked answer.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct QueryHit {
    /// The object.
    pub object_id: u32,
    /// Its most frequent caption.
    pub caption: String,
    /// Its carrier, if carried.
    pub carrier_id: Option<u32>,
    /// The carrier's caption.
    pub carrier_caption: Option<String>,
    /// Its room.
    pub room_id: Option<u32>,
    /// The room's type.
    pub room_type: Option<String>,
    /// The score (higher is better).
    pub score: f32,
}

/// Why the policy chose its action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// `F_t = 1`.
    Found,
    /// `CR_t = ∅`.
    NothingLeft,
    /// Every unexplored carrier is out of reach.
    NothingReachable,
    /// Rule 2: the candidate of highest `P_R`.
    HighestPriority,
    /// Rule 3: the commonsense picker's carrier.
    Commonsense,
    /// Rule 3, but the picker named no unexplored reachable carrier: the nearest one.
    NearestFallback,
}

/// A candidate in a trace record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceCandidate {
    /// Object id.
    pub object: u32,
    /// Its caption.
    pub caption: String,
    /// Its carrier.
    pub carrier: u32,
    /// `ss`.
    pub similarity: f32,
    /// `d̃`, metres.
    pub mean_depth_m: f32,
    /// `d`, metres.
    pub path_m: f32,
    /// `P_R`.
    pub priority: f32,
}

/// What kind of action a trace record's is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionKind {
    /// The goal is over.
    Stop,
    /// Explore a carrier.
    Explore,
    /// Go to a candidate.
    Goto,
}

impl ActionKind {
    /// Its name in the trace: `stop`, `explore` or `goto`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stop => "stop",
            Self::Explore => "explore",
            Self::Goto => "goto",
        }
    }
}

/// The action in a trace record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceAction {
    /// Stop, explore or go to.
    pub kind: ActionKind,
    /// The carrier explored, or the candidate's object.
    pub id: Option<u32>,
    /// Its caption.
    pub caption: Option<String>,
}

/// One line of the decision trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum TraceRecord {
    /// A goal was looked up.
    Goal {
        /// Index of the goal in the run.
        goal: usize,
        /// The goal in words.
        description: String,
        /// Which lookup ran (text, CLIP or captions).
        lookup: LookupPath,
        /// `O_target`, if the graph holds anything like it.
        target: Option<u32>,
        /// Its caption.
        target_caption: Option<String>,
        /// The lookup's best matches (up to three), `O_target` first when it was taken.
        hits: Vec<QueryHit>,
        /// `|CR_0|`.
        carriers: usize,
        /// `CT_0`.
        candidates: Vec<u32>,
        /// For a relational goal, the scan's other objects of its kind (`oon_nav::target::OthersOfKind`),
        /// by id in the scan's graph.
        others: Vec<u32>,
        /// The carriers at a relational goal's place, searched first.
        place: Vec<u32>,
        /// The method.
        method: Method,
    },
    /// The policy decided.
    Decision {
        /// Goal index.
        goal: usize,
        /// Action index within the goal.
        step: usize,
        /// `L_t`.
        robot_in_world: [f32; 2],
        /// `|CR_t|`.
        unexplored: usize,
        /// `CT_t`, ranked by `P_R` (reachable ones).
        candidates: Vec<TraceCandidate>,
        /// Candidates and carriers no path reaches.
        unreachable: Vec<u32>,
        /// `a_t`.
        action: TraceAction,
        /// Why.
        reason: Reason,
        /// The commonsense backend asked (rule 3), if any.
        picker: Option<String>,
        /// Why it gave no usable answer, if it did not.
        picker_failure: Option<String>,
    },
    /// What a visit showed.
    Outcome {
        /// Goal index.
        goal: usize,
        /// Action index within the goal.
        step: usize,
        /// Frames taken.
        observations: usize,
        /// Objects added to the graph, as (object, carrier).
        added: Vec<(u32, u32)>,
        /// Objects removed from the graph, as (object, the carrier it was listed on).
        removed: Vec<(u32, u32)>,
        /// `CR_observed`.
        observed_carriers: Vec<u32>,
        /// Objects checked on the explored carrier, with their verification scores.
        verified: Vec<(u32, f32)>,
        /// `F_{t+1}`.
        found: Option<u32>,
    },
    /// The goal ended.
    End(GoalEnd),
}
