//! The offline object-query experiment (the paper's Table I): queries of four kinds asked of
//! the map made from a scan, answered three ways, and judged against the scene as scanned.
//!
//! - **ours** — the CRSG query ([`QueryEngine::text`]): the target's SBERT match, times the
//!   anchors' match with the object's carrier or room.
//! - **concept-graph** — a ConceptGraphs-style object list ([`crate::concept_graph`]): the
//!   same objects with caption features and boxes, no carrier edges and no room layer; the
//!   query split by ours' parser, relations answered from the boxes' geometry, rooms from
//!   the captions of the objects around.
//! - **vlmap** — a VLMaps-style top-down grid ([`crate::vlmap`]): the points' features
//!   averaged per cell, a category found by argmax over a label set, its connected
//!   components the instances, relations in 2D between components.
//!
//! An object answer is right when the object is one of the query's right instances (the map
//! object's ground-truth id); a cell answer when its centre lies within `place_tolerance_m` of
//! the footprint of one of them. Features are SBERT caption features for all three (the CLIP
//! weights cannot be fetched here; with a CLIP-built map the list and grid use the same text
//! features all the same, so the comparison is between structures, not encoders).

use glam::Vec2;
use oon_config::{PaperConfig, QueryConfig};
use oon_core::TextEncoder;
use oon_crsg::{Crsg, CrsgError, QueryEngine};
use oon_sim::{NavGrid, ObjectQuery, QueryKind, Scene};
use serde::{Deserialize, Serialize};

use crate::concept_graph::ObjectListQuery;
use crate::vlmap::{FeatureGrid, VlmapQuery};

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

/// The three methods, ready to answer queries on one map.
pub struct QueryMethods<'a> {
    graph: &'a Crsg,
    encoder: &'a dyn TextEncoder,
    cfg: &'a QueryConfig,
    list: ObjectListQuery<'a>,
    vlmap: VlmapQuery<'a>,
}

impl<'a> QueryMethods<'a> {
    /// The methods over `graph` (and its `grid`, for the VLMaps-style one), the baselines'
    /// distances from `paper` (`baseline_relation_m`, `baseline_room_radius_m`); encodes the
    /// VLMaps-style label set once.
    pub fn new(
        graph: &'a Crsg,
        grid: &'a FeatureGrid,
        encoder: &'a dyn TextEncoder,
        cfg: &'a QueryConfig,
        paper: &PaperConfig,
    ) -> Result<Self, CrsgError> {
        Ok(Self {
            graph,
            encoder,
            cfg,
            list: ObjectListQuery::new(
                graph,
                encoder,
                cfg,
                paper.baseline_relation_m,
                paper.baseline_room_radius_m,
            ),
            vlmap: VlmapQuery::new(
                graph,
                grid,
                encoder,
                cfg,
                paper.baseline_relation_m,
                paper.baseline_room_radius_m,
            )?,
        })
    }

    /// Answers `query` with `method`.
    pub fn answer(&self, method: QueryMethod, query: &str) -> Result<QueryAnswer, CrsgError> {
        let object = |id: u32| QueryAnswer::Object {
            map_id: id,
            source_id: self.graph.object(id).and_then(|o| o.source_id.clone()),
        };
        Ok(match method {
            QueryMethod::Ours => QueryEngine::new(self.graph, self.encoder, self.cfg)
                .text(query)?
                .first()
                .map_or(QueryAnswer::Nothing, |h| object(h.object_id)),
            QueryMethod::ConceptGraph => {
                self.list.best(query)?.map_or(QueryAnswer::Nothing, object)
            }
            QueryMethod::Vlmap => self
                .vlmap
                .answer(query)?
                .map_or(QueryAnswer::Nothing, |p| QueryAnswer::Place(p.to_array())),
        })
    }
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
/// method order; the grid of `paper.feature_grid_cell_m`, places judged within
/// `paper.place_tolerance_m`.
pub fn run_queries(
    scene: &Scene,
    graph: &Crsg,
    queries: &[ObjectQuery],
    encoder: &dyn TextEncoder,
    cfg: &QueryConfig,
    paper: &PaperConfig,
) -> Result<Vec<QueryRecord>, CrsgError> {
    let grid = FeatureGrid::new(graph, paper.feature_grid_cell_m);
    let methods = QueryMethods::new(graph, &grid, encoder, cfg, paper)?;
    let mut out = Vec::with_capacity(queries.len() * QueryMethod::ALL.len());
    for q in queries {
        for method in QueryMethod::ALL {
            let answer = methods.answer(method, &q.text)?;
            let success = judge(&answer, q, scene, paper.place_tolerance_m);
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
