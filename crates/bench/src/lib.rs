//! Evaluation for openobject-nav: how a built instance map or graph compares with a scene's
//! ground truth, and navigation runs in the simulator scored against it.
//!
//! This crate reads the method's outputs and the simulator's ground truth; it changes
//! neither.

#[cfg(test)]
mod baseline_test_util;
pub mod cluster_bootstrap;
mod commonsense_eval;
pub mod compare;
pub mod concept_graph;
pub mod failure;
mod goal_levels;
mod graph_eval;
pub mod house_seeds;
mod image_check;
pub mod knowledge_eval;
mod map_eval;
mod mapping_run;
mod nav_eval;
mod nav_run;
pub mod paired;
pub mod paper;
pub mod paper_report;
mod query_eval;
pub mod scan_run;
pub mod vlmap;

pub use cluster_bootstrap::{Cluster, RESAMPLES, cluster_estimate};
pub use commonsense_eval::{CarrierQuestion, CommonsenseScore, load_questions, score_backend};
pub use concept_graph::ObjectListQuery;
pub use failure::{Failure, FailureStage};
pub use goal_levels::{GroupRates, LevelRates, level_header, level_rows};
pub use graph_eval::{EvalError, GraphEval, RoomMatch, evaluate_graph, match_rooms};
pub use image_check::LlmImageCheck;
pub use knowledge_eval::{
    FiveWayScore, HeldOut, HeldOutScore, ObjectSplit, Objects, PairQuestion, PairedScore, Ranking,
    agreement_questions, pooled_score, ranking_of, score_five_way, score_pairs, source_questions,
    table_ranking,
};
pub use map_eval::{EdgeScore, MapEval, ObjectMatch, edge_score, evaluate_map, recording_seen};
pub use mapping_run::{MappingRun, MappingRunError, PooledRuns, map_scene, pooled};
pub use nav_eval::{
    Estimate, HouseSummaries, MethodSummary, NavHouse, RunRecord, SequenceJob, estimate, houses_of,
    make_sequences, run_all, run_jobs, scan_house, summaries, summaries_by_house, summarize,
};
pub use nav_run::{
    GoalResult, NavRunError, RunRates, SequenceRun, goal_input, goal_objects, reached_object,
    run_methods, run_sequence,
};
pub use paired::{DIFFERENCE_COLUMNS, PairedDifference, PairedMetric, paired};
pub use query_eval::{QueryAnswer, QueryMethod, QueryMethods, QueryRecord, judge, run_queries};
pub use scan_run::{ScanError, ScanOptions, ScannedHouse, run_scan};
pub use vlmap::{FeatureGrid, VlmapQuery};
