//! `[grid]`: the navigation grid: the 2D occupancy grid paths are planned on.

use crate::declare::{Relations, any, positive, section};

section! {
    /// The navigation grid: the 2D occupancy grid paths are planned on.
    pub struct GridConfig in "grid" {
        /// Side of one grid cell, metres.
        cell_m: f32 = 0.05, positive();
        /// Geodesic distance fields (one per place planned from, 8 bytes per cell) kept while
        /// several methods run one sequence together, so each is computed once; results do not
        /// depend on it.
        field_cache_fields: usize = 128, any();
    }
}

impl Relations for GridConfig {}
