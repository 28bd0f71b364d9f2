//! File-system conventions shared by every reader and writer: atomic writes, and JSON
//! reading whose errors name the file and the JSON path of the offending value.

use std::io::Write;
use std::path::{Path, PathBuf};

/// What can go wrong with a document file (scene, map, graph, database). Every variant names
/// the file; those about content name the JSON path of the offending value.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not JSON of the expected shape (syntax error, missing field, wrong type).
    #[error("{file}: at `{json_path}`: {message}")]
    Parse {
        /// The file.
        file: PathBuf,
        /// Where in the document, as a JSON path (`objects[3].position`), `.` for the root.
        json_path: String,
        /// What the parser said.
        message: String,
    },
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
    /// The file could not be written.
    #[error("{file}: cannot write: {source}")]
    Write {
        /// The file.
        file: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl FileError {
    /// An [`FileError::Invalid`] for `file` at `json_path`.
    pub fn invalid(file: &Path, json_path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            file: file.to_owned(),
            json_path: json_path.into(),
            reason: reason.into(),
        }
    }

    /// The same error once more, for an error that is kept and reported each time it applies
    /// (a frame's unusable pose line). Content errors come back as they are; an I/O error,
    /// which cannot be copied, comes back as `Invalid` of the same file with its message.
    pub fn again(&self) -> Self {
        match self {
            Self::Parse {
                file,
                json_path,
                message,
            } => Self::Parse {
                file: file.clone(),
                json_path: json_path.clone(),
                message: message.clone(),
            },
            Self::Invalid {
                file,
                json_path,
                reason,
            } => Self::invalid(file, json_path.clone(), reason.clone()),
            Self::Read { file, source } | Self::Write { file, source } => {
                Self::invalid(file, ".", source.to_string())
            }
        }
    }
}

/// Reads and parses a JSON file into `T`; errors name the file and the JSON path.
pub fn read_json<T: serde::de::DeserializeOwned>(file: &Path) -> Result<T, FileError> {
    let bytes = std::fs::read(file).map_err(|source| FileError::Read {
        file: file.to_owned(),
        source,
    })?;
    parse_json(&bytes, file)
}

/// Parses JSON bytes into `T`; `file` names the source in errors.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    file: &Path,
) -> Result<T, FileError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        FileError::Parse {
            file: file.to_owned(),
            json_path: if path.is_empty() {
                ".".to_owned()
            } else {
                path
            },
            message: e.into_inner().to_string(),
        }
    })
}

/// Serialises `value` as JSON (pretty or compact) and writes it atomically.
pub fn write_json<T: serde::Serialize>(
    file: &Path,
    value: &T,
    pretty: bool,
) -> Result<(), FileError> {
    let text = if pretty {
        serde_json::to_vec_pretty(value).map(|mut v| {
            v.push(b'\n');
            v
        })
    } else {
        serde_json::to_vec(value)
    }
    .map_err(|e| FileError::invalid(file, ".", format!("cannot serialise: {e}")))?;
    write_atomic(file, &text).map_err(|source| FileError::Write {
        file: file.to_owned(),
        source,
    })
}

/// Checks a document's `format` tag and `version` against what this build reads.
pub fn check_header(
    file: &Path,
    (format, version): (&str, u32),
    (expected_format, expected_version): (&str, u32),
) -> Result<(), FileError> {
    if format != expected_format {
        return Err(FileError::invalid(
            file,
            "format",
            format!("expected {expected_format:?}, got {format:?}"),
        ));
    }
    if version != expected_version {
        return Err(FileError::invalid(
            file,
            "version",
            format!("this build reads version {expected_version}, the file is version {version}"),
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: into a temporary file in the same folder, flushed
/// and synced, then renamed over `path`. A crash or error leaves either the old file or the
/// new one, never half of one. Creates the parent folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(parent)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_owned());
    let tmp = parent.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_leaving_no_temp_files() {
        let dir = std::env::temp_dir().join(format!("oon-atomic-{}", std::process::id()));
        let path = dir.join("sub").join("x.json");
        write_atomic(&path, b"one").expect("writes");
        write_atomic(&path, b"two").expect("replaces");
        assert_eq!(std::fs::read(&path).expect("reads"), b"two");
        let entries = std::fs::read_dir(dir.join("sub")).expect("lists").count();
        assert_eq!(entries, 1, "no temporary file left behind");
        std::fs::remove_dir_all(&dir).expect("cleans up");
    }
}
