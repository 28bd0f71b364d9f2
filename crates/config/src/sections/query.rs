//! `[query]`: queries against the graph.

use crate::declare::{Relations, any, at_least, section};

section! {
    /// Queries against the graph.
    pub struct QueryConfig in "query" {
        /// How many ranked results a query returns.
        top_k: usize = 5, at_least(1.0);
        /// Words that split a relational query into target and anchors ("the cup **on** the table
        /// **in** the kitchen").
        relation_words: Vec<String> = ["on top of", "inside", "on", "in", "at", "from"], any();
    }
}

impl Relations for QueryConfig {}
