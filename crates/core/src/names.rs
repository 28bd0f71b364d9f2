//! Words for things: object-type names (`CounterTop` → "counter top") and the named colours
//! captions use.

/// The words of a CamelCase type name, lower case: `CounterTop` → "counter top",
/// `TVStand` → "tv stand", `CD` → "cd", `HousePlant` → "house plant".
pub fn type_phrase(type_name: &str) -> String {
    let chars: Vec<char> = type_name.chars().collect();
    let mut out = String::with_capacity(type_name.len() + 4);
    for (i, &c) in chars.iter().enumerate() {
        if i > 0 && c.is_uppercase() {
            let prev = chars[i - 1];
            let next_lower = chars.get(i + 1).is_some_and(|n| n.is_lowercase());
            if prev.is_lowercase() || prev.is_ascii_digit() || (prev.is_uppercase() && next_lower) {
                out.push(' ');
            }
        }
        if c == '_' {
            out.push(' ');
        } else {
            out.extend(c.to_lowercase());
        }
    }
    out
}

/// Lower-cases a caption and keeps only letters, digits and single spaces.
pub fn normalize_caption(caption: &str) -> String {
    let mut out = String::with_capacity(caption.len());
    let mut space = true;
    for c in caption.chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
            space = false;
        } else if !space {
            out.push(' ');
            space = true;
        }
    }
    out.trim_end().to_owned()
}

/// Named colours and their sRGB values in [0, 1].
pub const COLOURS: [(&str, [f32; 3]); 11] = [
    ("black", [0.05, 0.05, 0.05]),
    ("white", [0.95, 0.95, 0.95]),
    ("gray", [0.5, 0.5, 0.5]),
    ("red", [0.8, 0.1, 0.1]),
    ("orange", [0.95, 0.55, 0.1]),
    ("yellow", [0.95, 0.9, 0.15]),
    ("green", [0.15, 0.65, 0.2]),
    ("blue", [0.15, 0.3, 0.85]),
    ("purple", [0.5, 0.2, 0.65]),
    ("pink", [0.95, 0.6, 0.75]),
    ("brown", [0.45, 0.3, 0.15]),
];

/// The squared Euclidean distance of two colours.
fn distance2(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The name of the colour nearest to `rgb` (Euclidean in RGB).
pub fn colour_name(rgb: [f32; 3]) -> &'static str {
    COLOURS
        .iter()
        .map(|(name, c)| (*name, distance2(c, &rgb)))
        .fold(
            ("gray", f32::INFINITY),
            |b, x| if x.1 < b.1 { x } else { b },
        )
        .0
}

/// The colour word a person would give `rgb`: the nearest named colour, but only when `rgb`
/// lies nearer to it than half way to any other named colour (its own palette value's share
/// of the gap). A colour between names gets none: a light blue `[0.57, 0.7, 0.99]` is as near
/// "white" as "pink" and is neither. Goals that describe an object by words use this, so a
/// goal never names a colour the object does not plainly have.
pub fn clear_colour_name(rgb: [f32; 3]) -> Option<&'static str> {
    let dist = |a: &[f32; 3], b: &[f32; 3]| distance2(a, b).sqrt();
    let name = colour_name(rgb);
    let own = COLOURS.iter().find(|(n, _)| *n == name)?.1;
    let gap = COLOURS
        .iter()
        .filter(|(n, _)| *n != name)
        .map(|(_, c)| dist(c, &own))
        .fold(f32::INFINITY, f32::min);
    (dist(&rgb, &own) <= 0.5 * gap).then_some(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_camel_case() {
        assert_eq!(type_phrase("CounterTop"), "counter top");
        assert_eq!(type_phrase("TVStand"), "tv stand");
        assert_eq!(type_phrase("CD"), "cd");
        assert_eq!(type_phrase("HousePlant"), "house plant");
        assert_eq!(type_phrase("Mug"), "mug");
        assert_eq!(type_phrase("ToiletPaperHanger"), "toilet paper hanger");
        assert_eq!(normalize_caption("  The Black-Cup!! "), "the black cup");
    }

    #[test]
    fn a_colour_between_names_has_no_clear_name() {
        for (name, rgb) in COLOURS {
            assert_eq!(clear_colour_name(rgb), Some(name));
        }
        // A slightly dark red is still red.
        assert_eq!(clear_colour_name([0.7, 0.12, 0.1]), Some("red"));
        // Light blue: nearest "white" (0.46) but as near "pink"; a named colour would misdescribe it.
        assert_eq!(colour_name([0.57, 0.7, 0.99]), "white");
        assert_eq!(clear_colour_name([0.57, 0.7, 0.99]), None);
        // Magenta sits between purple and pink.
        assert_eq!(clear_colour_name([1.0, 0.0, 1.0]), None);
    }
}
