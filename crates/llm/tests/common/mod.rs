//! Shared by the local-model tests: an option's score computed the slow way, by candle's
//! own quantized decoders, one token at a time — the reference the batched scorer must
//! agree with.

/// exp of the mean log-probability of `option` after `prompt`, where `step(ids, pos)` feeds
/// `ids` at position `pos` and returns the next token's logits (candle's `forward`).
pub fn reference_score(
    mut step: impl FnMut(&[u32], usize) -> Vec<f32>,
    prompt: &[u32],
    option: &[u32],
) -> f32 {
    let log_softmax = |logits: Vec<f32>| {
        let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let lse = max + logits.iter().map(|l| (l - max).exp()).sum::<f32>().ln();
        logits
            .into_iter()
            .map(move |l| l - lse)
            .collect::<Vec<f32>>()
    };
    let mut logp = log_softmax(step(prompt, 0));
    let mut pos = prompt.len();
    let mut sum = 0.0f64;
    for (k, &t) in option.iter().enumerate() {
        sum += f64::from(logp[t as usize]);
        if k + 1 < option.len() {
            logp = log_softmax(step(&[t], pos));
            pos += 1;
        }
    }
    (sum / option.len() as f64).exp() as f32
}
