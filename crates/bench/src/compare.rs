//! `bench compare`: two methods of one results file (or one method's runs in two files), per
//! house and pooled — each method's
//! numbers and the paired differences `b − a` ([`mod@crate::paired`]) over the sequences both
//! ran. Reads a `bench paper` `results.jsonl` (its sequence records; query records are
//! skipped) or a `navigate bench --out` file (one [`RunRecord`] per line).

use std::path::{Path, PathBuf};

use oon_nav::Method;
use serde::Serialize;

use crate::paired::{PairedDifference, difference};
use crate::paper::PaperRecord;
use crate::{MethodSummary, RunRecord, houses_of, summarize};

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line is not a record.
    #[error("{file}:{line}: {reason}")]
    Line {
        /// The file.
        file: PathBuf,
        /// The line, from 1.
        line: usize,
        /// Why.
        reason: String,
    },
    /// A method name the program does not know.
    #[error(transparent)]
    UnknownMethod(#[from] oon_nav::UnknownMethod),
    /// The method has no sequence record in the file.
    #[error("{file}: no sequence run by {method} (the file has: {present})")]
    Absent {
        /// The file.
        file: PathBuf,
        /// The method.
        method: String,
        /// The methods it has.
        present: String,
    },
    /// The two methods ran no sequence in common.
    #[error("{file}: {a} and {b} ran no sequence in common (same house and sequence seed)")]
    NothingInCommon {
        /// The file.
        file: PathBuf,
        /// Method a.
        a: String,
        /// Method b.
        b: String,
    },
}

/// The sequence records of `file`: `bench paper` lines (`"experiment": "sequence"`; query
/// lines are skipped) or `navigate bench --out` lines. Blank lines are skipped; any other line
/// that is not a record is an error naming the file and line.
pub fn read_run_records(file: &Path) -> Result<Vec<RunRecord>, CompareError> {
    let text = std::fs::read_to_string(file).map_err(|source| CompareError::Read {
        file: file.to_owned(),
        source,
    })?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = |reason: String| CompareError::Line {
            file: file.to_owned(),
            line: i + 1,
            reason,
        };
        let value: serde_json::Value =
            serde_json::from_str(line).map_err(|e| bad(format!("not JSON: {e}")))?;
        if value.get("experiment").is_some() {
            match serde_json::from_value::<PaperRecord>(value) {
                Ok(PaperRecord::Sequence(r)) => out.push(r),
                Ok(PaperRecord::Query(_)) => {}
                Err(e) => return Err(bad(format!("not a bench paper record: {e}"))),
            }
        } else {
            let r = serde_json::from_value::<RunRecord>(value)
                .map_err(|e| bad(format!("not a sequence record: {e}")))?;
            out.push(r);
        }
    }
    Ok(out)
}

/// One house's (or all houses') comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareRow {
    /// The house; `None`: all houses together.
    pub house: Option<String>,
    /// Method a over the sequences and goals both ran.
    pub a: MethodSummary,
    /// Method b over the same.
    pub b: MethodSummary,
    /// `b − a`, paired.
    pub difference: PairedDifference,
}

/// A comparison of two methods: pooled, then per house (in file order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// All houses together (intervals stratified by house).
    pub pooled: CompareRow,
    /// Per house.
    pub houses: Vec<CompareRow>,
}

/// Compares `b` with `a` over `records` (read from `file`, named in errors): the sequences
/// both ran, and of each the goals both ran.
pub fn compare(
    file: &Path,
    records: &[RunRecord],
    a: Method,
    b: Method,
) -> Result<Comparison, CompareError> {
    compare_runs((file, records, a), (file, records, b))
}

/// The runs of `method` in `records` (read from `file`), or why there are none.
fn runs_of<'r>(
    file: &Path,
    records: &'r [RunRecord],
    method: Method,
) -> Result<Vec<&'r RunRecord>, CompareError> {
    let mine: Vec<&RunRecord> = records.iter().filter(|r| r.method == method).collect();
    if !mine.is_empty() {
        return Ok(mine);
    }
    let mut present: Vec<&str> = Vec::new();
    for r in records {
        if !present.contains(&r.method.name()) {
            present.push(r.method.name());
        }
    }
    Err(CompareError::Absent {
        file: file.to_owned(),
        method: method.name().to_owned(),
        present: if present.is_empty() {
            "no sequence records".to_owned()
        } else {
            present.join(", ")
        },
    })
}

/// Compares B with A, each a method's runs in the records of a file — one file, or two
/// runs of the same houses and sequences (say, under two configs): the sequences both ran,
/// and of each the goals both ran.
pub fn compare_runs(
    (a_file, a_records, a): (&Path, &[RunRecord], Method),
    (b_file, b_records, b): (&Path, &[RunRecord], Method),
) -> Result<Comparison, CompareError> {
    let pairs = crate::paired::pair_runs(
        &runs_of(a_file, a_records, a)?,
        &runs_of(b_file, b_records, b)?,
    );
    let nothing = || CompareError::NothingInCommon {
        file: b_file.to_owned(),
        a: a.name().to_owned(),
        b: b.name().to_owned(),
    };
    if pairs.is_empty() {
        return Err(nothing());
    }
    let row = |house: Option<&str>| -> Option<CompareRow> {
        let here: Vec<(RunRecord, RunRecord)> = pairs
            .iter()
            .filter(|(ra, _)| house.is_none_or(|h| ra.house == h))
            .cloned()
            .collect();
        let side = |first: bool| -> Vec<&RunRecord> {
            here.iter()
                .map(|(ra, rb)| if first { ra } else { rb })
                .collect()
        };
        Some(CompareRow {
            house: house.map(str::to_owned),
            a: summarize(a, &side(true)),
            b: summarize(b, &side(false)),
            difference: difference(a, b, &here, 5000)?,
        })
    };
    let pooled = row(None).ok_or_else(nothing)?;
    let houses = houses_of(pairs.iter().map(|(ra, _)| ra))
        .iter()
        .filter_map(|h| row(Some(h)))
        .collect();
    Ok(Comparison { pooled, houses })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-written navigate bench file: two houses, two sequences each, ours and
    /// nearest-unexplored; ours a bit better in house h1.
    fn file(dir: &Path) -> PathBuf {
        let goal = |s: bool, spl: f32| {
            format!(
                r#"{{"goal":"the mug","kind":"text","success":{s},"instance_success":{s},"path_length":2.0,"shortest_path":1.0,"spl":{spl},"explorations":1,"actions":3,"stopped_at":[0.0,0.0],"target_true_id":"mug","target_found_id":null,"ended":null,"lookup":null}}"#
            )
        };
        let line = |house: &str, seq: u64, method: &str, goals: &[(bool, f32)]| {
            let g: Vec<String> = goals.iter().map(|&(s, p)| goal(s, p)).collect();
            format!(
                r#"{{"house":"{house}","sequence":{seq},"method":"{method}","goals":[{}]}}"#,
                g.join(",")
            )
        };
        let text = [
            line("h1", 1, "ours", &[(true, 0.5), (true, 0.5)]),
            line("h1", 1, "nearest-unexplored", &[(true, 0.25), (false, 0.0)]),
            line("h1", 2, "ours", &[(true, 1.0), (false, 0.0)]),
            line("h1", 2, "nearest-unexplored", &[(true, 0.5), (false, 0.0)]),
            line("h2", 1, "ours", &[(false, 0.0), (true, 0.5)]),
            line("h2", 1, "nearest-unexplored", &[(false, 0.0), (true, 0.5)]),
        ]
        .join("\n");
        let f = dir.join("runs.jsonl");
        std::fs::write(&f, text + "\n").expect("write");
        f
    }

    #[test]
    fn compares_a_small_file_per_house_and_pooled() {
        let dir = tempfile::tempdir().expect("tempdir");
        let f = file(dir.path());
        let records = read_run_records(&f).expect("reads");
        assert_eq!(records.len(), 6);
        let c = compare(&f, &records, Method::NearestUnexplored, Method::Ours).expect("compares");
        let p = &c.pooled;
        assert_eq!((p.difference.sequences, p.difference.goals), (3, 6));
        // SR: ours 4/6, nearest-unexplored 3/6; SPL: ours 2.5/6, n-u 1.25/6.
        assert!((p.b.sr.mean - 4.0 / 6.0).abs() < 1e-6);
        assert!((p.a.sr.mean - 0.5).abs() < 1e-6);
        assert!((p.difference.sr.all.mean - 1.0 / 6.0).abs() < 1e-6);
        assert!((p.difference.spl.all.mean - 1.25 / 6.0).abs() < 1e-6);
        // Goal 1 paired: +0.25, +0.5, 0 → 0.25; goals 2–5: +0.5, 0, 0.
        assert!((p.difference.spl.first.mean - 0.25).abs() < 1e-6);
        let later = p.difference.spl.later.expect("second goals");
        assert!((later.mean - 0.5 / 3.0).abs() < 1e-6);
        // Tasks_SR over all goals: ours finished h1/1, n-u nothing.
        assert!((p.difference.tasks_sr_all.mean - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(c.houses.len(), 2);
        assert_eq!(c.houses[0].house.as_deref(), Some("h1"));
        assert!((c.houses[0].difference.sr.all.mean - 0.25).abs() < 1e-6);
        assert_eq!(c.houses[1].difference.spl.all.mean, 0.0);
        // b − a of the methods' own numbers is the paired mean.
        let own = p.b.spl.mean - p.a.spl.mean;
        assert!((own - p.difference.spl.all.mean).abs() < 1e-6);
    }

    #[test]
    fn one_method_of_two_files_is_compared_sequence_by_sequence() {
        let dir = tempfile::tempdir().expect("tempdir");
        let f = file(dir.path());
        let records = read_run_records(&f).expect("reads");
        // The second file: nearest-unexplored's runs relabelled ours (another config's run).
        let other = dir.path().join("other.jsonl");
        let text = std::fs::read_to_string(&f).expect("read");
        let relabelled: Vec<&str> = text
            .lines()
            .filter(|l| l.contains("nearest-unexplored"))
            .collect();
        std::fs::write(
            &other,
            relabelled.join("\n").replace("nearest-unexplored", "ours") + "\n",
        )
        .expect("write");
        let others = read_run_records(&other).expect("reads");
        let two = compare_runs(
            (&other, &others, Method::Ours),
            (&f, &records, Method::Ours),
        )
        .expect("compares");
        let one = compare(&f, &records, Method::NearestUnexplored, Method::Ours).expect("compares");
        assert_eq!(two.pooled.difference.spl, one.pooled.difference.spl);
        assert_eq!(two.pooled.difference.sr, one.pooled.difference.sr);
        assert_eq!(two.houses.len(), one.houses.len());
        // A method absent from the second file is named with that file.
        let e = compare_runs(
            (&other, &others, Method::NearestUnexplored),
            (&f, &records, Method::Ours),
        )
        .expect_err("absent");
        assert!(
            e.to_string()
                .contains("other.jsonl: no sequence run by nearest-unexplored"),
            "{e}"
        );
    }

    #[test]
    fn bad_input_names_file_line_and_reason() {
        let dir = tempfile::tempdir().expect("tempdir");
        let missing = dir.path().join("nope.jsonl");
        let e = read_run_records(&missing).expect_err("missing");
        assert!(e.to_string().contains("nope.jsonl: cannot read"), "{e}");
        let f = file(dir.path());
        let mut text = std::fs::read_to_string(&f).expect("read");
        text.push_str("{\"house\": \"h1\"}\n");
        std::fs::write(&f, &text).expect("write");
        let e = read_run_records(&f).expect_err("bad line");
        assert!(
            e.to_string()
                .contains("runs.jsonl:7: not a sequence record"),
            "{e}"
        );
        assert!("bogus".parse::<Method>().is_err());
        let f = file(dir.path());
        let records = read_run_records(&f).expect("reads");
        let e = compare(&f, &records, Method::Ours, Method::Oracle).expect_err("absent");
        assert!(e.to_string().contains("no sequence run by oracle"), "{e}");
        let moved: Vec<RunRecord> = records
            .into_iter()
            .map(|mut r| {
                if r.method == Method::Ours {
                    r.sequence += 100;
                }
                r
            })
            .collect();
        let e = compare(&f, &moved, Method::Ours, Method::NearestUnexplored).expect_err("none");
        assert!(e.to_string().contains("no sequence in common"), "{e}");
    }
}
