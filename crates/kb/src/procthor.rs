//! ProcTHOR's `receptacles.json`: for each receptacle type, how many times its houses put
//! each object type on or in it.

use std::collections::BTreeMap;
use std::path::Path;

use oon_config::files::FileError;
use serde::Deserialize;

use oon_core::names::type_phrase;

#[derive(Deserialize)]
struct Count {
    count: f64,
}

/// `object` was put on `receptacle` `count` times (types in words).
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// The object type, in words ("soap bottle").
    pub object: String,
    /// The receptacle type, in words ("counter top").
    pub receptacle: String,
    /// How many times.
    pub count: f64,
}

/// The counts of `file`, receptacles and objects in name order.
pub fn load(file: &Path) -> Result<Vec<Placed>, FileError> {
    let table: BTreeMap<String, BTreeMap<String, Count>> = oon_config::files::read_json(file)?;
    let mut out = Vec::new();
    for (receptacle, objects) in table {
        for (object, c) in objects {
            if !(c.count.is_finite() && c.count >= 0.0) {
                return Err(FileError::invalid(
                    file,
                    format!("{receptacle}.{object}.count"),
                    format!("{} is not a count", c.count),
                ));
            }
            if c.count > 0.0 {
                out.push(Placed {
                    object: type_phrase(&object),
                    receptacle: type_phrase(&receptacle),
                    count: c.count,
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_by_type_in_words_and_bad_counts_refused() {
        let dir = tempfile::tempdir().expect("temp dir");
        let f = dir.path().join("receptacles.json");
        std::fs::write(
            &f,
            r#"{"CounterTop": {"SoapBottle": {"count": 3, "p": 0.5}, "Mug": {"count": 0, "p": 0}}}"#,
        )
        .expect("writes");
        let got = load(&f).expect("loads");
        assert_eq!(
            got,
            [Placed {
                object: "soap bottle".into(),
                receptacle: "counter top".into(),
                count: 3.0
            }]
        );
        std::fs::write(&f, r#"{"Bed": {"Book": {"count": -1, "p": 0}}}"#).expect("writes");
        let err = load(&f).expect_err("negative").to_string();
        assert!(err.contains("Bed.Book.count"), "{err}");
    }
}
