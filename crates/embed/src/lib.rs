//! Text and image encoders for openobject-nav: the models behind `oon-core`'s
//! [`oon_core::TextEncoder`] (text in, unit-length vector out) and [`oon_core::ImageEncoder`].
//!
//! [`SbertEncoder`] is all-MiniLM-L6-v2 (Sentence-BERT) run through candle on the CPU;
//! [`CachedEncoder`] wraps any encoder so a text is encoded once per process;
//! [`StoredEncoder`] keeps a fixed set of texts' vectors in a file between runs.
//! [`ClipEncoder`] is OpenAI CLIP through candle and implements both, with image and text
//! vectors in one space.
//!
//! This crate knows nothing of what the embeddings are for.

mod cache;
mod clip;
mod sbert;
mod stored;

pub use cache::CachedEncoder;
pub use clip::{CLIP_MEAN, CLIP_STD, ClipEncoder, preprocess_clip};
pub use sbert::SbertEncoder;
pub use stored::{StoredEncoder, key_of};

use oon_core::EmbedError;

/// A candle result as an [`EmbedError::Model`] (the interface crate knows no candle).
pub(crate) trait CandleResult<T> {
    /// The value, or the candle error as [`EmbedError::Model`].
    fn model(self) -> Result<T, EmbedError>;
}

impl<T> CandleResult<T> for candle_core::Result<T> {
    fn model(self) -> Result<T, EmbedError> {
        self.map_err(|e| EmbedError::Model(e.to_string()))
    }
}
