//! Pictures of mapping on real frames: a frame with the detections the map received (each
//! mask tinted, its extent outlined, its caption and score), and an instance map from above
//! (each object's points in its own colour over the floor's, labelled with its caption).

use std::path::Path;

use image::{Rgb, RgbImage};
use oon_mapping::{Detection, InstanceMap};

use oon_export::palette::instance_colour;

use crate::VizError;
use crate::annotate::{Annotator, Rect, outline_rect, register_font};
use crate::pictures::write_png;

/// The frame `pixels` (`width` × `height`, row-major) with `detections` drawn over it: each
/// mask tinted in its own colour, the mask's extent outlined, and its first caption with its
/// confidence beside it. Written atomically as PNG.
pub fn save_detections(
    pixels: &[[u8; 3]],
    width: u32,
    height: u32,
    detections: &[Detection],
    out: &Path,
) -> Result<(), VizError> {
    register_font()?;
    let mut img = RgbImage::from_fn(width, height, |x, y| {
        Rgb(pixels
            .get((y * width + x) as usize)
            .copied()
            .unwrap_or([0, 0, 0]))
    });
    let mut ann = Annotator::new(width, height);
    for (k, d) in detections.iter().enumerate() {
        let c = instance_colour(k as u32);
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
        for &i in &d.mask {
            let (x, y) = (i % width, i / width);
            if y >= height {
                continue;
            }
            let p = img.get_pixel_mut(x, y);
            for (v, tint) in p.0.iter_mut().zip(c) {
                *v = (f32::from(*v) * 0.5 + f32::from(tint) * 0.5) as u8;
            }
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        if x0 > x1 {
            continue;
        }
        let rect = Rect {
            x: x0 as i32,
            y: y0 as i32,
            w: (x1 - x0 + 1) as i32,
            h: (y1 - y0 + 1) as i32,
        };
        outline_rect(&mut img, rect, c);
        let caption = d.captions.first().map_or("?", String::as_str);
        let text = format!("{caption} {:.2}", d.confidence);
        ann.label(&text, (x0 as i32 + 4, y0 as i32 + 10), 2, 13, c, false);
    }
    ann.draw(&mut img)?;
    write_png(&img, out)
}

/// The map from above (world x right, y up, z up out of the picture) at `px_per_m`: floor
/// points light grey, wall points dark grey, each object's points in its own colour, labelled
/// with its most frequent caption. Written atomically as PNG.
pub fn save_map_from_above(map: &InstanceMap, px_per_m: f32, out: &Path) -> Result<(), VizError> {
    register_font()?;
    let all = map
        .objects
        .iter()
        .flat_map(|o| o.points_in_world.iter())
        .chain(&map.structure.floor_points_in_world)
        .chain(&map.structure.wall_points_in_world);
    let (mut lo, mut hi) = (
        glam::Vec2::splat(f32::INFINITY),
        glam::Vec2::splat(f32::NEG_INFINITY),
    );
    for p in all {
        lo = lo.min(p.truncate());
        hi = hi.max(p.truncate());
    }
    if !(lo.x.is_finite() && hi.x.is_finite()) {
        return Err(VizError::no_points());
    }
    let margin = 0.3;
    let (lo, hi) = (
        lo - glam::Vec2::splat(margin),
        hi + glam::Vec2::splat(margin),
    );
    let size = (hi - lo) * px_per_m;
    let (w, h) = (size.x.ceil().max(1.0) as u32, size.y.ceil().max(1.0) as u32);
    let pixel = |p: glam::Vec3| -> Option<(u32, u32)> {
        let q = (p.truncate() - lo) * px_per_m;
        let (u, v) = (q.x.floor() as i64, (size.y - q.y).floor() as i64);
        (u >= 0 && v >= 0 && u < i64::from(w) && v < i64::from(h)).then_some((u as u32, v as u32))
    };
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    for p in &map.structure.floor_points_in_world {
        if let Some((u, v)) = pixel(*p) {
            img.put_pixel(u, v, Rgb([215, 215, 215]));
        }
    }
    for p in &map.structure.wall_points_in_world {
        if let Some((u, v)) = pixel(*p) {
            img.put_pixel(u, v, Rgb([90, 90, 90]));
        }
    }
    let mut ann = Annotator::new(w, h);
    for (k, o) in map.objects.iter().enumerate() {
        let c = instance_colour(k as u32);
        for p in &o.points_in_world {
            if let Some((u, v)) = pixel(*p) {
                img.put_pixel(u, v, Rgb(c));
            }
        }
        let centre = o.bbox.center;
        if let (Some((u, v)), Some(caption)) = (pixel(centre), o.captions.first()) {
            ann.label(&caption.text, (u as i32, v as i32), 4, 13, c, true);
        }
    }
    ann.draw(&mut img)?;
    write_png(&img, out)
}
