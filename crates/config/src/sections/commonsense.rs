//! `[commonsense]`: the offline commonsense backends: ProcTHOR's receptacle and placement data, and the knowledge base.

use crate::declare::{Relations, at_least, closed, non_negative, section, unit};

section! {
    /// The offline commonsense backends: ProcTHOR's receptacle and placement data, and the
    /// knowledge base.
    pub struct CommonsenseConfig in "commonsense" {
        /// A caption that names no known object type is read as the most similar known type when
        /// the SBERT cosine reaches this.
        backoff_min_similarity: f32 = 0.45, closed(-1.0, 1.0);
        /// Add-α smoothing of receptacle counts, so that a pairing never seen is unlikely, not
        /// impossible.
        smoothing: f32 = 0.5, non_negative();
        /// The knowledge base: weight `β` of the furniture prior against an object's evidence (`P(r
        /// | o) = (Σ_s P_s(r | o) + β π(r)) / (K(o) + β)`, `K(o)` the sources knowing the object);
        /// at the default the prior counts as one more source.
        kb_prior_weight: f32 = 1.0, non_negative();
        /// The knowledge base: a caption matches a kind of the table with its SBERT cosine as
        /// confidence, and not at all below this.
        kb_min_similarity: f32 = 0.5, unit();
        /// The knowledge base: an object named by no kind of the table takes the evidence of this
        /// many nearest kinds (SBERT, at or above `kb_min_similarity`), weighted by cosine.
        kb_neighbours: usize = 5, at_least(1.0);
    }
}

impl Relations for CommonsenseConfig {}
