//! Words for an object's looks: colour names, material adjectives, and the captions a
//! captioner would give.

use oon_llm::names::type_phrase;
pub use oon_llm::names::{COLOURS, colour_name};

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
}
