//! Names as the sources write them, turned into plain words.

/// The words of a WordNet synset name as BEHAVIOR writes it: `pack__of__ground_beef.n.01` →
/// "pack of ground beef", `electric_refrigerator.n.01` → "electric refrigerator". An
/// instance (`jar.n.01_2`) or a variable (`?jar.n.01`) names its synset's words too. `None`
/// for a name without a `.n.NN` sense.
pub fn synset_words(name: &str) -> Option<String> {
    let name = name.trim_start_matches('?');
    let (stem, rest) = name.split_once(".n.")?;
    if stem.is_empty() || !rest.starts_with(|c: char| c.is_ascii_digit()) {
        return None;
    }
    Some(plain(stem))
}

/// The synset of an instance: `jar.n.01_2` → `jar.n.01` (a synset stays itself).
pub fn instance_synset(instance: &str) -> &str {
    let name = instance.trim_start_matches('?');
    match name.rsplit_once('_') {
        Some((synset, n)) if n.chars().all(|c| c.is_ascii_digit()) && synset.contains(".n.") => {
            synset
        }
        _ => name,
    }
}

/// Lower case, `_` as spaces, single spaces: "TV stand" → "tv stand".
pub fn plain(text: &str) -> String {
    text.replace('_', " ")
        .split_whitespace()
        .map(str::to_lowercase)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Names the sources give one kind, each with the name the table uses (WordNet's synonyms
/// where BEHAVIOR writes a synset's first lemma and ProcTHOR or TextWorld another).
pub const SYNONYMS: [(&str, &str); 12] = [
    ("electric refrigerator", "fridge"),
    ("refrigerator", "fridge"),
    ("ashcan", "garbage can"),
    ("trash can", "garbage can"),
    ("chest of drawers", "dresser"),
    ("television receiver", "television"),
    ("tv", "television"),
    ("bedside table", "nightstand"),
    ("couch", "sofa"),
    ("washer", "washing machine"),
    ("clothes drier", "clothes dryer"),
    // BEHAVIOR's `hamper.n.02` ("a basket usually with a cover") holds laundry in every
    // definition that fills one: WordNet's clothes hamper, or laundry basket.
    ("hamper", "laundry basket"),
];

/// The table's name for `kind`: its synonym's, else itself.
pub fn canonical(kind: &str) -> &str {
    SYNONYMS
        .iter()
        .find(|(k, _)| *k == kind)
        .map_or(kind, |(_, c)| c)
}

/// The spelling key of a kind: its letters and digits only ("counter top" and "countertop"
/// are one kind).
pub fn spelling_key(kind: &str) -> String {
    kind.chars().filter(|c| c.is_alphanumeric()).collect()
}

/// A room's name as the table keys it: lower case, words joined by `_` (`LivingRoom`,
/// `living room` and `living_room` are all `living_room`).
pub fn room_kind(name: &str) -> String {
    oon_core::names::type_phrase(name.trim())
        .split(|c: char| c.is_whitespace() || c == '_' || c == '-')
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synsets_instances_and_variables_give_words() {
        assert_eq!(
            synset_words("pack__of__ground_beef.n.01").as_deref(),
            Some("pack of ground beef")
        );
        assert_eq!(synset_words("?jar.n.01").as_deref(), Some("jar"));
        assert_eq!(synset_words("jar.n.01_2").as_deref(), Some("jar"));
        assert_eq!(synset_words("kitchen"), None);
        assert_eq!(instance_synset("jar.n.01_2"), "jar.n.01");
        assert_eq!(instance_synset("?jar.n.01"), "jar.n.01");
        assert_eq!(instance_synset("jar.n.01"), "jar.n.01");
        assert_eq!(oon_core::names::type_phrase("TVStand"), "tv stand");
        assert_eq!(oon_core::names::type_phrase("CounterTop"), "counter top");
        assert_eq!(plain("TV  remote_control"), "tv remote control");
        assert_eq!(canonical("electric refrigerator"), "fridge");
        assert_eq!(canonical("sink"), "sink");
        assert_eq!(spelling_key("counter top"), spelling_key("countertop"));
    }

    #[test]
    fn rooms_are_keyed_alike_however_spelled() {
        for name in ["LivingRoom", "living room", "living_room", " Living  Room "] {
            assert_eq!(room_kind(name), "living_room", "{name}");
        }
        assert_eq!(room_kind("Kitchen"), "kitchen");
        assert_eq!(room_kind("childs_room"), "childs_room");
    }
}
