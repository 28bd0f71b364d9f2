//! The VLMaps-style baseline of Table I (Huang et al., 2023): a top-down grid whose cells hold
//! the average feature of the map points that fall in them, queried by label argmax.
//!
//! **The grid.** Every point of every map object (`points_in_world`) is projected onto the
//! floor grid of `paper.feature_grid_cell_m`; each point carries its object's caption feature
//! (VLMaps' points carry per-pixel LSeg features), and a cell's feature is the mean over its
//! points — the point-count-weighted mean of the features of the objects there.
//!
//! **A category.** Scored, as VLMaps scores it, against a label set: the category phrase
//! (attributes included — "black mug": the grid has only features) plus the distractor
//! labels, [`category_labels`]: every category name the map's captions use (a caption of an
//! object none of whose other captions it ends with — "mug" of "black ceramic mug", "mug")
//! and VLMaps' [`EXTRA_LABELS`]. A cell is the category's when the category's cosine beats
//! every other label's; 8-connected components of such cells are its instances, scored by the
//! mean cosine of the category over their cells.
//!
//! **Relations** in 2D, with the same parser as ours: each anchor is read two ways and the
//! better counts (as ours takes the better of carrier and room):
//! - **an object**: the anchor phrase's own components (by the same argmax); a target
//!   component within `relation_m` of one (edge to edge, between cells) scores that
//!   component's mean anchor cosine, the best such;
//! - **a place** (VLMaps has no rooms): the mean cosine of the anchor with the features of
//!   the occupied cells within `room_radius_m` of the component's centroid.
//!
//! The answer is the best component's centroid (ties: the larger, then the first in row-major
//! order); none when no cell is the category's.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use glam::Vec2;
use oon_config::QueryConfig;
use oon_core::{TextEncoder, names::normalize_caption};
use oon_crsg::query::ParsedQuery;
use oon_crsg::{Crsg, CrsgError};

/// Labels VLMaps always scores besides the map's categories (its default prompt list ends in
/// "other", and "floor" and "wall" are in every label set its paper shows).
pub const EXTRA_LABELS: [&str; 3] = ["other", "floor", "wall"];

/// The top-down grid of averaged features.
pub struct FeatureGrid {
    cell_m: f32,
    /// Occupied cells (x, y), in row-major order (y, then x).
    cells: Vec<(i32, i32)>,
    /// Each cell's mean feature, unit length (zero when the mean is zero).
    features: Vec<Vec<f32>>,
    /// Cell → its index in `cells`.
    index: BTreeMap<(i32, i32), usize>,
}

impl FeatureGrid {
    /// Projects every object point of `graph` onto cells of `cell_m`, averaging the points'
    /// features per cell.
    pub fn new(graph: &Crsg, cell_m: f32) -> Self {
        // (y, x) → object → points.
        let mut counts: BTreeMap<(i32, i32), BTreeMap<usize, u32>> = BTreeMap::new();
        for (i, o) in graph.objects.iter().enumerate() {
            if o.text_feature.is_empty() {
                continue;
            }
            for p in &o.points_in_world {
                if !p.is_finite() {
                    continue;
                }
                let key = ((p.y / cell_m).floor() as i32, (p.x / cell_m).floor() as i32);
                *counts.entry(key).or_default().entry(i).or_insert(0) += 1;
            }
        }
        let dim = graph
            .objects
            .iter()
            .map(|o| o.text_feature.len())
            .max()
            .unwrap_or(0);
        let mut cells = Vec::with_capacity(counts.len());
        let mut features = Vec::with_capacity(counts.len());
        for ((y, x), objects) in counts {
            let total: u32 = objects.values().sum();
            let mut mean = vec![0.0f32; dim];
            for (&i, &n) in &objects {
                let w = n as f32 / total as f32;
                for (m, f) in mean.iter_mut().zip(&graph.objects[i].text_feature) {
                    *m += w * f;
                }
            }
            cells.push((x, y));
            features.push(mean);
        }
        let index = cells.iter().enumerate().map(|(i, &c)| (c, i)).collect();
        Self {
            cell_m,
            cells,
            features,
            index,
        }
    }

    /// Occupied cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether no cell holds a feature.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The mean feature of the cell holding `point_in_world` (x–y), if occupied.
    pub fn feature_at(&self, point_in_world: Vec2) -> Option<&[f32]> {
        let c = (point_in_world / self.cell_m).floor();
        self.index
            .get(&(c.x as i32, c.y as i32))
            .map(|&i| self.features[i].as_slice())
    }

    fn centre(&self, i: usize) -> Vec2 {
        let (x, y) = self.cells[i];
        Vec2::new(x as f32 + 0.5, y as f32 + 0.5) * self.cell_m
    }
}

/// The distractor labels of a map: every category name its captions use (lower case, as
/// [`normalize_caption`] gives it; a caption is a category name unless another caption of
/// the same object is a proper word suffix of it), sorted, then [`EXTRA_LABELS`].
pub fn category_labels(graph: &Crsg) -> Vec<String> {
    let mut names = BTreeSet::new();
    for o in &graph.objects {
        let caps: Vec<String> = o
            .captions
            .iter()
            .map(|c| normalize_caption(&c.text))
            .collect();
        for c in &caps {
            let extended = caps
                .iter()
                .any(|s| !s.is_empty() && s != c && c.ends_with(&format!(" {s}")));
            if !c.is_empty() && !extended {
                names.insert(c.clone());
            }
        }
    }
    let mut out: Vec<String> = names.into_iter().collect();
    for e in EXTRA_LABELS {
        if !out.iter().any(|l| l == e) {
            out.push(e.to_owned());
        }
    }
    out
}

/// "the black mug" → "black mug": the phrase normalised, a leading article dropped.
fn bare(phrase: &str) -> String {
    let n = normalize_caption(phrase);
    for article in ["a ", "an ", "the "] {
        if let Some(rest) = n.strip_prefix(article) {
            return rest.to_owned();
        }
    }
    n
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn unit(mut v: Vec<f32>) -> Vec<f32> {
    let n = dot(&v, &v).sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
    v
}

/// Instances of one category phrase on the grid.
struct Category {
    /// The phrase's cosine with every cell.
    scores: Vec<f32>,
    /// Its components: cell indices (row-major), mean score.
    components: Vec<(Vec<usize>, f32)>,
}

/// The VLMaps-style query over one grid.
pub struct VlmapQuery<'a> {
    grid: &'a FeatureGrid,
    encoder: &'a dyn TextEncoder,
    relation_words: Vec<String>,
    relation_m: f32,
    room_radius_m: f32,
    labels: Vec<String>,
    /// Per cell, the cosine with each label.
    label_scores: Vec<Vec<f32>>,
    cell_units: Vec<Vec<f32>>,
}

impl<'a> VlmapQuery<'a> {
    /// A query over `grid` (made of `graph`), with `graph`'s [`category_labels`], split at
    /// `cfg`'s relation words; `relation_m` and `room_radius_m` as in the module doc
    /// (`paper.baseline_relation_m`, `paper.baseline_room_radius_m`).
    pub fn new(
        graph: &Crsg,
        grid: &'a FeatureGrid,
        encoder: &'a dyn TextEncoder,
        cfg: &QueryConfig,
        relation_m: f32,
        room_radius_m: f32,
    ) -> Result<Self, CrsgError> {
        let labels = category_labels(graph);
        let refs: Vec<&str> = labels.iter().map(String::as_str).collect();
        let label_features: Vec<Vec<f32>> = if refs.is_empty() {
            Vec::new()
        } else {
            encoder.encode_batch(&refs)?.into_iter().map(unit).collect()
        };
        let cell_units: Vec<Vec<f32>> = grid.features.iter().cloned().map(unit).collect();
        let label_scores = cell_units
            .iter()
            .map(|c| label_features.iter().map(|l| dot(c, l)).collect())
            .collect();
        Ok(Self {
            grid,
            encoder,
            relation_words: cfg.relation_words.clone(),
            relation_m,
            room_radius_m,
            labels,
            label_scores,
            cell_units,
        })
    }

    /// The distractor labels.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The place that best answers `text`: the chosen component's centroid.
    pub fn answer(&self, text: &str) -> Result<Option<Vec2>, CrsgError> {
        let q = ParsedQuery::parse(text, &self.relation_words);
        let target = self.category(if q.target.is_empty() { text } else { &q.target })?;
        let mut scored: Vec<(f32, usize, usize)> = target
            .components
            .iter()
            .enumerate()
            .map(|(k, (cells, s))| (*s, cells.len(), k))
            .collect();
        for (_, a) in &q.anchors {
            let anchor = self.category(a)?;
            let mut owner: BTreeMap<(i32, i32), usize> = BTreeMap::new();
            for (k, (cells, _)) in anchor.components.iter().enumerate() {
                for &c in cells {
                    owner.insert(self.grid.cells[c], k);
                }
            }
            for entry in &mut scored {
                let (cells, _) = &target.components[entry.2];
                let as_object = self
                    .near_components(cells, &owner)
                    .fold(0.0f32, |m, k| m.max(anchor.components[k].1));
                let as_place = self.place_match(cells, &anchor.scores);
                entry.0 *= as_object.max(as_place).max(0.0);
            }
        }
        // Best score, then the larger component, then the first.
        scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)).then(a.2.cmp(&b.2)));
        Ok(scored
            .first()
            .map(|&(_, _, k)| self.centroid(&target.components[k].0)))
    }

    /// The cells where `phrase` wins the label argmax, as components.
    pub fn instances(&self, phrase: &str) -> Result<Vec<Vec2>, CrsgError> {
        let c = self.category(phrase)?;
        Ok(c.components.iter().map(|(k, _)| self.centroid(k)).collect())
    }

    fn category(&self, phrase: &str) -> Result<Category, CrsgError> {
        let name = bare(phrase);
        let f = unit(self.encoder.encode(&name)?);
        let others: Vec<usize> = (0..self.labels.len())
            .filter(|&j| self.labels[j] != name)
            .collect();
        let scores: Vec<f32> = self.cell_units.iter().map(|c| dot(c, &f)).collect();
        let wins: BTreeSet<(i32, i32)> = (0..self.grid.len())
            .filter(|&i| others.iter().all(|&j| scores[i] > self.label_scores[i][j]))
            .map(|i| self.grid.cells[i])
            .collect();
        let mut seen = BTreeSet::new();
        let mut components = Vec::new();
        for i in 0..self.grid.len() {
            let start = self.grid.cells[i];
            if !wins.contains(&start) || !seen.insert(start) {
                continue;
            }
            let mut cells = Vec::new();
            let mut queue = VecDeque::from([start]);
            while let Some((x, y)) = queue.pop_front() {
                cells.push(self.grid.index[&(x, y)]);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let n = (x + dx, y + dy);
                        if wins.contains(&n) && seen.insert(n) {
                            queue.push_back(n);
                        }
                    }
                }
            }
            cells.sort_unstable();
            let mean = cells.iter().map(|&c| scores[c]).sum::<f32>() / cells.len() as f32;
            components.push((cells, mean));
        }
        Ok(Category { scores, components })
    }

    /// The anchor components with a cell within `relation_m` (edge to edge) of `cells`.
    fn near_components<'s>(
        &'s self,
        cells: &'s [usize],
        owner: &'s BTreeMap<(i32, i32), usize>,
    ) -> impl Iterator<Item = usize> + 's {
        let reach = (self.relation_m / self.grid.cell_m).ceil() as i32 + 1;
        let gap_m = self.relation_m;
        let cell_m = self.grid.cell_m;
        cells.iter().flat_map(move |&c| {
            let (x, y) = self.grid.cells[c];
            (-reach..=reach).flat_map(move |dy| {
                (-reach..=reach).filter_map(move |dx| {
                    let gap = Vec2::new((dx.abs() - 1).max(0) as f32, (dy.abs() - 1).max(0) as f32)
                        * cell_m;
                    if gap.length() > gap_m {
                        return None;
                    }
                    owner.get(&(x + dx, y + dy)).copied()
                })
            })
        })
    }

    /// The mean of `scores` over the occupied cells within `room_radius_m` of the centroid
    /// of `cells`.
    fn place_match(&self, cells: &[usize], scores: &[f32]) -> f32 {
        let at = self.centroid(cells);
        let (sum, n) = (0..self.grid.len())
            .filter(|&i| self.grid.centre(i).distance(at) <= self.room_radius_m)
            .fold((0.0f32, 0usize), |(s, n), i| (s + scores[i], n + 1));
        if n == 0 { 0.0 } else { sum / n as f32 }
    }

    fn centroid(&self, cells: &[usize]) -> Vec2 {
        cells.iter().map(|&c| self.grid.centre(c)).sum::<Vec2>() / cells.len().max(1) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline_test_util::{FakeBagOfWordsEncoder, node};
    use glam::Vec3;
    use oon_crsg::ObjectNode;

    fn graph(nodes: Vec<ObjectNode>) -> Crsg {
        let mut g = Crsg::new("test");
        g.objects = nodes;
        g.objects.sort_by_key(|o| o.id);
        g
    }

    fn ask(g: &Crsg, text: &str, relation_m: f32, room_radius_m: f32) -> Option<Vec2> {
        let grid = FeatureGrid::new(g, 0.05);
        VlmapQuery::new(
            g,
            &grid,
            &FakeBagOfWordsEncoder,
            &QueryConfig::default(),
            relation_m,
            room_radius_m,
        )
        .expect("labels")
        .answer(text)
        .expect("answers")
    }

    fn near(p: Option<Vec2>, x: f32, y: f32) -> bool {
        p.is_some_and(|p| p.distance(Vec2::new(x, y)) < 0.1)
    }

    /// A flat patch of points at height `z` covering `size` around `(x, y)`, every 2 cm.
    fn patch(x: f32, y: f32, size: f32, z: f32) -> Vec<Vec3> {
        let n = (size / 0.02).round() as i32;
        (0..n)
            .flat_map(|i| {
                (0..n).map(move |j| {
                    Vec3::new(
                        x - size / 2.0 + 0.01 + 0.02 * i as f32,
                        y - size / 2.0 + 0.01 + 0.02 * j as f32,
                        z,
                    )
                })
            })
            .collect()
    }

    #[test]
    fn a_cell_holds_the_point_weighted_mean_of_its_objects_features() {
        let mut a = node(1, "mug", Vec3::new(0.02, 0.02, 0.8), Vec3::splat(0.04));
        let mut b = node(2, "book", Vec3::new(0.02, 0.02, 0.7), Vec3::splat(0.04));
        // Three points of the mug and one of the book (lower) in the cell [0, 0.05)².
        a.points_in_world = vec![Vec3::new(0.01, 0.01, 0.8); 3];
        b.points_in_world = vec![Vec3::new(0.04, 0.04, 0.7)];
        let g = graph(vec![a.clone(), b.clone()]);
        let grid = FeatureGrid::new(&g, 0.05);
        assert_eq!(grid.len(), 1);
        let f = grid.feature_at(Vec2::new(0.03, 0.03)).expect("occupied");
        for (k, v) in f.iter().enumerate() {
            let want = 0.75 * a.text_feature[k] + 0.25 * b.text_feature[k];
            assert!((v - want).abs() < 1e-6, "axis {k}: {v} vs {want}");
        }
        assert!(grid.feature_at(Vec2::new(0.07, 0.03)).is_none());
    }

    #[test]
    fn labels_are_the_maps_category_names_and_the_extras() {
        let g = graph(vec![
            node(1, "black ceramic mug", Vec3::ZERO, Vec3::splat(0.1)),
            node(2, "table", Vec3::ZERO, Vec3::splat(0.1)),
        ]);
        assert_eq!(
            category_labels(&g),
            ["mug", "table", "other", "floor", "wall"]
        );
    }

    #[test]
    fn semantic_queries_find_the_category_component() {
        let g = graph(vec![
            node(1, "book", Vec3::new(0.5, 0.5, 0.1), Vec3::splat(0.2)),
            node(2, "mug", Vec3::new(2.5, 0.5, 0.05), Vec3::splat(0.1)),
        ]);
        assert!(near(ask(&g, "a mug", 0.15, 1.0), 2.5, 0.5));
        assert!(near(ask(&g, "a book", 0.15, 1.0), 0.5, 0.5));
        assert_eq!(ask(&g, "a table", 0.15, 1.0), None, "no cell is a table's");
    }

    #[test]
    fn instance_queries_win_only_where_the_attribute_beats_the_bare_category() {
        let g = graph(vec![
            node(1, "red mug", Vec3::new(0.5, 0.5, 0.05), Vec3::splat(0.1)),
            node(2, "black mug", Vec3::new(2.5, 0.5, 0.05), Vec3::splat(0.1)),
        ]);
        assert!(near(ask(&g, "the black mug", 0.15, 1.0), 2.5, 0.5));
        assert!(near(ask(&g, "the red mug", 0.15, 1.0), 0.5, 0.5));
    }

    #[test]
    fn requirement_queries_lose_the_argmax_to_category_names() {
        // "something to drink from" is near "mug" (the fake encoder puts "drink" on the mug
        // axis), but the label "mug" is nearer on every mug cell: VLMaps finds no such
        // category, though the best-matching cell would have been the mug's.
        let g = graph(vec![
            node(1, "book", Vec3::new(0.5, 0.5, 0.1), Vec3::splat(0.2)),
            node(2, "mug", Vec3::new(2.5, 0.5, 0.05), Vec3::splat(0.1)),
        ]);
        assert_eq!(ask(&g, "something to drink from", 0.15, 1.0), None);
        let grid = FeatureGrid::new(&g, 0.05);
        let need = FakeBagOfWordsEncoder
            .encode("something to drink from")
            .expect("fake");
        let on = |x: f32, y: f32| {
            oon_core::cosine(&need, grid.feature_at(Vec2::new(x, y)).expect("occupied"))
        };
        assert!(on(2.5, 0.5) > 0.2 && on(0.5, 0.5) == 0.0);
    }

    /// A 1 m table top (points at 0.75 m) at the origin and mugs around: the right one on the
    /// table, mixed with table points (a lower mean score than the floor mugs').
    fn table_scene() -> Crsg {
        let mut table = node(
            1,
            "table",
            Vec3::new(0.0, 0.0, 0.375),
            Vec3::new(1.0, 1.0, 0.75),
        );
        table.points_in_world = patch(0.0, 0.0, 1.0, 0.75);
        let mug = |id: u32, x: f32, y: f32, z: f32| {
            let mut m = node(id, "mug", Vec3::new(x, y, z + 0.05), Vec3::splat(0.1));
            m.points_in_world = [z + 0.02, z + 0.05, z + 0.08]
                .iter()
                .flat_map(|&h| patch(x, y, 0.1, h))
                .collect();
            m
        };
        graph(vec![
            table,
            mug(2, 1.5, -0.3, 0.0), // on the floor, 1 m off the table
            mug(3, 0.2, 0.2, 0.75), // on the table
            mug(4, 0.75, 0.6, 0.0), // on the floor, 0.2 m off the table's edge
        ])
    }

    #[test]
    fn on_means_a_component_within_the_stated_distance_of_the_anchor() {
        let g = table_scene();
        // The table's cells under the mug hold both: the mug's points outweigh the table's
        // there, so the mug is seen, its score lowered by the mix.
        let grid = FeatureGrid::new(&g, 0.05);
        let f = grid.feature_at(Vec2::new(0.21, 0.21)).expect("occupied");
        assert!(f[0] > 0.0 && f[2] > 0.0 && f[0] > f[2], "{f:?}");
        assert!(near(ask(&g, "the mug on the table", 0.15, 0.3), 0.2, 0.2));
        // Looser: the mug 0.2 m off the edge touches the table too, and its pure cells win.
        assert!(near(ask(&g, "the mug on the table", 0.25, 0.3), 0.75, 0.6));
        // No relation: the purest mug (the first in order among equals) wins.
        assert!(!near(ask(&g, "a mug", 0.15, 0.3), 0.2, 0.2));
    }

    #[test]
    fn in_a_carrier_means_inside_its_component() {
        // An open box (its rim as points) at x = 2 m with a mug in it; a second mug by a
        // stove at the origin, first in row-major order (it wins a tie).
        let mut open_box = node(1, "box", Vec3::new(2.0, 0.0, 0.15), Vec3::splat(0.3));
        open_box.points_in_world = patch(2.0, 0.0, 0.3, 0.3)
            .into_iter()
            .filter(|p| (p.x - 2.0).abs() > 0.1 || p.y.abs() > 0.1)
            .collect();
        let mut inside = node(3, "mug", Vec3::new(2.0, 0.0, 0.05), Vec3::splat(0.1));
        inside.points_in_world = patch(2.0, 0.0, 0.1, 0.1);
        let mut outside = node(2, "mug", Vec3::new(0.0, 0.0, 0.05), Vec3::splat(0.1));
        outside.points_in_world = patch(0.0, 0.0, 0.1, 0.1);
        let mut stove = node(4, "stove", Vec3::new(0.4, 0.0, 0.45), Vec3::splat(0.6));
        stove.points_in_world = patch(0.4, 0.0, 0.6, 0.9);
        let g = graph(vec![open_box, outside, inside, stove]);
        assert!(near(ask(&g, "the mug in the box", 0.15, 0.5), 2.0, 0.0));
        // In 2D, beside is as good as inside: the mug by the stove is "in" it.
        assert!(near(ask(&g, "the mug in the stove", 0.15, 0.5), 0.0, 0.0));
    }

    #[test]
    fn in_a_room_means_among_cells_of_that_room() {
        let obj = |id: u32, caption: &str, x: f32, y: f32, size: f32| {
            let mut n = node(id, caption, Vec3::new(x, y, 0.4), Vec3::splat(size));
            n.points_in_world = patch(x, y, size, 0.8);
            n
        };
        let g = graph(vec![
            obj(1, "stove", 0.6, 0.0, 0.6),
            obj(2, "mug", 5.0, 0.0, 0.1),
            obj(3, "mug", 0.0, 0.0, 0.1),
            obj(4, "bed", 5.0, 1.2, 1.0),
            obj(5, "sink", 0.0, -0.6, 0.6),
        ]);
        assert!(near(ask(&g, "the mug in the kitchen", 0.15, 1.5), 0.0, 0.0));
        assert!(near(ask(&g, "the mug in the bedroom", 0.15, 1.5), 5.0, 0.0));
    }
}
