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
//! the receptacle on, in or under (a basket on a kitchen floor is in the kitchen).

use std::collections::BTreeMap;

use crate::Relation;
use crate::sexpr::{self, Sexpr, SyntaxError};
use crate::words::{instance_synset, synset_words};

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
    for fact in facts {
        push_relation(fact, &BTreeMap::new(), Part::Init, &rooms, &mut out);
    }
    if let Some(goal) = section(":goal") {
        let mut vars = BTreeMap::new();
        collect_variables(goal, &mut vars);
        walk_goal(goal, &vars, &rooms, &mut out);
    }
    Ok(out)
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

fn walk_goal(
    e: &Sexpr,
    vars: &BTreeMap<String, String>,
    rooms: &BTreeMap<String, String>,
    out: &mut Vec<Placement>,
) {
    if e.is_form("not") {
        return;
    }
    if push_relation(e, vars, Part::Goal, rooms, out) {
        return;
    }
    for i in e.list().unwrap_or_default() {
        walk_goal(i, vars, rooms, out);
    }
}

/// Pushes `e` if it is `(relation a b)` between two kinds; whether it was a relation form.
fn push_relation(
    e: &Sexpr,
    vars: &BTreeMap<String, String>,
    part: Part,
    rooms: &BTreeMap<String, String>,
    out: &mut Vec<Placement>,
) -> bool {
    let Some([Sexpr::Atom(head, _), Sexpr::Atom(a, _), Sexpr::Atom(b, _)]) = e.list() else {
        return false;
    };
    let Some(relation) = Relation::from_bddl(head) else {
        return false;
    };
    let kind = |name: &str| {
        let synset = vars
            .get(name)
            .map_or_else(|| instance_synset(name), String::as_str);
        synset_words(synset)
    };
    if let (Some(object), Some(receptacle)) = (kind(a), kind(b))
        && object != "agent"
        && object != receptacle
    {
        // A goal names an instance as `?cabinet.n.01_1`; a quantified variable has no room.
        let room = rooms.get(b.trim_start_matches('?')).cloned();
        out.push(Placement {
            object,
            relation,
            receptacle,
            part,
            room,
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
    fn a_file_without_define_or_unbalanced_is_refused() {
        assert!(placements("(problem x)").is_err());
        let err = placements("(define (problem x)\n (:init (ontop a.n.01_1 b.n.01_1)\n")
            .expect_err("unbalanced");
        assert!(err.reason.contains("never closed"), "{err}");
    }
}
