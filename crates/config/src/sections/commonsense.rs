//! `[commonsense]`: the offline commonsense backends: ProcTHOR's receptacle and placement data, and the knowledge base.

use crate::declare::{Relations, any, at_least, closed, non_negative, positive, section, unit};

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
        /// The knowledge base, for carriers in a room of known type `m`: the room-blind
        /// evidence is reweighted by the mean lift `L_s(r | o, m)` of the room over the sources
        /// that place the object in such a room (BEHAVIOR's `inroom` facts), with `γ` (this)
        /// more of lift 1: `P(r | o, m) = P(r | o) · (Σ_s L_s + γ) / (K_m(o) + γ)`.
        kb_room_weight: f32 = 1.0, non_negative(), source "not in the paper";
        /// The knowledge base: for a target whose caption says a state ("a dirty shirt",
        /// "a wet towel") that no kind of the table names, the evidence for the thing is
        /// reweighted by the state's mean lift `L_s(r | σ)` over the sources placing things in
        /// that state (BEHAVIOR's `covered` / `saturated` facts, TextWorld's words), with `γ_σ`
        /// (this) more of lift 1: `Λ(r | σ) = (Σ_s L_s + γ_σ) / (K_σ + γ_σ)`.
        kb_state_weight: f32 = 1.0, non_negative(), source "not in the paper";
        /// The knowledge base: a caption matches a kind of the table with its SBERT cosine as
        /// confidence, and not at all below this.
        kb_min_similarity: f32 = 0.5, unit();
        /// The knowledge base: an object named by no kind of the table takes the evidence of this
        /// many nearest kinds (SBERT, at or above `kb_min_similarity`), weighted by cosine.
        kb_neighbours: usize = 5, at_least(1.0);
        /// The knowledge base: evidence for a receptacle kind counts that for similar kinds
        /// too, each by `exp((cos − 1) / τ)` of their SBERT cosine, τ this ("kitchen cabinet"
        /// lends to "cabinet"); 0 counts a kind's own evidence alone.
        kb_receptacle_spread: f32 = 0.0, non_negative(), source "not in the paper";
        /// The knowledge base: weight `λ` of SBERT's relatedness of the object's and the
        /// receptacle's words (a softmax over the table's receptacle kinds at temperature
        /// `kb_relatedness_temperature`) mixed into `P(r | o)` as one more source, times `1 −
        /// c_o` (none for an object the table names, `c_o` its match's confidence); a carrier
        /// of no kind of the table takes the same term for its own words; 0 leaves it out.
        kb_relatedness_weight: f32 = 30.0, non_negative(), source "not in the paper";
        /// The knowledge base: the temperature of the relatedness softmax (cosine units).
        kb_relatedness_temperature: f32 = 0.07, positive(), source "not in the paper";
        /// The knowledge base: a carrier scores `P(r | o) / π(r)^α`, α this: 0 ranks by how
        /// likely the object is there, 1 by how much more likely than any small thing
        /// (pointwise mutual information).
        kb_pmi_exponent: f32 = 0.0, unit(), source "not in the paper";
        /// The knowledge base: the rank `k` of the learned compatibility of object and
        /// receptacle words, `ℓ(o, r) = cos(o, r) / T + η (A o')ᵀ (B r')` (`o'`, `r'` their SBERT
        /// vectors with a 1 appended), fitted to the table's own placements when the backend is
        /// built and taking the place of `cos / T` in the relatedness softmax; 0 leaves it out.
        kb_learned_rank: usize = 8, any(), source "not in the paper";
        /// The knowledge base: the weight `η` of the learned bilinear term when it is used,
        /// `cos(o, r) / T + η (A o')ᵀ (B r')` (it is fitted at 1).
        kb_learned_weight: f32 = 0.6, non_negative(), source "not in the paper";
        /// The knowledge base: full-batch Adam steps of the learned compatibility's fit.
        kb_learned_steps: usize = 200, any(), source "not in the paper";
        /// The knowledge base: Adam's step size in the learned compatibility's fit.
        kb_learned_rate: f32 = 0.01, positive(), source "not in the paper";
        /// The knowledge base: the squared-norm penalty `μ (‖A‖² + ‖B‖²)` of the learned
        /// compatibility's fit.
        kb_learned_l2: f32 = 0.001, non_negative(), source "not in the paper";
        /// The knowledge base: the seed of the learned compatibility's starting matrices.
        kb_learned_seed: u64 = 1, any(), source "not in the paper";
    }
}

impl Relations for CommonsenseConfig {}
