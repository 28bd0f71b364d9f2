//! People move the objects (`tasks.move_policy = "people"`): destinations follow the Housekeep
//! study's votes, never where most people said an object would not be, and the file is read
//! by the simulator alone. Needs ProcTHOR's databases (`scripts/fetch-assets.sh`) and the
//! shared data's `housekeep-placements/placements.csv`.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{house, priors};
use oon_sim::people::{OBJECT_NAMES, RECEPTACLE_NAMES, ROOM_NAMES};
use oon_sim::{Dynamics, MovePolicy, PeoplePlacements, Scene, SceneObject};

/// The CSV read here by hand, independently of the simulator's reader: (object, room,
/// receptacle) → (correct, misplaced, implausible).
fn raw_votes() -> BTreeMap<(String, String, String), [u32; 3]> {
    let text = std::fs::read_to_string(PeoplePlacements::default_path()).expect("placements.csv");
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let n = |k: usize| f[k].parse::<u32>().expect("count");
            (
                (f[0].to_owned(), f[1].to_owned(), f[2].to_owned()),
                [n(3), n(4), n(5)],
            )
        })
        .collect()
}

fn name(table: &[(&str, &'static str)], t: &str) -> Option<&'static str> {
    table.iter().find(|(p, _)| *p == t).map(|(_, h)| *h)
}

fn room_type<'s>(s: &'s Scene, o: &SceneObject) -> Option<&'s str> {
    o.room
        .as_deref()
        .and_then(|id| s.rooms.iter().find(|r| r.id == id))
        .or_else(|| s.room_at(o.bbox.center.truncate()))
        .map(|r| r.room_type.as_str())
}

/// The (room type, carrier type) an object sits on.
fn kind_of(s: &Scene, id: &str) -> (Option<String>, String) {
    let o = s.object(id).expect("object");
    let c = s
        .object(o.parent.as_deref().expect("carried"))
        .expect("carrier");
    (room_type(s, c).map(str::to_owned), c.object_type.clone())
}

#[test]
fn no_object_lands_where_most_people_said_implausible() {
    let raw = raw_votes();
    let dynamics = Dynamics::new(priors());
    let mut moves = 0;
    let mut judged_by_file = 0;
    'houses: for seed in 31..=60 {
        let mut s = house(seed, Some(8));
        for round in 0..40 {
            let log = dynamics.move_items(
                &mut s,
                3,
                MovePolicy::People,
                &mut Dynamics::rng(seed, round),
            );
            for c in &log {
                let object_type = s.object(&c.object_id).expect("moved").object_type.clone();
                let (room, carrier) = kind_of(&s, &c.object_id);
                let receptacle = name(RECEPTACLE_NAMES, &carrier).unwrap_or_else(|| {
                    panic!("{carrier} has no Housekeep name: never a destination")
                });
                if let (Some(o), Some(r)) = (
                    name(OBJECT_NAMES, &object_type),
                    room.as_deref().and_then(|r| name(ROOM_NAMES, r)),
                ) {
                    let v = raw
                        .get(&(o.to_owned(), r.to_owned(), receptacle.to_owned()))
                        .unwrap_or_else(|| panic!("({o}, {r}, {receptacle}) is not in the file"));
                    assert!(v[2] < 7, "{object_type} on {carrier} in {r}: {v:?}");
                    assert!(
                        v[2] <= 5,
                        "most said implausible: {object_type} on {carrier} in {r}: {v:?}"
                    );
                    judged_by_file += 1;
                } else {
                    let j = priors()
                        .people
                        .as_ref()
                        .expect("placements")
                        .judgement(&object_type, room.as_deref(), &carrier)
                        .expect("a destination has a judgement");
                    assert!(j.implausible <= 5.0, "{object_type} on {carrier}: {j:?}");
                }
                moves += 1;
                if moves >= 1500 {
                    break 'houses;
                }
            }
        }
    }
    eprintln!("{moves} moves, {judged_by_file} judged by the file's own rows");
    assert!(moves >= 1000, "only {moves} moves");
    assert!(
        judged_by_file >= 500,
        "only {judged_by_file} of {moves} moves by the file's own rows"
    );
}

/// Where `object_id` of `scene` goes over `trials` seeded moves, by (room type, carrier
/// type), as shares.
fn destinations(
    scene: &Scene,
    object_id: &str,
    policy: MovePolicy,
    trials: u64,
) -> BTreeMap<(Option<String>, String), f64> {
    let dynamics = Dynamics::new(priors());
    let mut n: BTreeMap<(Option<String>, String), f64> = BTreeMap::new();
    let mut moved = 0.0;
    for t in 0..trials {
        let mut s = scene.clone();
        if dynamics
            .move_item(&mut s, object_id, policy, &mut Dynamics::rng(1000 + t, 0))
            .is_some()
        {
            *n.entry(kind_of(&s, object_id)).or_default() += 1.0;
            moved += 1.0;
        }
    }
    n.values_mut().for_each(|v| *v /= moved);
    n
}

/// What people's votes say: the carriers a move may choose (floor-standing receptacles other
/// than the current one, as the simulator picks them), grouped by kind, each kind weighted
/// by its plausible votes, as shares.
fn expected(scene: &Scene, object_id: &str) -> BTreeMap<(Option<String>, String), f64> {
    let people = priors().people.as_ref().expect("placements");
    let o = scene.object(object_id).expect("object");
    let mut w: BTreeMap<(Option<String>, String), f64> = BTreeMap::new();
    for c in &scene.objects {
        let carrier = c.parent.is_none()
            && Some(&c.id) != o.parent.as_ref()
            && c.object_type != "Fridge"
            && c.bbox.z_interval().1 <= 1.6
            && priors()
                .receptacles
                .get(&c.object_type)
                .is_some_and(|l| !l.is_empty());
        if !carrier {
            continue;
        }
        let room = room_type(scene, c);
        if let Some(j) = people.judgement(&o.object_type, room, &c.object_type) {
            w.insert((room.map(str::to_owned), c.object_type.clone()), j.weight());
        }
    }
    let total: f64 = w.values().sum();
    w.values_mut().for_each(|v| *v /= total);
    w.retain(|_, v| *v > 0.0);
    w
}

fn total_variation(
    a: &BTreeMap<(Option<String>, String), f64>,
    b: &BTreeMap<(Option<String>, String), f64>,
) -> f64 {
    let keys: std::collections::BTreeSet<_> = a.keys().chain(b.keys()).collect();
    0.5 * keys
        .into_iter()
        .map(|k| (a.get(k).copied().unwrap_or(0.0) - b.get(k).copied().unwrap_or(0.0)).abs())
        .sum::<f64>()
}

/// The smallest carried object of the house whose type passes `pick`.
fn small_item(s: &Scene, pick: impl Fn(&str) -> bool) -> String {
    s.objects
        .iter()
        .filter(|o| o.parent.is_some() && o.pickupable && pick(&o.object_type))
        .min_by(|a, b| {
            let (x, y) = (a.bbox.size(), b.bbox.size());
            (x.x * x.y).total_cmp(&(y.x * y.y)).then(a.id.cmp(&b.id))
        })
        .expect("a carried object")
        .id
        .clone()
}

/// With 2,000 seeded moves of one object, the shares of its destinations by (room type,
/// carrier type) are within total variation 0.06 of the votes' shares (the expected sampling
/// error is about 0.03 for ten kinds); a uniform mover is not.
#[test]
fn destinations_follow_the_votes() {
    let people = priors().people.as_ref().expect("placements");
    let s = house(44, Some(8));
    let id = small_item(&s, |t| people.knows_object(t));
    let want = expected(&s, &id);
    assert!(want.len() >= 4, "{want:?}");
    let got = destinations(&s, &id, MovePolicy::People, 2000);
    let tv = total_variation(&got, &want);
    assert!(tv <= 0.06, "TV {tv:.3}\ngot {got:?}\nwant {want:?}");
    let uniform = destinations(&s, &id, MovePolicy::Uniform, 2000);
    let tv_uniform = total_variation(&uniform, &want);
    eprintln!(
        "{} kinds of place: TV people {tv:.3}, TV uniform {tv_uniform:.3}",
        want.len()
    );
    assert!(
        tv_uniform > 0.06,
        "the bound cannot tell uniform moves apart: {tv_uniform:.3}"
    );
}

/// An object type the file lacks goes by the mean of the file's objects (so still never
/// where most say implausible, and by those shares); carrier types without a Housekeep name
/// receive nothing.
#[test]
fn unknown_types_behave_as_documented() {
    let people = priors().people.as_ref().expect("placements");
    let s = house(47, Some(8));
    let id = small_item(&s, |t| !people.knows_object(t));
    let t = s.object(&id).expect("object").object_type.clone();
    assert!(name(OBJECT_NAMES, &t).is_none(), "{t} has a name");
    let want = expected(&s, &id);
    let got = destinations(&s, &id, MovePolicy::People, 2000);
    let tv = total_variation(&got, &want);
    eprintln!("{t}: {} kinds of place, TV {tv:.3}", want.len());
    assert!(tv <= 0.06, "{t}: {got:?} vs {want:?}");
    for (_, carrier) in got.keys() {
        assert!(name(RECEPTACLE_NAMES, carrier).is_some(), "{carrier}");
    }
    // The mean judgement itself: the mean of every object's row for the pair.
    let raw = raw_votes();
    let rows: Vec<[u32; 3]> = raw
        .iter()
        .filter(|((_, r, c), _)| r == "kitchen" && c == "counter")
        .map(|(_, v)| *v)
        .collect();
    let mean = rows.iter().map(|v| f64::from(v[2])).sum::<f64>() / rows.len() as f64;
    let j = people
        .judgement(&t, Some("Kitchen"), "CounterTop")
        .expect("mean");
    assert!((j.implausible - mean).abs() < 1e-9, "{j:?} vs {mean}");
    assert!(
        people
            .judgement(&t, Some("Kitchen"), "GarbageCan")
            .is_none()
    );
}

/// Same seed, same moves.
#[test]
fn people_moves_are_seeded() {
    let dynamics = Dynamics::new(priors());
    let run = || {
        let mut s = house(12, Some(6));
        let log = dynamics.move_items(&mut s, 5, MovePolicy::People, &mut Dynamics::rng(3, 1));
        (log, s)
    };
    assert_eq!(run(), run());
}

/// Without the file people's moves are refused with the file's path, not made some other way.
#[test]
fn people_moves_need_the_file() {
    use oon_config::{AssetHome, Config};
    use oon_sim::{HousePriors, NavGrid, TaskError, TaskGenerator};
    let home = AssetHome::resolve(None);
    let db = |f: &str| home.procthor_db(f);
    let bare = HousePriors::load(
        &db("asset-database.json"),
        &db("placement-annotations.json"),
        &db("receptacles.json"),
    )
    .expect("loads");
    assert!(bare.people.is_none());
    let mut cfg = Config::default();
    assert_eq!(cfg.tasks.move_policy, "people");
    let s = house(5, Some(5));
    let nav = NavGrid::from_scene(&s, cfg.grid.cell_m, cfg.robot.radius_m);
    let e = TaskGenerator::new(&cfg.tasks, &cfg.robot, &bare)
        .generate(&s, &nav, 1)
        .expect_err("no placements");
    assert!(matches!(e, TaskError::NoPeoplePlacements(_)));
    assert!(e.to_string().contains("placements.csv"), "{e}");
    cfg.tasks.move_policy = "uniform".into();
    TaskGenerator::new(&cfg.tasks, &cfg.robot, &bare)
        .generate(&s, &nav, 1)
        .expect("uniform moves need no file");
}

/// The method never reads people's placements: none of the method's crates depends on the
/// simulator, and none of their sources names the file, the study or its reader.
#[test]
fn only_the_simulator_reads_the_placements() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for method in ["geom", "embed", "llm", "mapping", "crsg", "nav"] {
        let root = crates.join(method);
        let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("manifest");
        assert!(
            !manifest.contains("oon-sim"),
            "{method} depends on the simulator"
        );
        let mut stack = vec![root];
        let mut sources = 0;
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).expect("dir").flatten() {
                let p = entry.path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "rs") {
                    let text = std::fs::read_to_string(&p).expect("source").to_lowercase();
                    for word in ["placements.csv", "housekeep", "peopleplacements"] {
                        assert!(!text.contains(word), "{} names {word}", p.display());
                    }
                    sources += 1;
                }
            }
        }
        assert!(sources > 0, "{method}: no sources found");
    }
}
