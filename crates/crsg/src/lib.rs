//! The Carrier-Relationship Scene Graph (CRSG) of OpenObject-NAV (paper Sec. III-B).
//!
//! A [`Crsg`] is built from an [`oon_mapping::InstanceMap`] in three layers, one file each:
//! - [`rooms`]: the building and room layer, segmented from wall points and doors;
//! - [`carriers`]: the carrier layer, Eq. 2–4;
//! - [`support`]: the object layer, `h(Oj, Oi)` of Eq. 5 and `C(Oj)`.
//!
//! [`CrsgBuilder`] runs them in order; [`query`] answers text and relational goals;
//! [`adapt`] updates what carriers carry from new observations (Sec. III-D); the graph
//! saves and loads as versioned JSON. This crate knows nothing of how frames were made.

pub mod adapt;
mod build;
pub mod carriers;
mod graph;
pub mod query;
pub mod rooms;
pub mod support;

pub use adapt::{AdaptReport, Adapter, CameraView, CarrierMatch};
pub use build::CrsgBuilder;
pub use graph::{
    CRSG_FORMAT, CRSG_VERSION, Crsg, CrsgError, Layer, ObjectNode, RoomNode, SupportKind,
};
pub use query::{QueryEngine, QueryHit};
