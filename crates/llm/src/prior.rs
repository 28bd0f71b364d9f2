//! The offline commonsense backend: ProcTHOR's receptacle and placement statistics.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};

use oon_config::CommonsenseConfig;
use oon_core::{
    Commonsense, CommonsenseError, Embedding, TextEncoder, cosine,
    names::{normalize_caption, type_phrase},
};

use oon_kb::procthor_data::{PlacementAnnotations, load_receptacles};

/// One known object type.
struct KnownType {
    name: String,
    words: Vec<String>,
    feature: Embedding,
}

/// Commonsense from ProcTHOR's data: object type ↔ receptacle counts and object type ↔ room
/// type annotations, with SBERT back-off for captions that name no known type.
pub struct ProcthorPrior {
    types: Vec<KnownType>,
    /// receptacle type → object type → count.
    receptacles: BTreeMap<String, BTreeMap<String, u32>>,
    /// object type → room type (e.g. `Kitchen`) → annotation (0 never, 1 sometimes, 2 often).
    rooms: BTreeMap<String, BTreeMap<String, f32>>,
    encoder: Arc<dyn TextEncoder>,
    cfg: CommonsenseConfig,
    resolved: Mutex<HashMap<String, Option<usize>>>,
}

impl ProcthorPrior {
    /// Loads `receptacles.json` and `placement-annotations.json` and encodes the type names.
    pub fn load(
        receptacles_json: &Path,
        placement_json: &Path,
        encoder: Arc<dyn TextEncoder>,
        cfg: &CommonsenseConfig,
    ) -> Result<Self, CommonsenseError> {
        let receptacles = load_receptacles(receptacles_json)?;
        let placement = PlacementAnnotations::load(placement_json)?;
        let mut rooms: BTreeMap<String, BTreeMap<String, f32>> = BTreeMap::new();
        for (room, table) in placement.rooms() {
            for (object, v) in table {
                if let Some(v) = v {
                    rooms
                        .entry(object.clone())
                        .or_default()
                        .insert(room.to_owned(), *v as f32);
                }
            }
        }
        let mut names: Vec<String> = placement.instances.keys().cloned().collect();
        for (r, m) in &receptacles {
            names.push(r.clone());
            names.extend(m.keys().cloned());
        }
        names.sort();
        names.dedup();
        Self::new(names, receptacles, rooms, encoder, cfg)
    }

    /// A prior from explicit tables (for tests and other data sources).
    pub fn new(
        type_names: Vec<String>,
        receptacles: BTreeMap<String, BTreeMap<String, u32>>,
        rooms: BTreeMap<String, BTreeMap<String, f32>>,
        encoder: Arc<dyn TextEncoder>,
        cfg: &CommonsenseConfig,
    ) -> Result<Self, CommonsenseError> {
        let phrases: Vec<String> = type_names.iter().map(|n| type_phrase(n)).collect();
        let refs: Vec<&str> = phrases.iter().map(String::as_str).collect();
        let features = encoder.encode_batch(&refs)?;
        let types = type_names
            .into_iter()
            .zip(phrases)
            .zip(features)
            .map(|((name, phrase), feature)| KnownType {
                name,
                words: phrase.split(' ').map(str::to_owned).collect(),
                feature,
            })
            .collect();
        Ok(Self {
            types,
            receptacles,
            rooms,
            encoder,
            cfg: cfg.clone(),
            resolved: Mutex::new(HashMap::new()),
        })
    }

    /// Number of object types the prior knows.
    pub fn known_types(&self) -> usize {
        self.types.len()
    }

    /// The known object type a caption names, if any: the longest type name that appears in
    /// it as whole words (singular or plural; the later one on ties, as English puts the head
    /// noun last), else the most similar type name by SBERT when the cosine reaches
    /// `backoff_min_similarity`.
    pub fn resolve(&self, caption: &str) -> Result<Option<&str>, CommonsenseError> {
        let key = normalize_caption(caption);
        if let Some(hit) = self
            .resolved
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&key)
        {
            return Ok(hit.map(|i| self.types[i].name.as_str()));
        }
        let hit = match self.match_words(&key) {
            Some(i) => Some(i),
            None if key.is_empty() => None,
            None => {
                let f = self.encoder.encode(&key)?;
                self.types
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (i, cosine(&f, &t.feature)))
                    .filter(|(_, s)| *s >= self.cfg.backoff_min_similarity)
                    .fold(None, |best: Option<(usize, f32)>, (i, s)| match best {
                        Some((_, bs)) if bs >= s => best,
                        _ => Some((i, s)),
                    })
                    .map(|(i, _)| i)
            }
        };
        self.resolved
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(key, hit);
        Ok(hit.map(|i| self.types[i].name.as_str()))
    }

    fn match_words(&self, normalized: &str) -> Option<usize> {
        let words: Vec<&str> = normalized.split(' ').filter(|w| !w.is_empty()).collect();
        let mut best: Option<(usize, usize, usize)> = None; // (len, end, type)
        for (ti, t) in self.types.iter().enumerate() {
            let n = t.words.len();
            if n == 0 || n > words.len() {
                continue;
            }
            for start in 0..=(words.len() - n) {
                let matches = t.words.iter().enumerate().all(|(k, tw)| {
                    let w = words[start + k];
                    w == tw
                        || (k == n - 1
                            && (w.strip_suffix('s') == Some(tw.as_str())
                                || w.strip_suffix("es") == Some(tw.as_str())))
                });
                if matches {
                    let cand = (n, start + n, ti);
                    if best.is_none_or(|b| (cand.0, cand.1) > (b.0, b.1)) {
                        best = Some(cand);
                    }
                }
            }
        }
        best.map(|b| b.2)
    }

    fn first_resolved(&self, captions: &[String]) -> Result<Option<String>, CommonsenseError> {
        for c in captions {
            if let Some(t) = self.resolve(c)? {
                return Ok(Some(t.to_owned()));
            }
        }
        Ok(None)
    }

    /// P(receptacle type | object type) with add-α smoothing over the known receptacles.
    fn p_receptacle(&self, receptacle: &str, object: &str) -> f32 {
        let alpha = self.cfg.smoothing;
        let n = self.receptacles.len() as f32;
        let total: u32 = self
            .receptacles
            .values()
            .map(|m| m.get(object).copied().unwrap_or(0))
            .sum();
        let count = self
            .receptacles
            .get(receptacle)
            .and_then(|m| m.get(object))
            .copied()
            .unwrap_or(0);
        (count as f32 + alpha) / (total as f32 + alpha * n)
    }
}

impl Commonsense for ProcthorPrior {
    fn name(&self) -> &str {
        "prior"
    }

    fn is_carrier(&self, captions: &[&str]) -> Result<bool, CommonsenseError> {
        // Weighted vote of the captions that name a known type, most frequent first.
        let (mut yes, mut no) = (0usize, 0usize);
        for (i, c) in captions.iter().enumerate() {
            let weight = captions.len() - i;
            match self.resolve(c)? {
                Some(t) if self.receptacles.contains_key(t) => yes += weight,
                Some(_) => no += weight,
                None => {}
            }
        }
        Ok(yes > no)
    }

    /// The room is not used: receptacle statistics are per object type, not per room.
    fn rank_carriers_in_room(
        &self,
        target: &str,
        carriers: &[Vec<String>],
        _room: Option<&str>,
    ) -> Result<Vec<f32>, CommonsenseError> {
        // The target's type, or a similarity-weighted mix of the three most similar types.
        let targets: Vec<(String, f32)> = match self.resolve(target)? {
            Some(t) => vec![(t.to_owned(), 1.0)],
            None => {
                let f = self.encoder.encode(&normalize_caption(target))?;
                let mut sims: Vec<(usize, f32)> = self
                    .types
                    .iter()
                    .enumerate()
                    .map(|(i, t)| (i, cosine(&f, &t.feature).max(0.0)))
                    .collect();
                sims.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                sims.truncate(3);
                let total: f32 = sims.iter().map(|s| s.1).sum::<f32>().max(1e-6);
                sims.into_iter()
                    .map(|(i, s)| (self.types[i].name.clone(), s / total))
                    .collect()
            }
        };
        let mut scores = Vec::with_capacity(carriers.len());
        for captions in carriers {
            let score = match self.first_resolved(captions)? {
                Some(r) if self.receptacles.contains_key(&r) => targets
                    .iter()
                    .map(|(t, w)| w * self.p_receptacle(&r, t))
                    .sum(),
                // Not a receptacle the data knows: half the chance of a never-seen pairing.
                _ => targets
                    .iter()
                    .map(|(t, w)| 0.5 * w * self.p_receptacle("", t))
                    .sum(),
            };
            scores.push(score);
        }
        Ok(scores)
    }

    fn room_type(
        &self,
        object_captions: &[&str],
        room_types: &[String],
    ) -> Result<usize, CommonsenseError> {
        oon_core::commonsense::require_room_types(room_types)?;
        // Naive Bayes over the objects' room annotations (0 never, 1 sometimes, 2 often).
        let eps = self.cfg.smoothing;
        let mut log_score = vec![0f32; room_types.len()];
        let mut informative = 0;
        for c in object_captions {
            let Some(t) = self.resolve(c)? else { continue };
            let Some(table) = self.rooms.get(t) else {
                continue;
            };
            let total: f32 = room_types
                .iter()
                .map(|r| table.get(r).copied().unwrap_or(0.0) + eps)
                .sum();
            if table
                .values()
                .all(|v| *v == table.values().next().copied().unwrap_or(0.0))
            {
                continue; // found everywhere alike: says nothing
            }
            informative += 1;
            for (i, r) in room_types.iter().enumerate() {
                let v = table.get(r).copied().unwrap_or(0.0) + eps;
                log_score[i] += (v / total).ln();
            }
        }
        if informative == 0 {
            // Nothing known: the room type whose name is most like the objects' captions.
            let joined = object_captions.join(", ");
            if joined.is_empty() {
                return Ok(0);
            }
            let f = self.encoder.encode(&joined)?;
            for (i, r) in room_types.iter().enumerate() {
                log_score[i] = cosine(&f, &self.encoder.encode(&type_phrase(r))?);
            }
        }
        Ok(log_score
            .iter()
            .enumerate()
            .fold(
                (0, f32::NEG_INFINITY),
                |b, (i, s)| if *s > b.1 { (i, *s) } else { b },
            )
            .0)
    }
}
