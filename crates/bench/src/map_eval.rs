//! An instance map against the scene it was made of: instance precision and recall, centroid
//! error, and the carrier → carried edges of the graph built from it.
//!
//! Matching is geometric and label-free, so it works for any map: a map object and a scene
//! object are the same instance when the box centres are within `match_radius_m` and at least
//! `min_inside_share` of the map object's points lie in the scene object's box (grown by
//! `box_margin_m`); pairs are taken one-to-one, nearest first.

use std::collections::{BTreeMap, BTreeSet};

use oon_config::MapEvalConfig;
use oon_config::files::FileError;
use oon_crsg::Crsg;
use oon_geom::Obb;
use oon_mapping::InstanceMap;
use oon_sim::{Recording, Scene, SeenLog};
use serde::Serialize;

/// One matched pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectMatch {
    /// The map object's id.
    pub map_id: u32,
    /// The scene object's id.
    pub scene_id: String,
    /// Distance between the box centres, metres.
    pub centroid_error_m: f32,
}

/// The comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapEval {
    /// Share of the counted map objects that match a true object.
    pub precision: f32,
    /// Share of the true objects matched.
    pub recall: f32,
    /// Median centroid error of the matched pairs, metres (0 with no match).
    pub centroid_error_median_m: f32,
    /// Matched true objects.
    pub matched: usize,
    /// Scene objects that count: larger than `min_size_m` (and visible, with a recording).
    pub true_objects: usize,
    /// Map objects that count: all but those matched to a scene object that does not count
    /// and unmatched ones no larger than `min_size_m`.
    pub map_objects: usize,
    /// Every match with a counted scene object.
    pub matches: Vec<ObjectMatch>,
    /// True objects no map object matched.
    pub missed: Vec<String>,
    /// Map objects matched to scene objects that do not count (small or unseen).
    pub uncounted: Vec<u32>,
}

fn larger_than(b: &Obb, size_m: f32) -> bool {
    b.size().max_element() > size_m
}

/// What a simulator recording showed of each object of `scene`, from its ground-truth
/// instance images and depth; with the frames that could not be read (bad pose, missing or
/// broken file), which are left out as the mapping leaves them out.
pub fn recording_seen(rec: &Recording, scene: &Scene, voxel_m: f32) -> (SeenLog, Vec<FileError>) {
    let mut log = SeenLog::new(scene.objects.len(), voxel_m);
    let mut skipped = Vec::new();
    for i in 0..rec.len() {
        match rec
            .frame(i)
            .and_then(|(frame, _)| Ok((frame, rec.instance(i)?)))
        {
            Ok((frame, instance)) => log.add(&frame, &instance),
            Err(e) => skipped.push(e),
        }
    }
    (log, skipped)
}

/// Compares `map` with `scene`. With `seen` (what the scan showed), only objects it showed
/// enough count, and true centroids are those of the seen surfaces; without, every object
/// larger than `min_size_m` counts and true centroids are box centres. A map object's
/// centroid is the mean of its points.
pub fn evaluate_map(
    map: &InstanceMap,
    scene: &Scene,
    seen: Option<&SeenLog>,
    cfg: &MapEvalConfig,
) -> MapEval {
    let visible: Option<BTreeSet<usize>> =
        seen.map(|s| s.visible(cfg.visible_min_pixels, cfg.visible_min_frames));
    let counts_index = |si: usize| {
        larger_than(&scene.objects[si].bbox, cfg.min_size_m)
            && visible.as_ref().is_none_or(|v| v.contains(&si))
    };
    let true_centre = |si: usize| {
        seen.and_then(|s| s.centroid(si))
            .unwrap_or(scene.objects[si].bbox.center)
    };
    // Candidate pairs, nearest first; ties by ids so the result is deterministic.
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (mi, m) in map.objects.iter().enumerate() {
        let n = m.points_in_world.len().max(1) as f32;
        let centre = m.points_in_world.iter().copied().sum::<glam::Vec3>() / n;
        for (si, s) in scene.objects.iter().enumerate() {
            let d = centre.distance(true_centre(si));
            if d > cfg.match_radius_m || m.points_in_world.is_empty() {
                continue;
            }
            let grown = Obb {
                half_extents: s.bbox.half_extents + glam::Vec3::splat(cfg.box_margin_m),
                ..s.bbox
            };
            let inside = m
                .points_in_world
                .iter()
                .filter(|p| grown.contains(**p))
                .count();
            if inside as f32 >= cfg.min_inside_share * m.points_in_world.len() as f32 {
                pairs.push((d, mi, si));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let (mut map_used, mut scene_used) = (BTreeMap::new(), BTreeSet::new());
    for (d, mi, si) in pairs {
        if !map_used.contains_key(&mi) && scene_used.insert(si) {
            map_used.insert(mi, (si, d));
        }
    }
    let true_ids: Vec<usize> = (0..scene.objects.len())
        .filter(|&si| counts_index(si))
        .collect();
    let mut matches = Vec::new();
    let mut uncounted = Vec::new();
    let mut map_objects = 0;
    for (mi, m) in map.objects.iter().enumerate() {
        match map_used.get(&mi) {
            Some(&(si, d)) => {
                let s = &scene.objects[si];
                if counts_index(si) {
                    map_objects += 1;
                    matches.push(ObjectMatch {
                        map_id: m.id,
                        scene_id: s.id.clone(),
                        centroid_error_m: d,
                    });
                } else {
                    uncounted.push(m.id);
                }
            }
            None => map_objects += usize::from(larger_than(&m.bbox, cfg.min_size_m)),
        }
    }
    let matched_scene: BTreeSet<&str> = matches.iter().map(|m| m.scene_id.as_str()).collect();
    let missed = true_ids
        .iter()
        .map(|&si| scene.objects[si].id.clone())
        .filter(|id| !matched_scene.contains(id.as_str()))
        .collect();
    let mut errors: Vec<f32> = matches.iter().map(|m| m.centroid_error_m).collect();
    errors.sort_by(f32::total_cmp);
    let ratio = |a: usize, b: usize| if b == 0 { 0.0 } else { a as f32 / b as f32 };
    MapEval {
        precision: ratio(matches.len(), map_objects),
        recall: ratio(matches.len(), true_ids.len()),
        centroid_error_median_m: median(&errors),
        matched: matches.len(),
        true_objects: true_ids.len(),
        map_objects,
        matches,
        missed,
        uncounted,
    }
}

/// The median of ascending values (the mean of the middle two for an even count; 0 for none).
pub(crate) fn median(sorted: &[f32]) -> f32 {
    match sorted.len() {
        0 => 0.0,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Carrier → carried edges of a graph built from an estimated map against those of the
/// ground-truth graph, over the true objects of `eval` only.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EdgeScore {
    /// Share of the estimated edges among true objects that the truth has (an edge with an
    /// unmatched end is wrong).
    pub precision: f32,
    /// Share of the true edges (both ends true objects) the estimate has.
    pub recall: f32,
    /// Their harmonic mean.
    pub f1: f32,
    /// Estimated edges counted.
    pub found: usize,
    /// Of those, the ones the truth has.
    pub right: usize,
    /// True edges counted.
    pub truth: usize,
    /// True edges the estimate lacks, as (carried, carrier) scene ids.
    pub missed: Vec<(String, String)>,
    /// Estimated edges the truth lacks, as (carried, carrier) scene ids, `?` for an end that
    /// matches no scene object.
    pub spurious: Vec<(String, String)>,
}

/// Scores `found` (built from the map `eval` evaluated) against `truth` (built from the
/// scene's ground-truth map, whose objects carry scene ids).
pub fn edge_score(found: &Crsg, truth: &Crsg, eval: &MapEval) -> EdgeScore {
    let counted: BTreeSet<&str> = eval
        .matches
        .iter()
        .map(|m| m.scene_id.as_str())
        .chain(eval.missed.iter().map(String::as_str))
        .collect();
    let scene_of: BTreeMap<u32, &str> = eval
        .matches
        .iter()
        .map(|m| (m.map_id, m.scene_id.as_str()))
        .collect();
    let truth_source = |id: u32| truth.object(id).and_then(|o| o.source_id.as_deref());
    let true_edges: BTreeSet<(&str, &str)> = truth
        .objects
        .iter()
        .filter_map(|o| Some((o.source_id.as_deref()?, truth_source(o.carrier?)?)))
        .filter(|(c, p)| counted.contains(c) && counted.contains(p))
        .collect();
    let uncounted: BTreeSet<u32> = eval.uncounted.iter().copied().collect();
    let (mut found_n, mut right) = (0, 0);
    let mut hit = BTreeSet::new();
    let mut spurious = Vec::new();
    for o in &found.objects {
        let Some(carrier) = o.carrier else { continue };
        // Edges touching an object that does not count (a small or unseen scene object)
        // are left out; one with an end that matches nothing is wrong.
        if uncounted.contains(&o.id) || uncounted.contains(&carrier) {
            continue;
        }
        found_n += 1;
        let (c, p) = (scene_of.get(&o.id), scene_of.get(&carrier));
        if let (Some(c), Some(p)) = (c, p)
            && true_edges.contains(&(*c, *p))
        {
            right += 1;
            hit.insert((*c, *p));
        } else {
            let name = |x: Option<&&str>| x.map_or("?".to_owned(), |s| (*s).to_owned());
            spurious.push((name(c), name(p)));
        }
    }
    let missed = true_edges
        .iter()
        .filter(|e| !hit.contains(*e))
        .map(|(c, p)| ((*c).to_owned(), (*p).to_owned()))
        .collect();
    let precision = if found_n == 0 {
        0.0
    } else {
        right as f32 / found_n as f32
    };
    let recall = if true_edges.is_empty() {
        0.0
    } else {
        right as f32 / true_edges.len() as f32
    };
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    EdgeScore {
        precision,
        recall,
        f1,
        found: found_n,
        right,
        truth: true_edges.len(),
        missed,
        spurious,
    }
}
