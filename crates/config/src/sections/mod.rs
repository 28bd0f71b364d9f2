//! One file per config section, each declared once with the `section!` macro of
//! `declare.rs` (name, type, default, range, doc and paper symbol per field).

mod box_mask;
mod commonsense;
mod crsg;
mod detector;
mod embed;
mod grid;
mod gt_map;
mod house;
mod llm;
mod map_eval;
mod mapping;
mod nav;
mod paper;
mod perception;
mod query;
mod robot;
mod ros;
mod tasks;

pub use box_mask::BoxMaskConfig;
pub use commonsense::CommonsenseConfig;
pub use crsg::CrsgConfig;
pub use detector::DetectorConfig;
pub use embed::EmbedConfig;
pub use grid::GridConfig;
pub use gt_map::GtMapConfig;
pub use house::HouseConfig;
pub use llm::LlmConfig;
pub use map_eval::MapEvalConfig;
pub use mapping::MappingConfig;
pub use nav::NavConfig;
pub use paper::PaperConfig;
pub use perception::PerceptionConfig;
pub use query::QueryConfig;
pub use robot::RobotConfig;
pub use ros::RosConfig;
pub use tasks::TasksConfig;
