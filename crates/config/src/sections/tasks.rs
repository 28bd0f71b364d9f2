//! `[tasks]`: task sequences.

use crate::declare::{FieldError, Relations, any, at_least, one_of, positive, section, unit};

section! {
    /// Task sequences.
    ///
    /// Sequences of goals as in the paper's long-sequence experiment (Sec. IV-C): 4–5 goals of
    /// three kinds, the targets moved after the scan, more objects moved before every goal. See
    /// [simulator.md](simulator.md#task-sequences).
    pub struct TasksConfig in "tasks" {
        /// Fewest goals in a sequence (the paper's sequences have 4 or 5).
        goals_min: usize = 4, at_least(1.0);
        /// Most goals in a sequence.
        goals_max: usize = 5, any();
        /// Chance that each target is moved to another carrier after the scan, before the sequence
        /// starts (the paper moves them all).
        target_move_probability: f64 = 1.0, unit();
        /// Other carried objects moved before each goal.
        moves_per_goal: usize = 2, any();
        /// Chance, before each goal, that a new instance of the goal's category (another colour)
        /// appears somewhere.
        new_distractor_probability: f64 = 0.25, unit();
        /// Chance that each goal of a sequence is a category goal ("a mug": any object of the
        /// category counts) rather than an instance goal (text, relational or image: only that one
        /// object counts); the default is one goal in four.
        category_share: f64 = 0.25, unit();
        /// How moved objects choose their carrier: `people` (where people put things away or leave
        /// them out, from the Housekeep study's votes; the simulator alone reads them), `uniform`
        /// (any carrier, as the paper) or `prior` (ProcTHOR's receptacle frequencies, which the
        /// `prior` commonsense backend also ranks by).
        move_policy: String = "people", one_of(&["people", "uniform", "prior"]);
        /// Image goals are views from this close to the target, metres.
        image_view_min_m: f32 = 0.7, positive();
        /// … and at most this far.
        image_view_max_m: f32 = 1.8, positive();
        /// An image goal's view must show at least this many pixels of the target at the robot's
        /// image size.
        image_view_min_pixels: usize = 300, any();
        /// A goal is reached on a navigable cell within this distance of the target's footprint,
        /// metres; targets no such cell can be reached from the start are not chosen (the default
        /// is Habitat ObjectNav's success distance).
        success_radius_m: f32 = 1.0, positive(), source "Habitat ObjectNav";
    }
}

impl Relations for TasksConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.goals_min > self.goals_max {
            return Err(FieldError::new(
                "tasks.goals_min",
                "must be at most tasks.goals_max",
            ));
        }
        if self.image_view_min_m >= self.image_view_max_m {
            return Err(FieldError::new(
                "tasks.image_view_min_m",
                "must be below tasks.image_view_max_m",
            ));
        }
        Ok(())
    }
}
