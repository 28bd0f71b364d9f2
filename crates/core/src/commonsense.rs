//! The commonsense questions the method asks an LLM (paper Sec. III-B and III-C), as a
//! trait its backends implement.

/// Errors from a commonsense backend.
#[derive(Debug, thiserror::Error)]
pub enum CommonsenseError {
    /// A data file of the backend could not be read.
    #[error(transparent)]
    Data(#[from] oon_config::files::FileError),
    /// The text encoder failed.
    #[error("text encoder: {0}")]
    Encoder(#[from] crate::EmbedError),
    /// The question cannot be asked (e.g. no candidates).
    #[error("invalid question: {0}")]
    InvalidQuestion(String),
    /// The local model failed while answering.
    #[error("local model: {0}")]
    Model(String),
}

impl CommonsenseError {
    /// A carrier choice with nothing to choose from.
    pub fn no_carriers() -> Self {
        Self::InvalidQuestion("no carriers to choose from".to_owned())
    }
}

/// The error for a room-type question with no types to choose from.
pub fn require_room_types(room_types: &[String]) -> Result<(), CommonsenseError> {
    if room_types.is_empty() {
        return Err(CommonsenseError::InvalidQuestion(
            "no room types to choose from".to_owned(),
        ));
    }
    Ok(())
}

/// The index of the highest score (ties go to the lower index; 0 when empty).
pub fn best_index(scores: &[f32]) -> usize {
    scores
        .iter()
        .enumerate()
        .fold((0, f32::NEG_INFINITY), |best, (i, s)| {
            if *s > best.1 { (i, *s) } else { best }
        })
        .0
}

/// The commonsense questions the method asks (paper Sec. III-B and III-C).
pub trait Commonsense: Send + Sync {
    /// A short name for logs and traces, e.g. `prior`.
    fn name(&self) -> &str;

    /// Whether an object described by `captions` (most frequent first) is a carrier: furniture
    /// or a container that other objects are put on or in.
    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError>;

    /// How likely each carrier (each described by its captions, most frequent first) is to
    /// hold `target`: one non-negative score per carrier, higher is likelier.
    fn rank_carriers(
        &self,
        target: &str,
        carriers: &[Vec<String>],
    ) -> Result<Vec<f32>, CommonsenseError> {
        self.rank_carriers_in_room(target, carriers, None)
    }

    /// [`Commonsense::rank_carriers`] for carriers in a room of type `room`, when known
    /// (backends that cannot use the room rank without it).
    fn rank_carriers_in_room(
        &self,
        target: &str,
        carriers: &[Vec<String>],
        room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError>;

    /// The carrier most likely to hold `target`: the index of the best of
    /// [`Commonsense::rank_carriers`] (ties go to the lower index).
    fn choose_carrier(
        &self,
        target: &str,
        carriers: &[Vec<String>],
    ) -> Result<usize, CommonsenseError> {
        if carriers.is_empty() {
            return Err(CommonsenseError::no_carriers());
        }
        let scores = self.rank_carriers(target, carriers)?;
        Ok(best_index(&scores))
    }

    /// Which of `room_types` a room holding objects with these captions is: an index into
    /// `room_types`.
    fn room_type(
        &self,
        object_captions: &[&str],
        room_types: &[String],
    ) -> Result<usize, CommonsenseError>;
}
