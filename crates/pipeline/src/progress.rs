//! How a long job tells its progress: stages of steps, which the CLI draws as bars.

/// Progress of a long job, told to whoever shows it. Every method does nothing by default,
/// so [`Silent`] is the empty impl.
pub trait Progress: Sync {
    /// A stage of `len` steps begins (`len` 0: its length is not known yet, or it has no
    /// steps — a spinner); `what` names it ("scenes scanned").
    fn begin(&self, what: &str, len: u64) {
        let _ = (what, len);
    }
    /// The current stage's length became known.
    fn set_len(&self, len: u64) {
        let _ = len;
    }
    /// What the current stage is at (the scene being scanned, the stage of a spinner).
    fn message(&self, message: &str) {
        let _ = message;
    }
    /// One step of the current stage is done.
    fn step(&self) {}
    /// The current stage has done this many steps.
    fn set_position(&self, done: u64) {
        let _ = done;
    }
    /// The current stage is over.
    fn end(&self) {}
}

/// Tells nobody.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {}
