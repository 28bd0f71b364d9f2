//! A compatibility of object and receptacle words learned from the knowledge base's own
//! placements: which directions of SBERT's space of object names go with which directions of
//! receptacle names, so that an object the table does not name is ranked by what is known of
//! objects of like words, and a receptacle of no kind of the table by its words.
//!
//! For an object with SBERT vector `o` and a receptacle with vector `r`, the logit is
//!
//! `ℓ(o, r) = cos(o, r) / T + (A o')ᵀ (B r')`,   `o' = [o; 1]`, `r' = [r; 1]`,
//!
//! `A` and `B` `k × (d + 1)` (`k` the rank): SBERT's relatedness at temperature `T` plus a
//! learned low-rank bilinear term (the constant components give each receptacle a bias that
//! follows its words). It is fitted to the table by minimising the cross-entropy of
//! `softmax_r ℓ(o, r)` against each object kind's evidence (its sources' mean share of each
//! receptacle kind), plus `μ (‖A‖² + ‖B‖²)`, with full-batch Adam from a seeded start, in a
//! fixed order of operations: the same table and seed give the same matrices, bit for bit.

use oon_core::hash::Fnv1a;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// How the compatibility is fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct CompatibilityConfig {
    /// `k`, the rank of the bilinear term.
    pub rank: usize,
    /// Full-batch Adam steps.
    pub steps: usize,
    /// Adam's step size.
    pub learning_rate: f32,
    /// `μ`, the squared-norm penalty on `A` and `B`.
    pub l2: f32,
    /// `T`, the temperature of the cosine term.
    pub temperature: f32,
    /// The seed of the starting matrices.
    pub seed: u64,
}

/// The first bytes of a stored fit ([`Compatibility::to_bytes`]).
const MAGIC: &[u8; 8] = b"OONFIT1\n";

/// Where fitted compatibilities are kept between runs, by the key of what they were fitted
/// on ([`Compatibility::key`]).
pub trait FitStore: Send + Sync {
    /// The fit stored under `key`, if there is a sound one.
    fn load(&self, key: u64) -> Option<Compatibility>;
    /// Keeps `fit` under `key` (a failure is the store's to report; the fit is made again
    /// next time).
    fn save(&self, key: u64, fit: &Compatibility);
}

/// The fitted compatibility: `A` and `B`, row-major `k × (d + 1)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Compatibility {
    rank: usize,
    dim: usize,
    temperature: f32,
    /// `η`, the weight of the bilinear term in [`Compatibility::logit`] (1 while fitting).
    weight: f32,
    a: Vec<f32>,
    b: Vec<f32>,
    /// The mean cross-entropy at the start and the end of the fit.
    pub loss: (f32, f32),
}

/// One object kind's evidence: its share of each receptacle kind, summing to 1.
pub type Evidence = Vec<f32>;

impl Compatibility {
    /// Fits `A` and `B` to `targets` (one per object vector, one share per receptacle
    /// vector). All vectors are of SBERT's dimension and unit length.
    pub fn fit(
        objects: &[Vec<f32>],
        targets: &[Evidence],
        receptacles: &[Vec<f32>],
        cfg: &CompatibilityConfig,
    ) -> Self {
        let dim = receptacles.first().or(objects.first()).map_or(0, Vec::len);
        let (n, m, k, w) = (objects.len(), receptacles.len(), cfg.rank, dim + 1);
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let scale = 0.1 / (w as f32).sqrt();
        let mut init = || -> Vec<f32> {
            (0..k * w)
                .map(|_| rng.random_range(-scale..scale))
                .collect()
        };
        let mut fit = Self {
            rank: k,
            dim,
            temperature: cfg.temperature,
            weight: 1.0,
            a: init(),
            b: init(),
            loss: (0.0, 0.0),
        };
        if n == 0 || m == 0 || k == 0 {
            return fit;
        }
        let o1: Vec<Vec<f32>> = objects.iter().map(|o| augmented(o)).collect();
        let r1: Vec<Vec<f32>> = receptacles.iter().map(|r| augmented(r)).collect();
        let base: Vec<Vec<f32>> = objects
            .iter()
            .map(|o| {
                receptacles
                    .iter()
                    .map(|r| dot(o, r) / cfg.temperature)
                    .collect()
            })
            .collect();
        let mut adam_a = Adam::new(k * w);
        let mut adam_b = Adam::new(k * w);
        let inv_n = 1.0 / n as f32;
        for step in 0..=cfg.steps {
            let p: Vec<Vec<f32>> = o1.par_iter().map(|o| project(&fit.a, k, o)).collect();
            let q: Vec<Vec<f32>> = r1.par_iter().map(|r| project(&fit.b, k, r)).collect();
            // Per object: its row of G = (softmax(ℓ) − Y) / N, its loss, and dP = G Q.
            let rows: Vec<(Vec<f32>, f64, Vec<f32>)> = (0..n)
                .into_par_iter()
                .map(|o| {
                    let logits: Vec<f32> = (0..m).map(|r| base[o][r] + dot(&p[o], &q[r])).collect();
                    let top = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    let e: Vec<f32> = logits.iter().map(|l| (l - top).exp()).collect();
                    let z: f32 = e.iter().sum();
                    let log_z = z.ln() + top;
                    let loss: f64 = logits
                        .iter()
                        .zip(&targets[o])
                        .filter(|(_, y)| **y > 0.0)
                        .map(|(l, y)| -f64::from(y * (l - log_z)))
                        .sum();
                    let g: Vec<f32> = e
                        .iter()
                        .zip(&targets[o])
                        .map(|(x, y)| (x / z - y) * inv_n)
                        .collect();
                    let mut dp = vec![0.0f32; k];
                    for (gr, qr) in g.iter().zip(&q) {
                        for (d, x) in dp.iter_mut().zip(qr) {
                            *d += gr * x;
                        }
                    }
                    (g, loss, dp)
                })
                .collect();
            let loss: f64 = rows.iter().map(|r| r.1).sum();
            let norms = fit.a.iter().chain(&fit.b).map(|x| x * x).sum::<f32>();
            let total = (loss / n as f64) as f32 + cfg.l2 * norms;
            if step == 0 {
                fit.loss.0 = total;
            }
            fit.loss.1 = total;
            if step == cfg.steps {
                break;
            }
            // dQ = Gᵀ P; dA = dPᵀ O' + 2μA, dB = dQᵀ R' + 2μB (each sum in object order).
            let dq: Vec<Vec<f32>> = (0..m)
                .into_par_iter()
                .map(|r| {
                    let mut d = vec![0.0f32; k];
                    for (row, po) in rows.iter().zip(&p) {
                        let gr = row.0[r];
                        for (d, x) in d.iter_mut().zip(po) {
                            *d += gr * x;
                        }
                    }
                    d
                })
                .collect();
            let grad_a = gradient(&fit.a, cfg.l2, w, rows.iter().map(|r| &r.2[..]), &o1);
            let grad_b = gradient(&fit.b, cfg.l2, w, dq.iter().map(|d| &d[..]), &r1);
            adam_a.step(&mut fit.a, &grad_a, cfg.learning_rate);
            adam_b.step(&mut fit.b, &grad_b, cfg.learning_rate);
        }
        fit
    }

    /// A 64-bit FNV-1a hash of everything a fit depends on: the settings, and the bits of the
    /// vectors and targets. Equal keys give equal fits.
    pub fn key(
        objects: &[Vec<f32>],
        targets: &[Evidence],
        receptacles: &[Vec<f32>],
        cfg: &CompatibilityConfig,
    ) -> u64 {
        let mut h = Fnv1a::new();
        h.bytes(MAGIC);
        for x in [cfg.rank as u64, cfg.steps as u64, cfg.seed] {
            h.bytes(&x.to_le_bytes());
        }
        for x in [cfg.learning_rate, cfg.l2, cfg.temperature] {
            h.bytes(&x.to_le_bytes());
        }
        for group in [objects, targets, receptacles] {
            h.bytes(&(group.len() as u64).to_le_bytes());
            for v in group {
                h.bytes(&(v.len() as u64).to_le_bytes());
                for x in v {
                    h.bytes(&x.to_le_bytes());
                }
            }
        }
        h.finish()
    }

    /// The fit as bytes: the magic, `key`, rank, dimension, temperature, the two losses,
    /// then `A` and `B` (little-endian).
    pub fn to_bytes(&self, key: u64) -> Vec<u8> {
        let mut out = Vec::with_capacity(40 + 4 * (self.a.len() + self.b.len()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&key.to_le_bytes());
        out.extend_from_slice(&(self.rank as u32).to_le_bytes());
        out.extend_from_slice(&(self.dim as u32).to_le_bytes());
        for x in [self.temperature, self.loss.0, self.loss.1] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        for x in self.a.iter().chain(&self.b) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out
    }

    /// A fit read back from [`Compatibility::to_bytes`], if it is one of `key` and whole
    /// (else why not). Its bilinear weight is 1.
    pub fn from_bytes(bytes: &[u8], key: u64) -> Result<Self, String> {
        let rest = bytes
            .strip_prefix(MAGIC.as_slice())
            .ok_or("not a file of fitted compatibilities")?;
        let word = |at: usize, len: usize| -> Result<&[u8], String> {
            rest.get(at..at + len)
                .ok_or_else(|| format!("cut short at byte {}", MAGIC.len() + at))
        };
        let stored = u64::from_le_bytes(word(0, 8)?.try_into().map_err(|_| "key")?);
        if stored != key {
            return Err(format!(
                "fitted on other data (key {stored:016x}, not {key:016x})"
            ));
        }
        let u32_at = |at| -> Result<usize, String> {
            Ok(u32::from_le_bytes(word(at, 4)?.try_into().map_err(|_| "u32")?) as usize)
        };
        let f32_at = |at| -> Result<f32, String> {
            Ok(f32::from_le_bytes(
                word(at, 4)?.try_into().map_err(|_| "f32")?,
            ))
        };
        let (rank, dim) = (u32_at(8)?, u32_at(12)?);
        let (temperature, start, end) = (f32_at(16)?, f32_at(20)?, f32_at(24)?);
        let len = rank * (dim + 1);
        let body = &rest[28.min(rest.len())..];
        if body.len() != 8 * len {
            return Err(format!(
                "{} bytes of matrices where rank {rank} and dimension {dim} make {}",
                body.len(),
                8 * len
            ));
        }
        let values: Vec<f32> = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if values.iter().any(|x| !x.is_finite()) || !temperature.is_finite() || temperature <= 0.0 {
            return Err("a value that is not a finite number".to_owned());
        }
        let (a, b) = values.split_at(len);
        Ok(Self {
            rank,
            dim,
            temperature,
            weight: 1.0,
            a: a.to_vec(),
            b: b.to_vec(),
            loss: (start, end),
        })
    }

    /// The same compatibility with the bilinear term weighted by `weight`.
    pub fn weighted(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }

    /// `A o'`: what an object's vector contributes to the bilinear term.
    pub fn project_object(&self, object: &[f32]) -> Vec<f32> {
        project(&self.a, self.rank, &augmented(object))
    }

    /// `B r'`: what a receptacle's vector contributes to the bilinear term.
    pub fn project_receptacle(&self, receptacle: &[f32]) -> Vec<f32> {
        project(&self.b, self.rank, &augmented(receptacle))
    }

    /// `ℓ(o, r)` from the vectors and their projections.
    pub fn logit(
        &self,
        object: &[f32],
        object_projected: &[f32],
        receptacle: &[f32],
        receptacle_projected: &[f32],
    ) -> f64 {
        f64::from(
            dot(object, receptacle) / self.temperature
                + self.weight * dot(object_projected, receptacle_projected),
        )
    }

    /// The dimension of the vectors it was fitted on.
    pub fn dim(&self) -> usize {
        self.dim
    }
}

/// `[v; 1]`.
fn augmented(v: &[f32]) -> Vec<f32> {
    let mut x = Vec::with_capacity(v.len() + 1);
    x.extend_from_slice(v);
    x.push(1.0);
    x
}

/// `a · b`, in eight lanes summed in a fixed order (so the compiler may vectorise it).
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut lanes = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            lanes[l] += x[l] * y[l];
        }
    }
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    lanes.iter().sum::<f32>() + tail
}

/// `M x` for `M` row-major `k × x.len()`.
fn project(matrix: &[f32], k: usize, x: &[f32]) -> Vec<f32> {
    let w = x.len();
    (0..k)
        .map(|j| dot(&matrix[j * w..(j + 1) * w], x))
        .collect()
}

/// `Σ_i d_iᵀ x_i + 2μM` for `M` row-major `k × w`: row `j` is `Σ_i d_i[j] x_i + 2μ M_j`,
/// summed in the order of `i` (rows in parallel).
fn gradient<'a>(
    matrix: &[f32],
    l2: f32,
    w: usize,
    d: impl Iterator<Item = &'a [f32]>,
    x: &[Vec<f32>],
) -> Vec<f32> {
    let d: Vec<&[f32]> = d.collect();
    let mut grad: Vec<f32> = matrix.iter().map(|v| 2.0 * l2 * v).collect();
    grad.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
        for (di, xi) in d.iter().zip(x) {
            let c = di[j];
            if c == 0.0 {
                continue;
            }
            for (g, v) in row.iter_mut().zip(xi) {
                *g += c * v;
            }
        }
    });
    grad
}

/// Adam's moments for one parameter vector.
struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
}

impl Adam {
    const BETA1: f32 = 0.9;
    const BETA2: f32 = 0.999;
    const EPSILON: f32 = 1e-8;

    fn new(len: usize) -> Self {
        Self {
            m: vec![0.0; len],
            v: vec![0.0; len],
            t: 0,
        }
    }

    fn step(&mut self, x: &mut [f32], grad: &[f32], rate: f32) {
        self.t += 1;
        let c1 = 1.0 - Self::BETA1.powi(self.t);
        let c2 = 1.0 - Self::BETA2.powi(self.t);
        for ((x, g), (m, v)) in x
            .iter_mut()
            .zip(grad)
            .zip(self.m.iter_mut().zip(self.v.iter_mut()))
        {
            *m = Self::BETA1 * *m + (1.0 - Self::BETA1) * g;
            *v = Self::BETA2 * *v + (1.0 - Self::BETA2) * g * g;
            *x -= rate * (*m / c1) / ((*v / c2).sqrt() + Self::EPSILON);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(v: &[f32]) -> Vec<f32> {
        let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        v.iter().map(|x| x / n).collect()
    }

    /// Objects along two directions of a 4-d space, kept on two receptacles whose vectors are
    /// not near theirs: the cosine alone cannot say which goes where, the fit must learn it.
    fn toy() -> (Vec<Vec<f32>>, Vec<Evidence>, Vec<Vec<f32>>) {
        let objects = vec![
            unit(&[1.0, 0.1, 0.0, 0.0]),
            unit(&[1.0, -0.1, 0.0, 0.0]),
            unit(&[0.1, 1.0, 0.0, 0.0]),
            unit(&[-0.1, 1.0, 0.0, 0.0]),
        ];
        let targets = vec![
            vec![1.0, 0.0],
            vec![1.0, 0.0],
            vec![0.0, 1.0],
            vec![0.0, 1.0],
        ];
        let receptacles = vec![unit(&[0.0, 0.0, 1.0, 0.2]), unit(&[0.0, 0.0, 0.2, 1.0])];
        (objects, targets, receptacles)
    }

    fn cfg() -> CompatibilityConfig {
        CompatibilityConfig {
            rank: 2,
            steps: 300,
            learning_rate: 0.05,
            l2: 0.0001,
            temperature: 0.1,
            seed: 7,
        }
    }

    fn ranks_first(fit: &Compatibility, object: &[f32], receptacles: &[Vec<f32>]) -> usize {
        let p = fit.project_object(object);
        let scores: Vec<f64> = receptacles
            .iter()
            .map(|r| fit.logit(object, &p, r, &fit.project_receptacle(r)))
            .collect();
        usize::from(scores[1] > scores[0])
    }

    #[test]
    fn a_fit_learns_which_words_go_where_and_generalises_to_new_words() {
        let (objects, targets, receptacles) = toy();
        let fit = Compatibility::fit(&objects, &targets, &receptacles, &cfg());
        assert!(fit.loss.1 < 0.5 * fit.loss.0, "loss {:?}", fit.loss);
        // Objects it never saw, near each direction.
        assert_eq!(
            ranks_first(&fit, &unit(&[1.0, 0.3, 0.1, 0.0]), &receptacles),
            0
        );
        assert_eq!(
            ranks_first(&fit, &unit(&[0.3, 1.0, 0.0, 0.1]), &receptacles),
            1
        );
        // At weight 0 it is the cosine alone, which prefers neither by the objects' direction.
        let cosine = fit.clone().weighted(0.0);
        let o = unit(&[1.0, 0.3, 0.1, 0.0]);
        let p = cosine.project_object(&o);
        let l: Vec<f64> = receptacles
            .iter()
            .map(|r| cosine.logit(&o, &p, r, &cosine.project_receptacle(r)))
            .collect();
        assert!((l[0] - f64::from(dot(&o, &receptacles[0]) / 0.1)).abs() < 1e-6);
        assert!(l[0] > l[1], "the cosine favours the first here: {l:?}");
        let o = unit(&[0.3, 1.0, 0.1, 0.0]);
        assert_eq!(
            ranks_first(&cosine, &o, &receptacles),
            0,
            "cosine alone gets it wrong"
        );
        assert_eq!(
            ranks_first(&fit, &o, &receptacles),
            1,
            "the fit gets it right"
        );
    }

    #[test]
    fn the_same_data_and_seed_give_the_same_bits_and_another_seed_other_bits() {
        let (objects, targets, receptacles) = toy();
        let a = Compatibility::fit(&objects, &targets, &receptacles, &cfg());
        let b = Compatibility::fit(&objects, &targets, &receptacles, &cfg());
        assert_eq!(a, b);
        let c = Compatibility::fit(
            &objects,
            &targets,
            &receptacles,
            &CompatibilityConfig { seed: 8, ..cfg() },
        );
        assert_ne!(a.a, c.a);
        let k = Compatibility::key(&objects, &targets, &receptacles, &cfg());
        assert_eq!(
            k,
            Compatibility::key(&objects, &targets, &receptacles, &cfg())
        );
        assert_ne!(
            k,
            Compatibility::key(
                &objects,
                &targets,
                &receptacles,
                &CompatibilityConfig { seed: 8, ..cfg() }
            )
        );
        let mut moved = targets.clone();
        moved[0] = vec![0.9, 0.1];
        assert_ne!(
            k,
            Compatibility::key(&objects, &moved, &receptacles, &cfg())
        );
    }

    #[test]
    fn a_fit_reads_back_as_itself_and_a_damaged_or_foreign_one_is_refused() {
        let (objects, targets, receptacles) = toy();
        let fit = Compatibility::fit(&objects, &targets, &receptacles, &cfg());
        let bytes = fit.to_bytes(42);
        assert_eq!(
            Compatibility::from_bytes(&bytes, 42).expect("reads back"),
            fit
        );
        let other = Compatibility::from_bytes(&bytes, 43).expect_err("other key");
        assert!(other.contains("other data"), "{other}");
        let cut = Compatibility::from_bytes(&bytes[..bytes.len() - 3], 42).expect_err("cut");
        assert!(cut.contains("bytes of matrices"), "{cut}");
        let head = Compatibility::from_bytes(&bytes[..20], 42).expect_err("cut in the header");
        assert!(head.contains("cut short"), "{head}");
        assert!(Compatibility::from_bytes(b"hello", 42).is_err());
        let mut nan = bytes.clone();
        let at = nan.len() - 4;
        nan[at..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(Compatibility::from_bytes(&nan, 42).is_err());
    }
}
