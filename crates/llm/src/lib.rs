//! Commonsense for openobject-nav: the three jobs the paper gives an LLM.
//!
//! [`oon_core::Commonsense`] is the interface: is this object a carrier (furniture that holds things),
//! which of these carriers most likely holds a target, and what type of room holds these
//! objects. [`ProcthorPrior`] answers offline from real data: ProcTHOR's `receptacles.json`
//! (which object types were found on which receptacles, how often) and
//! `placement-annotations.json` (which object types appear in which room types), with SBERT
//! similarity as back-off for names the data does not know. [`OpenAiBackend`] asks any
//! OpenAI-compatible chat server, falling back on the prior, with a response cache on disk.
//! [`LocalLlm`] runs a small GGUF model on the CPU through candle and answers by scoring
//! each option's likelihood.
//!
//! This crate takes captions and returns choices; it knows nothing of the graph's internals.

pub mod cache;
pub mod compatibility;
mod knowledge;
pub mod llama;
pub mod local;
pub mod openai;
mod prior;

pub use cache::{CacheMode, ResponseCache};
pub use knowledge::{Explanation, KnowledgeBackend, RelatednessShare, Resolved, ResolvedKind};
pub use local::{LocalLlm, LocalModelError};
pub use openai::{HttpError, LlmStats, OpenAiBackend};
pub use prior::ProcthorPrior;
