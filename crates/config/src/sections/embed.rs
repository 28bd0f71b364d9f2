//! `[embed]`: the SBERT text encoder.

use crate::declare::{Relations, at_least, section};

section! {
    /// The SBERT text encoder.
    pub struct EmbedConfig in "embed" {
        /// Texts encoded in one forward pass.
        batch_size: usize = 32, at_least(1.0);
        /// Inputs longer than this many tokens are truncated (all-MiniLM-L6-v2 was trained at 256).
        max_tokens: usize = 256, at_least(2.0);
    }
}

impl Relations for EmbedConfig {}
