//! BEHAVIOR's activity definitions (BDDL): where an activity's objects are at its start
//! (`:init`) and where it leaves them (`:goal`), as `ontop` / `inside` / `under` relations
//! between object kinds (WordNet synsets).
//!
//! Instances (`jar.n.01_2`) are named by their synset; variables of the goal's quantifiers
//! (`forall`, `exists`, `forn`, `forpairs`, `fornpairs`: `(?jar.n.01 - jar.n.01)`) by the
//! kind they range over. A relation under `not` says where a thing is *not* and is left
//! out; so are the agent and the relations that say nothing about keeping (`covered`,
//! `nextto`, …). A placement's room is its receptacle's: the room `:init` puts that
//! instance in (`(inroom countertop.n.01_1 kitchen)`), or the room of what `:init` puts
//! the receptacle on, in or under (a basket on a kitchen floor is in the kitchen). A
//! placement's state is its object's in the same part ([`State`]): dirty when `covered` by
//! a stain, dust, dirt, … (`stained`, `dusty`), wet when `saturated` or `covered` by water
//! (`soaked`). What a goal says is *not* dirty is where the activity cleaned it (a
//! dishwasher, a sink), not where clean things are kept, so it says no state.

use std::collections::BTreeMap;

use crate::sexpr::{self, Sexpr, SyntaxError};
use crate::words::{instance_synset, synset_words};
use crate::{Relation, State};

/// Which part of the definition a placement comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// Where things are when the activity starts.
    Init,
    /// Where the activity leaves them.
    Goal,
}

/// One relation of a definition: `object` is `relation` `receptacle` (both in words).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Placement {
    /// The thing placed, in words ("pack of ground beef").
    pub object: String,
    /// How.
    pub relation: Relation,
    /// Where, in words ("electric refrigerator").
    pub receptacle: String,
    /// Init or goal.
    pub part: Part,
    /// The room its receptacle is in (`kitchen`, `living_room`), when the definition says.
    pub room: Option<String>,
    /// The object's state in that part, when the definition says.
    pub state: Option<State>,
}

/// The placements of one problem file's text, in file order.
pub fn placements(text: &str) -> Result<Vec<Placement>, SyntaxError> {
    let top = sexpr::parse(text)?;
    let define = top
        .iter()
        .find(|e| e.is_form("define"))
        .ok_or_else(|| SyntaxError {
            line: 1,
            reason: "no (define …)".into(),
        })?;
    let sections = define.list().unwrap_or_default();
    let section = |name: &str| sections.iter().find(|s| s.is_form(name));
    let facts = section(":init")
        .and_then(Sexpr::list)
        .map(|l| l.get(1..).unwrap_or_default())
        .unwrap_or_default();
    let rooms = instance_rooms(facts);
    let mut out = Vec::new();
    let mut init_states = BTreeMap::new();
    for fact in facts {
        collect_states(fact, &mut init_states);
    }
    let init = Context {
        vars: &BTreeMap::new(),
        rooms: &rooms,
        states: &init_states,
        part: Part::Init,
    };
    for fact in facts {
        push_relation(fact, &init, &mut out);
    }
    if let Some(goal) = section(":goal") {
        let mut vars = BTreeMap::new();
        collect_variables(goal, &mut vars);
        let mut states = BTreeMap::new();
        collect_states(goal, &mut states);
        let cx = Context {
            vars: &vars,
            rooms: &rooms,
            states: &states,
            part: Part::Goal,
        };
        walk_goal(goal, &cx, &mut out);
    }
    Ok(out)
}

/// What a relation's kinds, room and state are read with.
struct Context<'a> {
    /// Variables by the kind they range over.
    vars: &'a BTreeMap<String, String>,
    /// Instances by room.
    rooms: &'a BTreeMap<String, String>,
    /// Instances and variables (without `?`) by state.
    states: &'a BTreeMap<String, State>,
    part: Part,
}

/// The state every instance or variable (without `?`) is said to be in under `e`: the first
/// said for each. What is said *not* to be dirty is where an activity cleaned it (a
/// dishwasher, a sink), not where clean things are kept, so a `not` says no state.
fn collect_states(e: &Sexpr, out: &mut BTreeMap<String, State>) {
    let Some(items) = e.list() else { return };
    if e.is_form("not") {
        return;
    }
    let said = match items {
        [Sexpr::Atom(head, _), Sexpr::Atom(a, _), Sexpr::Atom(b, _)]
            if head == "covered" || head == "saturated" =>
        {
            let substance = synset_words(instance_synset(b));
            substance
                .as_deref()
                .and_then(State::of_covering)
                .map(|s| (a, s))
        }
        [Sexpr::Atom(head, _), Sexpr::Atom(a, _)] => match head.as_str() {
            "stained" | "dusty" => Some((a, State::Dirty)),
            "soaked" => Some((a, State::Wet)),
            _ => None,
        },
        _ => None,
    };
    if let Some((name, state)) = said {
        out.entry(name.trim_start_matches('?').to_owned())
            .or_insert(state);
        return;
    }
    for i in items {
        collect_states(i, out);
    }
}

/// The room of every instance `facts` place: its own `inroom`, else that of the instance
/// it is on, in or under (followed as far as the facts go).
fn instance_rooms(facts: &[Sexpr]) -> BTreeMap<String, String> {
    let mut rooms = BTreeMap::new();
    let mut on = BTreeMap::new();
    for f in facts {
        if let Some([Sexpr::Atom(head, _), Sexpr::Atom(a, _), Sexpr::Atom(b, _)]) = f.list() {
            if head == "inroom" {
                rooms.insert(a.clone(), b.clone());
            } else if Relation::from_bddl(head).is_some() {
                on.insert(a.clone(), b.clone());
            }
        }
    }
    for start in on.keys() {
        if rooms.contains_key(start) {
            continue;
        }
        let mut at = start;
        for _ in 0..on.len() {
            match on.get(at) {
                Some(next) => at = next,
                None => break,
            }
            if let Some(room) = rooms.get(at) {
                rooms.insert(start.clone(), room.clone());
                break;
            }
        }
    }
    rooms
}

/// Every `(?v - kind)` declaration under `e`.
fn collect_variables(e: &Sexpr, vars: &mut BTreeMap<String, String>) {
    let Some(items) = e.list() else { return };
    if let [
        Sexpr::Atom(v, _),
        Sexpr::Atom(dash, _),
        Sexpr::Atom(kind, _),
    ] = items
        && v.starts_with('?')
        && dash == "-"
    {
        vars.insert(v.clone(), kind.clone());
        return;
    }
    for i in items {
        collect_variables(i, vars);
    }
}

fn walk_goal(e: &Sexpr, cx: &Context<'_>, out: &mut Vec<Placement>) {
    if e.is_form("not") {
        return;
    }
    if push_relation(e, cx, out) {
        return;
    }
    for i in e.list().unwrap_or_default() {
        walk_goal(i, cx, out);
    }
}

/// Pushes `e` if it is `(relation a b)` between two kinds; whether it was a relation form.
fn push_relation(e: &Sexpr, cx: &Context<'_>, out: &mut Vec<Placement>) -> bool {
    let Some([Sexpr::Atom(head, _), Sexpr::Atom(a, _), Sexpr::Atom(b, _)]) = e.list() else {
        return false;
    };
    let Some(relation) = Relation::from_bddl(head) else {
        return false;
    };
    let kind = |name: &str| {
        let synset = cx
            .vars
            .get(name)
            .map_or_else(|| instance_synset(name), String::as_str);
        synset_words(synset)
    };
    if let (Some(object), Some(receptacle)) = (kind(a), kind(b))
        && object != "agent"
        && object != receptacle
    {
        // A goal names an instance as `?cabinet.n.01_1`; a quantified variable has no room.
        let room = cx.rooms.get(b.trim_start_matches('?')).cloned();
        out.push(Placement {
            object,
            relation,
            receptacle,
            part: cx.part,
            room,
            state: cx.states.get(a.trim_start_matches('?')).copied(),
        });
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const PROBLEM: &str = "(define (problem putting_away-0)
    (:domain omnigibson)
    (:objects
        sack.n.01_1 - sack.n.01
        canned_food.n.01_1 canned_food.n.01_2 - canned_food.n.01
        cabinet.n.01_1 - cabinet.n.01
        floor.n.01_1 - floor.n.01
        agent.n.01_1 - agent.n.01
    )
    (:init
        (ontop sack.n.01_1 floor.n.01_1)
        (inside canned_food.n.01_1 sack.n.01_1)
        (not (dusty cabinet.n.01_1))
        (inroom cabinet.n.01_1 kitchen)
        (ontop agent.n.01_1 floor.n.01_1)
    )
    (:goal
        (and
            (forall (?canned_food.n.01 - canned_food.n.01)
                (inside ?canned_food.n.01 ?cabinet.n.01_1))
            (not (inside ?sack.n.01_1 ?cabinet.n.01_1))
            (exists (?x - sack.n.01) (nextto ?x ?cabinet.n.01_1))
        )
    )
)";

    #[test]
    fn init_and_goal_relations_by_kind_without_negations_or_the_agent() {
        let p = placements(PROBLEM).expect("parses");
        let got: Vec<(&str, Relation, &str, Part, Option<&str>)> = p
            .iter()
            .map(|p| {
                let room = p.room.as_deref();
                (
                    p.object.as_str(),
                    p.relation,
                    p.receptacle.as_str(),
                    p.part,
                    room,
                )
            })
            .collect();
        // The floor is in no room here; the cabinet is in the kitchen.
        assert_eq!(
            got,
            [
                ("sack", Relation::On, "floor", Part::Init, None),
                ("canned food", Relation::In, "sack", Part::Init, None),
                (
                    "canned food",
                    Relation::In,
                    "cabinet",
                    Part::Goal,
                    Some("kitchen")
                ),
            ]
        );
    }

    #[test]
    fn a_receptacle_takes_the_room_of_what_it_stands_on() {
        let text = "(define (problem p)
            (:init
                (ontop basket.n.01_1 floor.n.01_1)
                (inroom floor.n.01_1 bedroom)
                (inside sock.n.01_1 basket.n.01_1)
                (ontop cup.n.01_1 table.n.02_1))
            (:goal (and (inside ?sock.n.01_1 ?basket.n.01_1))))";
        let placed = placements(text).expect("parses");
        let rooms: Vec<(&str, Option<&str>)> = placed
            .iter()
            .map(|p| (p.object.as_str(), p.room.as_deref()))
            .collect();
        assert_eq!(
            rooms,
            [
                ("basket", Some("bedroom")),
                ("sock", Some("bedroom")),
                ("cup", None),
                ("sock", Some("bedroom")),
            ]
        );
    }

    #[test]
    fn a_placement_takes_the_state_its_part_says() {
        let text = "(define (problem laundry)
            (:init
                (inside sock.n.01_1 hamper.n.02_1)
                (covered sock.n.01_1 stain.n.01_1)
                (ontop towel.n.01_1 floor.n.01_1)
                (saturated towel.n.01_1 water.n.06_1)
                (inside plate.n.04_1 sink.n.01_1)
                (covered plate.n.04_1 olive_oil.n.01_1)
                (ontop sweater.n.01_1 bed.n.01_1)
                (dusty sweater.n.01_1))
            (:goal (and
                (forall (?sock.n.01 - sock.n.01)
                    (and (not (covered ?sock.n.01 ?stain.n.01_1))
                         (inside ?sock.n.01 ?drawer.n.01_1)))
                (not (saturated ?towel.n.01_1 ?water.n.06_1))
                (ontop ?towel.n.01_1 ?rack.n.01_1))))";
        let placed = placements(text).expect("parses");
        let states: Vec<(&str, &str, Part, Option<State>)> = placed
            .iter()
            .map(|p| (p.object.as_str(), p.receptacle.as_str(), p.part, p.state))
            .collect();
        assert_eq!(
            states,
            [
                ("sock", "hamper", Part::Init, Some(State::Dirty)),
                ("towel", "floor", Part::Init, Some(State::Wet)),
                // Oil is no dirt.
                ("plate", "sink", Part::Init, None),
                ("sweater", "bed", Part::Init, Some(State::Dirty)),
                // Cleaned, not kept clean.
                ("sock", "drawer", Part::Goal, None),
                // Not wet is not kept apart.
                ("towel", "rack", Part::Goal, None),
            ]
        );
    }

    #[test]
    fn a_file_without_define_or_unbalanced_is_refused() {
        assert!(placements("(problem x)").is_err());
        let err = placements("(define (problem x)\n (:init (ontop a.n.01_1 b.n.01_1)\n")
            .expect_err("unbalanced");
        assert!(err.reason.contains("never closed"), "{err}");
    }
}
