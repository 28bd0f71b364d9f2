//! Task sequences: 4–5 goals, category goals naming their target's category and instance
//! goals of three kinds naming their targets uniquely, distractors present, targets moved,
//! image goals that show the target at the picture's centre, text goals in the imported ProcTHOR house, and
//! determinism. Needs
//! ProcTHOR's databases: `scripts/fetch-assets.sh`.

mod common;

use std::collections::BTreeSet;

use common::{house, priors};
use oon_config::Config;
use oon_core::names::type_phrase;
use oon_sim::attributes::{colour_name, material_adjective};
use oon_sim::procthor::import_house;
use oon_sim::{GoalKind, NavGrid, Scene, SceneObject, TaskGenerator, TaskSequence};

fn sequence(scene: &Scene, seed: u64) -> TaskSequence {
    let cfg = Config::default();
    let nav = NavGrid::from_scene(scene, cfg.grid.cell_m, cfg.robot.radius_m);
    TaskGenerator::new(&cfg.tasks, &cfg.robot, priors())
        .generate(scene, &nav, seed)
        .expect("a sequence")
}

/// Goal `i`'s picture (an image goal's): how many of its pixels show the target, and whether
/// its centre pixel does.
fn goal_picture(seq: &TaskSequence, i: usize, cfg: &Config) -> (usize, bool) {
    let frame = seq.goal_image(i, &cfg.robot).expect("renders");
    let idx = seq
        .scanned()
        .objects
        .iter()
        .position(|o| o.id == seq.goals[i].target_id)
        .expect("target") as u32
        + 1;
    let (w, h) = (frame.rgbd.intrinsics.width, frame.rgbd.intrinsics.height);
    let centre = (h / 2 * w + w / 2) as usize;
    (
        frame.instance.iter().filter(|&&x| x == idx).count(),
        frame.instance.get(centre) == Some(&idx),
    )
}

/// Every phrase a person could use for `o` in `scene`, built independently of the generator.
fn phrases(scene: &Scene, o: &SceneObject) -> BTreeSet<String> {
    let noun = type_phrase(&o.object_type);
    let mut out = BTreeSet::new();
    let c = o.color_rgb.map(colour_name);
    let m = o.materials.iter().find_map(|m| material_adjective(m));
    for words in [[c, None], [None, m], [c, m]] {
        let words: Vec<&str> = words.into_iter().flatten().collect();
        if !words.is_empty() {
            out.insert(format!("the {} {noun}", words.join(" ")));
        }
    }
    if let Some(p) = o.parent.as_deref().and_then(|p| scene.object(p)) {
        for prep in ["on", "in"] {
            out.insert(format!(
                "the {noun} {prep} the {}",
                type_phrase(&p.object_type)
            ));
        }
    }
    let room = o
        .room
        .as_deref()
        .and_then(|id| scene.rooms.iter().find(|r| r.id == id))
        .or_else(|| scene.room_at(o.bbox.center.truncate()));
    if let Some(r) = room {
        out.insert(format!("the {noun} in the {}", type_phrase(&r.room_type)));
    }
    out
}

fn procthor() -> Scene {
    import_house(
        &oon_config::data_dir().join("procthor-houses/procthor_train_1.json"),
        &priors().assets,
    )
    .expect("imports")
}

#[test]
fn sequences_have_unique_goals_of_every_kind_with_distractors_and_moved_targets() {
    let cfg = Config::default();
    let mut scenes: Vec<Scene> = (0..5).map(|s| house(s, Some(6))).collect();
    scenes.push(procthor());
    let mut kinds = BTreeSet::new();
    let (mut goals, mut with_distractors, mut moved) = (0, 0, 0);
    for (si, scene) in scenes.iter().enumerate() {
        for seed in 0..3 {
            let seq = sequence(scene, seed);
            assert!(
                (4..=5).contains(&seq.goals.len()),
                "{} goals",
                seq.goals.len()
            );
            let scanned = seq.scanned();
            for (i, g) in seq.goals.iter().enumerate() {
                goals += 1;
                kinds.insert(format!("{:?}", g.kind));
                assert_eq!(g.kind == GoalKind::Image, g.image_view.is_some());
                assert_eq!(g.kind == GoalKind::Image, g.text.is_none());
                if g.kind == GoalKind::Category {
                    let t = scanned.object(&g.target_id).expect("target");
                    let noun = type_phrase(&t.object_type);
                    assert!(
                        [format!("a {noun}"), format!("an {noun}")]
                            .contains(g.text.as_ref().expect("a category goal has text")),
                        "{:?} for a {noun}",
                        g.text
                    );
                } else if let Some(text) = &g.text {
                    let matching: Vec<&str> = scanned
                        .objects
                        .iter()
                        .filter(|o| phrases(scanned, o).contains(text))
                        .map(|o| o.id.as_str())
                        .collect();
                    assert_eq!(
                        matching,
                        vec![g.target_id.as_str()],
                        "scene {si} seed {seed}: {text:?} must name only its target"
                    );
                }
                if let Some(v) = g.image_view {
                    // No twin (its kind, its colour) rests on the same kind of furniture:
                    // the picture tells the target apart.
                    let t = scanned.object(&g.target_id).expect("target");
                    let looks = |o: &SceneObject| {
                        let on = o.parent.as_deref().and_then(|p| scanned.object(p));
                        (
                            o.object_type.clone(),
                            o.color_rgb.map(colour_name),
                            on.map(|c| c.object_type.clone()),
                        )
                    };
                    let twins = scanned
                        .objects
                        .iter()
                        .filter(|o| o.id != t.id && looks(o) == looks(t))
                        .count();
                    assert_eq!(twins, 0, "scene {si} seed {seed}: goal {i}'s picture");
                    assert!(v.target_pixels >= cfg.tasks.image_view_min_pixels, "{v:?}");
                    let (seen, centre) = goal_picture(&seq, i, &cfg);
                    assert_eq!(seen, v.target_pixels);
                    // The picture is aimed at the target and shows it at its centre (not an
                    // object in front of it, which the goal would then be read as).
                    assert!(centre, "scene {si} seed {seed}: goal {i}'s picture centre");
                }
                let now = seq.scene_at(i).expect("scene at goal");
                let t = now.object(&g.target_id).expect("target still there");
                assert!(t.parent.is_some(), "the target is carried");
                for d in &g.distractor_ids {
                    assert_eq!(
                        now.object(d).expect("distractor").object_type,
                        t.object_type
                    );
                }
                with_distractors += usize::from(!g.distractor_ids.is_empty());
                let moved_now = seq.goals[..=i]
                    .iter()
                    .flat_map(|g| &g.changes_before)
                    .any(|c| c.object_id == g.target_id && c.from.is_some());
                moved += usize::from(moved_now);
            }
        }
    }
    assert_eq!(kinds.len(), 4, "{kinds:?}");
    assert!(
        with_distractors * 2 >= goals,
        "{with_distractors} of {goals} with distractors"
    );
    assert!(moved * 10 >= goals * 9, "{moved} of {goals} targets moved");
}

#[test]
fn same_seed_same_sequence() {
    let s = house(3, Some(5));
    let json = |seq: &TaskSequence| serde_json::to_string(seq).expect("serialises");
    assert_eq!(json(&sequence(&s, 11)), json(&sequence(&s, 11)));
    assert_ne!(json(&sequence(&s, 11)), json(&sequence(&s, 12)));
    let a = sequence(&s, 11);
    let b = sequence(&s, 11);
    for i in 0..a.goals.len() {
        assert_eq!(a.scene_at(i), b.scene_at(i));
    }
}

#[test]
fn the_imported_procthor_house_has_text_goals_and_goal_kinds_round_trip() {
    let scene = procthor();
    let text_goals = (0..4)
        .flat_map(|seed| sequence(&scene, seed).goals)
        .filter(|g| g.kind == GoalKind::Text)
        .count();
    assert!(text_goals >= 1, "no text goal in four ProcTHOR sequences");
    for kind in GoalKind::ALL {
        let json = serde_json::to_string(&kind).expect("serialises");
        assert_eq!(json, format!("\"{}\"", kind.name()));
        let back: GoalKind = serde_json::from_str(&json).expect("parses");
        assert_eq!(back, kind);
    }
    assert_eq!(GoalKind::Category.level(), oon_sim::GoalLevel::Category);
    assert_eq!(GoalKind::Relational.level(), oon_sim::GoalLevel::Instance);
}

#[test]
fn no_sequence_starts_with_its_first_goal_already_met() {
    let cfg = Config::default();
    let radius = cfg.tasks.success_radius_m;
    let mut checked = 0;
    for house_seed in 0..6 {
        let scene = house(house_seed, None);
        for seed in 0..25 {
            let seq = sequence(&scene, seed);
            let g = &seq.goals[0];
            let now = seq.scene_at(0).expect("scene at goal 1");
            let target_type = &seq
                .scanned()
                .object(&g.target_id)
                .expect("target")
                .object_type;
            // What the success test would accept, written out: the target, or for a category
            // goal any object of the target's type.
            let met = now.objects.iter().any(|o| {
                let counted = o.id == g.target_id
                    || (g.kind == GoalKind::Category && &o.object_type == target_type);
                counted && NavGrid::footprint_distance(&o.bbox, seq.start_in_world) <= radius
            });
            assert!(
                !met,
                "house {house_seed} seed {seed}: {:?} is met at the start",
                g.label
            );
            assert!(!seq.met_at_start(0, radius));
            checked += 1;
        }
    }
    assert_eq!(checked, 150);
}

#[test]
fn a_goal_picture_shows_what_its_target_rests_on() {
    // A synthetic 4 × 5 picture: the target in rows 0–1 of columns 1–2, a table under it in
    // rows 3–4 (a gap row between), something else beside it.
    let det = |mask: Vec<u32>, caption: &str| oon_mapping::Detection {
        mask,
        captions: vec![caption.to_owned()],
        confidence: 1.0,
        source_id: None,
    };
    let picture = oon_sim::GoalPicture {
        width: 4,
        height: 5,
        rgb: vec![[0, 0, 0]; 20],
        detections: vec![
            det(vec![12, 13, 16, 17], "table"),
            det(vec![5, 6, 9, 10], "mug"),
            det(vec![3, 7, 11], "vase"),
        ],
        background: Vec::new(),
    };
    assert_eq!(
        picture.target_detection().map(|d| d.captions[0].as_str()),
        Some("mug")
    );
    assert_eq!(
        picture.support_detection().map(|d| d.captions[0].as_str()),
        Some("table")
    );
    let floating = oon_sim::GoalPicture {
        detections: picture.detections[1..].to_vec(),
        ..picture.clone()
    };
    assert!(
        floating.support_detection().is_none(),
        "nothing below the mug"
    );
    // A close-up's table covers too much of the picture to be the target (the segmenter's
    // background): it is still what the mug rests on, and never the target.
    let close_up = oon_sim::GoalPicture {
        detections: picture.detections[1..].to_vec(),
        background: picture.detections[..1].to_vec(),
        ..picture.clone()
    };
    assert_eq!(
        close_up.support_detection().map(|d| d.captions[0].as_str()),
        Some("table")
    );
    let only_background = oon_sim::GoalPicture {
        detections: Vec::new(),
        ..close_up.clone()
    };
    assert!(only_background.target_detection().is_none());
    // In a generated house, with perfect perception, the picture's support is the target's
    // carrier as scanned whenever there is one.
    let scene = house(1, None);
    let mut cfg = Config::default();
    cfg.perception.perfect = true;
    let (mut hits, mut total, mut with_carrier) = (0, 0, 0);
    for seed in 1..=8 {
        let seq = sequence(&scene, seed);
        for (i, g) in seq.goals.iter().enumerate() {
            if g.kind != GoalKind::Image {
                continue;
            }
            let p = seq
                .goal_picture(i, &cfg.robot, &cfg.perception)
                .expect("a picture");
            let carrier = seq
                .scanned()
                .object(&g.target_id)
                .and_then(|o| o.parent.clone());
            if carrier.is_some() {
                with_carrier += 1;
            }
            if let Some(support) = p.support_detection() {
                total += 1;
                if support.source_id == carrier {
                    hits += 1;
                }
            }
        }
    }
    // Every picture of a carried target shows its carrier (from close up, as background).
    assert!(total >= 3 && hits == total, "{hits} of {total}");
    assert!(
        with_carrier > 0 && total == with_carrier,
        "{total} of {with_carrier}"
    );
}

#[test]
fn every_image_goal_shows_its_target_at_the_pictures_centre() {
    // Houses of every size: in a bigger one the view that sees most of a target can have
    // another object in front of its centre (a laptop before a pillow).
    let cfg = Config::default();
    let mut pictures = 0;
    for h in 1..=6 {
        let scene = house(h, None);
        for seed in 1..=2 {
            let seq = sequence(&scene, seed);
            for (i, g) in seq.goals.iter().enumerate() {
                if g.image_view.is_none() {
                    continue;
                }
                let (_, centre) = goal_picture(&seq, i, &cfg);
                assert!(centre, "house {h} seed {seed}: goal {i}'s picture centre");
                pictures += 1;
            }
        }
    }
    assert!(pictures >= 6, "{pictures} image goals");
}
