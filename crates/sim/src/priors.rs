//! ProcTHOR's priors as sampling tables for the house generator: which furniture goes in
//! which room type and where (`placement-annotations.json`), which small objects go on which
//! receptacles and how often (`receptacles.json`), and asset sizes (`asset-database.json`).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::SceneError;
use crate::procthor::AssetDatabase;

#[derive(Deserialize)]
struct RawPlacement {
    #[serde(rename = "inKitchens")]
    in_kitchens: BTreeMap<String, Option<f64>>,
    #[serde(rename = "inLivingRooms")]
    in_living_rooms: BTreeMap<String, Option<f64>>,
    #[serde(rename = "inBedrooms")]
    in_bedrooms: BTreeMap<String, Option<f64>>,
    #[serde(rename = "inBathrooms")]
    in_bathrooms: BTreeMap<String, Option<f64>>,
    #[serde(rename = "onFloor")]
    on_floor: BTreeMap<String, Option<bool>>,
    #[serde(rename = "inMiddle")]
    in_middle: BTreeMap<String, Option<bool>>,
    #[serde(rename = "isPickupable")]
    is_pickupable: BTreeMap<String, Option<bool>>,
    #[serde(rename = "isStructure")]
    is_structure: BTreeMap<String, Option<bool>>,
}

#[derive(Deserialize)]
struct RawCount {
    count: u32,
}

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
}

impl HousePriors {
    /// Loads the three ProcTHOR databases.
    pub fn load(asset_db: &Path, placement: &Path, receptacles: &Path) -> Result<Self, SceneError> {
        let assets = AssetDatabase::load(asset_db)?;
        let raw: RawPlacement = oon_config::files::read_json(placement)?;
        let flag =
            |m: &BTreeMap<String, Option<bool>>, k: &str| m.get(k).copied().flatten() == Some(true);
        let mut furniture = BTreeMap::new();
        for (room, table) in [
            ("Kitchen", &raw.in_kitchens),
            ("LivingRoom", &raw.in_living_rooms),
            ("Bedroom", &raw.in_bedrooms),
            ("Bathroom", &raw.in_bathrooms),
        ] {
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
        let raw_r: BTreeMap<String, BTreeMap<String, RawCount>> =
            oon_config::files::read_json(receptacles)?;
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
                    .map(|(t, c)| (t, c.count))
                    .collect();
                (r, items)
            })
            .collect();
        Ok(Self {
            assets,
            furniture,
            in_middle,
            receptacles,
        })
    }
}
