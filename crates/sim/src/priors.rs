//! ProcTHOR's priors as sampling tables for the house generator: which furniture goes in
//! which room type and where (`placement-annotations.json`), which small objects go on which
//! receptacles and how often (`receptacles.json`), and asset sizes (`asset-database.json`).

use std::collections::BTreeMap;
use std::path::Path;

use oon_kb::procthor_data::{PlacementAnnotations, load_receptacles};

use crate::SceneError;
use crate::people::PeoplePlacements;
use crate::procthor::AssetDatabase;

/// The sampling tables.
pub struct HousePriors {
    /// Asset sizes and categories.
    pub assets: AssetDatabase,
    /// room type → furniture types that stand on its floor, with ProcTHOR's weight (1 or 2).
    pub furniture: BTreeMap<String, Vec<(String, f64)>>,
    /// Furniture types ProcTHOR places in the middle of a room rather than against a wall.
    pub in_middle: Vec<String>,
    /// receptacle type → small object types found on it, with counts.
    pub receptacles: BTreeMap<String, Vec<(String, u32)>>,
    /// People's judgements of where objects go (the Housekeep study), for
    /// [`crate::MovePolicy::People`]: from the shared data folder when it holds them
    /// ([`PeoplePlacements::default_path`]), else `None`.
    pub people: Option<PeoplePlacements>,
}

impl HousePriors {
    /// The priors from the asset home's ProcTHOR databases (`scripts/fetch-assets.sh`); a
    /// missing file is an error naming it and the script.
    pub fn from_home(home: &oon_config::AssetHome) -> Result<Self, SceneError> {
        let need = |f: &str| {
            home.require(home.procthor_db(f))
                .map_err(|e| SceneError::invalid(&home.procthor_db(f), ".", e.to_string()))
        };
        let mut priors = Self::load(
            &need("asset-database.json")?,
            &need("placement-annotations.json")?,
            &need("receptacles.json")?,
        )?;
        let people = PeoplePlacements::default_path();
        if people.exists() {
            priors.people = Some(PeoplePlacements::load(&people)?);
        }
        Ok(priors)
    }

    /// Loads the three ProcTHOR databases (no people's placements: set
    /// [`HousePriors::people`] for [`crate::MovePolicy::People`]).
    pub fn load(asset_db: &Path, placement: &Path, receptacles: &Path) -> Result<Self, SceneError> {
        let assets = AssetDatabase::load(asset_db)?;
        let raw = PlacementAnnotations::load(placement)?;
        let flag = PlacementAnnotations::flag;
        let mut furniture = BTreeMap::new();
        for (room, table) in raw.rooms() {
            let list: Vec<(String, f64)> = table
                .iter()
                .filter_map(|(t, w)| Some((t, (*w)?)))
                .filter(|(t, w)| {
                    *w > 0.0
                        && flag(&raw.on_floor, t)
                        && !flag(&raw.is_pickupable, t)
                        && !flag(&raw.is_structure, t)
                        && !assets.assets_of_type(t).is_empty()
                })
                .map(|(t, w)| (t.clone(), w))
                .collect();
            furniture.insert(room.to_owned(), list);
        }
        let in_middle = raw
            .in_middle
            .iter()
            .filter(|(_, v)| **v == Some(true))
            .map(|(k, _)| k.clone())
            .collect();
        let raw_r = load_receptacles(receptacles)?;
        let receptacles = raw_r
            .into_iter()
            .map(|(r, m)| {
                let items = m
                    .into_iter()
                    .filter(|(t, _)| {
                        assets
                            .assets_of_type(t)
                            .iter()
                            .any(|a| assets.get(a).is_some_and(|i| i.pickupable))
                    })
                    .collect();
                (r, items)
            })
            .collect();
        Ok(Self {
            assets,
            furniture,
            in_middle,
            receptacles,
            people: None,
        })
    }
}
