//! Procedurally generated houses: valid, connected, non-overlapping, items on surfaces,
//! distractors, deterministic. Needs ProcTHOR's databases: `scripts/fetch-assets.sh`.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::OnceLock;

use oon_config::{AssetHome, Config};
use oon_geom::polygon;
use oon_sim::attributes::colour_name;
use oon_sim::{HouseGenerator, HousePriors, NavGrid, Scene};

fn priors() -> &'static HousePriors {
    static P: OnceLock<HousePriors> = OnceLock::new();
    P.get_or_init(|| {
        let home = AssetHome::resolve(None);
        let need = |f: &str| {
            home.require(home.procthor_db(f))
                .unwrap_or_else(|e| panic!("{e}"))
        };
        HousePriors::load(
            &need("asset-database.json"),
            &need("placement-annotations.json"),
            &need("receptacles.json"),
        )
        .expect("priors load")
    })
}

fn house(seed: u64, rooms: Option<usize>) -> Scene {
    HouseGenerator::new(&Config::default().house, priors())
        .forward(seed, rooms)
        .expect("generates")
}

#[test]
fn houses_are_valid_and_have_the_rooms_asked_for() {
    for (seed, k) in [(1, 3), (2, 5), (3, 8), (4, 12)] {
        let s = house(seed, Some(k));
        s.validate(std::path::Path::new("generated"))
            .expect("valid scene");
        assert_eq!(s.rooms.len(), k, "seed {seed}");
        let types: BTreeSet<&str> = s.rooms.iter().map(|r| r.room_type.as_str()).collect();
        assert!(
            types.contains("Kitchen") && types.contains("LivingRoom"),
            "{types:?}"
        );
        for r in &s.rooms {
            let a = r.area_m2();
            assert!((3.0..40.0).contains(&a), "{} {} m²", r.room_type, a);
        }
    }
    let s = house(9, None);
    assert!((3..=12).contains(&s.rooms.len()));
}

#[test]
fn every_room_is_reachable_by_the_robot() {
    for seed in 0..12 {
        let s = house(seed, None);
        // Doors connect the room graph.
        let mut adj: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for d in &s.doors {
            adj.entry(&d.rooms[0]).or_default().push(&d.rooms[1]);
            adj.entry(&d.rooms[1]).or_default().push(&d.rooms[0]);
        }
        let mut seen = BTreeSet::from([s.rooms[0].id.as_str()]);
        let mut q = VecDeque::from([s.rooms[0].id.as_str()]);
        while let Some(r) = q.pop_front() {
            for n in adj.get(r).into_iter().flatten() {
                if seen.insert(n) {
                    q.push_back(n);
                }
            }
        }
        assert_eq!(
            seen.len(),
            s.rooms.len(),
            "seed {seed}: doors leave rooms unconnected"
        );
        // And the robot fits through: one free region of the navigable grid touches every room.
        let nav = NavGrid::from_scene(&s, 0.05, 0.18);
        // From the middle of a doorway (free by construction; a free cell picked at random
        // could be a pocket behind furniture).
        let d = &s.doors[0];
        let field = nav
            .field_from((d.start + d.end) * 0.5)
            .expect("doorway is free");
        for r in &s.rooms {
            let reachable = (0..nav.grid.len())
                .map(|i| nav.grid.cell_of_index(i))
                .any(|c| {
                    field.reachable(c)
                        && polygon::contains(&r.floor_polygon, nav.grid.cell_center(c))
                });
            assert!(
                reachable,
                "seed {seed}: {} ({}) unreachable",
                r.id, r.room_type
            );
        }
        // Every piece of furniture can be reached within 1 m.
        for o in s.objects.iter().filter(|o| o.parent.is_none()) {
            assert!(
                nav.reach_cell(&o.bbox, 1.0, &field).is_some(),
                "seed {seed}: {} unreachable",
                o.id
            );
        }
    }
}

#[test]
fn furniture_never_overlaps_and_items_rest_on_surfaces() {
    for seed in 0..12 {
        let s = house(seed, None);
        let furniture: Vec<_> = s.objects.iter().filter(|o| o.parent.is_none()).collect();
        assert!(
            furniture.len() >= 2 * s.rooms.len(),
            "seed {seed}: {} pieces",
            furniture.len()
        );
        for (i, a) in furniture.iter().enumerate() {
            for b in &furniture[i + 1..] {
                let inter = polygon::clip_convex(&a.bbox.footprint(), &b.bbox.footprint());
                assert!(
                    polygon::area(&inter) < 1e-4,
                    "seed {seed}: {} overlaps {}",
                    a.id,
                    b.id
                );
            }
            let room = s
                .rooms
                .iter()
                .find(|r| Some(&r.id) == a.room.as_ref())
                .expect("room");
            for p in a.bbox.footprint() {
                assert!(
                    polygon::contains(&room.floor_polygon, p),
                    "seed {seed}: {} leaves its room",
                    a.id
                );
            }
        }
        let items: Vec<_> = s.objects.iter().filter(|o| o.parent.is_some()).collect();
        assert!(
            items.len() >= s.rooms.len(),
            "seed {seed}: only {} items",
            items.len()
        );
        for o in &items {
            let p = s
                .object(o.parent.as_deref().expect("parent"))
                .expect("parent exists");
            let (bottom, _) = o.bbox.z_interval();
            let (_, top) = p.bbox.z_interval();
            assert!(
                (bottom - top).abs() < 0.01,
                "seed {seed}: {} floats ({bottom} vs {top})",
                o.id
            );
            assert!(polygon::contains(
                &p.bbox.footprint(),
                o.bbox.center.truncate()
            ));
            assert!(o.pickupable && o.color_rgb.is_some());
        }
    }
}

#[test]
fn same_category_distractors_of_other_colours_exist() {
    for seed in 0..6 {
        let s = house(seed, Some(6));
        let mut colours: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
        for o in s.objects.iter().filter(|o| o.parent.is_some()) {
            colours
                .entry(&o.object_type)
                .or_default()
                .insert(colour_name(o.color_rgb.expect("colour")));
        }
        let with_distractors = colours.values().filter(|c| c.len() >= 2).count();
        assert!(with_distractors >= 2, "seed {seed}: {colours:?}");
    }
}

#[test]
fn same_seed_same_house_bit_for_bit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    house(42, Some(7)).save(&a).expect("saves");
    house(42, Some(7)).save(&b).expect("saves");
    assert_eq!(
        std::fs::read(&a).expect("reads"),
        std::fs::read(&b).expect("reads")
    );
    assert_ne!(house(42, Some(7)), house(43, Some(7)));
    assert_eq!(Scene::load(&a).expect("loads"), house(42, Some(7)));
}
