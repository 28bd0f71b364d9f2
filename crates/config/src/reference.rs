//! The configuration reference, `docs/configuration.md`, generated from the sections'
//! declarations. `cargo test -p oon-config` checks that the file is current and, outside CI,
//! rewrites it when it is not (commit the result).

use crate::{Config, FieldInfo, SectionInfo};

const INTRO: &str = "\
# Configuration

<!-- Generated from crates/config/src/sections/*.rs by `cargo test -p oon-config`; do not edit. -->

Every parameter lives in one struct, `oon_config::Config`, loaded from TOML with
`--config FILE`. A file sets only the fields it changes; an unknown field or an out-of-range
value is an error that names the file and the field. `openobject-nav config show` prints every
field with the value in effect. Defaults are the paper's values where it gives one, else those
of the systems it builds on (ConceptGraphs, Habitat), else values measured and said so below.

Each field is declared once, in its section's file under `crates/config/src/sections/`: its
name, type, default, range, doc and symbol in the paper (or where its default comes from).
This page, the struct's `Default` and the range checks are made from those declarations; the
checks among a section's fields (one below another) are written beside them.
";

/// The reference as markdown: a section per config section, a row per field with its type,
/// default (as `config show` prints it), range, paper symbol or source, and doc.
pub fn markdown() -> String {
    let sections = Config::sections();
    let fields: usize = sections.iter().map(|s| s.fields.len()).sum();
    let mut out = String::from(INTRO);
    out.push_str(&format!(
        "\n{} sections, {fields} fields.\n",
        sections.len()
    ));
    for section in &sections {
        section_markdown(section, &mut out);
    }
    out
}

fn section_markdown(section: &SectionInfo, out: &mut String) {
    let paragraphs = paragraphs(section.doc);
    let title = paragraphs.first().map_or("", String::as_str);
    let title = title.strip_suffix('.').unwrap_or(title);
    let mut chars = title.chars();
    let title = chars
        .next()
        .map(|c| c.to_lowercase().chain(chars).collect::<String>())
        .unwrap_or_default();
    out.push_str(&format!("\n## `[{}]` — {title}\n\n", section.key));
    for paragraph in paragraphs.iter().skip(1) {
        out.push_str(paragraph);
        out.push_str("\n\n");
    }
    out.push_str("| field | type | default | range | symbol or source | meaning |\n");
    out.push_str("|---|---|---|---|---|---|\n");
    for field in &section.fields {
        out.push_str(&row(section, field));
    }
}

fn row(section: &SectionInfo, field: &FieldInfo) -> String {
    let default = section
        .defaults
        .get(field.name)
        .map_or_else(String::new, |v| format!("`{v}`"));
    let range = field.check.to_string();
    let source = if field.source.is_empty() {
        "–"
    } else {
        field.source
    };
    let doc = paragraphs(field.doc).join(" ");
    format!(
        "| `{}` | {} | {} | {} | {} | {} |\n",
        field.name,
        field.kind,
        cell(&default),
        if range.is_empty() {
            "–".to_owned()
        } else {
            cell(&range)
        },
        cell(source),
        cell(&doc)
    )
}

/// A doc comment's lines joined into paragraphs (blank lines separate them).
fn paragraphs(doc: &[&str]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut current = Vec::new();
    for line in doc {
        let line = line.trim();
        if line.is_empty() {
            if !current.is_empty() {
                out.push(current.join(" "));
                current.clear();
            }
        } else {
            current.push(line);
        }
    }
    if !current.is_empty() {
        out.push(current.join(" "));
    }
    out
}

/// Text safe in a markdown table cell: pipes escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/configuration.md is what the declarations make (as rust-analyzer keeps its
    /// generated config docs current). Outside CI a stale file is rewritten, and the test
    /// fails so the change is seen and committed.
    #[test]
    fn the_reference_is_current() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/configuration.md");
        let want = markdown();
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        if have != want {
            if std::env::var_os("CI").is_none() {
                crate::files::write_atomic(&path, want.as_bytes()).expect("rewrite the reference");
            }
            panic!(
                "docs/configuration.md was not current with crates/config/src/sections/*.rs{}",
                if std::env::var_os("CI").is_none() {
                    "; it has been rewritten: review and commit it"
                } else {
                    ""
                }
            );
        }
    }

    #[test]
    fn every_field_has_a_doc_that_does_not_repeat_its_default() {
        for section in Config::sections() {
            for field in &section.fields {
                let doc = paragraphs(field.doc).join(" ");
                assert!(!doc.is_empty(), "{}.{} has no doc", section.key, field.name);
                assert!(
                    !doc.contains("Default "),
                    "{}.{}'s doc repeats its default: {doc}",
                    section.key,
                    field.name
                );
            }
            assert!(
                !paragraphs(section.doc).is_empty(),
                "[{}] has no doc",
                section.key
            );
        }
    }

    #[test]
    fn every_field_of_the_toml_is_declared_and_has_a_default_in_the_reference() {
        let value: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("toml");
        let sections = Config::sections();
        assert_eq!(value.len(), sections.len());
        let text = markdown();
        for section in &sections {
            let table = value[section.key].as_table().expect("a table");
            let names: Vec<&str> = section.fields.iter().map(|f| f.name).collect();
            let mut keys: Vec<&str> = table.keys().map(String::as_str).collect();
            keys.sort_unstable();
            let mut sorted = names.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, keys, "[{}]", section.key);
            for (name, v) in table {
                assert!(text.contains(&format!("| `{name}` |")), "{name}");
                assert!(text.contains(&format!("`{v}`")), "{name} = {v}");
            }
        }
    }

    #[test]
    fn tables_have_one_cell_per_column() {
        for line in markdown().lines().filter(|l| l.starts_with("| `")) {
            let cells = line.replace("\\|", "").matches('|').count();
            assert_eq!(cells, 7, "{line}");
        }
    }
}
