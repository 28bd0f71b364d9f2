//! The offline object-query experiment (the paper's Table I): queries of four kinds asked of
//! the map made from a scan, answered three ways, and judged against the scene as scanned.
//!
//! - **ours** — the CRSG query ([`QueryEngine::text`]): the target's SBERT match, times the
//!   anchors' match with the object's carrier or room.
//! - **concept-graph** — a ConceptGraphs-style object list: the same objects, each with its
//!   caption feature (and no carrier or room relation); the whole query is encoded and the
//!   best-matching object returned.
//! - **vlmap** — a VLMaps-style top-down feature grid: every mapped point projected onto a
//!   grid, each cell keeping the feature of its highest point's object; the query returns the
//!   best-matching cell (the first in row-major order among equals).
//!
//! An object answer is right when the object is one of the query's right instances (the map
//! object's ground-truth id); a cell answer when its centre lies within `place_tolerance_m` of
//! the footprint of one of them. Features are SBERT caption features for all three (the CLIP
//! weights cannot be fetched here; with a CLIP-built map the list and grid use the same text
//! features all the same, so the comparison is between structures, not encoders).

use std::collections::BTreeMap;

use glam::Vec2;
use oon_config::QueryConfig;
use oon_crsg::{Crsg, CrsgError, QueryEngine};
use oon_embed::{TextEncoder, cosine};
use oon_sim::{NavGrid, ObjectQuery, QueryKind, Scene};
use serde::{Deserialize, Serialize};

/// How a query is answered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QueryMethod {
    /// The CRSG query.
    Ours,
    /// A ConceptGraphs-style object list.
    ConceptGraph,
    /// A VLMaps-style top-down feature grid.
    Vlmap,
}

impl QueryMethod {
    /// All methods, in table order.
    pub const ALL: [QueryMethod; 3] = [
        QueryMethod::Ours,
        QueryMethod::ConceptGraph,
        QueryMethod::Vlmap,
    ];

    /// The method's name as in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            QueryMethod::Ours => "ours",
            QueryMethod::ConceptGraph => "concept-graph",
            QueryMethod::Vlmap => "vlmap",
        }
    }
}

/// A method's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QueryAnswer {
    /// A map object (its id, and the scene object it was made of, if known).
    Object {
        /// The map object.
        map_id: u32,
        /// Its ground-truth id.
        source_id: Option<String>,
    },
    /// A place on the floor plan, world x–y.
    Place([f32; 2]),
    /// Nothing (an empty map).
    Nothing,
}

/// One query answered by one method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryRecord {
    /// The scene's name.
    pub scene: String,
    /// The query.
    pub query: String,
    /// Its kind.
    pub kind: QueryKind,
    /// The method.
    pub method: QueryMethod,
    /// What it answered.
    pub answer: QueryAnswer,
    /// Whether that is right.
    pub success: bool,
}

/// The top-down feature grid of a map: per cell, the object whose point is highest there.
pub struct FeatureGrid {
    cell_m: f32,
    /// (cell, object) in row-major order (y, then x).
    cells: Vec<((i32, i32), u32)>,
}

impl FeatureGrid {
    /// Projects every object point of `graph` onto cells of `cell_m`.
    pub fn new(graph: &Crsg, cell_m: f32) -> Self {
        let mut top: BTreeMap<(i32, i32), (f32, u32)> = BTreeMap::new();
        for o in &graph.objects {
            for p in &o.points_in_world {
                if !p.is_finite() {
                    continue;
                }
                let key = ((p.y / cell_m).floor() as i32, (p.x / cell_m).floor() as i32);
                let e = top.entry(key).or_insert((f32::NEG_INFINITY, o.id));
                if p.z > e.0 || (p.z == e.0 && o.id < e.1) {
                    *e = (p.z, o.id);
                }
            }
        }
        Self {
            cell_m,
            cells: top.into_iter().map(|(k, (_, id))| (k, id)).collect(),
        }
    }

    /// Cells that hold a feature.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether no cell holds a feature.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The centre of the cell that best matches `feature` (the objects' caption features in
    /// `graph`), the first in row-major order among equals.
    pub fn best_place(&self, graph: &Crsg, feature: &[f32]) -> Option<Vec2> {
        let score: BTreeMap<u32, f32> = graph
            .objects
            .iter()
            .map(|o| (o.id, cosine(feature, &o.text_feature)))
            .collect();
        let mut best: Option<((i32, i32), f32)> = None;
        for &(key, id) in &self.cells {
            let s = score.get(&id).copied().unwrap_or(f32::NEG_INFINITY);
            if best.is_none_or(|(_, b)| s > b) {
                best = Some((key, s));
            }
        }
        best.map(|((y, x), _)| Vec2::new(x as f32 + 0.5, y as f32 + 0.5) * self.cell_m)
    }
}

/// Answers `query` with `method` on the map `graph` (and its `grid` for the VLMaps-style
/// method).
pub fn answer_query(
    method: QueryMethod,
    query: &str,
    graph: &Crsg,
    grid: &FeatureGrid,
    encoder: &dyn TextEncoder,
    cfg: &QueryConfig,
) -> Result<QueryAnswer, CrsgError> {
    let object = |id: u32| QueryAnswer::Object {
        map_id: id,
        source_id: graph.object(id).and_then(|o| o.source_id.clone()),
    };
    Ok(match method {
        QueryMethod::Ours => QueryEngine::new(graph, encoder, cfg)
            .text(query)?
            .first()
            .map_or(QueryAnswer::Nothing, |h| object(h.object_id)),
        QueryMethod::ConceptGraph => {
            let f = encoder.encode(query)?;
            let mut best: Option<(u32, f32)> = None;
            for o in &graph.objects {
                let s = cosine(&f, &o.text_feature);
                if best.is_none_or(|(_, b)| s > b) {
                    best = Some((o.id, s));
                }
            }
            best.map_or(QueryAnswer::Nothing, |(id, _)| object(id))
        }
        QueryMethod::Vlmap => {
            let f = encoder.encode(query)?;
            grid.best_place(graph, &f)
                .map_or(QueryAnswer::Nothing, |p| QueryAnswer::Place(p.to_array()))
        }
    })
}

/// Whether `answer` is right for `query` in `scene` (the scene as scanned).
pub fn judge(answer: &QueryAnswer, query: &ObjectQuery, scene: &Scene, tolerance_m: f32) -> bool {
    match answer {
        QueryAnswer::Object { source_id, .. } => source_id
            .as_ref()
            .is_some_and(|id| query.accepted.contains(id)),
        QueryAnswer::Place(p) => query.accepted.iter().any(|id| {
            scene.object(id).is_some_and(|o| {
                NavGrid::footprint_distance(&o.bbox, Vec2::from_array(*p)) <= tolerance_m
            })
        }),
        QueryAnswer::Nothing => false,
    }
}

/// Every query of `queries` answered by every method on the map of `scene`, in query then
/// method order.
pub fn run_queries(
    scene: &Scene,
    graph: &Crsg,
    queries: &[ObjectQuery],
    encoder: &dyn TextEncoder,
    cfg: &QueryConfig,
    grid_cell_m: f32,
    tolerance_m: f32,
) -> Result<Vec<QueryRecord>, CrsgError> {
    let grid = FeatureGrid::new(graph, grid_cell_m);
    let mut out = Vec::with_capacity(queries.len() * QueryMethod::ALL.len());
    for q in queries {
        for method in QueryMethod::ALL {
            let answer = answer_query(method, &q.text, graph, &grid, encoder, cfg)?;
            let success = judge(&answer, q, scene, tolerance_m);
            out.push(QueryRecord {
                scene: scene.name.clone(),
                query: q.text.clone(),
                kind: q.kind,
                method,
                answer,
                success,
            });
        }
    }
    Ok(out)
}
