//! The interfaces of openobject-nav and the plain data they pass, at the bottom of the crate
//! graph and knowing no backend.
//!
//! - [`TextEncoder`] / [`ImageEncoder`]: text or images in, unit-length [`Embedding`]s out
//!   ([`cosine`], [`normalize`]); the candle models that implement them are in `oon-embed`.
//! - [`Commonsense`]: the three questions the paper asks an LLM; the prior, the knowledge
//!   base, the local model and the OpenAI client that answer them are in `oon-llm`.
//! - [`ObjectDetector`]: an image in, labelled boxes ([`BoxDetection`]) out; NanoDet through
//!   candle implements it in `oon-detect`.
//! - [`RgbImage`] / [`RgbImageRef`]: 8-bit sRGB images.
//! - [`hash`]: FNV-1a, for keys and seeds that are the same on every machine.
//! - [`names`]: the words for object types and the named colours captions use.
//! - [`frame`]: an RGB-D frame with its pose and the detections in it; [`protocol`]: the robot
//!   protocol — [`protocol::Observation`], the [`protocol::Robot`] trait, the
//!   [`protocol::Event`]s a driver sends a navigator and the [`protocol::Command`]s it
//!   answers; [`trace`]: the decision trace's records, which serialise and read back;
//!   [`method`]: the navigation methods by name.
//!
//! No candle, tokenizers or HTTP client: `oon-nav` and `oon-sim` name these traits and build
//! without those (CI checks it with `cargo tree`).

pub mod commonsense;
pub mod detector;
mod embedding;
pub mod frame;
pub mod hash;
mod image;
pub mod method;
pub mod names;
pub mod protocol;
pub mod trace;

pub use commonsense::{Commonsense, CommonsenseError};
pub use detector::{BoxDetection, DetectorError, ObjectDetector};
pub use embedding::{EmbedError, Embedding, ImageEncoder, TextEncoder, cosine, normalize};
pub use image::{RgbImage, RgbImageRef};
