//! Embeddings: unit-length vectors whose dot product is a cosine similarity, and the
//! encoders that make them from texts and images.

use std::path::PathBuf;

use crate::image::RgbImageRef;

/// Errors from loading or running a text or image encoder.
#[derive(Debug, thiserror::Error)]
pub enum EmbedError {
    /// A model file is missing or unreadable.
    #[error("cannot read model file {path}: {reason}")]
    ModelFile {
        /// The file.
        path: PathBuf,
        /// Why it could not be used.
        reason: String,
    },
    /// The tokenizer rejected an input or could not be configured.
    #[error("tokenizer: {0}")]
    Tokenizer(String),
    /// An input image is empty or its pixel buffer does not match its size.
    #[error("image: {0}")]
    Image(String),
    /// The model's tensors are not what the architecture expects, or a computation failed.
    #[error("model: {0}")]
    Model(String),
}

/// A unit-length embedding vector.
pub type Embedding = Vec<f32>;

/// Something that turns texts into unit-length vectors whose dot product is their cosine
/// similarity.
pub trait TextEncoder: Send + Sync {
    /// Length of every vector this encoder returns.
    fn dim(&self) -> usize;

    /// Encodes a batch of texts, one vector per text, in input order.
    fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, EmbedError>;

    /// Told `text`'s vector, found elsewhere (a file of vectors this encoder made before): an
    /// encoder that caches keeps it when it has none for `text`, so that what it answers later
    /// is what it would have answered had it encoded `text` itself. Others ignore it.
    fn remember(&self, _text: &str, _vector: &[f32]) {}

    /// Encodes one text.
    fn encode(&self, text: &str) -> Result<Embedding, EmbedError> {
        let mut v = self.encode_batch(&[text])?;
        v.pop()
            .ok_or_else(|| EmbedError::Tokenizer("encoder returned no vector".to_owned()))
    }
}

/// Cosine similarity of two vectors (0 when either is zero or their lengths differ).
pub fn cosine(a: &[f32], b: &[f32]) -> f32 {
    if a.len() != b.len() {
        return 0.0;
    }
    let (mut dot, mut na, mut nb) = (0f32, 0f32, 0f32);
    for (x, y) in a.iter().zip(b) {
        dot += x * y;
        na += x * x;
        nb += y * y;
    }
    if na == 0.0 || nb == 0.0 {
        0.0
    } else {
        dot / (na.sqrt() * nb.sqrt())
    }
}

/// Scales a vector to unit length in place (a zero vector stays zero).
pub fn normalize(v: &mut [f32]) {
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    }
}

/// Something that turns images into unit-length vectors whose dot product is their cosine
/// similarity.
pub trait ImageEncoder: Send + Sync {
    /// Length of every vector this encoder returns.
    fn dim(&self) -> usize;

    /// Encodes a batch of images, one vector per image, in input order.
    fn encode_images(&self, images: &[RgbImageRef<'_>]) -> Result<Vec<Embedding>, EmbedError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_basics() {
        assert!((cosine(&[1.0, 0.0], &[1.0, 0.0]) - 1.0).abs() < 1e-6);
        assert_eq!(cosine(&[1.0, 0.0], &[0.0, 1.0]), 0.0);
        assert_eq!(cosine(&[0.0, 0.0], &[0.0, 1.0]), 0.0);
        assert_eq!(cosine(&[1.0], &[0.0, 1.0]), 0.0);
        let mut v = vec![3.0, 4.0];
        normalize(&mut v);
        assert!((v[0] - 0.6).abs() < 1e-6);
    }
}
