//! The results as plain-text tables, for a terminal: every table the CLI prints, so any
//! front end prints the same ones.

use oon_bench::failure::FailureCounts;
use oon_bench::{GoalResult, LevelRates, MapEval, MappingRun, MethodSummary, SequenceRun};

use crate::table::Table;

/// A run's goals: kind, success, path against the shortest, SPL, explorations and how each
/// ended.
pub fn run_table(run: &SequenceRun) -> String {
    let mut t = Table::new(&[
        "goal",
        "kind",
        "success",
        "instance",
        "path (m)",
        "shortest (m)",
        "SPL",
        "explorations",
        "ended",
    ]);
    for i in 4..8 {
        t = t.right(i);
    }
    for g in &run.goals {
        t.row(goal_row(g));
    }
    t.render()
}

fn goal_row(g: &GoalResult) -> Vec<String> {
    vec![
        g.goal.clone(),
        g.kind.name().to_owned(),
        if g.success { "yes" } else { "no" }.to_owned(),
        if g.instance_success { "yes" } else { "no" }.to_owned(),
        format!("{:.2}", g.path_length),
        format!("{:.2}", g.shortest_path),
        format!("{:.3}", g.spl),
        g.explorations.to_string(),
        g.ended.map_or_else(
            || "-".to_owned(),
            |e| {
                serde_json::to_value(e)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default()
            },
        ),
    ]
}

/// Failed goals per method by the first stage that lost the target.
pub fn failure_table(counts: &[FailureCounts]) -> String {
    let header = oon_bench::failure::failure_header();
    let names: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&names);
    for i in 1..names.len() {
        t = t.right(i);
    }
    for row in oon_bench::failure::failure_rows(counts) {
        t.row(row);
    }
    t.render()
}

/// SR and SPL by goal level (with 95% intervals) and by instance kind, per method.
pub fn level_table(levels: &[LevelRates]) -> String {
    let header = oon_bench::level_header();
    let names: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut t = Table::new(&names).right(1).right(4);
    for row in oon_bench::level_rows(levels) {
        t.row(row);
    }
    t.render()
}

/// The evaluation table: SR, instance SR and SPL with 95% intervals, SPL of goal 1 and of
/// goals 2–5, Tasks_SR.
pub fn summary_table(summaries: &[MethodSummary]) -> String {
    let mut t = Table::new(&[
        "method",
        "goals",
        "SR [95% CI]",
        "instance SR [95% CI]",
        "SPL [95% CI]",
        "SPL goal 1",
        "SPL goals 2-5 [95% CI]",
        "SPL by goal",
        "Tasks_SR(1..5)",
        "Tasks_SR(all) [95% CI]",
        "path (m)",
        "explorations",
    ])
    .right(1)
    .right(5)
    .right(10)
    .right(11);
    for s in summaries {
        let list = |v: &[f32]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        t.row(vec![
            s.method.name().to_owned(),
            s.goals.to_string(),
            s.sr.cell(3),
            s.instance_sr.cell(3),
            s.spl.cell(3),
            format!("{:.3}", s.spl_by_goal.first().copied().unwrap_or(0.0)),
            s.spl_later.cell(3),
            list(&s.spl_by_goal),
            list(&s.tasks_sr),
            s.tasks_sr_all.cell(3),
            format!("{:.1}", s.path_length_mean),
            format!("{:.1}", s.explorations_mean),
        ]);
    }
    t.render()
}
/// The mapping evaluation: per house and perception, the map's precision, recall and
/// centroid error, the graph's edge precision, recall and F1 and its rooms; then pooled.
pub fn map_bench_table(runs: &[MappingRun]) -> String {
    let mut t = Table::new(&[
        "house",
        "perception",
        "frames",
        "true objects",
        "precision",
        "recall",
        "centroid median (m)",
        "edge P",
        "edge R",
        "edge F1",
        "rooms found / true",
        "room IoU",
    ]);
    for i in 2..12 {
        t = t.right(i);
    }
    for r in runs {
        t.row(vec![
            r.house.clone(),
            if r.perfect {
                "perfect"
            } else {
                "default noise"
            }
            .to_owned(),
            r.frames.to_string(),
            r.eval.true_objects.to_string(),
            format!("{:.3}", r.eval.precision),
            format!("{:.3}", r.eval.recall),
            format!("{:.3}", r.eval.centroid_error_median_m),
            format!("{:.3}", r.edges.precision),
            format!("{:.3}", r.edges.recall),
            format!("{:.3}", r.edges.f1),
            format!("{} / {}", r.rooms_found, r.rooms_true),
            format!("{:.3}", r.room_iou_mean),
        ]);
    }
    for perfect in [true, false] {
        let rows: Vec<&MappingRun> = runs.iter().filter(|r| r.perfect == perfect).collect();
        let p = oon_bench::pooled(&rows);
        t.row(vec![
            "all, pooled".to_owned(),
            if perfect { "perfect" } else { "default noise" }.to_owned(),
            p.frames.to_string(),
            p.true_objects.to_string(),
            format!("{:.3}", p.precision),
            format!("{:.3}", p.recall),
            format!("{:.3}", p.centroid_error_median_m),
            format!("{:.3}", p.edge_precision),
            format!("{:.3}", p.edge_recall),
            format!("{:.3}", p.edge_f1),
            format!("{} / {}", p.rooms_found, p.rooms_true),
            format!("{:.3}", p.room_iou_mean),
        ]);
    }
    t.render()
}

/// A map's scores against its scene.
pub fn map_eval_table(eval: &MapEval) -> String {
    let mut t = Table::new(&["metric", "value"]).right(1);
    for (k, v) in [
        ("precision", format!("{:.3}", eval.precision)),
        ("recall", format!("{:.3}", eval.recall)),
        (
            "centroid error, median (m)",
            format!("{:.3}", eval.centroid_error_median_m),
        ),
        ("matched", eval.matched.to_string()),
        ("true objects", eval.true_objects.to_string()),
        ("map objects counted", eval.map_objects.to_string()),
    ] {
        t.row(vec![k.to_owned(), v]);
    }
    t.render()
}

/// The demo's goals: what each asked, whether it was found, path against the shortest,
/// SPL, and the first stage that lost the target when it was not.
pub fn demo_goal_table(run: &SequenceRun) -> String {
    let mut t = Table::new(&[
        "goal",
        "kind",
        "found",
        "path (m)",
        "shortest (m)",
        "SPL",
        "why not (first stage that lost it)",
    ])
    .right(3)
    .right(4)
    .right(5);
    for (i, g) in run.goals.iter().enumerate() {
        t.row(vec![
            match g.kind {
                oon_sim::GoalKind::Image => format!("{}. (picture of) {}", i + 1, g.goal),
                _ => format!("{}. {}", i + 1, g.goal),
            },
            format!("{:?}", g.kind).to_lowercase(),
            if g.success { "yes" } else { "no" }.to_owned(),
            format!("{:.1}", g.path_length),
            format!("{:.1}", g.shortest_path),
            format!("{:.2}", g.spl),
            g.failure.as_ref().map_or(String::new(), |f| {
                format!("({}) {}: {}", f.stage.letter(), f.stage.name(), f.detail)
            }),
        ]);
    }
    t.render()
}

/// Each backend on AI2-THOR's scenes: top-1 and top-3 against chance, latency.
pub fn ai2thor_table(scores: &[oon_bench::CommonsenseScore]) -> String {
    let mut t = Table::new(&[
        "backend",
        "questions",
        "top-1",
        "chance top-1",
        "top-3",
        "chance top-3",
        "latency mean (ms)",
        "latency median (ms)",
    ]);
    for i in 1..8 {
        t = t.right(i);
    }
    for s in scores {
        t.row(vec![
            s.backend.clone(),
            s.questions.to_string(),
            format!("{:.3}", s.top1),
            format!("{:.3}", s.chance_top1),
            format!("{:.3}", s.top3),
            format!("{:.3}", s.chance_top3),
            format!("{:.3}", s.latency_ms_mean),
            format!("{:.3}", s.latency_ms_median),
        ]);
    }
    t.render()
}

/// Each backend on each source's held-out objects: five-way and paired accuracy with 95%
/// intervals.
pub fn held_out_table(held: &[oon_bench::HeldOutScore]) -> String {
    let mut t = Table::new(&[
        "backend",
        "source",
        "five-way",
        "top-1",
        "top-3",
        "chance top-1",
        "pairs",
        "paired (chance 0.5)",
        "latency (ms)",
    ]);
    for i in [2, 3, 4, 5, 6, 7, 8] {
        t = t.right(i);
    }
    for h in held {
        t.row(vec![
            h.five_way.backend.clone(),
            h.source.clone(),
            h.five_way.questions.to_string(),
            h.five_way.top1.cell(3),
            h.five_way.top3.cell(3),
            format!("{:.3}", h.five_way.chance_top1),
            h.paired.pairs.to_string(),
            h.paired.accuracy.cell(3),
            format!("{:.3}", h.five_way.latency_ms_mean),
        ]);
    }
    t.render()
}

/// A graph's scores against its scene: the summary, then each room's match.
pub fn graph_eval_table(eval: &oon_bench::GraphEval) -> String {
    let mut t = Table::new(&["metric", "value"]).right(1);
    for (k, v) in [
        ("edge precision", format!("{:.3}", eval.edge_precision)),
        ("edge recall", format!("{:.3}", eval.edge_recall)),
        ("carrier recall", format!("{:.3}", eval.carrier_recall)),
        ("room IoU (mean)", format!("{:.3}", eval.room_iou_mean)),
        (
            "room type accuracy",
            format!("{:.3}", eval.room_type_accuracy),
        ),
        (
            "rooms found / true",
            format!("{} / {}", eval.rooms_found, eval.rooms_true),
        ),
        (
            "edges found / true",
            format!("{} / {}", eval.edges_found, eval.edges_true),
        ),
    ] {
        t.row(vec![k.to_owned(), v]);
    }
    let mut r = Table::new(&["room", "type", "found", "found type", "IoU"]).right(4);
    for m in &eval.rooms {
        r.row(vec![
            m.true_id.clone(),
            m.true_type.clone(),
            m.found_id.map_or("-".into(), |i| i.to_string()),
            m.found_type.clone().unwrap_or_else(|| "-".into()),
            format!("{:.3}", m.iou),
        ]);
    }
    format!("{}\n{}", t.render(), r.render())
}

/// Task sequences, a row per goal: its kind, how it is given, the target, its distractors
/// and what changed before it.
pub fn tasks_table(seqs: &[oon_sim::TaskSequence]) -> String {
    let mut t = Table::new(&[
        "seq",
        "goal",
        "kind",
        "given as",
        "target",
        "distractors",
        "changes",
    ])
    .right(5)
    .right(6);
    for seq in seqs {
        for (i, g) in seq.goals.iter().enumerate() {
            let given = match (&g.text, &g.image_view) {
                (Some(text), _) => format!("{text:?}"),
                (None, Some(_)) => format!("goal-{}-{i}.png", seq.seed),
                (None, None) => String::new(),
            };
            t.row(vec![
                seq.seed.to_string(),
                i.to_string(),
                format!("{:?}", g.kind).to_lowercase(),
                given,
                g.label.clone(),
                g.distractor_ids.len().to_string(),
                g.changes_before.len().to_string(),
            ]);
        }
    }
    t.render()
}

/// A scene in words: its counts, a table of rooms, and what each carrier holds.
pub fn scene_summary(scene: &oon_sim::Scene, s: &oon_sim::SceneSummary) -> String {
    let mut out = String::new();
    let carried = s.objects.iter().filter(|o| o.parent.is_some()).count();
    out.push_str(&format!(
        "{}{}\n{} rooms, {} walls, {} doors, {} windows, {} objects ({} furniture, {} carried)\n\n",
        s.name,
        scene
            .source
            .as_ref()
            .map(|x| format!(" ({x})"))
            .unwrap_or_default(),
        s.rooms.len(),
        s.walls,
        s.doors,
        s.windows,
        s.objects.len(),
        s.objects.len() - carried,
        carried
    ));
    let mut rooms = Table::new(&["room", "type", "area m²", "objects"])
        .right(2)
        .right(3);
    for r in &s.rooms {
        let n = s
            .objects
            .iter()
            .filter(|o| o.room.as_deref() == Some(r.id.as_str()))
            .count();
        rooms.row(vec![
            r.id.clone(),
            r.room_type.clone(),
            format!("{:.2}", r.area_m2),
            n.to_string(),
        ]);
    }
    out.push_str(&rooms.render());
    let total: usize = s.carriers.iter().map(|c| c.children.len()).sum();
    out.push_str(&format!(
        "\n{} carriers hold {} objects:\n",
        s.carriers.len(),
        total
    ));
    for c in &s.carriers {
        let mut kinds: Vec<(String, usize)> = Vec::new();
        for k in &c.children {
            let t = scene
                .object(k)
                .map_or("?", |o| o.object_type.as_str())
                .to_owned();
            match kinds.iter_mut().find(|(n, _)| *n == t) {
                Some((_, count)) => *count += 1,
                None => kinds.push((t, 1)),
            }
        }
        let list: Vec<String> = kinds
            .into_iter()
            .map(|(t, n)| if n > 1 { format!("{t} ×{n}") } else { t })
            .collect();
        out.push_str(&format!(
            "  {} ({}, {}): {}\n",
            c.id,
            c.object_type,
            c.children.len(),
            list.join(", ")
        ));
    }
    out
}

/// A query's ranked hits: the object, its carrier and room, the score.
pub fn query_table(hits: &[oon_crsg::QueryHit]) -> String {
    let mut t = Table::new(&["#", "object", "carrier", "room", "score"])
        .right(0)
        .right(4);
    for (i, h) in hits.iter().enumerate() {
        t.row(vec![
            (i + 1).to_string(),
            format!("{} #{}", h.caption, h.object_id),
            h.carrier_caption
                .as_ref()
                .zip(h.carrier_id)
                .map_or("-".into(), |(c, id)| format!("{c} #{id}")),
            h.room_type
                .as_ref()
                .zip(h.room_id)
                .map_or("-".into(), |(t, id)| format!("{t} #{id}")),
            format!("{:.3}", h.score),
        ]);
    }
    t.render()
}

fn comparison_rows(
    c: &oon_bench::compare::Comparison,
) -> Vec<(String, &oon_bench::compare::CompareRow)> {
    std::iter::once(("all".to_owned(), &c.pooled))
        .chain(
            c.houses
                .iter()
                .map(|h| (h.house.clone().unwrap_or_default(), h)),
        )
        .collect()
}

/// A comparison of two methods (`bench compare`): each method's numbers, and the
/// differences B − A, paired by sequence.
pub fn comparison(c: &oon_bench::compare::Comparison, a: &str, b: &str) -> String {
    let mut own_table = Table::new(&[
        "house",
        "method",
        "sequences",
        "goals",
        "SR [95% CI]",
        "instance SR [95% CI]",
        "SPL [95% CI]",
        "Tasks_SR(all) [95% CI]",
    ])
    .right(2)
    .right(3);
    let header: Vec<&str> = std::iter::once("house")
        .chain(oon_bench::DIFFERENCE_COLUMNS)
        .collect();
    let mut diff = Table::new(&header).right(1);
    for (house, r) in comparison_rows(c) {
        for s in [&r.a, &r.b] {
            own_table.row(vec![
                house.clone(),
                s.method.name().to_owned(),
                s.sequences.to_string(),
                s.goals.to_string(),
                s.sr.cell(3),
                s.instance_sr.cell(3),
                s.spl.cell(3),
                s.tasks_sr_all.cell(3),
            ]);
        }
        diff.row(std::iter::once(house).chain(r.difference.cells()).collect());
    }
    format!(
        "Over the sequences both methods ran (same house and sequence seed) and the goals both \
         ran of each; 95% cluster-bootstrap intervals over sequences, stratified by house.\n\n\
         Each method:\n{}\nDifference {b} - {a} (paired by sequence: goal 1 goal for goal, \
         goals 2-5 by the sequence's mean):\n{}",
        own_table.render(),
        diff.render()
    )
}
