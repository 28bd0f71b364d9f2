//! Errors of scene loading, import and validation.

use std::path::PathBuf;

/// Everything that can be wrong with a scene or house file. Each variant names the file and,
/// where it applies, the JSON path of the offending value (e.g. `objects[3].assetId`).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not JSON of the expected shape (missing field, wrong type, syntax error).
    #[error(transparent)]
    Json(#[from] oon_config::files::JsonError),
    /// The JSON parsed but a value is not acceptable.
    #[error("{file}: at `{json_path}`: {reason}")]
    Invalid {
        /// The file.
        file: PathBuf,
        /// Where in the document, as a JSON path.
        json_path: String,
        /// Why it is rejected.
        reason: String,
    },
}

impl SceneError {
    pub(crate) fn invalid(
        file: &std::path::Path,
        json_path: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            file: file.to_owned(),
            json_path: json_path.into(),
            reason: reason.into(),
        }
    }
}
