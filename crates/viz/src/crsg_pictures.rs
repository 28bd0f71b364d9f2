//! The pictures of the demo: the Carrier-Relationship Scene Graph from above (rooms by type,
//! carriers, carried objects, labels, legend), and one picture per goal of a navigation run
//! (the robot's path, the candidates it weighed, the carriers it went to in order, where the
//! target was and what it found).

use std::collections::BTreeMap;
use std::path::Path;

use glam::Vec2;
use image::{Rgb, RgbImage};
use oon_crsg::{Crsg, Layer};
use oon_nav::TraceRecord;
use oon_sim::{NavGrid, Scene, TaskSequence};

use crate::VizError;
use crate::annotate::{Annotator, Rect, Swatch, legend};
use crate::pictures::{disc, line, ring, room_colour, write_png};

/// Height of the title bar, pixels.
const TITLE_H: u32 = 54;
/// Width of the legend panel, pixels.
const LEGEND_W: u32 = 250;
/// Fill and outline of carriers.
const CARRIER_FILL: [u8; 3] = [200, 162, 122];
const CARRIER_LINE: [u8; 3] = [110, 72, 40];
/// Carried objects.
const CARRIED: [u8; 3] = [214, 39, 40];
/// Walls.
const WALL: [u8; 3] = [40, 40, 40];

/// Pixels per metre so that the longer side of `size` is about `target_px`.
fn scale_for(size: Vec2, target_px: f32) -> f32 {
    (target_px / size.max_element().max(1.0)).clamp(25.0, 90.0)
}

/// A room type for people: `LivingRoom` → `Living room`.
pub fn room_name(room_type: &str) -> String {
    let mut out = String::new();
    for (i, c) in room_type.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push(' ');
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// World x–y ↔ canvas pixels, the map drawn below the title bar.
#[derive(Debug, Clone, Copy)]
struct Canvas {
    lo: Vec2,
    hi: Vec2,
    px_per_m: f32,
}

impl Canvas {
    fn new(lo: Vec2, hi: Vec2, target_px: f32) -> Self {
        let margin = Vec2::splat(0.4);
        let (lo, hi) = (lo - margin, hi + margin);
        Self {
            lo,
            hi,
            px_per_m: scale_for(hi - lo, target_px),
        }
    }

    fn map_size(&self) -> (u32, u32) {
        let s = (self.hi - self.lo) * self.px_per_m;
        (s.x.ceil() as u32, s.y.ceil() as u32)
    }

    /// The whole picture: title bar, map, legend panel.
    fn image(&self) -> RgbImage {
        let (w, h) = self.map_size();
        let height = (h + TITLE_H).max(TITLE_H + 620);
        RgbImage::from_pixel(w + LEGEND_W, height, Rgb([255, 255, 255]))
    }

    fn px(&self, p: Vec2) -> Vec2 {
        Vec2::new(
            (p.x - self.lo.x) * self.px_per_m,
            (self.hi.y - p.y) * self.px_per_m + TITLE_H as f32,
        )
    }

    fn world(&self, u: u32, v: u32) -> Vec2 {
        Vec2::new(
            self.lo.x + (u as f32 + 0.5) / self.px_per_m,
            self.hi.y - (v as f32 - TITLE_H as f32 + 0.5) / self.px_per_m,
        )
    }

    fn ipx(&self, p: Vec2) -> (i32, i32) {
        let q = self.px(p);
        (q.x.round() as i32, q.y.round() as i32)
    }

    fn upx(&self, p: Vec2) -> Option<(u32, u32)> {
        let (x, y) = self.ipx(p);
        (x >= 0 && y >= 0).then_some((x as u32, y as u32))
    }

    fn legend_area(&self, entries: usize) -> Rect {
        let (w, _) = self.map_size();
        Rect {
            x: w as i32 + 10,
            y: TITLE_H as i32,
            w: LEGEND_W as i32 - 20,
            h: 44 + 22 * entries as i32,
        }
    }
}

/// Fills `polygon` (world frame) with `colour` on the map part of `img`; `darken` draws its
/// one-pixel outline in a darker shade.
fn fill_polygon(img: &mut RgbImage, c: &Canvas, polygon: &[Vec2], colour: [u8; 3], darken: bool) {
    let Some((lo, hi)) =
        oon_geom::polygon::bounds(polygon.iter().copied()).filter(|_| polygon.len() >= 3)
    else {
        return;
    };
    let (a, b) = (c.px(Vec2::new(lo.x, hi.y)), c.px(Vec2::new(hi.x, lo.y)));
    let (w, h) = c.map_size();
    let u0 = a.x.floor().max(0.0) as u32;
    let v0 = a.y.floor().max(TITLE_H as f32) as u32;
    let u1 = (b.x.ceil() as u32).min(w.saturating_sub(1));
    let v1 = (b.y.ceil() as u32).min(h + TITLE_H - 1);
    for v in v0..=v1 {
        for u in u0..=u1 {
            if oon_geom::polygon::contains(polygon, c.world(u, v)) {
                img.put_pixel(u, v, Rgb(colour));
            }
        }
    }
    if darken {
        let edge = colour.map(|x| (f32::from(x) * 0.62) as u8);
        for (i, p) in polygon.iter().enumerate() {
            let q = polygon[(i + 1) % polygon.len()];
            line(img, c.px(*p), c.px(q), 2, edge);
        }
    }
}

/// The scene's walls, door openings left out.
fn draw_walls(img: &mut RgbImage, c: &Canvas, scene: &Scene) {
    for wall in &scene.walls {
        let len = wall.start.distance(wall.end);
        let steps = (len * c.px_per_m).ceil().max(1.0) as usize;
        for k in 0..steps {
            let (t0, t1) = (k as f32 / steps as f32, (k + 1) as f32 / steps as f32);
            let (p, q) = (wall.start.lerp(wall.end, t0), wall.start.lerp(wall.end, t1));
            let mid = p.lerp(q, 0.5);
            let in_door = scene.doors.iter().any(|d| {
                let ab = d.end - d.start;
                let s = (mid - d.start).dot(ab) / ab.length_squared().max(1e-9);
                s > 0.0 && s < 1.0 && mid.distance(d.start + ab * s) < 0.05
            });
            if !in_door {
                line(img, c.px(p), c.px(q), 3, WALL);
            }
        }
    }
}

/// A point inside `polygon` far from its edges (for a room's label): the best of a grid of
/// candidates, else the vertex mean.
fn label_point(polygon: &[Vec2]) -> Vec2 {
    let mean = polygon.iter().copied().sum::<Vec2>() / polygon.len().max(1) as f32;
    let Some((lo, hi)) = oon_geom::polygon::bounds(polygon.iter().copied()) else {
        return mean;
    };
    let edge_distance = |p: Vec2| {
        (0..polygon.len())
            .map(|i| {
                let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared().max(1e-9)).clamp(0.0, 1.0);
                p.distance(a + ab * t)
            })
            .fold(f32::MAX, f32::min)
    };
    let mut best = (mean, -1.0f32);
    let n = 24;
    for i in 0..=n {
        for j in 0..=n {
            let p = Vec2::new(
                lo.x + (hi.x - lo.x) * i as f32 / n as f32,
                lo.y + (hi.y - lo.y) * j as f32 / n as f32,
            );
            if oon_geom::polygon::contains(polygon, p) {
                // Prefer the middle a little: among equally clear points, the central one.
                let score = edge_distance(p) - 0.02 * p.distance(mean);
                if score > best.1 {
                    best = (p, score);
                }
            }
        }
    }
    best.0
}

/// Writes the title: a bold-ish first line and a grey second line.
fn title(ann: &mut Annotator, first: &str, second: &str) {
    ann.put(first, (12, 8), 18, [20, 20, 20]);
    ann.put(second, (12, 32), 13, [90, 90, 90]);
}

/// The legend entries of the room types present.
fn room_entries(types: &[&str]) -> Vec<(Swatch, String)> {
    let mut seen: Vec<&str> = Vec::new();
    for t in types {
        if !seen.contains(t) {
            seen.push(t);
        }
    }
    seen.sort_unstable();
    seen.into_iter()
        .map(|t| (Swatch::Fill(room_colour(t)), room_name(t)))
        .collect()
}

/// The graph from above: its rooms filled by type with their names, its carriers as boxes
/// with their captions, the objects they carry as red dots with theirs (as many labels as fit
/// without overlapping), the scene's walls when `scene` is given, a title and a legend.
/// Returns how many labels did not fit.
pub fn save_crsg(graph: &Crsg, scene: Option<&Scene>, out: &Path) -> Result<usize, VizError> {
    let mut pts: Vec<Vec2> = graph
        .rooms
        .iter()
        .flat_map(|r| r.polygon_in_world.iter().copied())
        .collect();
    pts.extend(
        graph
            .objects
            .iter()
            .filter(|o| o.layer != Layer::Door)
            .flat_map(|o| o.bbox.footprint()),
    );
    if let Some((lo, hi)) = scene.and_then(Scene::floor_bounds) {
        pts.extend([lo, hi]);
    }
    let (lo, hi) = oon_geom::polygon::bounds(pts)
        .ok_or_else(|| VizError::Nothing(format!("the graph {} is empty", graph.source)))?;
    let c = Canvas::new(lo, hi, 1000.0);
    let mut img = c.image();
    let mut ann = Annotator::new(img.width(), img.height());
    for r in &graph.rooms {
        fill_polygon(
            &mut img,
            &c,
            &r.polygon_in_world,
            room_colour(&r.room_type),
            true,
        );
    }
    if let Some(scene) = scene {
        draw_walls(&mut img, &c, scene);
    }
    let carriers: Vec<_> = graph.carriers().collect();
    for k in &carriers {
        fill_polygon(&mut img, &c, &k.bbox.footprint(), CARRIER_FILL, false);
        let fp = k.bbox.footprint();
        for (i, p) in fp.iter().enumerate() {
            line(
                &mut img,
                c.px(*p),
                c.px(fp[(i + 1) % fp.len()]),
                2,
                CARRIER_LINE,
            );
        }
    }
    let carried: Vec<_> = graph
        .objects
        .iter()
        .filter(|o| o.layer == Layer::Object && o.carrier.is_some())
        .collect();
    for o in &carried {
        if let Some(p) = c.upx(o.bbox.center.truncate()) {
            disc(&mut img, p, 5, [255, 255, 255]);
            disc(&mut img, p, 4, CARRIED);
            ann.reserve_disc(c.ipx(o.bbox.center.truncate()), 5);
        }
    }
    let types: Vec<&str> = graph.rooms.iter().map(|r| r.room_type.as_str()).collect();
    let mut entries = room_entries(&types);
    entries.push((
        Swatch::Boxed(CARRIER_FILL, CARRIER_LINE),
        "carrier (furniture)".into(),
    ));
    entries.push((Swatch::Dot(CARRIED), "carried object".into()));
    if scene.is_some() {
        entries.push((Swatch::Line(WALL), "wall (door gaps open)".into()));
    }
    legend(
        &mut img,
        &mut ann,
        c.legend_area(entries.len()),
        "Legend",
        &entries,
    );
    title(
        &mut ann,
        &format!("Carrier-Relationship Scene Graph: {}", graph.source),
        &format!(
            "{} rooms, {} carriers, {} carried objects ({} objects in all)",
            graph.rooms.len(),
            carriers.len(),
            graph.edge_count(),
            graph.objects.len()
        ),
    );
    // Labels: rooms first, then carriers by size (big furniture first), then objects.
    for r in &graph.rooms {
        let at = c.ipx(label_point(&r.polygon_in_world));
        ann.label(&room_name(&r.room_type), at, 0, 17, [60, 60, 60], true);
    }
    let mut by_size = carriers.clone();
    by_size.sort_by(|a, b| {
        b.bbox
            .footprint_area()
            .total_cmp(&a.bbox.footprint_area())
            .then(a.id.cmp(&b.id))
    });
    for k in by_size {
        ann.label(
            k.caption(),
            c.ipx(k.bbox.center.truncate()),
            4,
            12,
            CARRIER_LINE,
            true,
        );
    }
    for o in &carried {
        ann.label(
            o.caption(),
            c.ipx(o.bbox.center.truncate()),
            7,
            11,
            [150, 20, 20],
            false,
        );
    }
    let dropped = ann.dropped;
    ann.draw(&mut img)?;
    write_png(&img, out)?;
    Ok(dropped)
}

/// Where the graph had its objects: ids → (centre, caption), from every graph given (the
/// first that has an id wins).
fn object_places(graphs: &[&Crsg]) -> BTreeMap<u32, (Vec2, String)> {
    let mut out = BTreeMap::new();
    for g in graphs {
        for o in &g.objects {
            out.entry(o.id)
                .or_insert_with(|| (o.bbox.center.truncate(), o.caption().to_owned()));
        }
    }
    out
}

/// What one goal's picture shows, gathered from the run.
pub struct GoalView<'a> {
    /// Goal index.
    pub index: usize,
    /// The goal's result.
    pub result: &'a oon_bench::GoalResult,
    /// The robot's path, world x–y.
    pub path: &'a [Vec2],
    /// The node accepted, where it stood and its caption when the goal ended.
    pub accepted: Option<&'a (Vec2, String)>,
    /// The goal picture of an image goal.
    pub picture: Option<&'a RgbImage>,
}

/// The goal picture, scaled to the legend's width, below the legend.
fn inset(img: &mut RgbImage, ann: &mut Annotator, picture: &RgbImage, below: Rect) {
    let w = below.w as u32;
    let h = (picture.height() * w / picture.width().max(1)).max(1);
    let small = image::imageops::resize(picture, w, h, image::imageops::FilterType::Triangle);
    let (x0, y0) = (below.x, below.y + below.h + 30);
    ann.put("The goal picture", (x0, y0 - 20), 13, [40, 40, 40]);
    for (u, v, p) in small.enumerate_pixels() {
        let (x, y) = (x0 as u32 + u, y0 as u32 + v);
        if x < img.width() && y < img.height() {
            img.put_pixel(x, y, *p);
        }
    }
    ann.reserve(Rect {
        x: x0,
        y: y0,
        w: w as i32,
        h: h as i32,
    });
}

/// One visit of a goal: what the robot went to and where it stood when the visit ended.
struct VisitMark {
    kind: oon_nav::ActionKind,
    caption: String,
    ended_at: Vec2,
}

/// Candidates weighed (any decision's `CT_t`) and visits (the carriers explored and the
/// candidates gone to, in order, each ending where the next decision was made, the last at
/// the path's end) of goal `index`.
fn goal_decisions(
    trace: &[TraceRecord],
    index: usize,
    path_end: Option<Vec2>,
) -> (Vec<u32>, Vec<VisitMark>) {
    let mut candidates = Vec::new();
    let mut visits: Vec<VisitMark> = Vec::new();
    for r in trace {
        match r {
            TraceRecord::Goal {
                goal,
                candidates: c,
                ..
            } if *goal == index => candidates.extend(c.iter().copied()),
            TraceRecord::Decision {
                goal,
                candidates: c,
                action,
                robot_in_world,
                ..
            } if *goal == index => {
                candidates.extend(c.iter().map(|c| c.object));
                let here = Vec2::from_array(*robot_in_world);
                if let Some(last) = visits.last_mut() {
                    last.ended_at = here;
                }
                if action.id.is_some() {
                    visits.push(VisitMark {
                        kind: action.kind,
                        caption: action.caption.clone().unwrap_or_default(),
                        ended_at: path_end.unwrap_or(here),
                    });
                }
            }
            _ => {}
        }
    }
    candidates.sort_unstable();
    candidates.dedup();
    (candidates, visits)
}

/// One goal of a run from above: the house as it was when the goal was given, the robot's
/// path, where it started and stopped, the candidates it weighed (orange rings), the carriers
/// and candidates it went to (numbered in order), the true target (magenta ring, with where
/// the scan had seen it when it has moved since), and the object it accepted (green).
pub fn save_goal(
    seq: &TaskSequence,
    nav: &NavGrid,
    graphs: &[&Crsg],
    trace: &[TraceRecord],
    view: &GoalView<'_>,
    goals_in_run: usize,
    out: &Path,
) -> Result<(), VizError> {
    let i = view.index;
    let scene = seq
        .scene_at(i)
        .ok_or_else(|| VizError::Nothing(format!("the sequence has no goal {}", i + 1)))?;
    let goal = &seq.goals[i];
    let (lo, hi) = scene.floor_bounds().ok_or_else(VizError::no_rooms)?;
    let c = Canvas::new(lo, hi, 1000.0);
    let mut img = c.image();
    // The house as the simulator has it now, as `sim map` draws it, copied below the title.
    let (base, proj) = crate::pictures::top_down(scene, nav, c.px_per_m)?;
    let offset = c.px(Vec2::ZERO) - proj.point(Vec2::ZERO);
    let (w, h) = c.map_size();
    for (u, v, p) in base.enumerate_pixels() {
        let (x, y) = (u as f32 + offset.x, v as f32 + offset.y);
        if x >= 0.0 && y >= TITLE_H as f32 && (x as u32) < w && (y as u32) < h + TITLE_H {
            img.put_pixel(x as u32, y as u32, *p);
        }
    }
    let mut ann = Annotator::new(img.width(), img.height());
    let places = object_places(graphs);
    let (candidates, visits) = goal_decisions(trace, i, view.path.last().copied());
    const PATH: [u8; 3] = [0, 110, 200];
    const CANDIDATE: [u8; 3] = [245, 130, 48];
    const VISIT: [u8; 3] = [90, 60, 160];
    const TARGET: [u8; 3] = [220, 30, 160];
    const FOUND: [u8; 3] = [30, 160, 60];
    const MOVED: [u8; 3] = [130, 130, 130];
    // Where the scan had the target, when it has moved since.
    let moved_from = seq.goals[..=i]
        .iter()
        .flat_map(|g| g.changes_before.iter())
        .filter(|ch| ch.object_id == goal.target_id)
        .find_map(|ch| ch.from_center)
        .map(|p| p.truncate());
    let target_at = scene
        .object(&goal.target_id)
        .map(|o| o.bbox.center.truncate());
    // Only worth a mark when it is somewhere else now.
    let moved_from = moved_from.filter(|from| target_at.is_some_and(|to| from.distance(to) > 0.3));
    if let (Some(from), Some(to)) = (moved_from, target_at) {
        let (a, b) = (c.px(from), c.px(to));
        let dash = (a.distance(b) / 10.0).ceil().max(1.0) as usize;
        for k in (0..dash).step_by(2) {
            let (s, t) = (
                k as f32 / dash as f32,
                ((k + 1) as f32 / dash as f32).min(1.0),
            );
            line(&mut img, a.lerp(b, s), a.lerp(b, t), 2, MOVED);
        }
        if let Some(p) = c.upx(from) {
            ring(&mut img, p, 8, 2, MOVED);
            ann.reserve_disc(c.ipx(from), 8);
        }
    }
    for p in view.path.windows(2) {
        line(&mut img, c.px(p[0]), c.px(p[1]), 4, PATH);
    }
    for id in &candidates {
        if let Some(p) = places.get(id).and_then(|(at, _)| c.upx(*at)) {
            ring(&mut img, p, 7, 2, CANDIDATE);
        }
    }
    if let Some((at, p)) = target_at.and_then(|at| Some((at, c.upx(at)?))) {
        ring(&mut img, p, 12, 3, TARGET);
        ann.reserve_disc(c.ipx(at), 12);
    }
    let found = view.accepted.cloned();
    // Visits: numbered where each ended (the robot looks around there); several ending at
    // one place stand side by side.
    let mut marks: Vec<(usize, i32, i32)> = Vec::new();
    for (n, v) in visits.iter().enumerate() {
        let (x, y) = c.ipx(v.ended_at);
        let shift = marks
            .iter()
            .filter(|m| (m.1 - x).abs() < 40 && (m.2 - y).abs() < 4)
            .count() as i32;
        let (x, y) = (x + 17 * shift, y);
        if x < 0 || y < 0 {
            continue;
        }
        disc(&mut img, (x as u32, y as u32), 9, [255, 255, 255]);
        disc(&mut img, (x as u32, y as u32), 8, VISIT);
        let label = (n + 1).to_string();
        let (tw, th) = crate::annotate::text_size(&label, 11);
        ann.put(&label, (x - tw / 2, y - th / 2), 11, [255, 255, 255]);
        ann.reserve_disc((x, y), 9);
        marks.push((n, x, y));
    }
    if let Some((at, p)) = found.as_ref().and_then(|(at, _)| Some((*at, c.upx(*at)?))) {
        ring(&mut img, p, 9, 4, FOUND);
        ann.reserve_disc(c.ipx(at), 9);
    }
    if let Some(p) = view.path.last().and_then(|p| c.upx(*p)) {
        ring(&mut img, p, 6, 2, [0, 0, 0]);
    }
    if let Some((x, y)) = view.path.first().map(|p| c.ipx(*p)) {
        let r = Rect {
            x: x - 5,
            y: y - 5,
            w: 11,
            h: 11,
        };
        crate::annotate::fill_rect(&mut img, r, [0, 0, 0]);
        crate::annotate::outline_rect(&mut img, r, [255, 255, 255]);
        ann.reserve(r);
    }
    let mut entries = vec![
        (Swatch::Line(PATH), "robot's path".to_owned()),
        (Swatch::Boxed([0, 0, 0], [0, 0, 0]), "start".to_owned()),
        (Swatch::Ring([0, 0, 0]), "stop".to_owned()),
        (Swatch::Ring(CANDIDATE), "candidate weighed".to_owned()),
        (
            Swatch::Numbered(VISIT),
            "visit, numbered where it ended".to_owned(),
        ),
        (Swatch::Ring(TARGET), "the target, now".to_owned()),
    ];
    if moved_from.is_some() {
        entries.push((Swatch::Ring(MOVED), "the target at the scan".to_owned()));
    }
    entries.push((Swatch::Ring(FOUND), "object accepted".to_owned()));
    let types: Vec<&str> = scene.rooms.iter().map(|r| r.room_type.as_str()).collect();
    entries.extend(room_entries(&types));
    entries.push((
        Swatch::Boxed([120, 100, 85], [120, 100, 85]),
        "furniture (true places)".to_owned(),
    ));
    let area = c.legend_area(entries.len());
    legend(&mut img, &mut ann, area, "Legend", &entries);
    if let Some(picture) = view.picture {
        inset(&mut img, &mut ann, picture, area);
    }
    // Labels: what was found, the target, then what each visit went to.
    if let Some((at, caption)) = &found {
        ann.label(
            &format!("accepted: {caption}"),
            c.ipx(*at),
            12,
            12,
            FOUND,
            false,
        );
    }
    if let Some(at) = target_at {
        let words = |t: &str| room_name(t).to_lowercase();
        let now = scene.object(&goal.target_id).map_or_else(String::new, |o| {
            match o.parent.as_deref().and_then(|p| scene.object(p)) {
                Some(p) => format!("{} on the {}", words(&o.object_type), words(&p.object_type)),
                None => words(&o.object_type),
            }
        });
        ann.label(
            &format!("target now: {now}"),
            c.ipx(at),
            14,
            12,
            TARGET,
            false,
        );
    }
    if let (Some(from), Some(_)) = (moved_from, target_at) {
        ann.label(
            "the target at the scan",
            c.ipx(from),
            10,
            11,
            [90, 90, 90],
            false,
        );
    }
    for &(n, x, y) in &marks {
        let v = &visits[n];
        let what = if v.kind == oon_nav::ActionKind::Explore {
            "explore"
        } else {
            "go to"
        };
        ann.label(
            &format!("{}. {what} {}", n + 1, v.caption),
            (x, y),
            11,
            11,
            VISIT,
            false,
        );
    }
    let r = view.result;
    let kind = format!("{:?}", r.kind).to_lowercase();
    let asked = goal
        .text
        .clone()
        .unwrap_or_else(|| "find what the picture shows".to_owned());
    title(
        &mut ann,
        &format!("Goal {} of {goals_in_run} ({kind}): {asked}", i + 1),
        &format!(
            "{} - path {:.1} m, shortest {:.1} m, SPL {:.2}; {} visits, {} explorations",
            match (&found, r.success) {
                (Some((_, caption)), true) => format!("found the {caption}"),
                (Some((_, caption)), false) => format!("accepted a {caption}, not the target"),
                (None, _) => "not found".to_owned(),
            },
            r.path_length,
            r.shortest_path,
            r.spl,
            r.actions,
            r.explorations,
        ),
    );
    ann.draw(&mut img)?;
    write_png(&img, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn room_names_read_as_words() {
        assert_eq!(room_name("LivingRoom"), "Living room");
        assert_eq!(room_name("Kitchen"), "Kitchen");
    }

    #[test]
    fn a_room_label_sits_inside_an_l_shaped_room() {
        let l = [
            Vec2::new(0.0, 0.0),
            Vec2::new(6.0, 0.0),
            Vec2::new(6.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 6.0),
            Vec2::new(0.0, 6.0),
        ];
        let p = label_point(&l);
        assert!(oon_geom::polygon::contains(&l, p), "{p}");
        // The vertex mean (2.33, 2.33) is outside the L.
        assert!(!oon_geom::polygon::contains(&l, Vec2::splat(7.0 / 3.0)));
    }
}
