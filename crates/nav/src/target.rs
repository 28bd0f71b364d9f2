//! Target lookup (paper Sec. III-C): the goal (text, relational text, or image) against the
//! current CRSG gives `O_target`; its SBERT feature is the reference every candidate's `ss`
//! is measured against, and the objects on carriers that resemble it form `CT_0`.
//!
//! A text goal with an indefinite article ("a mug", "an apple", "any mug") asks for any
//! object of its category ([`category_of`]): its reference is the category's own SBERT
//! feature, so every object of the category is a candidate and passes verification alike,
//! whichever instance the lookup ranks first.
//!
//! Image goals use CLIP when an image encoder is configured; otherwise the goal image goes
//! through the segmenter + captioner that perceives the scene and is matched by its
//! captions. [`LookupPath`] says which ran.

use oon_config::QueryConfig;
use oon_core::{Embedding, TextEncoder, cosine};
use oon_crsg::query::ParsedQuery;
use oon_crsg::{Crsg, CrsgError, ObjectNode, QueryEngine, QueryHit};

pub use oon_core::protocol::{GoalInput, LookupPath};

use crate::place::GoalPlace;
use crate::policy::Candidate;
use crate::verify::GoalLook;

/// The result of a lookup.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// `O_target`, when the graph holds anything like the goal.
    pub object_id: Option<u32>,
    /// The reference feature for `ss`: `O_target`'s SBERT feature, or the goal's own when
    /// nothing matched.
    pub reference: Embedding,
    /// Which way the goal was matched.
    pub path: LookupPath,
    /// The ranked matches.
    pub hits: Vec<QueryHit>,
}

/// What the goal itself says, as verification checks a seen object against it: the object
/// it names, and its kind (the phrase without colour and material words).
///
/// A shared colour word makes different things look alike to SBERT ("black soap bottle" is
/// 0.79 from "black spray bottle", over σ2; "soap bottle" is 0.64 from "spray bottle"), and
/// one colour word apart makes the same thing look different ("cell phone" is 0.70 from
/// "purple cell phone"). So an object fits the words when it fits both the whole phrase
/// and, by its captions without their colour and material words, the kind
/// ([`GoalWords::similarity`]); the colour itself is the image check's to judge.
///
/// `O_target` is the lookup's guess at which node of the graph the goal means; the goal's
/// own words are what the user asked. Verification measures a seen object against the
/// words, so a lookup that took the wrong node ("the white mug" matched to a white pillow
/// when the scan's graph holds no white mug) neither rejects the true target nor accepts the
/// wrong node's look-alikes. Relations are not checked at the object's new place: they say
/// where the object was when the house was scanned ("the mug on the tv stand" before it was
/// moved), which is how the lookup picked `O_target`, whose look (its colour) the image check
/// then compares.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalWords {
    /// SBERT features of the object phrase: "white mug" of "the white mug", "mug" of "the
    /// mug on the table" or "a mug", an image goal's caption. Empty when the goal has no
    /// words (an image goal with no caption).
    pub object: Vec<Embedding>,
    /// SBERT features of the kind the object phrase names ([`kind_words`]: "soap bottle" of
    /// "the black soap bottle", "sofa" of "fabric sofa").
    pub kind: Vec<Embedding>,
}

/// Material adjectives, as a captioner puts them before a noun ("wooden chair").
const MATERIALS: [&str; 12] = [
    "wooden", "wood", "metal", "metallic", "plastic", "glass", "fabric", "leather", "ceramic",
    "stone", "steel", "paper",
];

/// The kind `text` names: its words without the colour and material adjectives before the
/// last ("black glass bottle" → "bottle"; "toilet paper" and "orange" keep their nouns);
/// words split at white space, compared in lower case.
pub fn kind_words(text: &str) -> String {
    let words: Vec<&str> = text.split_whitespace().collect();
    let last = words.len().saturating_sub(1);
    words
        .iter()
        .enumerate()
        .filter(|(i, w)| {
            let w = w.to_lowercase();
            *i == last
                || !(oon_core::names::COLOURS.iter().any(|(c, _)| *c == w)
                    || MATERIALS.contains(&w.as_str()))
        })
        .map(|(_, w)| *w)
        .collect::<Vec<_>>()
        .join(" ")
}

impl GoalWords {
    /// The words of `goal`: a text goal's object phrase (split at `relation_words`, its
    /// article dropped), an image goal's `description` (the goal picture's caption).
    pub fn new(
        goal: &GoalInput,
        description: &str,
        encoder: &dyn TextEncoder,
        relation_words: &[String],
    ) -> Result<Self, oon_core::EmbedError> {
        let object = match goal {
            GoalInput::Text(t) => object_phrase(t, relation_words),
            GoalInput::ImageClip(_) | GoalInput::ImageCaptions(_) => strip_article(description),
        };
        let kind = kind_words(&object);
        Ok(Self {
            object: if object.is_empty() {
                Vec::new()
            } else {
                vec![encoder.encode(&object)?]
            },
            kind: if kind.is_empty() {
                Vec::new()
            } else {
                vec![encoder.encode(&kind)?]
            },
        })
    }

    /// How well `o` fits the words: the best SBERT similarity to the phrase of its feature
    /// and of its `top` most frequent captions, each encoded by `encoder` — but no more than
    /// the best similarity of the kind to those captions without their colour and material
    /// words (−∞ without words).
    pub fn similarity(
        &self,
        o: &ObjectNode,
        encoder: &dyn TextEncoder,
        top: usize,
    ) -> Result<f32, oon_core::EmbedError> {
        let captions = o.top_captions(top);
        let features = if captions.is_empty() {
            Vec::new()
        } else {
            encoder.encode_batch(&captions)?
        };
        let whole = self
            .object
            .iter()
            .flat_map(|w| {
                std::iter::once(&o.text_feature)
                    .chain(&features)
                    .map(move |f| cosine(f, w))
            })
            .fold(f32::NEG_INFINITY, f32::max);
        Ok(match self.kind_fit(&captions, encoder)? {
            Some(kind) => whole.min(kind),
            None => whole,
        })
    }

    /// The best SBERT similarity of the goal's kind to those of `captions` ([`kind_words`]);
    /// `None` when either has no words left.
    fn kind_fit(
        &self,
        captions: &[&str],
        encoder: &dyn TextEncoder,
    ) -> Result<Option<f32>, oon_core::EmbedError> {
        let kinds: Vec<String> = captions
            .iter()
            .map(|c| kind_words(c))
            .filter(|c| !c.is_empty())
            .collect();
        if self.kind.is_empty() || kinds.is_empty() {
            return Ok(None);
        }
        let features =
            encoder.encode_batch(&kinds.iter().map(String::as_str).collect::<Vec<_>>())?;
        Ok(Some(
            self.kind
                .iter()
                .flat_map(|w| features.iter().map(move |f| cosine(f, w)))
                .fold(f32::NEG_INFINITY, f32::max),
        ))
    }

    /// Whether `o` is of the goal's kind, whatever its colour: the best SBERT similarity of
    /// the kind (the phrase without colour and material words) to its `top` captions
    /// without theirs ("black cell phone" is 0.70 from "cell phone", but of its kind);
    /// [`Self::similarity`] when either has no words left.
    pub fn kind_similarity(
        &self,
        o: &ObjectNode,
        encoder: &dyn TextEncoder,
        top: usize,
    ) -> Result<f32, oon_core::EmbedError> {
        match self.kind_fit(&o.top_captions(top), encoder)? {
            Some(kind) => Ok(kind),
            None => self.similarity(o, encoder, top),
        }
    }
}

/// For a relational goal ("the pen on the coffee table"): where the scan saw the *other*
/// objects of the goal's kind — those it saw where the relation does not hold (a pen on the
/// desk). The relation is what names the target, and it names it by the scan: the target has
/// moved since. A pen seen again where the scan saw the desk's pen is that pen, not the
/// target, so verification does not accept it and the robot does not go to it as a
/// candidate; a pen anywhere else may be the target.
///
/// An object's relation holds when, for every anchor of the goal, its carrier's caption
/// feature — or for "in", "inside", "at" and "from" also its room's type — is within
/// `nav.relation_margin` of the best match any carrier (or room) of the graph has with the
/// anchor. An object of the kind is one whose top captions without colour and material
/// words are within σ2 of the goal's words without theirs ([`GoalWords::kind_similarity`]).
/// An uncarried object says nothing of "on" and is never another. `O_target` is never
/// another. Empty for every other goal.
///
/// When the graph holds no `O_target` and the goal names no colour, the target's looks are
/// unknown but the others' are not: an object of the kind that has the colour of one of them
/// is taken for it, wherever it is now ([`OthersOfKind::colours`]; a twin of the same colour
/// is then missed, as it would be accepted wrongly otherwise).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OthersOfKind {
    /// The others, by id, with their box centres as scanned (world frame).
    pub others: Vec<(u32, glam::Vec3)>,
    /// The colours (sRGB in [0, 1]) the others' top captions name, each once.
    pub colours: Vec<[f32; 3]>,
    /// How close to such a centre an object is at that other's place, metres.
    pub radius_m: f32,
}

impl OthersOfKind {
    /// The others of `goal` in `scanned` (the graph as the scan built it); `target` is the
    /// lookup's `O_target` (its id and box centre in the current graph), which no node at
    /// its place is.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        goal: &GoalInput,
        words: &GoalWords,
        target: Option<(u32, glam::Vec3)>,
        scanned: &Crsg,
        encoder: &dyn TextEncoder,
        query: &QueryConfig,
        nav: &oon_config::NavConfig,
        top_captions: usize,
    ) -> Result<Self, oon_core::EmbedError> {
        let mut out = Self {
            others: Vec::new(),
            colours: Vec::new(),
            radius_m: nav.known_place_m,
        };
        let is_target = |o: &ObjectNode| {
            target
                .is_some_and(|(id, c)| id == o.id || c.distance(o.bbox.center) <= nav.known_place_m)
        };
        let others: Vec<&ObjectNode> =
            kind_at_places(goal, words, scanned, encoder, query, nav, top_captions)?
                .into_iter()
                .filter(|(o, holds)| !holds && !is_target(o))
                .map(|(o, _)| o)
                .collect();
        out.others = others.iter().map(|o| (o.id, o.bbox.center)).collect();
        for o in &others {
            let captions = o.top_captions(top_captions);
            // The colour it was seen with, else its captions' colour word.
            if let Some(c) = o
                .colour_rgb
                .or_else(|| GoalLook::from_words("", &captions).colour_rgb)
                && !out.colours.contains(&c)
            {
                out.colours.push(c);
            }
        }
        Ok(out)
    }

    /// Whether an object whose box centre is `center_in_world` is at another's place.
    pub fn at_other_place(&self, center_in_world: glam::Vec3) -> bool {
        self.others
            .iter()
            .any(|(_, c)| c.distance(center_in_world) <= self.radius_m)
    }

    /// Whether node `id` of `graph` is another object at its place, and so no candidate;
    /// `target` (`O_target`) never is.
    pub fn rules_out(&self, graph: &Crsg, id: u32, target: Option<u32>) -> bool {
        Some(id) != target
            && graph
                .object(id)
                .is_some_and(|o| self.at_other_place(o.bbox.center))
    }
}

/// For a relational goal, the carried objects of `scanned` (the graph as the scan built it)
/// of the goal's kind — a cheap first cut by feature at σ1, then σ2 by the kind of their top
/// captions (colour aside: another pen of any colour is another pen) — each with whether the
/// goal's relation holds for it ([`GoalPlace::holds`], by its carrier and room). Empty for
/// every other goal.
fn kind_at_places<'g>(
    goal: &GoalInput,
    words: &GoalWords,
    scanned: &'g Crsg,
    encoder: &dyn TextEncoder,
    query: &QueryConfig,
    nav: &oon_config::NavConfig,
    top_captions: usize,
) -> Result<Vec<(&'g ObjectNode, bool)>, oon_core::EmbedError> {
    let GoalInput::Text(text) = goal else {
        return Ok(Vec::new());
    };
    if !is_relational(goal, &query.relation_words) || words.object.is_empty() {
        return Ok(Vec::new());
    }
    let mut kind = Vec::new();
    for o in scanned.objects.iter().filter(|o| o.carrier.is_some()) {
        if o.layer == oon_crsg::Layer::Door {
            continue;
        }
        let best_feature = words
            .object
            .iter()
            .map(|w| cosine(&o.text_feature, w))
            .fold(f32::NEG_INFINITY, f32::max);
        if best_feature <= nav.candidate_similarity {
            continue;
        }
        if words.kind_similarity(o, encoder, top_captions)? > nav.success_score {
            kind.push(o);
        }
    }
    if kind.is_empty() {
        return Ok(Vec::new());
    }
    let place = GoalPlace::new(
        text,
        scanned,
        encoder,
        query,
        nav.relation_margin,
        top_captions,
    )?;
    Ok(kind
        .into_iter()
        .map(|o| (o, place.holds(o.carrier, o.room)))
        .collect())
}

/// A relational goal's node in `scanned` (the graph as the scan built it): the object of the
/// goal's kind the scan saw where the relation holds — the first of `ranked` (the scan
/// lookup's hits, best first) that is one, else the one most like the goal's object words;
/// `None` when the scan saw none there (the target was not in its graph). The goal names its
/// target by that place, so a lookup's best match of another kind ("the pepper shaker in the
/// kitchen" against the kitchen's salt shaker) or at another place (an apple on a bed for
/// "the apple in the living room") is not it.
#[allow(clippy::too_many_arguments)]
pub fn relational_node(
    goal: &GoalInput,
    words: &GoalWords,
    ranked: &[u32],
    scanned: &Crsg,
    encoder: &dyn TextEncoder,
    query: &QueryConfig,
    nav: &oon_config::NavConfig,
    top_captions: usize,
) -> Result<Option<u32>, oon_core::EmbedError> {
    let at_place: Vec<&ObjectNode> =
        kind_at_places(goal, words, scanned, encoder, query, nav, top_captions)?
            .into_iter()
            .filter(|(_, holds)| *holds)
            .map(|(o, _)| o)
            .collect();
    if let Some(&id) = ranked
        .iter()
        .find(|id| at_place.iter().any(|o| o.id == **id))
    {
        return Ok(Some(id));
    }
    let likeness = |o: &ObjectNode| {
        words
            .object
            .iter()
            .map(|w| cosine(&o.text_feature, w))
            .fold(f32::NEG_INFINITY, f32::max)
    };
    Ok(at_place
        .into_iter()
        .max_by(|a, b| likeness(a).total_cmp(&likeness(b)).then(b.id.cmp(&a.id)))
        .map(|o| o.id))
}

/// Whether `goal` names one instance by a relation: a text goal with an anchor ("the mug on
/// the table", "the mug in the kitchen"), not a category goal ("a mug in the kitchen").
pub fn is_relational(goal: &GoalInput, relation_words: &[String]) -> bool {
    match goal {
        GoalInput::Text(t) => {
            category_of(t).is_none() && !ParsedQuery::parse(t, relation_words).anchors.is_empty()
        }
        _ => false,
    }
}

/// The object a text goal names, without its relations and article ("cell phone" of "the
/// cell phone in the sink").
pub fn object_phrase(text: &str, relation_words: &[String]) -> String {
    let q = ParsedQuery::parse(text, relation_words);
    if q.target.trim().is_empty() {
        strip_article(text)
    } else {
        strip_article(&q.target)
    }
}

/// `text`'s leading article ("the", "a", "an" or "any", in lower case) and the words after
/// it, when it starts with one followed by more.
fn leading_article(text: &str) -> Option<(String, &str)> {
    let (first, rest) = text.trim().split_once(char::is_whitespace)?;
    let first = first.to_lowercase();
    matches!(first.as_str(), "the" | "a" | "an" | "any").then(|| (first, rest.trim()))
}

/// `text` without a leading article ("the white mug" → "white mug").
pub(crate) fn strip_article(text: &str) -> String {
    leading_article(text)
        .map_or(text.trim(), |(_, rest)| rest)
        .to_owned()
}

/// The category a text goal asks for when it asks for any object of one: the words after
/// an indefinite article ("a mug" → "mug", "an apple" → "apple", "any mug" → "mug");
/// `None` for a goal naming one instance ("the white mug", "the mug on the table").
pub fn category_of(text: &str) -> Option<&str> {
    let (article, rest) = leading_article(text)?;
    (article != "the" && !rest.is_empty()).then_some(rest)
}

/// Looks goals up in a graph.
pub struct TargetLookup<'a> {
    graph: &'a Crsg,
    encoder: &'a dyn TextEncoder,
    cfg: QueryConfig,
    min_score: f32,
}

impl<'a> TargetLookup<'a> {
    /// A lookup over `graph` with `encoder` (SBERT); the best match is `O_target` only when
    /// its score reaches `min_score`.
    pub fn new(
        graph: &'a Crsg,
        encoder: &'a dyn TextEncoder,
        cfg: &QueryConfig,
        min_score: f32,
    ) -> Self {
        Self {
            graph,
            encoder,
            cfg: cfg.clone(),
            min_score,
        }
    }

    /// `O_target` for `goal`.
    pub fn find(&self, goal: &GoalInput) -> Result<Target, CrsgError> {
        let engine = QueryEngine::new(self.graph, self.encoder, &self.cfg);
        let (hits, path, fallback) = match goal {
            GoalInput::Text(t) => {
                // With no match, the reference is the object the goal names, without its
                // relations ("cell phone" of "the cell phone in the sink").
                let object = object_phrase(t, &self.cfg.relation_words);
                (engine.text(t)?, LookupPath::Text, object)
            }
            GoalInput::ImageClip(f) => (engine.image(f), LookupPath::Clip, String::new()),
            GoalInput::ImageCaptions(c) => {
                let text = c.first().cloned().unwrap_or_default();
                (engine.text(&text)?, LookupPath::Captions, text)
            }
        };
        let object_id = hits
            .first()
            .filter(|h| h.score >= self.min_score)
            .map(|h| h.object_id);
        let category = match goal {
            GoalInput::Text(t) => category_of(t),
            _ => None,
        };
        let reference = match (category, object_id.and_then(|id| self.graph.object(id))) {
            // Any of the category: the category itself, not the instance ranked first.
            (Some(noun), _) => self.encoder.encode(noun)?,
            (None, Some(o)) => o.text_feature.clone(),
            (None, None) if !fallback.is_empty() => self.encoder.encode(&fallback)?,
            (None, None) => Vec::new(),
        };
        Ok(Target {
            object_id,
            reference,
            path,
            hits,
        })
    }

    /// `CT_0`: the carried objects whose SBERT similarity to the target's reference exceeds
    /// `sigma1`, with `O_target` itself always among them when it is carried.
    pub fn candidates(&self, target: &Target, sigma1: f32) -> Vec<Candidate> {
        self.graph
            .objects
            .iter()
            .filter_map(|o| {
                let carrier = o.carrier?;
                let ss = cosine(&o.text_feature, &target.reference);
                (ss > sigma1 || Some(o.id) == target.object_id).then_some(Candidate {
                    object: o.id,
                    carrier,
                    similarity: ss,
                    mean_depth_m: o.mean_depth_m,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_nodes::FakeEncoder;
    use oon_crsg::ObjectNode;

    fn node(id: u32, caption: &str, carrier: Option<u32>, clip: Option<Vec<f32>>) -> ObjectNode {
        let feature = FakeEncoder.encode(caption).expect("encodes");
        let mut n = crate::test_nodes::node(
            id,
            glam::Vec3::new(id as f32, 0.0, 0.5),
            glam::Vec3::splat(0.2),
            feature,
            carrier,
        );
        n.captions[0].text = caption.to_owned();
        n.clip_feature = clip;
        n
    }

    fn graph() -> Crsg {
        let mut g = Crsg::new("test");
        g.objects = vec![
            node(0, "table", None, None),
            node(1, "red mug", Some(0), Some(vec![1.0, 0.0])),
            node(2, "cup", Some(0), Some(vec![0.6, 0.8])),
            node(3, "book", Some(0), Some(vec![0.0, 1.0])),
        ];
        g
    }

    #[test]
    fn text_goals_pick_the_target_and_its_lookalikes() {
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .find(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(1), LookupPath::Text));
        let ids: Vec<u32> = lookup
            .candidates(&t, 0.5)
            .iter()
            .map(|c| c.object)
            .collect();
        assert_eq!(ids, [1, 2], "the mug and the cup, not the book");
        let c = lookup.candidates(&t, 0.5)[0];
        assert!((c.similarity - 1.0).abs() < 1e-5 && c.carrier == 0 && c.mean_depth_m == 1.5);
        // Even above every threshold, the target itself stays a candidate.
        assert_eq!(lookup.candidates(&t, 0.999_999).len(), 1);
    }

    #[test]
    fn a_shared_colour_word_does_not_make_another_kind_fit_the_goal() {
        let words = GoalWords::new(
            &GoalInput::Text("the red mug".into()),
            "",
            &FakeEncoder,
            &QueryConfig::default().relation_words,
        )
        .expect("encodes");
        let fit = |caption: &str| {
            words
                .similarity(&node(1, caption, Some(0), None), &FakeEncoder, 3)
                .expect("encodes")
        };
        // "red book" is 0.5 from "red mug" by the shared "red" alone; its kind is no mug.
        assert!(fit("red book").abs() < 1e-6, "{}", fit("red book"));
        assert!((fit("red mug") - 1.0).abs() < 1e-6);
        // An uncoloured caption of the kind fits as the whole phrase does (the colour is the
        // image check's).
        assert!((fit("mug") - 0.5f32.sqrt()).abs() < 1e-5, "{}", fit("mug"));
        assert_eq!(kind_words("Black glass bottle"), "bottle");
        assert_eq!(kind_words("white toilet paper"), "toilet paper");
        assert_eq!(kind_words("the orange"), "the orange");
    }

    #[test]
    fn a_category_goal_takes_any_object_of_the_category() {
        assert_eq!(category_of("a mug"), Some("mug"));
        assert_eq!(category_of("An apple"), Some("apple"));
        assert_eq!(category_of("any alarm clock"), Some("alarm clock"));
        assert_eq!(category_of("the red mug"), None);
        assert_eq!(category_of("a"), None);
        let mut g = graph();
        g.objects
            .push(node(4, "mug", Some(0), Some(vec![1.0, 0.0])));
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .find(&GoalInput::Text("a mug".into()))
            .expect("looks up");
        // The reference is "mug", not the first-ranked instance: the red mug and the plain
        // one score alike, and both are candidates.
        assert_eq!(t.reference, FakeEncoder.encode("mug").expect("encodes"));
        assert!(matches!(t.object_id, Some(1 | 4)), "{:?}", t.object_id);
        let ids: Vec<u32> = lookup
            .candidates(&t, 0.5)
            .iter()
            .map(|c| c.object)
            .collect();
        assert!(
            ids.contains(&1) && ids.contains(&4) && !ids.contains(&3),
            "{ids:?}"
        );
        // "the red mug" keeps the red mug's own feature.
        let t = lookup
            .find(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!(t.object_id, Some(1));
        assert_ne!(t.reference, FakeEncoder.encode("mug").expect("encodes"));
    }

    #[test]
    fn image_goals_go_by_clip_or_by_captions() {
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .find(&GoalInput::ImageClip(vec![0.1, 1.0]))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(3), LookupPath::Clip));
        let t = lookup
            .find(&GoalInput::ImageCaptions(vec![
                "book".into(),
                "red book".into(),
            ]))
            .expect("looks up");
        assert_eq!((t.object_id, t.path), (Some(3), LookupPath::Captions));
    }

    #[test]
    fn a_goal_that_matches_nothing_keeps_its_own_feature_and_has_no_candidates() {
        let g = Crsg::new("empty");
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .find(&GoalInput::Text("red mug".into()))
            .expect("looks up");
        assert_eq!(t.object_id, None);
        assert_eq!(t.reference, FakeEncoder.encode("red mug").expect("encodes"));
        assert!(lookup.candidates(&t, 0.5).is_empty());
    }

    #[test]
    fn a_weak_best_match_is_not_the_target() {
        // "giraffe" is none of the fake encoder's words: similar to nothing in the graph.
        let g = graph();
        let lookup = TargetLookup::new(&g, &FakeEncoder, &QueryConfig::default(), 0.45);
        let t = lookup
            .find(&GoalInput::Text("giraffe".into()))
            .expect("looks up");
        assert!(!t.hits.is_empty(), "the query still ranks everything");
        assert_eq!(t.object_id, None);
        assert!(lookup.candidates(&t, 0.5).is_empty());
    }

    /// A scan's graph: table 0 holds a red mug (1), the "book" shelf 5 another red mug (6).
    fn two_mugs() -> Crsg {
        let mut g = Crsg::new("test");
        let mug = |id: u32, carrier: u32, x: f32| {
            let mut n = node(id, "red mug", Some(carrier), None);
            n.bbox =
                oon_geom::Obb::upright(glam::Vec3::new(x, 0.0, 0.8), glam::Vec3::splat(0.1), 0.0);
            n.captions.push(oon_mapping::CaptionCount {
                text: "mug".to_owned(),
                count: 2,
            });
            n
        };
        g.objects = vec![
            node(0, "table", None, None),
            node(5, "book", None, None),
            mug(1, 0, 0.0),
            mug(6, 5, 5.0),
        ];
        g
    }

    fn others(g: &Crsg, goal: &str, target: Option<(u32, glam::Vec3)>) -> OthersOfKind {
        let input = GoalInput::Text(goal.to_owned());
        let q = QueryConfig::default();
        let words = GoalWords::new(&input, goal, &FakeEncoder, &q.relation_words).expect("words");
        OthersOfKind::new(
            &input,
            &words,
            target,
            g,
            &FakeEncoder,
            &q,
            &oon_config::NavConfig::default(),
            3,
        )
        .expect("others")
    }

    #[test]
    fn a_relational_goal_knows_the_other_objects_of_its_kind_by_their_scan_places() {
        let g = two_mugs();
        // "the mug on the table": the mug on the shelf is another one; the table's is not.
        let o = others(&g, "the mug on the table", None);
        let ids: Vec<u32> = o.others.iter().map(|x| x.0).collect();
        assert_eq!(ids, [6]);
        assert!(o.at_other_place(glam::Vec3::new(5.1, 0.1, 0.8)));
        assert!(!o.at_other_place(glam::Vec3::new(0.0, 0.0, 0.8)));
        assert!(!o.at_other_place(glam::Vec3::new(5.5, 0.0, 0.8)));
        assert_eq!(o.colours.len(), 1, "its colour word, red");
        // The lookup's O_target (at the shelf's place) is never another.
        assert!(
            others(&g, "the mug on the book", None)
                .others
                .iter()
                .any(|x| x.0 == 1)
        );
        let at_shelf = Some((6, glam::Vec3::new(5.0, 0.0, 0.8)));
        assert!(
            others(&g, "the mug on the table", at_shelf)
                .others
                .is_empty()
        );
        // A mug captioned only with its colour ("red mug" is 0.71 from "mug") is of the kind.
        let mut g3 = g.clone();
        let mut red = node(7, "red mug", Some(5), None);
        red.bbox =
            oon_geom::Obb::upright(glam::Vec3::new(6.0, 0.0, 0.8), glam::Vec3::splat(0.1), 0.0);
        g3.objects.push(red);
        let ids: Vec<u32> = others(&g3, "the mug on the table", None)
            .others
            .iter()
            .map(|x| x.0)
            .collect();
        assert_eq!(ids, [6, 7]);
        // Not relational: a category goal, a goal without a relation.
        for goal in ["a mug on the table", "the red mug", "mug"] {
            assert!(others(&g, goal, None).others.is_empty(), "{goal}");
            assert!(!is_relational(
                &GoalInput::Text(goal.into()),
                &QueryConfig::default().relation_words
            ));
        }
        assert!(is_relational(
            &GoalInput::Text("the mug on the table".into()),
            &QueryConfig::default().relation_words
        ));
    }

    fn scan_node(g: &Crsg, goal: &str, ranked: &[u32]) -> Option<u32> {
        let input = GoalInput::Text(goal.to_owned());
        let q = QueryConfig::default();
        let words = GoalWords::new(&input, goal, &FakeEncoder, &q.relation_words).expect("words");
        relational_node(
            &input,
            &words,
            ranked,
            g,
            &FakeEncoder,
            &q,
            &oon_config::NavConfig::default(),
            3,
        )
        .expect("node")
    }

    #[test]
    fn a_relational_goals_scan_node_is_the_one_of_its_kind_at_its_place() {
        let g = two_mugs();
        // The lookup ranked the shelf's mug first: the table's is the one the goal names.
        assert_eq!(scan_node(&g, "the mug on the table", &[6, 1]), Some(1));
        assert_eq!(scan_node(&g, "the mug on the table", &[]), Some(1));
        assert_eq!(scan_node(&g, "the mug on the book", &[1, 6]), Some(6));
        // The table's mug not in the scan: the lookup's best match elsewhere is not it.
        let mut g2 = g.clone();
        g2.objects.retain(|o| o.id != 1);
        assert_eq!(scan_node(&g2, "the mug on the table", &[6]), None);
        // Nor is a best match of another kind at the place.
        g2.objects.push(node(3, "book", Some(0), None));
        assert_eq!(scan_node(&g2, "the mug on the table", &[3, 6]), None);
        // Not relational: no node.
        assert_eq!(scan_node(&g, "the red mug", &[1]), None);
    }
}
