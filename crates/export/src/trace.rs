//! Reading a decision trace back (`navigate --trace`, `demo`): the JSON lines the navigator
//! writes (`oon_nav::TraceRecord`), as much of them as a viewer needs.

use serde_json::Value;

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

fn field<'a>(v: &'a Value, name: &str, line: usize) -> Result<&'a Value, ExportError> {
    v.get(name).ok_or_else(|| ExportError::Trace {
        line,
        reason: format!("no field `{name}`"),
    })
}

fn index(v: &Value, name: &str, line: usize) -> Result<usize, ExportError> {
    field(v, name, line)?
        .as_u64()
        .map(|x| x as usize)
        .ok_or_else(|| ExportError::Trace {
            line,
            reason: format!("`{name}` is not a whole number"),
        })
}

/// Parses trace text (JSON lines). Lines of kinds a viewer does not need (`outcome`) are
/// checked to be JSON objects with an `event` and otherwise skipped; blank lines are
/// ignored.
pub fn parse_trace(text: &str) -> Result<Trace, ExportError> {
    let mut trace = Trace::default();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        if raw.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(raw).map_err(|e| ExportError::Trace {
            line,
            reason: format!("not JSON: {e}"),
        })?;
        let event = field(&v, "event", line)?
            .as_str()
            .ok_or_else(|| ExportError::Trace {
                line,
                reason: "`event` is not a string".to_owned(),
            })?;
        match event {
            "goal" => {
                let goal = index(&v, "goal", line)?;
                let text = field(&v, "description", line)?
                    .as_str()
                    .unwrap_or_default()
                    .to_owned();
                if trace.goals.len() <= goal {
                    trace.goals.resize(goal + 1, String::new());
                    trace.found.resize(goal + 1, None);
                }
                trace.goals[goal] = text;
            }
            "decision" => {
                let at = field(&v, "robot_in_world", line)?;
                let xy = at
                    .as_array()
                    .filter(|a| a.len() == 2)
                    .and_then(|a| Some([a[0].as_f64()? as f32, a[1].as_f64()? as f32]))
                    .filter(|p| p.iter().all(|c| c.is_finite()))
                    .ok_or_else(|| ExportError::Trace {
                        line,
                        reason: "`robot_in_world` is not two finite numbers".to_owned(),
                    })?;
                let action = field(&v, "action", line)?;
                trace.decisions.push(TraceDecision {
                    goal: index(&v, "goal", line)?,
                    step: index(&v, "step", line)?,
                    robot_in_world: xy,
                    action: field(action, "kind", line)?
                        .as_str()
                        .unwrap_or_default()
                        .to_owned(),
                    action_id: action
                        .get("id")
                        .and_then(Value::as_u64)
                        .and_then(|x| u32::try_from(x).ok()),
                    action_caption: action
                        .get("caption")
                        .and_then(Value::as_str)
                        .map(str::to_owned),
                    reason: v
                        .get("reason")
                        .and_then(Value::as_str)
                        .unwrap_or_default()
                        .to_owned(),
                });
            }
            "end" => {
                // `End(GoalEnd)` is written flattened: its goal index is that of the last
                // goal record.
                let found = v
                    .get("found")
                    .and_then(Value::as_u64)
                    .and_then(|x| u32::try_from(x).ok());
                if let Some(last) = trace.found.last_mut() {
                    *last = found;
                }
            }
            "outcome" => {}
            other => {
                return Err(ExportError::Trace {
                    line,
                    reason: format!("unknown event {other:?} (goal, decision, outcome or end)"),
                });
            }
        }
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRACE: &str = r#"{"event":"goal","goal":0,"description":"the red mug","lookup":"text","target":3,"target_caption":"red mug","carriers":2,"candidates":[3],"method":"ours"}
{"event":"decision","goal":0,"step":0,"robot_in_world":[5.0,1.5],"unexplored":2,"candidates":[],"unreachable":[],"action":{"kind":"explore","id":2,"caption":"kitchen counter"},"reason":"commonsense","picker":null,"picker_failure":null}
{"event":"outcome","goal":0,"step":0,"observations":8,"added":[],"removed":[],"observed_carriers":[2],"verified":[[3,0.9]],"found":3}

{"event":"end","found":3,"reason":"found","actions":1,"explorations":1,"lookup":"text"}
"#;

    #[test]
    fn a_trace_gives_goals_decisions_and_what_was_found() {
        let t = parse_trace(TRACE).expect("parses");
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
        let cases = [
            ("{\"event\":\"goal\"", "line 1: not JSON"),
            ("{\"goal\":0}", "line 1: no field `event`"),
            (
                "\n{\"event\":\"teleport\"}",
                "line 2: unknown event \"teleport\"",
            ),
            (
                "{\"event\":\"decision\",\"goal\":0,\"step\":0,\"robot_in_world\":[1.0],\"action\":{\"kind\":\"stop\"}}",
                "line 1: `robot_in_world` is not two finite numbers",
            ),
            (
                "{\"event\":\"decision\",\"goal\":-1,\"step\":0,\"robot_in_world\":[1.0,2.0],\"action\":{\"kind\":\"stop\"}}",
                "line 1: `goal` is not a whole number",
            ),
        ];
        for (text, want) in cases {
            let e = parse_trace(text).expect_err(text).to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
