//! Reading a decision trace back (`navigate --trace`, `demo`): the JSON lines the navigator
//! writes, read by the type that writes them (`oon_nav::TraceRecord`), and as much of them as
//! a viewer needs.

use oon_nav::TraceRecord;

use crate::ExportError;
/// One decision of the trace: where the robot was and what it chose.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceDecision {
    /// Goal index.
    pub goal: usize,
    /// Action index within the goal.
    pub step: usize,
    /// Where the robot was, world x–y.
    pub robot_in_world: [f32; 2],
    /// `stop`, `explore` or `goto`.
    pub action: String,
    /// The carrier explored or the candidate gone to.
    pub action_id: Option<u32>,
    /// Its caption.
    pub action_caption: Option<String>,
    /// Why (the policy's rule).
    pub reason: String,
}

/// What a trace holds: the goals' descriptions and every decision, in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Goal descriptions by goal index.
    pub goals: Vec<String>,
    /// Decisions in the order they were made.
    pub decisions: Vec<TraceDecision>,
    /// The object found per goal index (graph id), when the goal ended with one.
    pub found: Vec<Option<u32>>,
}

/// Parses trace text (JSON lines of [`TraceRecord`]s); blank lines are ignored. A line that
/// is not one is an error naming the line and what is wrong.
pub fn parse_trace(text: &str) -> Result<Trace, ExportError> {
    let mut trace = Trace::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let record: TraceRecord = serde_json::from_str(raw).map_err(|e| ExportError::Trace {
            line,
            reason: format!("not a trace record: {e}"),
        })?;
        match record {
            TraceRecord::Goal {
                goal, description, ..
            } => {
                if trace.goals.len() <= goal {
                    trace.goals.resize(goal + 1, String::new());
                    trace.found.resize(goal + 1, None);
                }
                trace.goals[goal] = description;
            }
            TraceRecord::Decision {
                goal,
                step,
                robot_in_world,
                action,
                reason,
                ..
            } => {
                if !robot_in_world.iter().all(|c| c.is_finite()) {
                    return Err(ExportError::Trace {
                        line,
                        reason: "`robot_in_world` is not two finite numbers".to_owned(),
                    });
                }
                trace.decisions.push(TraceDecision {
                    goal,
                    step,
                    robot_in_world,
                    action: action.kind.name().to_owned(),
                    action_id: action.id,
                    action_caption: action.caption,
                    reason: serde_json::to_value(reason)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_owned))
                        .unwrap_or_default(),
                });
            }
            // An end record's goal is that of the last goal record.
            TraceRecord::End(end) => {
                if let Some(last) = trace.found.last_mut() {
                    *last = end.found;
                }
            }
            TraceRecord::Outcome { .. } => {}
        }
    }
    Ok(trace)
}

#[cfg(test)]
pub(crate) mod tests {
    use oon_nav::{
        ActionKind, EndReason, GoalEnd, LookupPath, Method, Reason, TraceAction, TraceRecord,
    };

    use super::*;

    /// A trace as the navigator writes it: one goal, one decision, its outcome, the end.
    pub(crate) fn written_trace() -> String {
        let records = [
            TraceRecord::Goal {
                goal: 0,
                description: "the red mug".to_owned(),
                lookup: LookupPath::Text,
                target: Some(3),
                target_caption: Some("red mug".to_owned()),
                hits: Vec::new(),
                carriers: 2,
                candidates: vec![3],
                others: Vec::new(),
                place: Vec::new(),
                method: Method::Ours,
            },
            TraceRecord::Decision {
                goal: 0,
                step: 0,
                robot_in_world: [5.0, 1.5],
                unexplored: 2,
                candidates: Vec::new(),
                unreachable: Vec::new(),
                action: TraceAction {
                    kind: ActionKind::Explore,
                    id: Some(2),
                    caption: Some("kitchen counter".to_owned()),
                },
                reason: Reason::Commonsense,
                picker: None,
                picker_failure: None,
            },
            TraceRecord::Outcome {
                goal: 0,
                step: 0,
                observations: 8,
                added: Vec::new(),
                removed: Vec::new(),
                observed_carriers: vec![2],
                verified: vec![(3, 0.9)],
                found: Some(3),
            },
            TraceRecord::End(GoalEnd {
                found: Some(3),
                reason: EndReason::Found,
                actions: 1,
                explorations: 1,
                lookup: LookupPath::Text,
            }),
        ];
        let lines: Vec<String> = records
            .iter()
            .map(|r| serde_json::to_string(r).expect("a record serialises"))
            .collect();
        // A blank line between records is allowed.
        format!("{}\n{}\n{}\n\n{}\n", lines[0], lines[1], lines[2], lines[3])
    }

    #[test]
    fn a_trace_gives_goals_decisions_and_what_was_found() {
        let t = parse_trace(&written_trace()).expect("parses");
        assert_eq!(t.goals, vec!["the red mug".to_owned()]);
        assert_eq!(t.found, vec![Some(3)]);
        assert_eq!(t.decisions.len(), 1);
        let d = &t.decisions[0];
        assert_eq!((d.goal, d.step), (0, 0));
        assert_eq!(d.robot_in_world, [5.0, 1.5]);
        assert_eq!(d.action, "explore");
        assert_eq!(d.action_id, Some(2));
        assert_eq!(d.action_caption.as_deref(), Some("kitchen counter"));
        assert_eq!(d.reason, "commonsense");
    }

    #[test]
    fn malformed_lines_name_their_line_and_reason() {
        let decision = written_trace()
            .lines()
            .nth(1)
            .expect("a decision")
            .to_owned();
        let cases = [
            (
                "{\"event\":\"goal\"".to_owned(),
                "line 1: not a trace record",
            ),
            (
                "{\"goal\":0}".to_owned(),
                "line 1: not a trace record: missing field `event`",
            ),
            (
                "\n{\"event\":\"teleport\"}".to_owned(),
                "line 2: not a trace record: unknown variant `teleport`",
            ),
            (
                decision.replace("[5.0,1.5]", "[1.0]"),
                "line 1: not a trace record: invalid length 1",
            ),
            (
                decision.replace("\"goal\":0", "\"goal\":-1"),
                "line 1: not a trace record: invalid value: integer `-1`",
            ),
            (
                decision.replace("[5.0,1.5]", "[1e39,1.5]"),
                "line 1: `robot_in_world` is not two finite numbers",
            ),
        ];
        for (text, want) in cases {
            let e = parse_trace(&text).expect_err(&text).to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
