//! The carrier-choice job measured on a labelled set the offline prior has not seen: the 195
//! hand-made AI2-THOR scenes of ProcTHOR's `ai2thor-object-metadata.json`. For every
//! pickupable object resting in a receptacle (its `parentReceptacles`), the question is which
//! of the receptacle types present in that scene holds it; a backend ranks them. Top-1 and
//! top-3 accuracy come with the chance level of the same questions, and the latency per
//! question.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use oon_config::files::FileError;
use oon_core::{Commonsense, CommonsenseError, names::type_phrase};
use serde::{Deserialize, Serialize};

#[derive(Deserialize)]
struct MetaObject {
    #[serde(rename = "objectType")]
    object_type: String,
    #[serde(rename = "objectId")]
    object_id: String,
    #[serde(rename = "parentReceptacles", default)]
    parent_receptacles: Option<Vec<String>>,
    #[serde(default)]
    receptacle: bool,
    #[serde(default)]
    pickupable: bool,
}

/// One question: which of `options` (receptacle types) holds `object` (a type).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarrierQuestion {
    /// The scene group and index, e.g. `kitchens/3`.
    pub scene: String,
    /// The object's type, in words ("soap bottle").
    pub object: String,
    /// The receptacle types of the scene, in words, sorted.
    pub options: Vec<String>,
    /// Index of the right one in `options`.
    pub answer: usize,
    /// The scene's room type (`kitchen`, `living_room`, `bedroom`, `bathroom`: its group's),
    /// none for RoboTHOR's apartments of several rooms.
    pub room: Option<String>,
}

/// The room type of an AI2-THOR scene group: `kitchens` → `kitchen`, none for `robothor`.
fn group_room(group: &str) -> Option<String> {
    match group {
        "kitchens" | "living_rooms" | "bedrooms" | "bathrooms" => {
            Some(group.trim_end_matches('s').to_owned())
        }
        _ => None,
    }
}

/// The questions of `ai2thor-object-metadata.json` (scene groups in name order, objects in
/// scene order; an object in several receptacles counts its first).
pub fn load_questions(file: &Path) -> Result<Vec<CarrierQuestion>, FileError> {
    let groups: BTreeMap<String, Vec<Vec<MetaObject>>> = oon_config::files::read_json(file)?;
    let mut out = Vec::new();
    for (group, scenes) in &groups {
        for (si, scene) in scenes.iter().enumerate() {
            let by_id: BTreeMap<&str, &MetaObject> =
                scene.iter().map(|o| (o.object_id.as_str(), o)).collect();
            let mut options: Vec<String> = scene
                .iter()
                .filter(|o| o.receptacle)
                .map(|o| type_phrase(&o.object_type))
                .collect();
            options.sort();
            options.dedup();
            if options.len() < 2 {
                continue;
            }
            for o in scene.iter().filter(|o| o.pickupable) {
                let Some(parent) = o
                    .parent_receptacles
                    .as_ref()
                    .and_then(|p| p.first())
                    .and_then(|id| by_id.get(id.as_str()))
                else {
                    continue;
                };
                let want = type_phrase(&parent.object_type);
                if let Some(answer) = options.iter().position(|x| *x == want) {
                    out.push(CarrierQuestion {
                        scene: format!("{group}/{si}"),
                        object: type_phrase(&o.object_type),
                        options: options.clone(),
                        answer,
                        room: group_room(group),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// How a backend did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommonsenseScore {
    /// The backend's name.
    pub backend: String,
    /// Questions asked.
    pub questions: usize,
    /// Share answered right at rank 1.
    pub top1: f32,
    /// Share with the right one in the top 3.
    pub top3: f32,
    /// Chance level of top-1 (mean of 1 / options).
    pub chance_top1: f32,
    /// Chance level of top-3.
    pub chance_top3: f32,
    /// Mean latency per question, milliseconds.
    pub latency_ms_mean: f32,
    /// Median latency, milliseconds.
    pub latency_ms_median: f32,
}

/// Ranks every question with `backend` (ties to the lower index) and scores it; with
/// `rooms`, telling the backend each scene's room type (its name then ends `+rooms`).
pub fn score_backend(
    backend: &dyn Commonsense,
    questions: &[CarrierQuestion],
    rooms: bool,
    progress: &dyn Fn(usize),
) -> Result<CommonsenseScore, CommonsenseError> {
    let (mut top1, mut top3, mut chance1, mut chance3) = (0usize, 0usize, 0f64, 0f64);
    let mut latencies = Vec::with_capacity(questions.len());
    for (k, q) in questions.iter().enumerate() {
        let options: Vec<Vec<String>> = q.options.iter().map(|o| vec![o.clone()]).collect();
        let t0 = Instant::now();
        let room = q.room.as_deref().filter(|_| rooms);
        let scores = backend.rank_carriers_in_room(&q.object, &options, room)?;
        latencies.push(t0.elapsed().as_secs_f32() * 1000.0);
        let mut order: Vec<usize> = (0..options.len()).collect();
        order.sort_by(|&a, &b| {
            let (x, y) = (scores.get(a).copied(), scores.get(b).copied());
            y.unwrap_or(f32::NEG_INFINITY)
                .total_cmp(&x.unwrap_or(f32::NEG_INFINITY))
                .then(a.cmp(&b))
        });
        let rank = order
            .iter()
            .position(|&i| i == q.answer)
            .unwrap_or(usize::MAX);
        top1 += usize::from(rank == 0);
        top3 += usize::from(rank < 3);
        let n = options.len() as f64;
        chance1 += 1.0 / n;
        chance3 += n.min(3.0) / n;
        progress(k + 1);
    }
    let n = questions.len().max(1) as f64;
    let mut sorted = latencies.clone();
    sorted.sort_by(f32::total_cmp);
    Ok(CommonsenseScore {
        backend: if rooms {
            format!("{}+rooms", backend.name())
        } else {
            backend.name().to_owned()
        },
        questions: questions.len(),
        top1: (top1 as f64 / n) as f32,
        top3: (top3 as f64 / n) as f32,
        chance_top1: (chance1 / n) as f32,
        chance_top3: (chance3 / n) as f32,
        latency_ms_mean: latencies.iter().sum::<f32>() / latencies.len().max(1) as f32,
        latency_ms_median: crate::map_eval::median(&sorted),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn questions_come_from_parent_receptacles_among_the_scene_receptacle_types() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("meta.json");
        let doc = serde_json::json!({
            "kitchens": [[
                {"objectType": "CounterTop", "objectId": "c1", "receptacle": true, "pickupable": false},
                {"objectType": "CounterTop", "objectId": "c2", "receptacle": true, "pickupable": false},
                {"objectType": "Fridge", "objectId": "f", "receptacle": true, "pickupable": false},
                {"objectType": "Apple", "objectId": "a", "parentReceptacles": ["f"], "pickupable": true},
                {"objectType": "Mug", "objectId": "m", "parentReceptacles": ["c2", "f"], "pickupable": true},
                {"objectType": "Bread", "objectId": "b", "parentReceptacles": null, "pickupable": true}
            ]],
            "robothor": [[
                {"objectType": "Sofa", "objectId": "s", "receptacle": true},
                {"objectType": "Vase", "objectId": "v", "parentReceptacles": ["s"], "pickupable": true}
            ]]
        });
        std::fs::write(&file, doc.to_string()).expect("writes");
        let q = load_questions(&file).expect("loads");
        assert_eq!(
            q.len(),
            2,
            "one-receptacle scenes and loose objects ask nothing"
        );
        assert_eq!(q[0].object, "apple");
        assert_eq!(q[0].options, ["counter top", "fridge"]);
        assert_eq!(q[0].answer, 1);
        assert_eq!((q[1].object.as_str(), q[1].answer), ("mug", 0));
        assert_eq!(q[0].room.as_deref(), Some("kitchen"));
        std::fs::write(&file, b"{\"kitchens\": [[{\"objectType\": 3}]]}").expect("writes");
        let e = load_questions(&file).expect_err("bad file");
        assert!(e.to_string().contains("meta.json"), "{e}");
    }
}
