//! Text on pictures: labels placed where they overlap nothing already placed, titles, and
//! legends, drawn with the embedded font over a raster picture.

use image::{Rgb, RgbImage};
use plotters::prelude::*;
use plotters::style::FontStyle;

/// DejaVu Sans, cut to printable ASCII (and dashes): pictures need a font and the machine may
/// have none. Its licence is `assets/fonts/DejaVuSans-LICENSE.txt`.
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans-ASCII.ttf");

use crate::VizError;

/// Registers the embedded font as plotters' `sans-serif` (once per process).
pub fn register_font() -> Result<(), VizError> {
    static FONT_OK: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *FONT_OK.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok { Ok(()) } else { Err(VizError::Font) }
}

/// An axis-aligned pixel rectangle: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

impl Rect {
    fn overlaps(&self, o: &Rect) -> bool {
        self.x < o.x + o.w && o.x < self.x + self.w && self.y < o.y + o.h && o.y < self.y + self.h
    }

    fn inside(&self, w: u32, h: u32) -> bool {
        self.x >= 0 && self.y >= 0 && self.x + self.w <= w as i32 && self.y + self.h <= h as i32
    }
}

/// The printable form of `text` for the embedded font (ASCII only): other characters become
/// `?`, so a caption in another script still shows that something is there.
pub fn printable(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\u{2013}' | '\u{2014}' => '-',
            '\u{b2}' => '2',
            c if c.is_ascii() && !c.is_ascii_control() => c,
            _ => '?',
        })
        .collect()
}

/// The size in pixels of `text` at `size_px`.
pub fn text_size(text: &str, size_px: u32) -> (i32, i32) {
    let font = ("sans-serif", f64::from(size_px)).into_font();
    match font.box_size(&printable(text)) {
        Ok((w, h)) => (w as i32, (h as i32).max(size_px as i32)),
        // An estimate: DejaVu Sans averages about 0.55 em per character.
        Err(_) => (
            (text.len() as f32 * size_px as f32 * 0.55) as i32,
            size_px as i32,
        ),
    }
}

struct Item {
    text: String,
    at: (i32, i32),
    size_px: u32,
    colour: [u8; 3],
    backdrop: bool,
}

/// Collects text to draw over a picture, keeping labels clear of each other.
pub struct Annotator {
    width: u32,
    height: u32,
    taken: Vec<Rect>,
    items: Vec<Item>,
    /// Labels that found no free place.
    pub dropped: usize,
}

/// Pixels between a label and its anchor, and around a label's backdrop.
const PAD: i32 = 2;

impl Annotator {
    /// An empty set of labels for a `width` × `height` picture.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            taken: Vec::new(),
            items: Vec::new(),
            dropped: 0,
        }
    }

    /// Keeps labels off `rect` (a marker, a legend).
    pub fn reserve(&mut self, rect: Rect) {
        self.taken.push(rect);
    }

    /// Keeps labels off a disc of radius `r` around `at`.
    pub fn reserve_disc(&mut self, at: (i32, i32), r: i32) {
        self.reserve(Rect {
            x: at.0 - r,
            y: at.1 - r,
            w: 2 * r + 1,
            h: 2 * r + 1,
        });
    }

    /// Places `text` next to `anchor` (right, left, above, below, then the corners, `gap`
    /// pixels away) where it overlaps no placed label or reserved area and stays inside the
    /// picture; `centred` tries the anchor itself first. Returns false (and counts it in
    /// `dropped`) when no place is free.
    pub fn label(
        &mut self,
        text: &str,
        anchor: (i32, i32),
        gap: i32,
        size_px: u32,
        colour: [u8; 3],
        centred: bool,
    ) -> bool {
        let (w, h) = text_size(text, size_px);
        let (ax, ay) = anchor;
        let mid_y = ay - h / 2;
        let mut spots = Vec::with_capacity(9);
        if centred {
            spots.push((ax - w / 2, mid_y));
        }
        spots.extend([
            (ax + gap, mid_y),
            (ax - gap - w, mid_y),
            (ax - w / 2, ay - gap - h),
            (ax - w / 2, ay + gap),
            (ax + gap, ay - gap - h),
            (ax - gap - w, ay - gap - h),
            (ax + gap, ay + gap),
            (ax - gap - w, ay + gap),
        ]);
        for (x, y) in spots {
            let rect = Rect {
                x: x - PAD,
                y: y - PAD,
                w: w + 2 * PAD,
                h: h + 2 * PAD,
            };
            if rect.inside(self.width, self.height) && !self.taken.iter().any(|t| t.overlaps(&rect))
            {
                self.taken.push(rect);
                self.items.push(Item {
                    text: text.to_owned(),
                    at: (x, y),
                    size_px,
                    colour,
                    backdrop: true,
                });
                return true;
            }
        }
        self.dropped += 1;
        false
    }

    /// Draws `text` with its top-left at `at`, whatever it overlaps (titles, legends), and
    /// keeps labels off it.
    pub fn put(&mut self, text: &str, at: (i32, i32), size_px: u32, colour: [u8; 3]) {
        let (w, h) = text_size(text, size_px);
        self.taken.push(Rect {
            x: at.0,
            y: at.1,
            w,
            h,
        });
        self.items.push(Item {
            text: text.to_owned(),
            at,
            size_px,
            colour,
            backdrop: false,
        });
    }

    /// Draws every label onto `img` (a white, mostly opaque backdrop under each placed label).
    pub fn draw(self, img: &mut RgbImage) -> Result<(), VizError> {
        register_font()?;
        for it in self.items.iter().filter(|it| it.backdrop) {
            let (w, h) = text_size(&it.text, it.size_px);
            blend_rect(
                img,
                Rect {
                    x: it.at.0 - PAD,
                    y: it.at.1 - PAD,
                    w: w + 2 * PAD,
                    h: h + 2 * PAD,
                },
                [255, 255, 255],
                0.78,
            );
        }
        let (w, h) = img.dimensions();
        let root = BitMapBackend::with_buffer(img.as_mut(), (w, h)).into_drawing_area();
        for it in &self.items {
            let [r, g, b] = it.colour;
            let style = ("sans-serif", f64::from(it.size_px))
                .into_font()
                .color(&RGBColor(r, g, b));
            root.draw(&Text::new(printable(&it.text), it.at, style))
                .map_err(|e| VizError::Draw(format!("a label: {e}")))?;
        }
        root.present()
            .map_err(|e| VizError::Draw(format!("labels: {e}")))
    }
}

/// Mixes `colour` into the pixels of `rect` with weight `alpha`.
pub fn blend_rect(img: &mut RgbImage, rect: Rect, colour: [u8; 3], alpha: f32) {
    let (w, h) = img.dimensions();
    for y in rect.y.max(0)..(rect.y + rect.h).min(h as i32) {
        for x in rect.x.max(0)..(rect.x + rect.w).min(w as i32) {
            let p = img.get_pixel_mut(x as u32, y as u32);
            for (c, t) in p.0.iter_mut().zip(colour) {
                *c = (f32::from(*c) * (1.0 - alpha) + f32::from(t) * alpha).round() as u8;
            }
        }
    }
}

/// Fills `rect` with `colour`.
pub fn fill_rect(img: &mut RgbImage, rect: Rect, colour: [u8; 3]) {
    blend_rect(img, rect, colour, 1.0);
}

/// Draws a 1-pixel outline of `rect`.
pub fn outline_rect(img: &mut RgbImage, rect: Rect, colour: [u8; 3]) {
    let (w, h) = img.dimensions();
    let mut put = |x: i32, y: i32| {
        if x >= 0 && y >= 0 && x < w as i32 && y < h as i32 {
            img.put_pixel(x as u32, y as u32, Rgb(colour));
        }
    };
    for x in rect.x..rect.x + rect.w {
        put(x, rect.y);
        put(x, rect.y + rect.h - 1);
    }
    for y in rect.y..rect.y + rect.h {
        put(rect.x, y);
        put(rect.x + rect.w - 1, y);
    }
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Swatch {
    /// A filled square (a room type).
    Fill([u8; 3]),
    /// A filled square with a darker outline (a piece of furniture).
    Boxed([u8; 3], [u8; 3]),
    /// A dot (an object).
    Dot([u8; 3]),
    /// A ring (a target).
    Ring([u8; 3]),
    /// A thick line (a path, a wall).
    Line([u8; 3]),
    /// A numbered disc (a visit).
    Numbered([u8; 3]),
}

/// Draws a legend panel: `title`, then one row per entry, in `area` of `img`; its text goes
/// through `ann`.
pub fn legend(
    img: &mut RgbImage,
    ann: &mut Annotator,
    area: Rect,
    title: &str,
    entries: &[(Swatch, String)],
) {
    fill_rect(img, area, [250, 250, 250]);
    outline_rect(img, area, [180, 180, 180]);
    ann.reserve(area);
    let (x0, mut y) = (area.x + 12, area.y + 10);
    ann.put(title, (x0, y), 15, [20, 20, 20]);
    y += 26;
    let row = 22;
    for (swatch, text) in entries {
        let (cx, cy) = (x0 + 8, y + 7);
        match *swatch {
            Swatch::Fill(c) => fill_rect(
                img,
                Rect {
                    x: x0,
                    y,
                    w: 16,
                    h: 14,
                },
                c,
            ),
            Swatch::Boxed(fill, line) => {
                let r = Rect {
                    x: x0,
                    y,
                    w: 16,
                    h: 14,
                };
                fill_rect(img, r, fill);
                outline_rect(img, r, line);
            }
            Swatch::Dot(c) => {
                crate::pictures::disc(img, (cx as u32, cy as u32), 5, [255, 255, 255]);
                crate::pictures::disc(img, (cx as u32, cy as u32), 4, c);
            }
            Swatch::Ring(c) => crate::pictures::ring(img, (cx as u32, cy as u32), 7, 2, c),
            Swatch::Line(c) => fill_rect(
                img,
                Rect {
                    x: x0,
                    y: cy - 1,
                    w: 18,
                    h: 3,
                },
                c,
            ),
            Swatch::Numbered(c) => {
                crate::pictures::disc(img, (cx as u32, cy as u32), 7, c);
                ann.put("1", (cx - 3, cy - 6), 11, [255, 255, 255]);
            }
        }
        ann.put(text, (x0 + 26, y), 13, [40, 40, 40]);
        y += row;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_never_overlap_and_stay_inside() {
        register_font().expect("font");
        let mut ann = Annotator::new(200, 120);
        let mut placed = 0;
        for i in 0..40 {
            if ann.label(&format!("label {i}"), (100, 60), 6, 12, [0, 0, 0], false) {
                placed += 1;
            }
        }
        assert!(placed >= 2, "room for a few around one anchor: {placed}");
        assert_eq!(placed + ann.dropped, 40);
        for (i, a) in ann.taken.iter().enumerate() {
            assert!(a.inside(200, 120));
            for b in &ann.taken[i + 1..] {
                assert!(!a.overlaps(b), "{a:?} overlaps {b:?}");
            }
        }
    }

    #[test]
    fn labels_at_anchors_far_apart_are_all_placed() {
        register_font().expect("font");
        let mut ann = Annotator::new(400, 300);
        for (i, at) in [(60, 40), (300, 40), (60, 250), (300, 250)]
            .into_iter()
            .enumerate()
        {
            assert!(ann.label(&format!("carrier {i}"), at, 4, 12, [0, 0, 0], true));
        }
        assert_eq!(ann.dropped, 0);
        // Reserved areas are kept clear: a label whose every spot is reserved is dropped.
        ann.reserve(Rect {
            x: 100,
            y: 100,
            w: 200,
            h: 100,
        });
        assert!(!ann.label("hidden", (200, 150), 4, 12, [0, 0, 0], true));
        assert_eq!(ann.dropped, 1);
    }

    #[test]
    fn text_is_measured_by_the_font() {
        register_font().expect("font");
        let (short, h) = text_size("mug", 12);
        let (long, _) = text_size("a much longer caption", 12);
        assert!(short > 10 && long > 3 * short, "{short} {long}");
        assert!((12..=18).contains(&h), "{h}");
        assert_eq!(printable("Küche – 12 m²"), "K?che - 12 m2");
    }
}
