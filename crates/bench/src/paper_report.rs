//! The report of the paper's experiments: the tables of [`PaperResults`], with the paper's own
//! numbers beside ours where it has them, as Markdown and as a standalone HTML page. Both
//! render the same tables; pictures are referenced by file name.

use std::fmt::Write as _;

use oon_nav::Method;

use crate::QueryMethod;
use crate::paper::PaperResults;

/// The paper's Table I success rates (Gibson, 50 queries).
pub const PAPER_TABLE1: [(QueryMethod, f32); 3] = [
    (QueryMethod::Ours, 0.86),
    (QueryMethod::ConceptGraph, 0.62),
    (QueryMethod::Vlmap, 0.44),
];

/// The paper's Table III SPL (single-object navigation).
pub const PAPER_TABLE3: [(Method, f32); 3] = [
    (Method::OnlyCarriersRandom, 0.205),
    (Method::OnlyCarriersLlm, 0.309),
    (Method::Ours, 0.342),
];

/// What the report says about the run besides its results.
#[derive(Debug, Clone, Default)]
pub struct ReportMeta {
    /// The command that made it.
    pub command: String,
    /// Whether it was the quick run.
    pub quick: bool,
    /// The commonsense backend's name.
    pub backend: String,
    /// Wall-clock time of the run, seconds (of this invocation, when resumed).
    pub elapsed_s: f64,
    /// The Fig. 5 plot's file name, if drawn.
    pub fig5: Option<String>,
    /// Per method: the file name of a top-down picture of one sequence.
    pub pictures: Vec<(String, String)>,
}

/// A table: title, header, rows, and a note under it.
struct Table {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    note: String,
}

fn percent(v: f32) -> String {
    format!("{:.0}", 100.0 * v)
}

/// The rows of a table all scenes together ("all"), then per scene.
fn scoped<'s>(
    pooled: &'s [crate::MethodSummary],
    per_scene: &'s [crate::HouseSummaries],
) -> Vec<(String, &'s crate::MethodSummary)> {
    let mut rows: Vec<(String, &crate::MethodSummary)> =
        pooled.iter().map(|s| ("all".to_owned(), s)).collect();
    for h in per_scene {
        rows.extend(h.methods.iter().map(|s| (h.house.clone(), s)));
    }
    rows
}

fn tables(r: &PaperResults) -> Vec<Table> {
    let mut out = Vec::new();
    let mut header = vec!["method".to_owned()];
    header.extend(r.scenes.iter().cloned());
    header.extend(
        [
            "SR [95% CI]",
            "semantic",
            "instance",
            "relational",
            "requirement",
            "paper SR",
        ]
        .map(str::to_owned),
    );
    out.push(Table {
        title: "Table I — object query on the offline map".to_owned(),
        header,
        rows: r
            .table1
            .iter()
            .map(|row| {
                let mut cells = vec![row.method.name().to_owned()];
                cells.extend(row.per_scene.iter().map(|(ok, n)| format!("{ok}/{n}")));
                cells.push(row.sr.cell(3));
                cells.extend(row.by_kind.iter().map(|v| format!("{v:.2}")));
                cells.push(
                    PAPER_TABLE1
                        .iter()
                        .find(|(m, _)| *m == row.method)
                        .map_or("–".to_owned(), |(_, v)| format!("{v:.2}")),
                );
                cells
            })
            .collect(),
        note: "Right answers per scene; success rate over all queries with its 95% bootstrap \
               interval (queries resampled independently); success by query kind. The paper's are Gibson scenes, 50 queries."
            .to_owned(),
    });
    let pct =
        |e: &crate::Estimate| format!("{} [{}, {}]", percent(e.mean), percent(e.lo), percent(e.hi));
    for t in &r.table2 {
        let mut header = vec!["goal i".to_owned()];
        header.extend(
            t.rates
                .iter()
                .map(|s| format!("{} SR / instance SR / Tasks_SR(i) %", s.method.name())),
        );
        let longest = t.rates.iter().map(|s| s.sr.len()).max().unwrap_or(0);
        out.push(Table {
            title: format!(
                "Table II — long sequences, {} ({} sequences)",
                t.scene, t.sequences
            ),
            header,
            rows: (0..longest)
                .map(|i| {
                    let mut cells = vec![(i + 1).to_string()];
                    cells.extend(t.rates.iter().map(|s| {
                        match (s.sr.get(i), s.instance_sr.get(i), s.tasks_sr.get(i)) {
                            (Some(sr), Some(isr), Some(tsr)) => {
                                format!("{} / {} / {}", pct(sr), pct(isr), pct(tsr))
                            }
                            _ => "–".to_owned(),
                        }
                    }));
                    cells
                })
                .collect(),
            note: "SR of the i-th goal of the sequences (stopped within the success radius of the \
                   target), instance SR (that, and the accepted object is the target itself), and \
                   Tasks_SR(i): the share of sequences whose first i goals all succeeded; 95% \
                   bootstrap intervals over sequences in brackets."
                .to_owned(),
        });
    }
    out.push(Table {
        title: "Table III — single-object navigation (SPL)".to_owned(),
        header: [
            "scene",
            "method",
            "goals",
            "SPL [95% CI]",
            "SR [95% CI]",
            "instance SR [95% CI]",
            "paper SPL",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows: scoped(&r.table3, &r.table3_per_scene)
            .into_iter()
            .map(|(scene, s)| {
                vec![
                    scene,
                    s.method.name().to_owned(),
                    s.goals.to_string(),
                    s.spl.cell(3),
                    s.sr.cell(3),
                    s.instance_sr.cell(3),
                    PAPER_TABLE3
                        .iter()
                        .find(|(m, _)| *m == s.method)
                        .map_or("–".to_owned(), |(_, v)| format!("{v:.3}")),
                ]
            })
            .collect(),
        note: "The first goal of every sequence: one object, moved since the scan; all scenes \
               together, then per scene. Nearest-unexplored is GOAT's rule; the oracle walks the \
               shortest path."
            .to_owned(),
    });
    out.push(Table {
        title: "Navigation — every method, all goals it ran".to_owned(),
        header: [
            "scene",
            "method",
            "sequences",
            "goals",
            "SR [95% CI]",
            "instance SR [95% CI]",
            "SPL [95% CI]",
            "SPL goals 2–5 [95% CI]",
            "Tasks_SR(all) [95% CI]",
        ]
        .map(str::to_owned)
        .to_vec(),
        rows: scoped(&r.pooled, &r.per_scene)
            .into_iter()
            .map(|(scene, s)| {
                vec![
                    scene,
                    s.method.name().to_owned(),
                    s.sequences.to_string(),
                    s.goals.to_string(),
                    s.sr.cell(3),
                    s.instance_sr.cell(3),
                    s.spl.cell(3),
                    s.spl_later.cell(3),
                    s.tasks_sr_all.cell(3),
                ]
            })
            .collect(),
        note: "All scenes together (intervals stratified by scene), then per scene. The three \
               Table III-only methods ran the first goal alone."
            .to_owned(),
    });
    out.push(Table {
        title: "Paired differences — ours minus each method".to_owned(),
        header: ["scene", "ours −"]
            .into_iter()
            .chain(crate::DIFFERENCE_COLUMNS)
            .map(str::to_owned)
            .collect(),
        rows: r
            .paired
            .iter()
            .map(|p| {
                let labels = [
                    p.scene.clone().unwrap_or_else(|| "all".to_owned()),
                    p.difference.a.name().to_owned(),
                ];
                labels.into_iter().chain(p.difference.cells()).collect()
            })
            .collect(),
        note: "Over the sequences both ran and the goals both ran of each. Goal 1 is the same \
               episode for both methods and is paired per sequence; goals 2–5 start where each \
               method stopped, so they are paired by the sequence's mean over them. Intervals: \
               the cluster bootstrap of the per-sequence differences, stratified by scene."
            .to_owned(),
    });
    let longest = r.fig5.iter().map(|s| s.spl.len()).max().unwrap_or(0);
    let mut header = vec!["method".to_owned()];
    header.extend((1..=longest).map(|i| format!("goal {i}")));
    out.push(Table {
        title: "Fig. 5 — SPL by goal index".to_owned(),
        header,
        rows: r
            .fig5
            .iter()
            .map(|s| {
                let mut cells = vec![s.method.name().to_owned()];
                cells.extend(
                    (0..longest).map(|i| s.spl.get(i).map_or("–".to_owned(), |e| e.cell(2))),
                );
                cells
            })
            .collect(),
        note:
            "Mean SPL of the i-th goal over all sequences the method ran (no-update: each \
               scene's first `ablation_sequences_per_scene`) with its 95% cluster-bootstrap \
               interval; no-update navigates on the scan's graph throughout (never adapted, within or \
               between goals; it still verifies what it sees on the carrier it explores)."
                .to_owned(),
    });
    out.push(Table {
        title: "Goal levels — category vs instance goals".to_owned(),
        header: crate::level_header(),
        rows: crate::level_rows(&r.levels),
        note: "Every method over all the goals it ran (Table III's baselines ran the first \
               goal of each sequence only). Category goals (\"a mug\") succeed at any object \
               of the category in the house; instance goals (text, relational, image) only \
               at the target."
            .to_owned(),
    });
    out.push(Table {
        title: "Why goals failed — the first stage that lost the target".to_owned(),
        header: crate::failure::failure_header(),
        rows: crate::failure::failure_rows(&r.failures),
        note: "Every method over all the goals it ran; each failed goal counted once, at the \
               first stage that lost its target, named from ground truth the method never \
               sees: (a) never in the camera's view; (b) in view, never detected; (c) detected, \
               fused into no object of it where it stands; (d) fused, but never a graph node \
               of it, or a node on no carrier; (e) its carrier explored with no node of it on \
               it; (f) scored below σ2, or on the explored carrier but not in that visit's \
               frames; (g) another object accepted first; (h) out of reach or the action \
               budget spent. Shares are of the goals run."
            .to_owned(),
    });
    out
}

fn preamble(r: &PaperResults, meta: &ReportMeta) -> Vec<String> {
    let sequences = r.table2.iter().map(|t| t.sequences).max().unwrap_or(0);
    let queries = r
        .table1
        .first()
        .map_or(0, |row| row.per_scene.iter().map(|(_, n)| n).sum::<usize>());
    vec![
        format!(
            "{}: {} scene{}, {} sequences per scene, {} queries; commonsense backend `{}`; {:.0} s.",
            if meta.quick { "Quick run" } else { "Run" },
            r.scenes.len(),
            if r.scenes.len() == 1 { "" } else { "s" },
            sequences,
            queries,
            meta.backend,
            meta.elapsed_s
        ),
        format!(
            "Command: `{}`. The exact config is `config.toml` beside this report; the raw results are `results.jsonl`.",
            meta.command
        ),
    ]
}

/// The report as Markdown.
pub fn markdown(r: &PaperResults, meta: &ReportMeta) -> String {
    let mut s = String::from("# openobject-nav — the paper's experiments\n\n");
    for p in preamble(r, meta) {
        let _ = writeln!(s, "{p}\n");
    }
    for t in tables(r) {
        let _ = writeln!(s, "## {}\n", t.title);
        let _ = writeln!(s, "| {} |", t.header.join(" | "));
        let _ = writeln!(s, "|{}", "---|".repeat(t.header.len()));
        for row in &t.rows {
            let _ = writeln!(s, "| {} |", row.join(" | "));
        }
        let _ = writeln!(s, "\n{}\n", t.note);
        if t.title.starts_with("Fig. 5")
            && let Some(f) = &meta.fig5
        {
            let _ = writeln!(s, "![SPL by goal index]({f})\n");
        }
    }
    if !meta.pictures.is_empty() {
        s += "## One sequence per method, from above\n\n";
        for (method, file) in &meta.pictures {
            let _ = writeln!(s, "**{method}**\n\n![{method}]({file})\n");
        }
    }
    s
}

/// `text` with `&`, `<`, `>` and `"` escaped for HTML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The report as a standalone HTML page.
pub fn html(r: &PaperResults, meta: &ReportMeta) -> String {
    let mut s = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>openobject-nav — the paper's experiments</title>\n<style>\
         body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em}\
         table{border-collapse:collapse;margin:.5em 0}\
         td,th{border:1px solid #bbb;padding:.2em .6em;text-align:right}\
         td:first-child,th:first-child{text-align:left}\
         .note{color:#555}img{max-width:100%}</style></head><body>\n\
         <h1>openobject-nav — the paper's experiments</h1>\n",
    );
    for p in preamble(r, meta) {
        let _ = writeln!(s, "<p>{}</p>", escape(&p).replace('`', ""));
    }
    for t in tables(r) {
        let _ = writeln!(s, "<h2>{}</h2>\n<table><tr>", escape(&t.title));
        for h in &t.header {
            let _ = write!(s, "<th>{}</th>", escape(h));
        }
        s += "</tr>\n";
        for row in &t.rows {
            s += "<tr>";
            for c in row {
                let _ = write!(s, "<td>{}</td>", escape(c));
            }
            s += "</tr>\n";
        }
        let _ = writeln!(s, "</table>\n<p class=\"note\">{}</p>", escape(&t.note));
        if t.title.starts_with("Fig. 5")
            && let Some(f) = &meta.fig5
        {
            let _ = writeln!(s, "<img src=\"{}\" alt=\"SPL by goal index\">", escape(f));
        }
    }
    if !meta.pictures.is_empty() {
        s += "<h2>One sequence per method, from above</h2>\n";
        for (method, file) in &meta.pictures {
            let _ = writeln!(
                s,
                "<h3>{}</h3><img src=\"{}\" alt=\"{}\">",
                escape(method),
                escape(file),
                escape(method)
            );
        }
    }
    s += "</body></html>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::aggregate;

    #[test]
    fn both_reports_show_every_table_and_the_html_is_escaped() {
        let results = aggregate(&[], &["scene <1>".to_owned()]);
        let meta = ReportMeta {
            command: "openobject-nav bench paper --quick".to_owned(),
            quick: true,
            backend: "prior".to_owned(),
            elapsed_s: 12.0,
            fig5: Some("fig5.png".to_owned()),
            pictures: vec![("ours".to_owned(), "paths-ours.png".to_owned())],
        };
        let md = markdown(&results, &meta);
        let page = html(&results, &meta);
        assert!(md.contains("Quick run: 1 scene, 0 sequences per scene, 0 queries;"));
        for text in [&md, &page] {
            for title in [
                "Table I",
                "Table II",
                "Table III",
                "Navigation — every method",
                "Paired differences",
                "Fig. 5",
                "Goal levels",
                "paths-ours.png",
            ] {
                assert!(text.contains(title), "{title}");
            }
        }
        assert!(md.contains("scene <1>") && md.contains("fig5.png"));
        assert!(page.contains("scene &lt;1&gt;") && !page.contains("scene <1>"));
        assert!(page.starts_with("<!DOCTYPE html>") && page.ends_with("</html>\n"));
    }
}
