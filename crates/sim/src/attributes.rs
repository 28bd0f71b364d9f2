//! Words for an object's looks: colour names, material adjectives, and the captions a
//! captioner would give.

use oon_core::names::type_phrase;
pub use oon_core::names::{COLOURS, colour_name};

use crate::SceneObject;

/// The adjective for one of ProcTHOR's material categories, if it is a material at all
/// (ProcTHOR also files object-specific materials under the object's own name).
pub fn material_adjective(category: &str) -> Option<&'static str> {
    Some(match category {
        "Wood" => "wooden",
        "Metal" => "metal",
        "Plastic" => "plastic",
        "Glass" => "glass",
        "Fabric" => "fabric",
        "Wax" => "wax",
        "Paper" => "paper",
        "Ceramic" => "ceramic",
        "Stone" => "stone",
        "Leather" => "leather",
        _ => return None,
    })
}

/// The words of a ProcTHOR material name, lower case: split at non-letters and at
/// camel-case humps ("Porcelain_Off_White_Mat" → porcelain, off, white, mat;
/// "LightBlueRubber" → light, blue, rubber; "GREYGRANITE" → greygranite).
fn name_words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    for chunk in name.split(|c: char| !c.is_ascii_alphabetic()) {
        let mut word = String::new();
        let mut prev_lower = false;
        for c in chunk.chars() {
            if c.is_ascii_uppercase() && prev_lower && !word.is_empty() {
                words.push(std::mem::take(&mut word));
            }
            prev_lower = c.is_ascii_lowercase();
            word.push(c.to_ascii_lowercase());
        }
        if !word.is_empty() {
            words.push(word);
        }
    }
    words
}

/// Whether `word` is `stem`, or `stem` joined to a word of four letters or more
/// ("greygranite", "blueplastic"; not "redo" nor "hammered").
fn word_is(word: &str, stem: &str) -> bool {
    word == stem || (word.starts_with(stem) && word.len() >= stem.len() + 4)
}

/// The colour (in [`COLOURS`]' names) a ProcTHOR material name names, if any: the first of
/// its words that is a colour name or a shade of one (grey, maroon, teal, aqua).
pub fn colour_in_material_name(name: &str) -> Option<&'static str> {
    const SHADES: [(&str, &str); 4] = [
        ("grey", "gray"),
        ("maroon", "red"),
        ("teal", "green"),
        ("aqua", "blue"),
    ];
    name_words(name).iter().find_map(|w| {
        COLOURS
            .iter()
            .map(|(n, _)| (*n, *n))
            .chain(SHADES)
            .find(|(stem, _)| word_is(w, stem))
            .map(|(_, colour)| colour)
    })
}

/// The material category (as ProcTHOR names them: `Ceramic`, `Metal`, …, each with a
/// [`material_adjective`]) a ProcTHOR material name names, if any ("Porcelain_Off_White_Mat"
/// → `Ceramic`, "BlackPlastic" → `Plastic`, "DarkWoodSmooth2" → `Wood`).
pub fn material_in_name(name: &str) -> Option<&'static str> {
    const STEMS: [(&str, &str); 16] = [
        ("porcelain", "Ceramic"),
        ("ceramic", "Ceramic"),
        ("glass", "Glass"),
        ("plastic", "Plastic"),
        ("plasitc", "Plastic"),
        ("metal", "Metal"),
        ("steel", "Metal"),
        ("aluminum", "Metal"),
        ("iron", "Metal"),
        ("copper", "Metal"),
        ("brass", "Metal"),
        ("wood", "Wood"),
        ("fabric", "Fabric"),
        ("cloth", "Fabric"),
        ("leather", "Leather"),
        ("granite", "Stone"),
    ];
    name_words(name).iter().find_map(|w| {
        STEMS
            .iter()
            .find(|(stem, _)| word_is(w, stem) || w.ends_with(stem))
            .map(|(_, category)| *category)
    })
}

/// The captions a perfect captioner gives an object, most frequent first, with counts: its
/// full description (colour, material, category) and its bare category.
pub fn captions(object: &SceneObject) -> Vec<(String, u32)> {
    let noun = type_phrase(&object.object_type);
    let mut words: Vec<&str> = Vec::new();
    if let Some(rgb) = object.color_rgb {
        words.push(colour_name(rgb));
    }
    if let Some(m) = object.materials.iter().find_map(|m| material_adjective(m)) {
        words.push(m);
    }
    if words.is_empty() {
        return vec![(noun, 3)];
    }
    let full = format!("{} {noun}", words.join(" "));
    vec![(full, 2), (noun, 1)]
}

/// Other words a captioner may use for an object category (as words, e.g. "counter top").
pub fn synonyms(noun: &str) -> &'static [&'static str] {
    match noun {
        "mug" => &["cup", "coffee mug"],
        "cup" => &["mug", "glass"],
        "sofa" => &["couch"],
        "television" => &["tv", "monitor"],
        "counter top" => &["kitchen counter", "countertop"],
        "dining table" => &["table"],
        "coffee table" => &["low table"],
        "side table" => &["night stand", "end table"],
        "tv stand" => &["tv cabinet", "media console"],
        "cell phone" => &["phone", "smartphone"],
        "remote control" => &["remote"],
        "laptop" => &["notebook computer"],
        "book" => &["novel", "hardcover book"],
        "bowl" => &["dish"],
        "plate" => &["dish"],
        "pillow" => &["cushion"],
        "garbage can" => &["trash can", "bin"],
        "alarm clock" => &["clock"],
        "fridge" => &["refrigerator"],
        "house plant" => &["potted plant"],
        "spray bottle" => &["bottle"],
        "wine bottle" => &["bottle"],
        "desk lamp" => &["lamp"],
        "floor lamp" => &["lamp"],
        "arm chair" => &["armchair"],
        "dresser" => &["chest of drawers"],
        _ => &[],
    }
}

/// Categories a captioner confuses an object category with.
pub fn confusables(noun: &str) -> &'static [&'static str] {
    match noun {
        "mug" | "cup" => &["bowl", "vase", "cup", "mug"],
        "bowl" => &["plate", "cup"],
        "plate" => &["bowl", "tray"],
        "book" => &["box", "notebook", "laptop"],
        "laptop" => &["book", "tablet"],
        "cell phone" => &["remote control", "credit card"],
        "remote control" => &["cell phone"],
        "vase" => &["bottle", "cup"],
        "candle" => &["cup", "vase"],
        "apple" => &["tomato", "ball"],
        "tomato" => &["apple"],
        "pillow" => &["teddy bear", "blanket"],
        "statue" => &["vase"],
        "alarm clock" => &["box"],
        "dining table" | "coffee table" | "side table" | "desk" => {
            &["desk", "table", "counter top"]
        }
        "chair" | "arm chair" | "stool" => &["chair", "stool", "sofa"],
        _ => &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_colours() {
        assert_eq!(colour_name([0.0, 0.0, 0.0]), "black");
        assert_eq!(colour_name([0.9, 0.1, 0.2]), "red");
        assert_eq!(colour_name([0.54, 0.11, 0.40]), "purple");
        assert_eq!(material_adjective("Wood"), Some("wooden"));
        assert_eq!(material_adjective("AlarmClock"), None);
    }

    #[test]
    fn reads_colours_and_materials_from_procthor_material_names() {
        let colour = colour_in_material_name;
        assert_eq!(colour("Porcelain_Off_White_Mat"), Some("white"));
        assert_eq!(colour("LightBlueRubber"), Some("blue"));
        assert_eq!(colour("GREYGRANITE"), Some("gray"));
        assert_eq!(colour("MaroonPlasticScratched"), Some("red"));
        assert_eq!(colour("BlackPlastic"), Some("black"));
        // "hammered" holds "red" but is no colour; nor is a material without one.
        assert_eq!(colour("HammeredMetal_AlbedoTransparency"), None);
        assert_eq!(colour("Mug_Mat1"), None);
        assert_eq!(material_in_name("Porcelain_Off_White_Mat"), Some("Ceramic"));
        assert_eq!(
            material_in_name("HammeredMetal_AlbedoTransparency"),
            Some("Metal")
        );
        assert_eq!(material_in_name("DarkWoodSmooth2"), Some("Wood"));
        assert_eq!(material_in_name("TealPlasitc"), Some("Plastic"));
        assert_eq!(material_in_name("Cup1_Mat"), None);
        for m in [
            "Ceramic", "Metal", "Wood", "Plastic", "Glass", "Fabric", "Leather", "Stone",
        ] {
            assert!(material_adjective(m).is_some(), "{m}");
        }
    }
}
