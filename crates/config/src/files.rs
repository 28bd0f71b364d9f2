//! File-system conventions shared by every reader and writer: atomic writes, and JSON
//! reading whose errors name the file and the JSON path of the offending value.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A JSON file could not be read into the expected type.
#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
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
}

/// Reads and parses a JSON file into `T`; errors name the file and the JSON path.
pub fn read_json<T: serde::de::DeserializeOwned>(file: &Path) -> Result<T, JsonError> {
    let bytes = std::fs::read(file).map_err(|source| JsonError::Io {
        file: file.to_owned(),
        source,
    })?;
    parse_json(&bytes, file)
}

/// Parses JSON bytes into `T`; `file` names the source in errors.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    file: &Path,
) -> Result<T, JsonError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        JsonError::Parse {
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
