//! The knowledge-base backend: where things are kept, from the table of [`oon_kb`] (BEHAVIOR's
//! activity definitions, TextWorld Commonsense, ProcTHOR's counts), with names resolved to the
//! table's kinds rather than guessed.
//!
//! A target or carrier caption is resolved to a kind of the table's vocabulary (object kinds
//! for targets, receptacle kinds for carriers) as the better of two matches, by SBERT cosine
//! to the whole caption: the longest run of its words that is a kind ("wooden counter top" →
//! "counter top"; singular or plural), and the SBERT nearest kind over the whole vocabulary
//! ("tablespoon" → "spoon"). The cosine is kept as the match's confidence `c` (0 below
//! `commonsense.kb_min_similarity`; 1 for a caption that is a kind). A carrier `k` resolved
//! with confidence `c_k` for a target `o` resolved with confidence `c_o` scores
//!
//! `score = c_k · P̃(k | o) + (1 − c_k) · mean_r P̃(r | o)`, with
//! `P̃(r | o) = c_o · P(r | o) + (1 − c_o) · π(r)`,
//!
//! `P` and `π` the table's evidence and furniture prior ([`oon_kb::KnowledgeBase`]): an unknown
//! object gets the furniture prior, a carrier of no known kind the object's mean. For an
//! object the table does not name, SBERT's relatedness of its words to the receptacles'
//! stands in for what the table does not know (`commonsense.kb_relatedness_weight`), a
//! carrier of no known kind taking it for its own words. For
//! carriers in a room of known type `m`, `P(r | o)` is the table's room-aware
//! `P(r | o, m)` ([`KnowledgeBase::p_receptacle_in`]). Whether a thing is a carrier and what
//! room a room is are the ProcTHOR prior's answers.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use oon_config::CommonsenseConfig;
use oon_core::{
    Commonsense, CommonsenseError, Embedding, TextEncoder, cosine, names::normalize_caption,
};
use oon_kb::words::{canonical, spelling_key};
use oon_kb::{KnowledgeBase, State};

use crate::compatibility::{Compatibility, CompatibilityConfig, FitStore};
use crate::prior::ProcthorPrior;

/// A caption resolved to a kind of a vocabulary.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The kind, in the table's words.
    pub kind: String,
    /// The SBERT cosine of caption and kind (1 when they are the same words), or 0 below
    /// `commonsense.kb_min_similarity`.
    pub confidence: f32,
    /// How it was found: `exact`, `words` (a run of the caption's words) or `nearest`.
    pub how: &'static str,
    /// The kinds whose evidence is pooled, with their cosines: `kind` alone, or for a
    /// `nearest` match the `commonsense.kb_neighbours` nearest at or above
    /// `kb_min_similarity`.
    pub neighbours: Vec<(String, f32)>,
}

/// One vocabulary (object kinds or receptacle kinds) with its SBERT features.
struct Vocabulary {
    kinds: Vec<String>,
    features: Vec<Embedding>,
    index: HashMap<String, usize>,
}

impl Vocabulary {
    fn new(kinds: Vec<String>, encoder: &dyn TextEncoder) -> Result<Self, CommonsenseError> {
        let refs: Vec<&str> = kinds.iter().map(String::as_str).collect();
        let features = encoder.encode_batch(&refs)?;
        let index = kinds
            .iter()
            .enumerate()
            .map(|(i, k)| (spelling_key(k), i))
            .collect();
        Ok(Self {
            kinds,
            features,
            index,
        })
    }

    /// The kind spelled by `words` (but for spaces), singular or plural.
    fn lookup(&self, words: &str) -> Option<usize> {
        let key = spelling_key(canonical(words));
        self.index.get(&key).copied().or_else(|| {
            let singular = key
                .strip_suffix("es")
                .filter(|s| self.index.contains_key(*s))
                .or_else(|| key.strip_suffix('s'))?;
            self.index.get(singular).copied()
        })
    }

    /// The longest run of `caption`'s words that is a kind (the later on ties).
    fn longest_run(&self, caption: &str) -> Option<usize> {
        let words: Vec<&str> = caption.split(' ').filter(|w| !w.is_empty()).collect();
        for len in (1..=words.len()).rev() {
            for start in (0..=words.len() - len).rev() {
                if let Some(i) = self.lookup(&words[start..start + len].join(" ")) {
                    return Some(i);
                }
            }
        }
        None
    }
}

/// Commonsense from the knowledge base.
pub struct KnowledgeBackend {
    kb: KnowledgeBase,
    objects: Vocabulary,
    receptacles: Vocabulary,
    prior: Arc<ProcthorPrior>,
    encoder: Arc<dyn TextEncoder>,
    min_similarity: f32,
    neighbours: usize,
    relatedness_weight: f64,
    relatedness_temperature: f64,
    pmi_exponent: f64,
    /// The learned compatibility of object and receptacle words, with `B r'` of each
    /// receptacle kind in vocabulary order; `None` when `kb_learned_rank` is 0.
    learned: Option<(Compatibility, Vec<Vec<f32>>)>,
    /// `π(r)` per receptacle kind, in vocabulary order.
    prior_of_kind: Vec<f64>,
    /// Per receptacle kind, the kinds lending it evidence with their weights (itself at 1);
    /// empty when `kb_receptacle_spread` is 0.
    spread: Vec<Vec<(usize, f64)>>,
    /// `π(r)` spread as the evidence is, in vocabulary order.
    spread_prior: Vec<f64>,
    resolved: Mutex<HashMap<(bool, String), Resolved>>,
    targets: Mutex<HashMap<TargetKey, Arc<TargetScores>>>,
}

/// A target's caption (normalised) and the room kind asked about, if any.
type TargetKey = (String, Option<String>);

/// A target's score for every receptacle kind of the table, and their mean.
#[derive(Debug)]
struct TargetScores {
    resolved: Resolved,
    /// The state its caption says, when the table does not name the caption itself.
    state: Option<State>,
    score: Vec<f64>,
    mean: f64,
    /// What scores a carrier of no kind of the table by its own words; `None` when the
    /// relatedness is off for this target (or the spread or PMI is on).
    caption_relatedness: Option<CaptionRelatedness>,
}

/// SBERT's relatedness of a target to the table's receptacle kinds.
struct Relatedness {
    /// `R(r | o)` per kind, in vocabulary order.
    shares: Vec<f64>,
    feature: Embedding,
    /// `A o'` of the learned compatibility (empty without it).
    projected: Vec<f32>,
    top: f64,
    partition: f64,
}

impl Relatedness {
    /// What scores carriers of no kind by their captions with this relatedness, at weight
    /// `λ'` = `weight` beside the object's mean `P̃`, `p_mean`.
    fn for_captions(self, weight: f64, p_mean: f64) -> CaptionRelatedness {
        CaptionRelatedness {
            feature: self.feature,
            projected: self.projected,
            weight,
            top: self.top,
            partition: self.partition,
            p_mean,
        }
    }
}

/// The relatedness of a target to carriers by their captions, for a carrier of no kind of
/// the table: `s(x) = (mean_r P̃(r | o) + λ' R(x | o)) / (1 + λ')`, `R(x | o)` the
/// softmax term of the caption `x` against the table's kinds' partition.
#[derive(Debug)]
struct CaptionRelatedness {
    feature: Embedding,
    /// `A o'` of the learned compatibility (empty without it).
    projected: Vec<f32>,
    /// `λ'`.
    weight: f64,
    /// The largest logit and the partition `Σ_r exp(cos(o, r) / T − top)`.
    top: f64,
    partition: f64,
    /// `mean_r P̃(r | o)`.
    p_mean: f64,
}

impl KnowledgeBackend {
    /// The backend over `kb`, encoding its vocabularies with `encoder`; `prior` answers the
    /// carrier and room questions. The learned compatibility (`kb_learned_rank` > 0) is
    /// fitted here.
    pub fn new(
        kb: KnowledgeBase,
        prior: Arc<ProcthorPrior>,
        encoder: Arc<dyn TextEncoder>,
        cfg: &CommonsenseConfig,
    ) -> Result<Self, CommonsenseError> {
        Self::with_fit_store(kb, prior, encoder, cfg, None)
    }

    /// [`KnowledgeBackend::new`], taking the learned compatibility from `store` when it
    /// holds the fit of this table, vocabulary and settings, and leaving a new fit there.
    pub fn with_fit_store(
        kb: KnowledgeBase,
        prior: Arc<ProcthorPrior>,
        encoder: Arc<dyn TextEncoder>,
        cfg: &CommonsenseConfig,
        store: Option<&dyn FitStore>,
    ) -> Result<Self, CommonsenseError> {
        let objects = kb.objects().into_iter().map(str::to_owned).collect();
        let receptacles: Vec<String> = kb.receptacles().into_iter().map(str::to_owned).collect();
        let receptacles = Vocabulary::new(receptacles, encoder.as_ref())?;
        let prior_of_kind: Vec<f64> = receptacles.kinds.iter().map(|r| kb.prior(r)).collect();
        let tau = f64::from(cfg.kb_receptacle_spread);
        let spread: Vec<Vec<(usize, f64)>> = if tau > 0.0 {
            let f = &receptacles.features;
            (0..f.len())
                .map(|k| {
                    (0..f.len())
                        .filter_map(|r| {
                            let w = if r == k {
                                1.0
                            } else {
                                ((f64::from(cosine(&f[k], &f[r])) - 1.0) / tau).exp()
                            };
                            (w >= 1e-4).then_some((r, w))
                        })
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        let spread_prior = spread
            .iter()
            .map(|lenders| lenders.iter().map(|&(r, w)| w * prior_of_kind[r]).sum())
            .collect();
        let objects = Vocabulary::new(objects, encoder.as_ref())?;
        let learned = (cfg.kb_learned_rank > 0).then(|| {
            let fit = learned_compatibility(&kb, &objects, &receptacles, cfg, store);
            let projected = receptacles
                .features
                .iter()
                .map(|g| fit.project_receptacle(g))
                .collect();
            (fit, projected)
        });
        Ok(Self {
            objects,
            receptacles,
            learned,
            kb,
            prior,
            encoder,
            min_similarity: cfg.kb_min_similarity,
            neighbours: cfg.kb_neighbours,
            relatedness_weight: f64::from(cfg.kb_relatedness_weight),
            relatedness_temperature: f64::from(cfg.kb_relatedness_temperature),
            pmi_exponent: f64::from(cfg.kb_pmi_exponent),
            prior_of_kind,
            spread,
            spread_prior,
            resolved: Mutex::new(HashMap::new()),
            targets: Mutex::new(HashMap::new()),
        })
    }

    /// `caption` resolved to an object kind (`receptacle` false) or a receptacle kind.
    pub fn resolve(&self, caption: &str, receptacle: bool) -> Result<Resolved, CommonsenseError> {
        let key = (receptacle, normalize_caption(caption));
        if let Some(r) = self
            .resolved
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&key)
        {
            return Ok(r.clone());
        }
        let vocab = if receptacle {
            &self.receptacles
        } else {
            &self.objects
        };
        let text = key.1.as_str();
        let resolved = if let Some(i) = vocab.lookup(text) {
            Resolved {
                kind: vocab.kinds[i].clone(),
                confidence: 1.0,
                how: "exact",
                neighbours: vec![(vocab.kinds[i].clone(), 1.0)],
            }
        } else if text.is_empty() || vocab.kinds.is_empty() {
            Resolved {
                kind: String::new(),
                confidence: 0.0,
                how: "nearest",
                neighbours: Vec::new(),
            }
        } else {
            let f = self.encoder.encode(text)?;
            let mut sims: Vec<(usize, f32)> = vocab
                .features
                .iter()
                .enumerate()
                .map(|(i, g)| (i, cosine(&f, g)))
                .collect();
            sims.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            let near_sim = sims.first().map_or(0.0, |s| s.1);
            let run = vocab
                .longest_run(text)
                .map(|i| (i, cosine(&f, &vocab.features[i])));
            let keep = |sim: f32| {
                if sim >= self.min_similarity {
                    sim.clamp(0.0, 1.0)
                } else {
                    0.0
                }
            };
            match run {
                Some((i, sim)) if sim >= near_sim => Resolved {
                    kind: vocab.kinds[i].clone(),
                    confidence: keep(sim),
                    how: "words",
                    neighbours: vec![(vocab.kinds[i].clone(), sim)],
                },
                _ => {
                    let neighbours: Vec<(String, f32)> = sims
                        .iter()
                        .take(self.neighbours)
                        .filter(|(_, s)| *s >= self.min_similarity)
                        .map(|(i, s)| (vocab.kinds[*i].clone(), *s))
                        .collect();
                    Resolved {
                        kind: sims
                            .first()
                            .map_or_else(String::new, |(i, _)| vocab.kinds[*i].clone()),
                        confidence: keep(near_sim),
                        how: "nearest",
                        neighbours,
                    }
                }
            }
        };
        self.resolved
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(key, resolved.clone());
        Ok(resolved)
    }

    /// `P(r | o, m)` of the table pooled over the target's neighbours, weighted by cosine
    /// (`P(r | o)` without a room).
    fn evidence(&self, target: &Resolved, receptacle: &str, room: Option<&str>) -> f64 {
        let weight: f32 = target.neighbours.iter().map(|n| n.1).sum();
        if target.confidence <= 0.0 || weight <= 0.0 {
            return 0.0;
        }
        target
            .neighbours
            .iter()
            .map(|(k, w)| f64::from(*w) * self.kb.p_receptacle_in(k, receptacle, room))
            .sum::<f64>()
            / f64::from(weight)
    }

    /// `P̃(r | o)` for a target resolved as `target`, in a room of type `room` if known.
    fn p_tilde(&self, target: &Resolved, receptacle: &str, room: Option<&str>) -> f64 {
        let c = f64::from(target.confidence);
        c * self.evidence(target, receptacle, room) + (1.0 - c) * self.kb.prior(receptacle)
    }

    /// `λ' = λ (1 − c_o)`: the relatedness's weight for a target resolved as `target`.
    fn relatedness_weight_for(&self, target: &Resolved) -> f64 {
        self.relatedness_weight * (1.0 - f64::from(target.confidence))
    }

    /// SBERT's relatedness of `caption` to each receptacle kind: a softmax of their cosines
    /// at `kb_relatedness_temperature`, with what it takes to score other words alike.
    fn relatedness(&self, caption: &str) -> Result<Relatedness, CommonsenseError> {
        let feature = self.encoder.encode(caption)?;
        let t = self.relatedness_temperature;
        let (logits, projected): (Vec<f64>, Vec<f32>) = match &self.learned {
            Some((fit, receptacles)) => {
                let p = fit.project_object(&feature);
                let logits = self
                    .receptacles
                    .features
                    .iter()
                    .zip(receptacles)
                    .map(|(g, q)| fit.logit(&feature, &p, g, q))
                    .collect();
                (logits, p)
            }
            None => (
                self.receptacles
                    .features
                    .iter()
                    .map(|g| f64::from(cosine(&feature, g)) / t)
                    .collect(),
                Vec::new(),
            ),
        };
        let top = logits.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let e: Vec<f64> = logits.iter().map(|l| (l - top).exp()).collect();
        let partition: f64 = e.iter().sum();
        Ok(Relatedness {
            shares: e.into_iter().map(|x| x / partition).collect(),
            feature,
            projected,
            top,
            partition,
        })
    }

    /// `R(x | o)` for a carrier caption `x` of no kind of the table: its softmax term against
    /// the partition of the target's relatedness over the table's kinds.
    fn caption_share(
        &self,
        x: &CaptionRelatedness,
        caption: &str,
    ) -> Result<f64, CommonsenseError> {
        let g = self.encoder.encode(&normalize_caption(caption))?;
        let logit = match &self.learned {
            Some((fit, _)) => fit.logit(&x.feature, &x.projected, &g, &fit.project_receptacle(&g)),
            None => f64::from(cosine(&x.feature, &g)) / self.relatedness_temperature,
        };
        Ok((logit - x.top).exp() / x.partition)
    }

    /// The target's score for every receptacle kind (memoised):
    /// `s(r) = Σ_r' w(r, r') P̂(r' | o) / (Σ_r' w(r, r') π(r'))^α`, with
    /// `P̂ = (P̃ + λ' R) / (1 + λ')`, `R` the relatedness, `λ' = λ (1 − c_o)` (relatedness
    /// stands in for what the table does not know of the object: none for a kind of it) and
    /// `w` the spread between kinds
    /// (`w(r, r) = 1`, no others when the spread is off).
    fn target_scores(
        &self,
        target: &str,
        room: Option<&str>,
    ) -> Result<Arc<TargetScores>, CommonsenseError> {
        let key = normalize_caption(target);
        let memo = (key.clone(), room.map(oon_kb::words::room_kind));
        if let Some(t) = self
            .targets
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&memo)
        {
            return Ok(t.clone());
        }
        // A caption saying a state ("dirty white shirt") that no kind of the table names: the
        // thing's evidence, lifted by the state's.
        let state = match State::of_caption(&key) {
            (Some(s), _) if self.objects.lookup(&key).is_none() => Some(s),
            _ => None,
        };
        let resolved = self.resolve(target, false)?;
        let kinds = &self.receptacles.kinds;
        let mut p: Vec<f64> = kinds
            .iter()
            .map(|r| self.p_tilde(&resolved, r, memo.1.as_deref()))
            .collect();
        if let Some(s) = state {
            // `P̃_σ(r | o) ∝ Λ(r | σ) P̃(r | o)`, summing to what `P̃` does.
            let before: f64 = p.iter().sum();
            for (x, r) in p.iter_mut().zip(kinds) {
                *x *= self.kb.state_lift(r, s);
            }
            let after: f64 = p.iter().sum();
            if after > 0.0 {
                p.iter_mut().for_each(|x| *x *= before / after);
            }
        }
        let l = self.relatedness_weight_for(&resolved);
        let mut caption_relatedness = None;
        if l > 0.0 && !key.is_empty() {
            let p_mean = p.iter().sum::<f64>() / p.len().max(1) as f64;
            let r = self.relatedness(&key)?;
            for (x, share) in p.iter_mut().zip(&r.shares) {
                *x = (*x + l * share) / (1.0 + l);
            }
            if self.spread.is_empty() && self.pmi_exponent <= 0.0 {
                caption_relatedness = Some(r.for_captions(l, p_mean));
            }
        }
        let (spread_p, prior): (Vec<f64>, &[f64]) = if self.spread.is_empty() {
            (p, &self.prior_of_kind)
        } else {
            let s = self
                .spread
                .iter()
                .map(|lenders| lenders.iter().map(|&(r, w)| w * p[r]).sum())
                .collect();
            (s, &self.spread_prior)
        };
        let a = self.pmi_exponent;
        let score: Vec<f64> = if a > 0.0 {
            spread_p
                .iter()
                .zip(prior)
                .map(|(x, q)| x / q.max(f64::MIN_POSITIVE).powf(a))
                .collect()
        } else {
            spread_p
        };
        let mean = score.iter().sum::<f64>() / kinds.len().max(1) as f64;
        let t = Arc::new(TargetScores {
            resolved,
            state,
            score,
            mean,
            caption_relatedness,
        });
        self.targets
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(memo, t.clone());
        Ok(t)
    }

    /// The score of a carrier described by `captions` (most frequent first) for `target`:
    /// `c_k · s(k) + (1 − c_k) · s(x)` for the carrier read as kind `k` with confidence
    /// `c_k`, `s(x)` what its own words `x` score: `(mean_r P̃(r | o) + λ' R(x | o)) / (1 +
    /// λ')` with the relatedness on (`mean_r s(r)` without, or for a target the table names).
    fn carrier_score(
        &self,
        target: &TargetScores,
        captions: &[String],
    ) -> Result<f64, CommonsenseError> {
        let Some(first) = captions.first() else {
            return Ok(target.mean);
        };
        let k = self.resolve(first, true)?;
        let c = f64::from(k.confidence);
        // What a carrier scores beyond its kind: the target's mean, or with the relatedness
        // on, the relatedness of its own words.
        let beyond = match &target.caption_relatedness {
            Some(x) if c < 1.0 => {
                (x.p_mean + x.weight * self.caption_share(x, first)?) / (1.0 + x.weight)
            }
            _ => target.mean,
        };
        let own = match self.receptacles.index.get(&spelling_key(&k.kind)) {
            Some(&i) if c > 0.0 => target.score[i],
            _ => return Ok(beyond),
        };
        Ok(c * own + (1.0 - c) * beyond)
    }
}

/// The compatibility of object and receptacle words fitted to `kb`'s placements: each object
/// kind's target is its sources' mean share of each receptacle kind, `Σ_s P_s(r | o) / K(o)`.
fn learned_compatibility(
    kb: &KnowledgeBase,
    objects: &Vocabulary,
    receptacles: &Vocabulary,
    cfg: &CommonsenseConfig,
    store: Option<&dyn FitStore>,
) -> Compatibility {
    let started = std::time::Instant::now();
    let mut features = Vec::new();
    let mut targets = Vec::new();
    for (o, f) in objects.kinds.iter().zip(&objects.features) {
        let mut y: Vec<f32> = receptacles
            .kinds
            .iter()
            .map(|r| kb.votes(o, r).iter().map(|v| v.1 as f32).sum())
            .collect();
        // No source knowing the object leaves no votes, so nothing to learn from.
        let total: f32 = y.iter().sum();
        if total <= 0.0 {
            continue;
        }
        y.iter_mut().for_each(|x| *x /= total);
        features.push(f.clone());
        targets.push(y);
    }
    let settings = CompatibilityConfig {
        rank: cfg.kb_learned_rank,
        steps: cfg.kb_learned_steps,
        learning_rate: cfg.kb_learned_rate,
        l2: cfg.kb_learned_l2,
        temperature: cfg.kb_relatedness_temperature,
        seed: cfg.kb_learned_seed,
    };
    let key = Compatibility::key(&features, &targets, &receptacles.features, &settings);
    if let Some(fit) = store.and_then(|s| s.load(key)) {
        tracing::debug!(
            key = format!("{key:016x}"),
            "the learned compatibility, from the store"
        );
        return fit.weighted(cfg.kb_learned_weight);
    }
    let fit = Compatibility::fit(&features, &targets, &receptacles.features, &settings);
    if let Some(s) = store {
        s.save(key, &fit);
    }
    let fit = fit.weighted(cfg.kb_learned_weight);
    tracing::info!(
        objects = features.len(),
        receptacles = receptacles.kinds.len(),
        loss_start = fit.loss.0,
        loss_end = fit.loss.1,
        seconds = started.elapsed().as_secs_f32(),
        "fitted the learned compatibility of object and receptacle words"
    );
    fit
}

/// Where one carrier's score came from ([`KnowledgeBackend::explain`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Explanation {
    /// The target as resolved.
    pub target: ResolvedKind,
    /// The carrier as resolved (its most frequent caption).
    pub carrier: ResolvedKind,
    /// `P(k | o)` of the table for the resolved kinds (`P(k | o, m)` in a room).
    pub evidence: f64,
    /// `π(k)`, the furniture prior.
    pub prior: f64,
    /// The state the target's caption says (when the table does not name the caption), by
    /// which `P̃` is lifted.
    pub state: Option<&'static str>,
    /// `Λ(k | σ)`, the state's lift of the carrier's kind (1 without a state).
    pub state_lift: f64,
    /// The final score.
    pub score: f64,
    /// The relatedness of the target's words to the carrier's, when it weighs (the target
    /// is of no kind of the table).
    pub relatedness: Option<RelatednessShare>,
    /// The kinds whose evidence was pooled for the target, with their cosines.
    pub neighbours: Vec<(String, f32)>,
    /// Per pooled kind and source knowing it, the vote `P_s(k | o)`.
    pub votes: Vec<(String, String, f64)>,
    /// The rows behind the evidence, of every pooled kind (kind, source and origin), at
    /// most ten.
    pub rows: Vec<String>,
    /// How many rows there are.
    pub row_count: usize,
}

/// What the relatedness says of one carrier ([`Explanation::relatedness`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RelatednessShare {
    /// `R(k | o)` of the carrier's kind (`R(x | o)` of its own words when it is of no kind).
    pub share: f64,
    /// `λ' = λ (1 − c_o)`, its weight against the evidence.
    pub weight: f64,
    /// `learned` (the learned compatibility) or `cosine`.
    pub by: &'static str,
}

/// A [`Resolved`] for reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ResolvedKind {
    /// The caption asked about.
    pub caption: String,
    /// The kind it was read as.
    pub kind: String,
    /// The confidence of the match.
    pub confidence: f32,
    /// `exact`, `words` or `nearest`.
    pub how: &'static str,
}

impl KnowledgeBackend {
    /// Where the score of a carrier described by `captions` (in a room of type `room`, if
    /// known) for `target` comes from.
    pub fn explain(
        &self,
        target: &str,
        captions: &[String],
        room: Option<&str>,
    ) -> Result<Explanation, CommonsenseError> {
        let scores = self.target_scores(target, room)?;
        let t = scores.resolved.clone();
        let score = self.carrier_score(&scores, captions)?;
        let caption = captions.first().cloned().unwrap_or_default();
        let k = self.resolve(&caption, true)?;
        let rows: Vec<&oon_kb::Row> = t
            .neighbours
            .iter()
            .flat_map(|(n, _)| self.kb.rows_for(n, &k.kind))
            .collect();
        let weight = self.relatedness_weight_for(&t);
        let key = normalize_caption(target);
        let relatedness = if weight > 0.0 && !key.is_empty() {
            let r = self.relatedness(&key)?;
            let share = match self.receptacles.index.get(&spelling_key(&k.kind)) {
                Some(&i) if k.confidence >= 1.0 => r.shares[i],
                _ => self.caption_share(&r.for_captions(weight, 0.0), &caption)?,
            };
            Some(RelatednessShare {
                share,
                weight,
                by: if self.learned.is_some() {
                    "learned"
                } else {
                    "cosine"
                },
            })
        } else {
            None
        };
        let kind = |caption: &str, r: &Resolved| ResolvedKind {
            caption: caption.to_owned(),
            kind: r.kind.clone(),
            confidence: r.confidence,
            how: r.how,
        };
        Ok(Explanation {
            target: kind(target, &t),
            carrier: kind(&caption, &k),
            evidence: self.evidence(&t, &k.kind, room),
            prior: self.kb.prior(&k.kind),
            state: scores.state.map(State::name),
            state_lift: scores.state.map_or(1.0, |s| self.kb.state_lift(&k.kind, s)),
            score,
            relatedness,
            neighbours: t.neighbours.clone(),
            votes: t
                .neighbours
                .iter()
                .flat_map(|(n, _)| {
                    self.kb
                        .votes(n, &k.kind)
                        .into_iter()
                        .map(|(s, v)| (n.clone(), s.name().to_owned(), v))
                })
                .collect(),
            rows: rows
                .iter()
                .take(10)
                .map(|r| format!("{}: {} {}", r.object, r.source.name(), r.origin))
                .collect(),
            row_count: rows.len(),
        })
    }
}

impl Commonsense for KnowledgeBackend {
    fn name(&self) -> &str {
        "kb"
    }

    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError> {
        self.prior.is_carrier(captions)
    }

    /// With a room, the table's room-aware evidence ([`KnowledgeBase::p_receptacle_in`]).
    fn rank_carriers_in_room(
        &self,
        target: &str,
        carriers: &[Vec<String>],
        room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        let t = self.target_scores(target, room)?;
        carriers
            .iter()
            .map(|c| self.carrier_score(&t, c).map(|s| s as f32))
            .collect()
    }

    fn room_type(
        &self,
        object_captions: &[&str],
        room_types: &[String],
    ) -> Result<usize, CommonsenseError> {
        self.prior.room_type(object_captions, room_types)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_kb::{Relation, Row, Source};

    /// A fake encoder for these unit tests: one dimension per word of a small vocabulary, so
    /// captions sharing words are similar.
    struct FakeWordsEncoder;
    const WORDS: [&str; 8] = [
        "mug", "cup", "pen", "shelf", "desk", "table", "sofa", "thing",
    ];
    impl TextEncoder for FakeWordsEncoder {
        fn dim(&self) -> usize {
            WORDS.len() + 1
        }
        fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Embedding>, oon_core::EmbedError> {
            Ok(texts
                .iter()
                .map(|t| {
                    let mut v: Vec<f32> = WORDS
                        .iter()
                        .map(|w| f32::from(u8::from(t.split(' ').any(|x| x == *w))))
                        .collect();
                    v.push(0.1);
                    oon_core::normalize(&mut v);
                    v
                })
                .collect())
        }
    }

    fn row(object: &str, receptacle: &str) -> Row {
        Row {
            object: object.into(),
            relation: Relation::On,
            receptacle: receptacle.into(),
            count: 1.0,
            source: Source::Twc,
            origin: "test".into(),
            room: None,
            state: None,
        }
    }

    fn backend() -> KnowledgeBackend {
        backend_with(
            vec![row("mug", "shelf"), row("pen", "desk"), row("cup", "table")],
            &CommonsenseConfig::default(),
        )
    }

    fn backend_with(rows: Vec<Row>, cfg: &CommonsenseConfig) -> KnowledgeBackend {
        let kb = KnowledgeBase::from_rows(rows, 1.0);
        let encoder: Arc<dyn TextEncoder> = Arc::new(FakeWordsEncoder);
        KnowledgeBackend::new(kb, fake_prior(&encoder), encoder, cfg).expect("backend")
    }

    /// A ProcTHOR prior that knows one type, over the fake encoder's words.
    fn fake_prior(encoder: &Arc<dyn TextEncoder>) -> Arc<ProcthorPrior> {
        let prior = ProcthorPrior::new(
            vec!["Mug".into()],
            Default::default(),
            Default::default(),
            encoder.clone(),
            &CommonsenseConfig::default(),
        )
        .expect("prior");
        Arc::new(prior)
    }

    fn carriers(names: &[&str]) -> Vec<Vec<String>> {
        names.iter().map(|n| vec![(*n).to_owned()]).collect()
    }

    #[test]
    fn names_resolve_by_their_words_then_by_similarity() {
        let b = backend();
        let r = b.resolve("mug", false).expect("resolves");
        assert_eq!(
            (r.kind.as_str(), r.how, r.confidence),
            ("mug", "exact", 1.0)
        );
        let r = b.resolve("a red mug", false).expect("resolves");
        assert_eq!((r.kind.as_str(), r.how), ("mug", "words"));
        assert!(r.confidence > 0.5, "{r:?}");
        let r = b.resolve("cups", false).expect("resolves");
        assert_eq!((r.kind.as_str(), r.how), ("cup", "exact"), "plural");
        let r = b.resolve("wooden shelf", true).expect("resolves");
        assert_eq!((r.kind.as_str(), r.how), ("shelf", "words"));
        // Nothing alike: no confidence, so the furniture prior alone.
        let r = b.resolve("giraffe", false).expect("resolves");
        assert_eq!(r.confidence, 0.0, "{r:?}");
    }

    #[test]
    fn a_known_object_ranks_by_its_evidence_an_unknown_one_by_the_prior() {
        // Without the learned compatibility, whose receptacle bias would stand in for the
        // prior (`the_learned_compatibility_…` below).
        let b = backend_with(
            vec![row("mug", "shelf"), row("pen", "desk"), row("cup", "table")],
            &CommonsenseConfig {
                kb_learned_rank: 0,
                ..CommonsenseConfig::default()
            },
        );
        let s = b
            .rank_carriers("pen", &carriers(&["shelf", "desk", "table"]))
            .expect("ranks");
        assert!(s[1] > s[0] && s[1] > s[2], "{s:?}");
        let s = b
            .rank_carriers("mug", &carriers(&["shelf", "desk", "table"]))
            .expect("ranks");
        assert!(s[0] > s[1] && s[0] > s[2], "{s:?}");
        // The same order for any unknown thing: the prior's (alike here).
        let a = b
            .rank_carriers("giraffe", &carriers(&["shelf", "desk"]))
            .expect("ranks");
        assert!((a[0] - a[1]).abs() < 1e-6, "{a:?}");
        // A carrier of no known kind scores the object's mean.
        let s = b
            .rank_carriers("pen", &carriers(&["desk", "sofa", "shelf"]))
            .expect("ranks");
        assert!(s[0] > s[1] && s[1] > s[2], "{s:?}");
        let e = b
            .explain("pen", &["desk".to_owned()], None)
            .expect("explains");
        assert_eq!(e.votes, [("pen".to_owned(), "twc".to_owned(), 1.0)]);
        assert_eq!(e.row_count, 1);
        assert!((e.score - f64::from(s[0])).abs() < 1e-6);
    }

    #[test]
    fn the_learned_compatibility_relates_new_words_to_where_like_words_are_kept() {
        let rows = vec![row("mug", "shelf"), row("cup", "shelf"), row("pen", "desk")];
        let off = backend_with(
            rows.clone(),
            &CommonsenseConfig {
                kb_learned_rank: 0,
                ..CommonsenseConfig::default()
            },
        );
        let on = backend_with(rows, &CommonsenseConfig::default());
        let at = |b: &KnowledgeBackend, kind: &str| b.receptacles.index[kind];
        let (shelf, desk) = (at(&on, "shelf"), at(&on, "desk"));
        // "mug thing" and "pen thing" share no word with "shelf" or "desk": the cosine
        // relates them to neither more than the other; the fit learned that mug-words go on
        // shelves and pen-words on desks.
        for (caption, kept, other) in [("mug thing", shelf, desk), ("pen thing", desk, shelf)] {
            let r = off.relatedness(caption).expect("relatedness");
            assert!(
                (r.shares[kept] - r.shares[other]).abs() < 1e-9,
                "{:?}",
                r.shares
            );
            let r = on.relatedness(caption).expect("relatedness");
            assert!(
                r.shares[kept] > 2.0 * r.shares[other],
                "{caption}: {:?}",
                r.shares
            );
        }
        // And so it ranks carriers for a thing of no kind of the table.
        let s = on
            .rank_carriers("pen thing", &carriers(&["shelf", "desk"]))
            .expect("ranks");
        assert!(s[1] > s[0], "{s:?}");
        // The same fit from a store as fitted here: the same scores.
        struct Kept(Mutex<Option<(u64, Compatibility)>>);
        impl FitStore for Kept {
            fn load(&self, key: u64) -> Option<Compatibility> {
                let kept = self.0.lock().expect("lock");
                kept.as_ref().filter(|k| k.0 == key).map(|k| k.1.clone())
            }
            fn save(&self, key: u64, fit: &Compatibility) {
                *self.0.lock().expect("lock") = Some((key, fit.clone()));
            }
        }
        let store = Kept(Mutex::new(None));
        let build = || {
            let encoder: Arc<dyn TextEncoder> = Arc::new(FakeWordsEncoder);
            KnowledgeBackend::with_fit_store(
                KnowledgeBase::from_rows(
                    vec![row("mug", "shelf"), row("cup", "shelf"), row("pen", "desk")],
                    1.0,
                ),
                fake_prior(&encoder),
                encoder,
                &CommonsenseConfig::default(),
                Some(&store),
            )
            .expect("backend")
        };
        let first = build().rank_carriers("pen thing", &carriers(&["shelf", "desk"]));
        assert!(
            store.0.lock().expect("lock").is_some(),
            "the fit was left in the store"
        );
        let second = build().rank_carriers("pen thing", &carriers(&["shelf", "desk"]));
        assert_eq!(first.expect("ranks"), s);
        assert_eq!(second.expect("ranks"), s);
    }

    #[test]
    fn a_room_reorders_carriers_by_the_placements_said_in_it() {
        let in_room = |receptacle: &str, room: &str| Row {
            room: Some(room.into()),
            source: Source::Behavior1k,
            ..row("towel", receptacle)
        };
        let rows = vec![
            in_room("countertop", "kitchen"),
            in_room("countertop", "kitchen"),
            in_room("countertop", "kitchen"),
            in_room("rack", "bathroom"),
            row("mug", "rack"),
        ];
        let b = backend_with(rows, &CommonsenseConfig::default());
        let asked = carriers(&["countertop", "rack"]);
        let blind = b.rank_carriers("towel", &asked).expect("ranks");
        assert!(blind[0] > blind[1], "{blind:?}");
        let bath = b
            .rank_carriers_in_room("towel", &asked, Some("Bathroom"))
            .expect("ranks");
        assert!(bath[1] > bath[0], "in a bathroom the rack: {bath:?}");
        // A room no source places a towel in leaves the order as it was.
        let garage = b
            .rank_carriers_in_room("towel", &asked, Some("garage"))
            .expect("ranks");
        assert_eq!(garage, blind);
    }

    #[test]
    fn a_spread_lends_a_kind_the_evidence_of_similar_kinds() {
        let rows = vec![
            row("pen", "desk"),
            row("mug", "shelf"),
            row("cup", "table"),
            row("thing", "desk table"),
        ];
        let asked = carriers(&["desk table", "shelf"]);
        let off = backend_with(rows.clone(), &CommonsenseConfig::default());
        let s = off.rank_carriers("pen", &asked).expect("ranks");
        assert!((s[0] - s[1]).abs() < 1e-6, "no evidence for either: {s:?}");
        let cfg = CommonsenseConfig {
            kb_receptacle_spread: 0.5,
            ..CommonsenseConfig::default()
        };
        let on = backend_with(rows, &cfg);
        let s = on.rank_carriers("pen", &asked).expect("ranks");
        assert!(s[0] > s[1], "the desk lends to the desk table: {s:?}");
        let s = on.rank_carriers("mug", &asked).expect("ranks");
        assert!(s[1] > s[0], "the mug's own evidence still wins: {s:?}");
    }

    #[test]
    fn relatedness_orders_carriers_for_an_object_the_table_does_not_know() {
        let rows = vec![row("mug", "shelf"), row("pen", "desk"), row("cup", "desk")];
        let asked = carriers(&["desk", "shelf"]);
        // Unknown ("shelf thing" is like no object kind): the prior alone puts the desk first.
        let off = backend_with(
            rows.clone(),
            &CommonsenseConfig {
                kb_relatedness_weight: 0.0,
                ..CommonsenseConfig::default()
            },
        );
        assert_eq!(
            off.resolve("shelf thing", false)
                .expect("resolves")
                .confidence,
            0.0
        );
        let s = off.rank_carriers("shelf thing", &asked).expect("ranks");
        assert!(s[0] > s[1], "{s:?}");
        let cfg = CommonsenseConfig {
            kb_relatedness_weight: 1.0,
            ..CommonsenseConfig::default()
        };
        let on = backend_with(rows, &cfg);
        let s = on.rank_carriers("shelf thing", &asked).expect("ranks");
        assert!(s[1] > s[0], "its words relate it to the shelf: {s:?}");
    }

    #[test]
    fn a_carrier_of_no_kind_takes_the_relatedness_of_its_own_words() {
        // Neither "sofa" nor "table" is a receptacle kind of this table; "sofa thing" is no
        // object kind.
        let rows = vec![row("mug", "shelf"), row("pen", "desk")];
        let asked = carriers(&["table", "sofa"]);
        let off = backend_with(
            rows.clone(),
            &CommonsenseConfig {
                kb_relatedness_weight: 0.0,
                ..CommonsenseConfig::default()
            },
        );
        for c in ["sofa", "table"] {
            assert_eq!(
                off.resolve(c, true).expect("resolves").confidence,
                0.0,
                "{c}"
            );
        }
        let s = off.rank_carriers("sofa thing", &asked).expect("ranks");
        assert!((s[0] - s[1]).abs() < 1e-9, "both the object's mean: {s:?}");
        let on = backend_with(rows, &CommonsenseConfig::default());
        let s = on.rank_carriers("sofa thing", &asked).expect("ranks");
        assert!(s[1] > s[0], "its words relate it to the sofa: {s:?}");
        // A known object is ranked by the table alone: both carriers its mean.
        let s = on.rank_carriers("mug", &asked).expect("ranks");
        assert!((s[0] - s[1]).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn a_state_in_the_caption_lifts_the_receptacles_things_in_it_are_placed_in() {
        let dirty = |object: &str, receptacle: &str| Row {
            state: Some(State::Dirty),
            ..row(object, receptacle)
        };
        // Mugs are mostly on the shelf; the dirty things of the table are on the table.
        let rows = vec![
            row("mug", "shelf"),
            row("mug", "shelf"),
            row("mug", "shelf"),
            row("mug", "table"),
            dirty("cup", "table"),
            dirty("pen", "table"),
            row("pen", "shelf"),
        ];
        let b = backend_with(rows, &CommonsenseConfig::default());
        let asked = carriers(&["shelf", "table"]);
        let plain = b.rank_carriers("mug", &asked).expect("ranks");
        assert!(plain[0] > plain[1], "{plain:?}");
        let s = b.rank_carriers("a dirty mug", &asked).expect("ranks");
        assert!(s[1] > s[0], "dirty things are on the table: {s:?}");
        let e = b.explain("a dirty mug", &asked[1], None).expect("explains");
        assert_eq!(e.state, Some("dirty"));
        assert!(e.state_lift > 1.0, "{e:?}");
        assert_eq!(
            b.explain("mug", &asked[1], None).expect("explains").state,
            None
        );
    }

    #[test]
    fn pmi_leaves_an_unknown_object_no_order_from_the_furniture() {
        let rows = vec![row("mug", "shelf"), row("pen", "desk"), row("cup", "desk")];
        let asked = carriers(&["desk", "shelf"]);
        let cfg = CommonsenseConfig {
            kb_pmi_exponent: 1.0,
            kb_relatedness_weight: 0.0,
            ..CommonsenseConfig::default()
        };
        let b = backend_with(rows, &cfg);
        let s = b.rank_carriers("giraffe", &asked).expect("ranks");
        assert!((s[0] - s[1]).abs() < 1e-6, "{s:?}");
        // A known object keeps its own order: the mug is on the shelf though desks hold more.
        let s = b.rank_carriers("mug", &asked).expect("ranks");
        assert!(s[1] > s[0], "{s:?}");
    }
}
