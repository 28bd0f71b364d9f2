//! The schema of ProcTHOR's `placement-annotations.json` and `receptacles.json`, shared by
//! the commonsense prior and the house generator.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

/// `placement-annotations.json`: per object type, where ProcTHOR puts it. Room columns hold
/// 0 (never), 1 (sometimes) or 2 (often); `None` where the type is not placed at all.
#[derive(Debug, Clone, Deserialize)]
pub struct PlacementAnnotations {
    /// How many instances ProcTHOR's annotators saw.
    pub instances: BTreeMap<String, Option<f64>>,
    /// In kitchens.
    #[serde(rename = "inKitchens")]
    pub in_kitchens: BTreeMap<String, Option<f64>>,
    /// In living rooms.
    #[serde(rename = "inLivingRooms")]
    pub in_living_rooms: BTreeMap<String, Option<f64>>,
    /// In bedrooms.
    #[serde(rename = "inBedrooms")]
    pub in_bedrooms: BTreeMap<String, Option<f64>>,
    /// In bathrooms.
    #[serde(rename = "inBathrooms")]
    pub in_bathrooms: BTreeMap<String, Option<f64>>,
    /// Stands on the floor.
    #[serde(rename = "onFloor")]
    pub on_floor: BTreeMap<String, Option<bool>>,
    /// Goes in the middle of a room.
    #[serde(rename = "inMiddle")]
    pub in_middle: BTreeMap<String, Option<bool>>,
    /// Can be picked up.
    #[serde(rename = "isPickupable")]
    pub is_pickupable: BTreeMap<String, Option<bool>>,
    /// Is part of the building (doors, windows).
    #[serde(rename = "isStructure")]
    pub is_structure: BTreeMap<String, Option<bool>>,
}

impl PlacementAnnotations {
    /// Reads the file.
    pub fn load(file: &Path) -> Result<Self, oon_config::files::FileError> {
        oon_config::files::read_json(file)
    }

    /// The four room columns with the room type each describes.
    pub fn rooms(&self) -> [(&'static str, &BTreeMap<String, Option<f64>>); 4] {
        [
            ("Kitchen", &self.in_kitchens),
            ("LivingRoom", &self.in_living_rooms),
            ("Bedroom", &self.in_bedrooms),
            ("Bathroom", &self.in_bathrooms),
        ]
    }

    /// Whether a boolean column is true for a type.
    pub fn flag(column: &BTreeMap<String, Option<bool>>, object_type: &str) -> bool {
        column.get(object_type).copied().flatten() == Some(true)
    }
}

#[derive(Deserialize)]
struct RawCount {
    count: u32,
}

/// `receptacles.json`: receptacle type → object type → how many times ProcTHOR found that
/// object on that receptacle.
pub fn load_receptacles(
    file: &Path,
) -> Result<BTreeMap<String, BTreeMap<String, u32>>, oon_config::files::FileError> {
    let raw: BTreeMap<String, BTreeMap<String, RawCount>> = oon_config::files::read_json(file)?;
    Ok(raw
        .into_iter()
        .map(|(r, m)| (r, m.into_iter().map(|(o, c)| (o, c.count)).collect()))
        .collect())
}
