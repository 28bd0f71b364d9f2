//! An in-process embedding cache keyed by text.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use oon_core::{EmbedError, Embedding, TextEncoder};

/// Wraps an encoder so that each distinct text is encoded once per process. Batches only send
/// the texts not seen before to the inner encoder.
pub struct CachedEncoder<E> {
    inner: E,
    cache: Mutex<HashMap<String, Arc<[f32]>>>,
}

impl<E: TextEncoder> CachedEncoder<E> {
    /// A cache in front of `inner`.
    pub fn new(inner: E) -> Self {
        Self {
            inner,
            cache: Mutex::new(HashMap::new()),
        }
    }

    /// Number of distinct texts cached.
    pub fn len(&self) -> usize {
        self.cache
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    /// Whether nothing has been cached yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The wrapped encoder.
    pub fn inner(&self) -> &E {
        &self.inner
    }
}

impl<E: TextEncoder> TextEncoder for CachedEncoder<E> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    fn remember(&self, text: &str, vector: &[f32]) {
        // Told on every answer from a file of vectors: no copy of the text once it is known.
        let mut cache = self.cache.lock().unwrap_or_else(PoisonError::into_inner);
        if !cache.contains_key(text) {
            cache.insert(text.to_owned(), vector.into());
        }
    }

    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
        let missing: Vec<&str> = {
            let cache = self.cache.lock().unwrap_or_else(PoisonError::into_inner);
            let mut seen = std::collections::HashSet::new();
            texts
                .iter()
                .copied()
                .filter(|t| !cache.contains_key(*t) && seen.insert(*t))
                .collect()
        };
        if !missing.is_empty() {
            let fresh = self.inner.encode_batch(&missing)?;
            let mut cache = self.cache.lock().unwrap_or_else(PoisonError::into_inner);
            for (t, v) in missing.iter().zip(fresh) {
                cache.insert((*t).to_owned(), v.into());
            }
        }
        let cache = self.cache.lock().unwrap_or_else(PoisonError::into_inner);
        texts
            .iter()
            .map(|t| {
                cache.get(*t).map(|v| v.to_vec()).ok_or_else(|| {
                    EmbedError::Tokenizer(format!("encoder returned no vector for {t:?}"))
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fake encoder for this unit test only: counts the texts it is asked to encode.
    struct FakeCountingEncoder {
        calls: AtomicUsize,
    }

    impl TextEncoder for FakeCountingEncoder {
        fn dim(&self) -> usize {
            2
        }
        fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError> {
            self.calls.fetch_add(texts.len(), Ordering::SeqCst);
            Ok(texts.iter().map(|t| vec![t.len() as f32, 1.0]).collect())
        }
    }

    #[test]
    fn encodes_each_text_once() {
        let enc = CachedEncoder::new(FakeCountingEncoder {
            calls: AtomicUsize::new(0),
        });
        let a = enc.encode_batch(&["cup", "table", "cup"]).expect("encodes");
        assert_eq!(a[0], a[2]);
        let b = enc.encode_batch(&["table", "mug"]).expect("encodes");
        assert_eq!(b[0], a[1]);
        assert_eq!(enc.inner().calls.load(Ordering::SeqCst), 3);
        assert_eq!(enc.len(), 3);
    }

    #[test]
    fn a_remembered_vector_is_answered_and_never_replaces_one_it_has() {
        let enc = CachedEncoder::new(FakeCountingEncoder {
            calls: AtomicUsize::new(0),
        });
        let cup = enc.encode("cup").expect("encodes");
        enc.remember("cup", &[9.0, 9.0]);
        enc.remember("bowl", &[0.25, 0.5]);
        assert_eq!(enc.encode("cup").expect("encodes"), cup);
        assert_eq!(enc.encode("bowl").expect("encodes"), [0.25, 0.5]);
        assert_eq!(enc.inner().calls.load(Ordering::SeqCst), 1);
    }
}
