//! TextWorld Commonsense's object locations (`twc_objects.folds.json`): for each of its
//! objects, the furniture a person would put it on or in, split into train / valid / test
//! folds.

use std::collections::BTreeMap;
use std::path::Path;

use oon_config::files::FileError;
use serde::Deserialize;

use crate::words::plain;

#[derive(Deserialize)]
struct Entry {
    locations: Vec<String>,
}

/// One object's locations: `object` (words) goes at each of `locations` (words), from
/// `fold`.
#[derive(Debug, Clone, PartialEq)]
pub struct Locations {
    /// The object, in words ("tv remote control").
    pub object: String,
    /// Where it goes, in words.
    pub locations: Vec<String>,
    /// `train`, `valid` or `test`.
    pub fold: String,
}

/// The objects of `file`, folds and objects in file order.
pub fn load(file: &Path) -> Result<Vec<Locations>, FileError> {
    let folds: BTreeMap<String, BTreeMap<String, Entry>> = oon_config::files::read_json(file)?;
    let mut out = Vec::new();
    for (fold, objects) in folds {
        for (name, entry) in objects {
            if entry.locations.is_empty() {
                return Err(FileError::invalid(
                    file,
                    format!("{fold}.{name}.locations"),
                    "empty: an object must go somewhere",
                ));
            }
            out.push(Locations {
                object: plain(&name),
                locations: entry.locations.iter().map(|l| plain(l)).collect(),
                fold: fold.clone(),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objects_with_their_locations_and_folds() {
        let dir = tempfile::tempdir().expect("temp dir");
        let f = dir.path().join("twc.json");
        std::fs::write(
            &f,
            r#"{"train": {"TV remote control": {"locations": ["TV stand"], "type": "o"}},
                "test": {"teapot": {"locations": ["coffee table", "kitchen cupboard"]}}}"#,
        )
        .expect("writes");
        let got = load(&f).expect("loads");
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].object, "teapot");
        assert_eq!(got[0].locations, ["coffee table", "kitchen cupboard"]);
        assert_eq!(got[0].fold, "test");
        assert_eq!(got[1].object, "tv remote control");
        assert_eq!(got[1].locations, ["tv stand"]);
    }

    #[test]
    fn an_object_with_no_location_is_refused_by_name() {
        let dir = tempfile::tempdir().expect("temp dir");
        let f = dir.path().join("twc.json");
        std::fs::write(&f, r#"{"train": {"mug": {"locations": []}}}"#).expect("writes");
        let err = load(&f).expect_err("empty").to_string();
        assert!(
            err.contains("train.mug.locations") && err.contains("twc.json"),
            "{err}"
        );
    }
}
