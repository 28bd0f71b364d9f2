//! The table built from the real sources in the asset home. Needs `scripts/fetch-assets.sh`.

use oon_config::AssetHome;
use oon_kb::{KnowledgeBase, Source, State, load_source};

fn home() -> AssetHome {
    AssetHome::resolve(None)
}

#[test]
fn every_source_parses_and_says_what_people_know() {
    let home = home();
    let mut sizes = Vec::new();
    for s in Source::ALL {
        let rows = load_source(home.root(), s).unwrap_or_else(|e| panic!("{e}"));
        let objects: std::collections::BTreeSet<&str> =
            rows.iter().map(|r| r.object.as_str()).collect();
        sizes.push((s, rows.len(), objects.len()));
    }
    let objects_of = |s: Source| sizes.iter().find(|x| x.0 == s).map_or(0, |x| x.2);
    // BEHAVIOR-1K's ~1,000 activities place hundreds of kinds; the others fewer.
    assert!(objects_of(Source::Behavior1k) > 500, "{sizes:?}");
    assert!(objects_of(Source::Behavior100) > 100, "{sizes:?}");
    assert!(objects_of(Source::Twc) > 100, "{sizes:?}");
    assert!(objects_of(Source::Procthor) > 30, "{sizes:?}");
    let kb = KnowledgeBase::load(home.root(), 1.0).unwrap_or_else(|e| panic!("{e}"));
    let p = |o, r| kb.p_receptacle(o, r);
    // Facts from different sources, each against an implausible alternative.
    assert!(p("pillow", "bed") > p("pillow", "sink"));
    assert!(p("milk", "fridge") > p("milk", "sofa"));
    assert!(p("soap bottle", "countertop") > p("soap bottle", "bed"));
    assert!(p("tv remote control", "tv stand") > p("tv remote control", "bathtub"));
    // Synonyms and spellings are one kind: BEHAVIOR's "electric refrigerator" is the
    // fridge, ProcTHOR's "counter top" the countertop.
    assert!(!kb.receptacles().contains("electric refrigerator"));
    assert!(!kb.receptacles().contains("counter top"));
    assert!(kb.sources_of("milk").len() >= 2);
    // The rows behind a fact say where they came from.
    let rows = kb.rows_for("pillow", "bed");
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| !r.origin.is_empty()));
    // BEHAVIOR says rooms: nearly all its rows name the receptacle's room (its fixtures
    // and floors are `inroom`), and most fridges are in kitchens.
    let b1k = load_source(home.root(), Source::Behavior1k).unwrap_or_else(|e| panic!("{e}"));
    let in_room = b1k.iter().filter(|r| r.room.is_some()).count();
    assert!(
        in_room * 10 > b1k.len() * 9,
        "{in_room} of {} rows",
        b1k.len()
    );
    let fridge_rooms: Vec<&str> = b1k
        .iter()
        .filter(|r| r.receptacle == "electric refrigerator")
        .filter_map(|r| r.room.as_deref())
        .collect();
    let kitchen = fridge_rooms.iter().filter(|r| **r == "kitchen").count();
    assert!(kitchen * 2 > fridge_rooms.len(), "{fridge_rooms:?}");
    // A room lifts what the sources do there: a pillow's bed in a bedroom, its sofa in a
    // living room.
    let p_in = |o, r, m| kb.p_receptacle_in(o, r, Some(m));
    assert!(p_in("pillow", "bed", "bedroom") > p("pillow", "bed"));
    assert!(p_in("pillow", "sofa", "living_room") > p("pillow", "sofa"));
    assert!(p_in("pillow", "sofa", "bedroom") < p("pillow", "sofa"));
    // Cabinets, dressers (chests of drawers) and drawers are receptacles the table knows.
    let receptacles = kb.receptacles();
    assert!(receptacles.contains("cabinet") && receptacles.contains("dresser"));
    assert!(
        receptacles.iter().any(|r| r.ends_with("drawer")),
        "{receptacles:?}"
    );
    // States: BEHAVIOR's stained and dusty things, TextWorld's "dirty …" and "wet …". Dirty
    // things go in the laundry basket (BEHAVIOR's "hamper") and the washing machine (its
    // "washer"), not the wardrobe; wet ones in the clothes dryer (TextWorld's "drier").
    for s in [Source::Behavior1k, Source::Behavior100, Source::Twc] {
        assert!(
            kb.rows_with_state(s) > 10,
            "{s:?}: {}",
            kb.rows_with_state(s)
        );
    }
    assert_eq!(kb.rows_with_state(Source::Procthor), 0);
    let lift = |r, s| kb.state_lift(r, s);
    assert!(lift("laundry basket", State::Dirty) > 1.0);
    assert!(lift("washing machine", State::Dirty) > 1.0);
    assert!(lift("wardrobe", State::Dirty) < 1.0);
    assert!(lift("clothes dryer", State::Wet) > lift("wardrobe", State::Wet));
    for other in ["washer", "clothes drier", "hamper"] {
        assert!(!receptacles.contains(other), "{other}");
    }
}
