//! Pictures for people: rendered frames as PNG.

use std::path::Path;

use anyhow::Context;
use image::{Rgb, RgbImage};
use oon_sim::Frame;

/// Writes the frame's colour image and its depth (near bright, far dark, no reading black)
/// side by side, atomically.
pub fn save_rgb_depth(frame: &Frame, depth_max_m: f32, out: &Path) -> anyhow::Result<()> {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let mut img = RgbImage::new(2 * w, h);
    for v in 0..h {
        for u in 0..w {
            let i = (v * w + u) as usize;
            img.put_pixel(u, v, Rgb(frame.rgb[i]));
            let d = frame.depth_m[i];
            let g = if d > 0.0 {
                (255.0 * (1.0 - (d / depth_max_m).clamp(0.0, 1.0) * 0.85)) as u8
            } else {
                0
            };
            img.put_pixel(w + u, v, Rgb([g, g, g]));
        }
    }
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .context("cannot encode PNG")?;
    oon_config::files::write_atomic(out, &bytes)
        .with_context(|| format!("cannot write {}", out.display()))
}
