//! Vectors kept in a file between runs: an encoder that answers the texts a file holds from
//! it and asks its inner encoder for the rest, recording what it answers so that the file can
//! be written for the next run.
//!
//! The file is a cache, named by a key the caller makes of everything the vectors depend on
//! (the model, the texts): a missing file, one of another key or dimension, or one that cannot
//! be read is ignored (with a warning when it exists) and the vectors are computed again. It is
//! written to a temporary file of the process's own, then renamed, so a reader never sees half
//! of one.
//!
//! A vector answered from the file is also told to the inner encoder
//! ([`TextEncoder::remember`]), so that a cache behind it ends as it would have had it encoded
//! the text: a run with the file gives the same numbers, bit for bit, as the run that wrote it.

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

use oon_core::{EmbedError, Embedding, TextEncoder};

/// The file's first bytes.
const MAGIC: &[u8; 8] = b"OONVEC1\n";

/// A 64-bit FNV-1a hash of `parts`, each followed by a zero byte: a key for
/// [`StoredEncoder`] that is the same on every machine and every build.
pub fn key_of(parts: &[&str]) -> u64 {
    oon_core::hash::fnv1a_parts(parts)
}

/// An encoder answering from a file of stored vectors first, then from `inner`.
pub struct StoredEncoder {
    inner: Arc<dyn TextEncoder>,
    path: PathBuf,
    key: u64,
    stored: HashMap<String, Embedding>,
    /// What was answered since [`StoredEncoder::open`], until [`StoredEncoder::finish`].
    recorded: Mutex<Option<Recording>>,
}

#[derive(Default)]
struct Recording {
    order: Vec<String>,
    vectors: HashMap<String, Embedding>,
    missed: bool,
}

impl StoredEncoder {
    /// `inner`, with the vectors of the file at `path` when it holds vectors of `key` and of
    /// `inner`'s dimension; recording what it answers from now on.
    pub fn open(inner: Arc<dyn TextEncoder>, path: &Path, key: u64) -> Self {
        let stored = match std::fs::read(path) {
            Ok(bytes) => match parse(&bytes, key, inner.dim()) {
                Ok(v) => v,
                Err(reason) => {
                    tracing::warn!(
                        "ignoring the stored vectors {}: {reason}; computing them again",
                        path.display()
                    );
                    HashMap::new()
                }
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => HashMap::new(),
            Err(e) => {
                tracing::warn!("cannot read the stored vectors {}: {e}", path.display());
                HashMap::new()
            }
        };
        Self {
            inner,
            path: path.to_owned(),
            key,
            stored,
            recorded: Mutex::new(Some(Recording::default())),
        }
    }

    /// How many texts the file gave.
    pub fn stored_len(&self) -> usize {
        self.stored.len()
    }

    /// Stops recording; when some text answered since [`StoredEncoder::open`] was not in the
    /// file, writes every text answered since then, with its vector, as the file. Returns
    /// whether it wrote.
    pub fn finish(&self) -> Result<bool, EmbedError> {
        let Some(rec) = self
            .recorded
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
        else {
            return Ok(false);
        };
        if !rec.missed {
            return Ok(false);
        }
        let dim = self.inner.dim();
        let count = u32::try_from(rec.order.len()).map_err(|_| self.error("too many texts"))?;
        let dim32 = u32::try_from(dim).map_err(|_| self.error("dimension too large"))?;
        let mut bytes = Vec::with_capacity(24 + rec.order.len() * (16 + 4 * dim));
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&self.key.to_le_bytes());
        bytes.extend_from_slice(&dim32.to_le_bytes());
        bytes.extend_from_slice(&count.to_le_bytes());
        for text in &rec.order {
            let len = u32::try_from(text.len()).map_err(|_| self.error("text too long"))?;
            bytes.extend_from_slice(&len.to_le_bytes());
            bytes.extend_from_slice(text.as_bytes());
            for x in &rec.vectors[text] {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| self.error(&e.to_string()))?;
        }
        // A name of this process's own, so that two runs storing at once never write into one
        // temporary file (the later rename wins, whole).
        let tmp = self
            .path
            .with_extension(format!("{}.tmp", std::process::id()));
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            std::fs::rename(&tmp, &self.path)
        };
        write().map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            self.error(&e.to_string())
        })?;
        Ok(true)
    }

    fn error(&self, reason: &str) -> EmbedError {
        EmbedError::ModelFile {
            path: self.path.clone(),
            reason: format!("cannot store vectors: {reason}"),
        }
    }
}

impl TextEncoder for StoredEncoder {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        let missing: Vec<&str> = texts
            .iter()
            .copied()
            .filter(|t| !self.stored.contains_key(*t))
            .collect();
        let fresh = if missing.is_empty() {
            Vec::new()
        } else {
            self.inner.encode_batch(&missing)?
        };
        if fresh.len() != missing.len() {
            return Err(EmbedError::Model(format!(
                "encoder returned {} vectors for {} texts",
                fresh.len(),
                missing.len()
            )));
        }
        let mut fresh = missing.iter().copied().zip(fresh);
        let out: Vec<Embedding> = texts
            .iter()
            .map(|t| match self.stored.get(*t) {
                Some(v) => {
                    self.inner.remember(t, v);
                    v.clone()
                }
                None => fresh.next().map(|(_, v)| v).unwrap_or_default(),
            })
            .collect();
        let mut rec = self.recorded.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(rec) = rec.as_mut() {
            rec.missed |= !missing.is_empty();
            for (t, v) in texts.iter().zip(&out) {
                if !rec.vectors.contains_key(*t) {
                    rec.order.push((*t).to_owned());
                    rec.vectors.insert((*t).to_owned(), v.clone());
                }
            }
        }
        Ok(out)
    }
}

/// The vectors of a file's bytes, or why they are not usable for `key` and `dim`.
fn parse(bytes: &[u8], key: u64, dim: usize) -> Result<HashMap<String, Embedding>, String> {
    let mut at = 0usize;
    let mut take = |n: usize| -> Result<&[u8], String> {
        let end = at.checked_add(n).filter(|&e| e <= bytes.len());
        let end = end.ok_or_else(|| format!("truncated at byte {at} of {}", bytes.len()))?;
        let s = &bytes[at..end];
        at = end;
        Ok(s)
    };
    let u32_of = |b: &[u8]| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
    if take(8)? != MAGIC {
        return Err("not a file of stored vectors (its first bytes)".to_owned());
    }
    let file_key = u64::from_le_bytes(take(8)?.try_into().map_err(|_| "key")?);
    if file_key != key {
        return Err(format!(
            "made for other texts or another model (key {file_key:016x}, wanted {key:016x})"
        ));
    }
    let file_dim = u32_of(take(4)?);
    if file_dim != dim {
        return Err(format!(
            "vectors of {file_dim} numbers, the model's have {dim}"
        ));
    }
    let count = u32_of(take(4)?);
    let mut out = HashMap::with_capacity(count.min(1 << 20));
    for _ in 0..count {
        let len = u32_of(take(4)?);
        let text = std::str::from_utf8(take(len)?)
            .map_err(|e| format!("a text is not UTF-8: {e}"))?
            .to_owned();
        let v: Embedding = take(4 * dim)?
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        out.insert(text, v);
    }
    if at != bytes.len() {
        return Err(format!("{} bytes after the last vector", bytes.len() - at));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fake encoder for this unit test only: counts the texts it is asked, and makes a
    /// vector of a text's length and first byte.
    struct FakeCountingEncoder(AtomicUsize);

    impl TextEncoder for FakeCountingEncoder {
        fn dim(&self) -> usize {
            3
        }
        fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
            self.0.fetch_add(texts.len(), Ordering::SeqCst);
            Ok(texts
                .iter()
                .map(|t| vec![t.len() as f32, f32::from(t.as_bytes()[0]) / 7.0, 0.5])
                .collect())
        }
    }

    fn fake() -> Arc<FakeCountingEncoder> {
        Arc::new(FakeCountingEncoder(AtomicUsize::new(0)))
    }

    #[test]
    fn a_second_run_answers_from_the_file_with_the_same_vectors() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("cache").join("v.bin");
        let key = key_of(&["model", "spoon", "sink"]);
        let first_inner = fake();
        let first = StoredEncoder::open(first_inner.clone(), &path, key);
        assert_eq!(first.stored_len(), 0);
        let a = first
            .encode_batch(&["spoon", "sink", "spoon"])
            .expect("encode");
        assert!(
            first.finish().expect("write"),
            "nothing was stored: it writes"
        );
        assert_eq!(first_inner.0.load(Ordering::SeqCst), 3);
        // After finish, nothing more is recorded or written.
        first.encode_batch(&["cup"]).expect("encode");
        assert!(!first.finish().expect("finish"));

        let second_inner = fake();
        let second = StoredEncoder::open(second_inner.clone(), &path, key);
        assert_eq!(second.stored_len(), 2);
        let b = second
            .encode_batch(&["spoon", "sink", "spoon"])
            .expect("encode");
        assert_eq!(a, b);
        assert_eq!(
            second_inner.0.load(Ordering::SeqCst),
            0,
            "all from the file"
        );
        assert!(
            !second.finish().expect("finish"),
            "nothing new: nothing written"
        );
        // A text the file lacks goes to the model.
        let c = second.encode_batch(&["sink", "bowl"]).expect("encode");
        assert_eq!(c[0], a[1]);
        assert_eq!(second_inner.0.load(Ordering::SeqCst), 1);

        // A cache behind it is told the stored vectors, as though it had made them.
        let cached = Arc::new(crate::CachedEncoder::new(FakeCountingEncoder(
            AtomicUsize::new(0),
        )));
        let third = StoredEncoder::open(cached.clone(), &path, key);
        third.encode_batch(&["spoon"]).expect("encode");
        assert_eq!(cached.len(), 1);
        assert_eq!(cached.encode("spoon").expect("encode"), a[0]);
        assert_eq!(cached.inner().0.load(Ordering::SeqCst), 0);
    }

    #[test]
    fn a_file_of_another_key_or_a_damaged_one_is_ignored_and_written_anew() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("v.bin");
        let first = StoredEncoder::open(fake(), &path, 1);
        first.encode_batch(&["spoon"]).expect("encode");
        assert!(first.finish().expect("write"));
        assert_eq!(StoredEncoder::open(fake(), &path, 1).stored_len(), 1);
        assert_eq!(StoredEncoder::open(fake(), &path, 2).stored_len(), 0);
        let good = std::fs::read(&path).expect("read");
        for bad in [
            good[..good.len() - 3].to_vec(),
            [good.as_slice(), b"x"].concat(),
            b"not vectors at all".to_vec(),
            Vec::new(),
        ] {
            std::fs::write(&path, &bad).expect("write");
            let enc = StoredEncoder::open(fake(), &path, 1);
            assert_eq!(enc.stored_len(), 0, "{} bytes", bad.len());
            enc.encode_batch(&["spoon"]).expect("encode");
            assert!(enc.finish().expect("rewrite"));
            assert_eq!(std::fs::read(&path).expect("read"), good);
        }
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .expect("dir")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(
            left,
            [std::ffi::OsString::from("v.bin")],
            "no temporary file left"
        );
    }

    #[test]
    fn a_file_where_none_can_be_written_is_an_error_naming_it() {
        let dir = tempfile::tempdir().expect("tempdir");
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, b"").expect("write");
        let path = blocker.join("v.bin");
        let enc = StoredEncoder::open(fake(), &path, 1);
        enc.encode_batch(&["spoon"]).expect("encode");
        let e = enc.finish().expect_err("a file is no folder").to_string();
        assert!(e.contains("v.bin") && e.contains("cannot store"), "{e}");
    }

    #[test]
    fn keys_differ_by_any_part_and_by_where_parts_split() {
        assert_eq!(key_of(&["a", "b"]), key_of(&["a", "b"]));
        assert_ne!(key_of(&["a", "b"]), key_of(&["a", "c"]));
        assert_ne!(key_of(&["ab"]), key_of(&["a", "b"]));
    }
}
