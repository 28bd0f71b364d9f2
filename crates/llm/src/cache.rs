//! The on-disk cache of LLM responses, keyed by (backend, model, prompt): benchmarks become
//! reproducible and cheap to run again. One JSON file per entry, named by a 64-bit FNV-1a
//! hash of the key; the key is stored in the file and compared on reading, so a hash
//! collision is a miss, never a wrong answer. Files are written atomically.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Whether the cache is read, and written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheMode {
    /// Cached answers are used; new ones are not stored.
    Read,
    /// Cached answers are used and new ones stored.
    Write,
}

impl CacheMode {
    /// `off` (`None`), `read` or `write`.
    pub fn parse(s: &str) -> Result<Option<Self>, String> {
        match s {
            "off" => Ok(None),
            "read" => Ok(Some(Self::Read)),
            "write" => Ok(Some(Self::Write)),
            other => Err(format!("cache mode {other:?}: use off, read or write")),
        }
    }
}

#[derive(Serialize, Deserialize)]
struct Entry {
    backend: String,
    model: String,
    prompt: String,
    response: String,
}

/// A folder of cached responses.
#[derive(Debug, Clone)]
pub struct ResponseCache {
    dir: PathBuf,
    mode: CacheMode,
}

impl ResponseCache {
    /// The cache in `dir` (made when first written).
    pub fn new(dir: &Path, mode: CacheMode) -> Self {
        Self {
            dir: dir.to_owned(),
            mode,
        }
    }

    fn file(&self, backend: &str, model: &str, prompt: &str) -> PathBuf {
        self.dir.join(format!(
            "{:016x}.json",
            oon_core::hash::fnv1a_parts(&[backend, model, prompt])
        ))
    }

    /// The cached response, if any (unreadable entries are misses).
    pub fn get(&self, backend: &str, model: &str, prompt: &str) -> Option<String> {
        let bytes = std::fs::read(self.file(backend, model, prompt)).ok()?;
        let e: Entry = serde_json::from_slice(&bytes).ok()?;
        (e.backend == backend && e.model == model && e.prompt == prompt).then_some(e.response)
    }

    /// Stores a response (in `write` mode; a failure to write is logged, not fatal).
    pub fn put(&self, backend: &str, model: &str, prompt: &str, response: &str) {
        if self.mode != CacheMode::Write {
            return;
        }
        let e = Entry {
            backend: backend.to_owned(),
            model: model.to_owned(),
            prompt: prompt.to_owned(),
            response: response.to_owned(),
        };
        let file = self.file(backend, model, prompt);
        let written = std::fs::create_dir_all(&self.dir)
            .and_then(|()| serde_json::to_vec(&e).map_err(std::io::Error::other))
            .and_then(|bytes| oon_config::files::write_atomic(&file, &bytes));
        if let Err(err) = written {
            tracing::warn!(file = %file.display(), %err, "cannot cache an LLM response");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_round_trip_by_their_whole_key() {
        let dir = tempfile::tempdir().expect("tempdir");
        let c = ResponseCache::new(dir.path(), CacheMode::Write);
        assert_eq!(c.get("openai", "m", "p"), None);
        c.put("openai", "m", "p", "answer");
        assert_eq!(c.get("openai", "m", "p").as_deref(), Some("answer"));
        assert_eq!(c.get("openai", "m2", "p"), None);
        assert_eq!(c.get("openai", "m", "p2"), None);
        // Read-only: used, never written.
        let r = ResponseCache::new(dir.path(), CacheMode::Read);
        assert_eq!(r.get("openai", "m", "p").as_deref(), Some("answer"));
        r.put("openai", "m", "q", "other");
        assert_eq!(r.get("openai", "m", "q"), None);
        // A corrupt entry is a miss.
        let f = c.file("openai", "m", "p");
        std::fs::write(&f, b"{not json").expect("writes");
        assert_eq!(c.get("openai", "m", "p"), None);
        assert_eq!(CacheMode::parse("off"), Ok(None));
        assert!(CacheMode::parse("sometimes").is_err());
    }
}
