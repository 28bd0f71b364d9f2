//! The Carrier-Relationship Scene Graph as Graphviz DOT: the building, its rooms (one cluster
//! each, filled by room type), the carriers in each room (boxes) and what they carry
//! (ellipses), joined by the graph's edges. `dot -Tsvg crsg.dot > crsg.svg` draws it.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use oon_crsg::{Crsg, Layer, ObjectNode};

/// A DOT string literal: quotes and backslashes escaped, line breaks as `\n`.
fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => {}
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Fill colour of a room cluster by its type ([`crate::palette::room_colour`]), as `#rrggbb`.
pub fn room_fill(room_type: &str) -> String {
    let [r, g, b] = crate::palette::room_colour(room_type);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// The graph as a DOT digraph named `crsg`. Node ids: `building`, `room_N`, `o_N`.
pub fn to_dot(graph: &Crsg) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph crsg {{");
    let _ = writeln!(out, "  label={};", quoted(&graph.source));
    let _ = writeln!(
        out,
        "  rankdir=LR; compound=true; fontname=\"Helvetica\";\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontname=\"Helvetica\", fontsize=9, color=\"#555555\"];"
    );
    let _ = writeln!(
        out,
        "  building [shape=house, style=filled, fillcolor=\"#444444\", fontcolor=white, label={}];",
        quoted(&format!("building\n{} rooms", graph.rooms.len()))
    );
    let mut by_room: BTreeMap<Option<u32>, Vec<&ObjectNode>> = BTreeMap::new();
    for c in graph.carriers() {
        by_room.entry(c.room).or_default().push(c);
    }
    let carried = |c: &ObjectNode, indent: &str, out: &mut String| {
        let _ = writeln!(
            out,
            "{indent}o_{} [shape=box, style=\"rounded,filled\", fillcolor=\"#c8a27a\", label={}];",
            c.id,
            quoted(&format!("{} #{}", c.caption(), c.id))
        );
        for k in graph.carried_by(c.id) {
            let _ = writeln!(
                out,
                "{indent}o_{} [shape=ellipse, style=filled, fillcolor=\"#f4b6b6\", label={}];",
                k.id,
                quoted(&format!("{} #{}", k.caption(), k.id))
            );
        }
    };
    for r in &graph.rooms {
        let _ = writeln!(out, "  subgraph cluster_room_{} {{", r.id);
        let _ = writeln!(
            out,
            "    style=filled; fillcolor={}; color=\"#888888\"; label={};",
            quoted(&room_fill(&r.room_type)),
            quoted(&format!("{} {} ({:.1} m²)", r.room_type, r.id, r.area_m2))
        );
        let _ = writeln!(
            out,
            "    room_{} [shape=folder, label={}];",
            r.id,
            quoted(&format!("room {}\n{}", r.id, r.room_type))
        );
        for c in by_room.get(&Some(r.id)).into_iter().flatten() {
            carried(c, "    ", &mut out);
        }
        let _ = writeln!(out, "  }}");
    }
    for c in by_room.get(&None).into_iter().flatten() {
        carried(c, "  ", &mut out);
    }
    for r in &graph.rooms {
        let _ = writeln!(out, "  building -> room_{};", r.id);
    }
    for c in graph.carriers() {
        match c.room.filter(|id| graph.room(*id).is_some()) {
            Some(room) => {
                let _ = writeln!(out, "  room_{room} -> o_{};", c.id);
            }
            None => {
                let _ = writeln!(out, "  building -> o_{};", c.id);
            }
        }
        for k in graph.carried_by(c.id) {
            let _ = writeln!(out, "  o_{} -> o_{} [label=\"carries\"];", c.id, k.id);
        }
    }
    let loose = graph
        .objects
        .iter()
        .filter(|o| o.layer == Layer::Object && o.carrier.is_none())
        .count();
    if loose > 0 {
        let _ = writeln!(
            out,
            "  // {loose} objects on no carrier (floor-standing or unsupported) are left out"
        );
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_are_escaped() {
        assert_eq!(quoted("a \"b\"\\c\nd"), "\"a \\\"b\\\"\\\\c\\nd\"");
    }

    #[test]
    fn rooms_carriers_and_carried_objects_are_joined_in_order() {
        let dot = to_dot(&crate::test_graph());
        assert!(dot.contains("label=\"test \\\"house\\\"\";"), "{dot}");
        assert!(dot.contains("subgraph cluster_room_1 {"));
        assert!(
            dot.contains("fillcolor=\"#fcecc4\""),
            "a kitchen is filled as one"
        );
        assert!(dot.contains("building -> room_1;"));
        assert!(dot.contains("room_1 -> o_2;"));
        assert!(dot.contains("o_2 -> o_3 [label=\"carries\"];"));
        assert!(
            dot.contains("building -> o_4;"),
            "a carrier in no room hangs off the building"
        );
        assert!(dot.contains("label=\"red mug #3\""));
        // Braces balance: the file parses as one graph.
        assert_eq!(dot.matches('{').count(), dot.matches('}').count());
    }

    #[test]
    fn an_empty_graph_is_a_building_alone() {
        let dot = to_dot(&Crsg::new("empty"));
        assert!(dot.starts_with("digraph crsg {"));
        assert!(dot.contains("building ["));
        assert!(!dot.contains("->"));
        assert!(dot.ends_with("}\n"));
    }
}
