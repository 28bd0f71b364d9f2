//! Object queries for the paper's offline query experiment (Sec. IV-B, Table I): what a user
//! asks of a map made from a scan, of four kinds — semantic ("a mug"), instance ("the black
//! mug"), relational ("the mug on the dining table") and requirement-driven ("something to
//! drink from") — each with the scene objects that answer it rightly.
//!
//! Queries describe the scene as it was scanned (the map's scene), name only objects the
//! caller says the map has, and follow from the scene, the list and the seed.

use std::collections::{BTreeMap, BTreeSet};

use oon_core::names::type_phrase;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::Scene;
use crate::tasks::{relational_goal, text_goal};

/// What a query asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QueryKind {
    /// A category: "a mug". Any instance of it answers.
    Semantic,
    /// One instance by its attributes: "the black mug".
    Instance,
    /// One instance by its carrier or room: "the mug on the dining table".
    Relational,
    /// A need: "something to drink from". Any instance of a fitting category answers.
    Requirement,
}

impl QueryKind {
    /// All kinds, in table order.
    pub const ALL: [QueryKind; 4] = [
        QueryKind::Semantic,
        QueryKind::Instance,
        QueryKind::Relational,
        QueryKind::Requirement,
    ];

    /// The kind's name as in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            QueryKind::Semantic => "semantic",
            QueryKind::Instance => "instance",
            QueryKind::Relational => "relational",
            QueryKind::Requirement => "requirement",
        }
    }
}

/// One query and its right answers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ObjectQuery {
    /// What the user says.
    pub text: String,
    /// Its kind.
    pub kind: QueryKind,
    /// The scene objects that answer it rightly (ids), sorted.
    pub accepted: Vec<String>,
}

/// Needs and the categories (ProcTHOR object types) that meet them.
pub const REQUIREMENTS: &[(&str, &[&str])] = &[
    ("something to drink from", &["Mug", "Cup"]),
    ("something to read", &["Book", "Newspaper"]),
    (
        "something to eat",
        &["Apple", "Bread", "Egg", "Potato", "Tomato", "Lettuce"],
    ),
    ("something to cut food with", &["Knife", "ButterKnife"]),
    ("something that tells the time", &["AlarmClock", "Watch"]),
    ("something to call someone with", &["CellPhone"]),
    ("something to write with", &["Pen", "Pencil"]),
    ("something to change the TV channel", &["RemoteControl"]),
    ("something to dry my hands with", &["Towel", "HandTowel"]),
    (
        "something to wash my hands with",
        &["SoapBar", "SoapBottle"],
    ),
    ("something to cook in", &["Pan", "Pot"]),
    ("something to serve soup in", &["Bowl"]),
    ("something to eat soup with", &["Spoon", "Ladle"]),
    ("something to serve food on", &["Plate"]),
    (
        "something to play with",
        &["TeddyBear", "BasketBall", "BaseballBat", "TennisRacket"],
    ),
    ("something to work on", &["Laptop"]),
    ("something to rest my head on", &["Pillow"]),
    ("something to put flowers in", &["Vase"]),
    ("something to light a dark room", &["Candle"]),
    (
        "something to clean with",
        &["DishSponge", "Cloth", "SprayBottle"],
    ),
    ("something to pay with", &["CreditCard"]),
    ("something to open the door with", &["KeyChain"]),
    ("something to boil water in", &["Kettle"]),
    (
        "something to wipe my nose with",
        &["TissueBox", "ToiletPaper"],
    ),
];

/// Up to `per_kind` queries of each kind about the objects `mapped` (scene ids the map has),
/// chosen with `seed`: semantic queries for categories the map has, instance and relational
/// ones for objects a description names uniquely in the scene (objects of a category with
/// others of it in the scene first: they are what tells methods apart), requirement queries
/// for needs a mapped object meets. Only objects a person would pick up are asked about.
pub fn object_queries(
    scene: &Scene,
    mapped: &BTreeSet<String>,
    per_kind: usize,
    seed: u64,
) -> Vec<ObjectQuery> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let objects: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| o.pickupable && mapped.contains(&o.id))
        .collect();
    let mut by_type: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for o in &objects {
        by_type
            .entry(o.object_type.as_str())
            .or_default()
            .push(o.id.clone());
    }
    let mut out = Vec::new();
    // Semantic: a category.
    let mut types: Vec<(&str, Vec<String>)> = by_type.clone().into_iter().collect();
    types.shuffle(&mut rng);
    out.extend(types.into_iter().take(per_kind).map(|(t, mut ids)| {
        ids.sort();
        ObjectQuery {
            text: with_article(&type_phrase(t)),
            kind: QueryKind::Semantic,
            accepted: ids,
        }
    }));
    // Instance and relational: one object, named uniquely; those with lookalikes first.
    let mut shuffled = objects.clone();
    shuffled.shuffle(&mut rng);
    shuffled.sort_by_key(|o| by_type.get(o.object_type.as_str()).map_or(0, Vec::len) < 2);
    let one = |kind: QueryKind, describe: &dyn Fn(&crate::SceneObject) -> Option<String>| {
        let mut texts = BTreeSet::new();
        shuffled
            .iter()
            .filter_map(|o| describe(o).map(|text| (text, o.id.clone())))
            .filter(|(text, _)| texts.insert(text.clone()))
            .take(per_kind)
            .map(|(text, id)| ObjectQuery {
                text,
                kind,
                accepted: vec![id],
            })
            .collect::<Vec<_>>()
    };
    out.extend(one(QueryKind::Instance, &|o| text_goal(scene, o)));
    out.extend(one(QueryKind::Relational, &|o| {
        relational_goal(scene, o, true)
    }));
    // Requirement: a need some mapped object meets.
    let mut needs: Vec<(&str, Vec<String>)> = REQUIREMENTS
        .iter()
        .filter_map(|(need, fits)| {
            let mut ids: Vec<String> = fits
                .iter()
                .filter_map(|t| by_type.get(t))
                .flatten()
                .cloned()
                .collect();
            ids.sort();
            (!ids.is_empty()).then_some((*need, ids))
        })
        .collect();
    needs.shuffle(&mut rng);
    out.extend(
        needs
            .into_iter()
            .take(per_kind)
            .map(|(need, accepted)| ObjectQuery {
                text: need.to_owned(),
                kind: QueryKind::Requirement,
                accepted,
            }),
    );
    out
}

/// "mug" → "a mug", "apple" → "an apple".
fn with_article(noun: &str) -> String {
    if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        format!("an {noun}")
    } else {
        format!("a {noun}")
    }
}
