//! `[paper]`: the paper's experiments as one run (`bench paper`).

use crate::declare::{Relations, any, at_least, non_negative, positive, section};

section! {
    /// The paper's experiments as one run (`bench paper`).
    ///
    /// Which scenes the experiments of the paper's Sec. IV run in, and how many task sequences
    /// and object queries each gets; `--quick` uses the smaller counts.
    pub struct PaperConfig in "paper" {
        /// Seeds of the generated houses among the scenes.
        generated_houses: Vec<u64> = vec![1, 2], any();
        /// Whether the ProcTHOR house (the shared data's `procthor_train_1.json`) is a scene too.
        procthor_house: bool = true, any();
        /// Task sequences per scene (the paper ran 13–16; 50 keeps the full run under 15 min on 2
        /// cores with every method searching).
        sequences_per_scene: usize = 50, at_least(1.0);
        /// Of those, the first this many per scene are run by the ablation (Fig. 5's no-update: the
        /// scan's graph, never adapted), the slowest method (it walks 2–3 times ours' path
        /// searching for what moved); its interval is the wider for it.
        ablation_sequences_per_scene: usize = 25, any();
        /// Object queries of each kind per scene (Table I; the paper asked 50 in all).
        queries_per_kind: usize = 6, any();
        /// `--quick`: task sequences per scene.
        quick_sequences_per_scene: usize = 1, at_least(1.0);
        /// `--quick`: object queries of each kind per scene.
        quick_queries_per_kind: usize = 2, any();
        /// `--quick`: rooms of its one scene, the first generated house made this small.
        quick_house_rooms: usize = 3, at_least(1.0);
        /// The VLMaps-style baseline's top-down grid cell, metres.
        feature_grid_cell_m: f32 = 0.05, positive();
        /// A place answer (the grid baseline's) is right within this distance of the right object's
        /// footprint, metres.
        place_tolerance_m: f32 = 0.1, non_negative();
        /// The baselines' relation distance, metres: an object is "on" or "in" an anchor object
        /// (ConceptGraphs-style) when its box centre lies within this of the anchor's box footprint
        /// and its bottom between the anchor's bottom and top (each widened by this); a target
        /// component is "on" or "in" an anchor component (VLMaps-style) when a cell of one lies
        /// within this of a cell of the other.
        baseline_relation_m: f32 = 0.15, non_negative();
        /// The baselines' room radius, metres: with no room layer, "X in the kitchen" scores an
        /// object (a grid component) by the mean similarity of the room word to the caption
        /// features of the objects (the grid cells) within this of it.
        baseline_room_radius_m: f32 = 2.0, positive();
    }
}

impl Relations for PaperConfig {}
