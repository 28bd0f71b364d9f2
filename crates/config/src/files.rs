//! File-system conventions shared by every reader and writer: atomic writes, and JSON
//! reading whose errors name the file and the JSON path of the offending value.

use std::io::Write;
use std::path::{Path, PathBuf};

/// What can go wrong with a document file (scene, map, graph, database). Every variant names
/// the file; those about content name the JSON path of the offending value.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file could not be read.
    #[error("{file}: {cause}")]
    Read {
        /// The file.
        file: PathBuf,
        /// The underlying error (in the message, so not also a `source` that would print it
        /// twice).
        cause: std::io::Error,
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
    #[error("{file}: cannot write: {cause}")]
    Write {
        /// The file.
        file: PathBuf,
        /// The underlying error (in the message only).
        cause: std::io::Error,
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
            Self::Read { file, cause } | Self::Write { file, cause } => {
                Self::invalid(file, ".", cause.to_string())
            }
        }
    }
}

/// Reads and parses a JSON file into `T`; errors name the file and the JSON path.
pub fn read_json<T: serde::de::DeserializeOwned>(file: &Path) -> Result<T, FileError> {
    parse_json(&read_bytes(file)?, file)
}

/// The file's bytes, or a [`FileError::Read`] naming it.
fn read_bytes(file: &Path) -> Result<Vec<u8>, FileError> {
    std::fs::read(file).map_err(|cause| FileError::Read {
        file: file.to_owned(),
        cause,
    })
}

/// Reads a versioned JSON file into `T`, first checking its `format` and `version` fields
/// against `expected` (so another kind of file is refused as such, not by the first field it
/// lacks).
pub fn read_json_versioned<T: serde::de::DeserializeOwned>(
    file: &Path,
    expected: (&str, u32),
) -> Result<T, FileError> {
    /// Only the header; the rest of the document is skipped.
    #[derive(serde::Deserialize)]
    struct Header {
        format: Option<String>,
        version: Option<u32>,
    }
    let bytes = read_bytes(file)?;
    // A document that is not even a header is reported by the full parse below.
    if let Ok(Header {
        format: Some(format),
        version,
    }) = serde_json::from_slice::<Header>(&bytes)
    {
        check_header(file, (&format, version.unwrap_or(expected.1)), expected)?;
    }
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
    write_atomic(file, &text).map_err(|cause| FileError::Write {
        file: file.to_owned(),
        cause,
    })
}

/// Serialises each of `records` as one compact JSON line and writes them atomically.
pub fn write_jsonl<T: serde::Serialize>(
    file: &Path,
    records: impl IntoIterator<Item = T>,
) -> Result<(), FileError> {
    let mut bytes = Vec::new();
    for (i, r) in records.into_iter().enumerate() {
        serde_json::to_writer(&mut bytes, &r).map_err(|e| {
            FileError::invalid(
                file,
                format!("line {}", i + 1),
                format!("cannot serialise: {e}"),
            )
        })?;
        bytes.push(b'\n');
    }
    write_atomic(file, &bytes).map_err(|cause| FileError::Write {
        file: file.to_owned(),
        cause,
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

    #[test]
    fn json_lines_are_one_compact_record_a_line_written_atomically() {
        let dir = std::env::temp_dir().join(format!("oon-jsonl-{}", std::process::id()));
        let path = dir.join("runs.jsonl");
        write_jsonl(
            &path,
            [serde_json::json!({"a": 1}), serde_json::json!([2, 3])],
        )
        .expect("writes");
        assert_eq!(
            std::fs::read_to_string(&path).expect("reads"),
            "{\"a\":1}\n[2,3]\n"
        );
        write_jsonl(&path, Vec::<u32>::new()).expect("replaces");
        assert_eq!(std::fs::read(&path).expect("reads"), b"");
        assert_eq!(std::fs::read_dir(&dir).expect("lists").count(), 1);
        std::fs::remove_dir_all(&dir).expect("cleans up");
    }

    #[derive(Debug, serde::Deserialize, PartialEq)]
    struct Doc {
        format: String,
        version: u32,
        items: Vec<u32>,
    }

    #[test]
    fn a_versioned_file_of_another_kind_is_refused_by_its_format() {
        let dir = std::env::temp_dir().join(format!("oon-versioned-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let file = dir.join("doc.json");
        let read = |text: &str| {
            std::fs::write(&file, text).expect("write");
            read_json_versioned::<Doc>(&file, ("doc", 2))
        };
        assert_eq!(
            read(r#"{"format": "doc", "version": 2, "items": [1]}"#).expect("reads"),
            Doc {
                format: "doc".into(),
                version: 2,
                items: vec![1]
            }
        );
        let e = read(r#"{"format": "map", "version": 1, "objects": []}"#)
            .expect_err("another kind")
            .to_string();
        assert!(
            e.contains("at `format`: expected \"doc\", got \"map\""),
            "{e}"
        );
        let e = read(r#"{"format": "doc", "version": 3, "items": []}"#)
            .expect_err("newer")
            .to_string();
        assert!(e.contains("at `version`"), "{e}");
        // Without a header, the full parse says what is missing.
        let e = read(r#"{"items": []}"#).expect_err("no header").to_string();
        assert!(e.contains("missing field `format`"), "{e}");
        let e = read("{not json").expect_err("not JSON").to_string();
        assert!(e.contains("doc.json: at `"), "{e}");
        assert!(e.contains("line 1 column 2"), "{e}");
        std::fs::remove_dir_all(&dir).expect("cleans up");
        // A missing file is said once.
        let e = read_json_versioned::<Doc>(&dir.join("none.json"), ("doc", 2))
            .expect_err("missing")
            .to_string();
        assert_eq!(e.matches("os error").count(), 1, "{e}");
    }
}
