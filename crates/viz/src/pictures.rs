//! Pictures for people: rendered frames, top-down maps with paths, and plots, as PNG.

use std::path::Path;

use glam::Vec2;
use image::{Rgb, RgbImage};
use oon_geom::grid::CellState;
use oon_sim::{Frame, NavGrid, Scene};

use crate::VizError;

/// Writes the frame's colour image and its depth (near bright, far dark, no reading black)
/// side by side, atomically.
pub fn save_rgb_depth(frame: &Frame, depth_max_m: f32, out: &Path) -> Result<(), VizError> {
    let (w, h) = (frame.rgbd.intrinsics.width, frame.rgbd.intrinsics.height);
    let mut img = RgbImage::new(2 * w, h);
    for v in 0..h {
        for u in 0..w {
            let i = (v * w + u) as usize;
            img.put_pixel(u, v, Rgb(frame.rgbd.rgb[i]));
            let d = frame.rgbd.depth_m[i];
            let g = if d > 0.0 {
                (255.0 * (1.0 - (d / depth_max_m).clamp(0.0, 1.0) * 0.85)) as u8
            } else {
                0
            };
            img.put_pixel(w + u, v, Rgb([g, g, g]));
        }
    }
    write_png(&img, out)
}

/// Writes the frame's colour image alone (an image goal), atomically.
pub fn save_rgb(frame: &Frame, out: &Path) -> Result<(), VizError> {
    write_png(&rgb_image(frame), out)
}

/// The frame's colour image.
pub fn rgb_image(frame: &Frame) -> RgbImage {
    let (w, h) = (frame.rgbd.intrinsics.width, frame.rgbd.intrinsics.height);
    RgbImage::from_fn(w, h, |u, v| Rgb(frame.rgbd.rgb[(v * w + u) as usize]))
}

/// Room fill colours by type (shared with the exporters).
pub use oon_export::palette::room_colour;

/// A top-down picture of a scene at `px_per_m`: rooms coloured by type, the navigable area
/// tinted, furniture as dark boxes, small objects in their own colours, walls black, doors
/// as gaps. Written atomically as PNG.
pub fn save_top_down(
    scene: &Scene,
    nav: &NavGrid,
    px_per_m: f32,
    out: &Path,
) -> Result<(), VizError> {
    write_png(&top_down(scene, nav, px_per_m)?.0, out)
}

/// World x–y → pixel of a top-down picture.
#[derive(Debug, Clone, Copy)]
pub struct TopDown {
    lo: Vec2,
    size: Vec2,
    px_per_m: f32,
}

impl TopDown {
    /// Where a world point falls in the picture, in pixels (it may be outside).
    pub fn point(&self, point_in_world: Vec2) -> Vec2 {
        let q = (point_in_world - self.lo) * self.px_per_m;
        Vec2::new(q.x, self.size.y - q.y)
    }

    /// The pixel a world point falls in, if inside the picture.
    pub fn pixel(&self, point_in_world: Vec2) -> Option<(u32, u32)> {
        let q = (point_in_world - self.lo) * self.px_per_m;
        let (u, v) = (q.x.floor() as i64, (self.size.y - q.y).floor() as i64);
        (u >= 0 && v >= 0 && u < self.size.x.ceil() as i64 && v < self.size.y.ceil() as i64)
            .then_some((u as u32, v as u32))
    }
}

/// The picture of [`save_top_down`] and its projection.
pub fn top_down(
    scene: &Scene,
    nav: &NavGrid,
    px_per_m: f32,
) -> Result<(RgbImage, TopDown), VizError> {
    let (lo, hi) = scene.floor_bounds().ok_or_else(VizError::no_rooms)?;
    let margin = 0.3;
    let (lo, hi) = (lo - Vec2::splat(margin), hi + Vec2::splat(margin));
    let size = (hi - lo) * px_per_m;
    let (w, h) = (size.x.ceil().max(1.0) as u32, size.y.ceil().max(1.0) as u32);
    // Pixel centre → world point; image rows grow downwards, world y upwards.
    let world = |u: u32, v: u32| {
        Vec2::new(
            lo.x + (u as f32 + 0.5) / px_per_m,
            hi.y - (v as f32 + 0.5) / px_per_m,
        )
    };
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let objects: Vec<(Vec<Vec2>, [u8; 3])> = scene
        .objects
        .iter()
        .map(|o| {
            let colour = if o.parent.is_some() {
                o.color_rgb.map_or([200, 40, 40], |rgb| {
                    rgb.map(|x| (x.clamp(0.0, 1.0) * 255.0) as u8)
                })
            } else {
                [120, 100, 85]
            };
            (o.bbox.footprint(), colour)
        })
        .collect();
    for v in 0..h {
        for u in 0..w {
            let p = world(u, v);
            let mut c = match scene
                .rooms
                .iter()
                .find(|r| oon_geom::polygon::contains(&r.floor_polygon, p))
            {
                Some(r) => room_colour(&r.room_type),
                None => continue,
            };
            if nav
                .grid
                .cell_at(p)
                .is_some_and(|cell| nav.grid.get(cell) == CellState::Free)
            {
                c = [
                    c[0].saturating_sub(18),
                    c[1].saturating_sub(8),
                    c[2].saturating_sub(18),
                ];
            }
            for (footprint, colour) in &objects {
                if oon_geom::polygon::contains(footprint, p) {
                    c = *colour;
                }
            }
            img.put_pixel(u, v, Rgb(c));
        }
    }
    // Walls (door holes left open), drawn as 2-pixel lines.
    let wall_px = |p: Vec2| -> Option<(u32, u32)> {
        let q = (p - lo) * px_per_m;
        let (u, v) = (q.x.floor() as i64, (size.y - q.y).floor() as i64);
        (u >= 0 && v >= 0 && u < i64::from(w) && v < i64::from(h)).then_some((u as u32, v as u32))
    };
    for wall in &scene.walls {
        let len = wall.start.distance(wall.end);
        let steps = (len * px_per_m * 2.0).ceil() as usize;
        for k in 0..=steps {
            let t = k as f32 / steps.max(1) as f32;
            let p = wall.start + (wall.end - wall.start) * t;
            let in_door = scene.doors.iter().any(|d| {
                let ab = d.end - d.start;
                let s = ((p - d.start).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                p.distance(d.start + ab * s) < 0.5 / px_per_m + 0.01 && s > 0.0 && s < 1.0
            });
            if in_door {
                continue;
            }
            if let Some((u, v)) = wall_px(p) {
                img.put_pixel(u, v, Rgb([30, 30, 30]));
                if u + 1 < w {
                    img.put_pixel(u + 1, v, Rgb([30, 30, 30]));
                }
                if v + 1 < h {
                    img.put_pixel(u, v + 1, Rgb([30, 30, 30]));
                }
            }
        }
    }
    Ok((img, TopDown { lo, size, px_per_m }))
}

/// A disc of radius `r` pixels.
pub fn disc(img: &mut RgbImage, at: (u32, u32), r: i64, c: [u8; 3]) {
    for dv in -r..=r {
        for du in -r..=r {
            if du * du + dv * dv <= r * r {
                let (u, v) = (i64::from(at.0) + du, i64::from(at.1) + dv);
                if u >= 0 && v >= 0 && u < i64::from(img.width()) && v < i64::from(img.height()) {
                    img.put_pixel(u as u32, v as u32, Rgb(c));
                }
            }
        }
    }
}

/// A ring of outer radius `r` and `thickness` pixels.
pub fn ring(img: &mut RgbImage, at: (u32, u32), r: i64, thickness: i64, c: [u8; 3]) {
    let inner = (r - thickness).max(0);
    for dv in -r..=r {
        for du in -r..=r {
            let d2 = du * du + dv * dv;
            if d2 <= r * r && d2 > inner * inner {
                let (u, v) = (i64::from(at.0) + du, i64::from(at.1) + dv);
                if u >= 0 && v >= 0 && u < i64::from(img.width()) && v < i64::from(img.height()) {
                    img.put_pixel(u as u32, v as u32, Rgb(c));
                }
            }
        }
    }
}

/// A line `thickness` pixels wide from `a` to `b` (pixel coordinates).
pub fn line(img: &mut RgbImage, a: Vec2, b: Vec2, thickness: i64, c: [u8; 3]) {
    let steps = (a.distance(b) * 2.0).ceil().max(1.0) as usize;
    for k in 0..=steps {
        let p = a.lerp(b, k as f32 / steps as f32);
        if p.x >= 0.0 && p.y >= 0.0 {
            disc(img, (p.x as u32, p.y as u32), thickness / 2, c);
        }
    }
}

/// Colours of the goals' paths, in order (then repeated).
pub const PATH_COLOURS: [[u8; 3]; 5] = [
    [230, 25, 75],
    [0, 130, 200],
    [245, 130, 48],
    [145, 30, 180],
    [60, 180, 75],
];

/// The house from above with the robot's path of each goal in its own colour
/// ([`PATH_COLOURS`]: goal 1 red, 2 blue, 3 orange, 4 purple, 5 green), a black dot where
/// each goal started, a ring in the goal's colour around its true target (where it was
/// when the goal was given), and a white-centred dot where the robot stopped.
pub fn save_paths(
    scene: &Scene,
    nav: &NavGrid,
    seq: &oon_sim::TaskSequence,
    run: &oon_bench::SequenceRun,
    out: &Path,
) -> Result<(), VizError> {
    let px_per_m = 40.0;
    let (mut img, proj) = top_down(scene, nav, px_per_m)?;
    for (i, path) in run.paths.iter().enumerate() {
        let c = PATH_COLOURS[i % PATH_COLOURS.len()];
        for w in path.windows(2) {
            let steps = (w[0].distance(w[1]) * px_per_m * 2.0).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let p = w[0].lerp(w[1], k as f32 / steps as f32);
                if let Some(px) = proj.pixel(p) {
                    disc(&mut img, px, 1, c);
                }
            }
        }
        if let Some(px) = path.first().and_then(|p| proj.pixel(*p)) {
            disc(&mut img, px, 4, [0, 0, 0]);
        }
        let target = seq
            .goals
            .get(i)
            .zip(seq.scene_at(i))
            .and_then(|(g, s)| s.object(&g.target_id));
        if let Some(px) = target.and_then(|o| proj.pixel(o.bbox.center.truncate())) {
            disc(&mut img, px, 8, c);
            disc(&mut img, px, 5, [255, 255, 255]);
            disc(&mut img, px, 3, c);
        }
        if let Some(px) = path.last().and_then(|p| proj.pixel(*p)) {
            disc(&mut img, px, 5, c);
            disc(&mut img, px, 2, [255, 255, 255]);
        }
    }
    write_png(&img, out)
}

/// A plotted series: its name, and at x = 1, 2, … a value with its interval `(mean, lo, hi)`.
pub type Series = (String, Vec<(f32, f32, f32)>);

/// A line plot of `series` (each value's interval drawn as an error bar) against `x_label` / `y_label`, y from 0 to 1, one colour per
/// series (the first red, then blue, orange, purple, green), with a legend; written as PNG.
pub fn save_line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    out: &Path,
) -> Result<(), VizError> {
    use plotters::prelude::*;
    crate::annotate::register_font()?;
    let (w, h) = (800u32, 500u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let longest = series.iter().map(|s| s.1.len()).max().unwrap_or(1).max(1);
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let fail = |e: &dyn std::fmt::Display| VizError::Draw(format!("{title}: {e}"));
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 26))
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.75f32..longest as f32 + 0.25, 0f32..1f32)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_labels(longest)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(|e| fail(&e))?;
        for (i, (name, values)) in series.iter().enumerate() {
            let [r, g, b] = PATH_COLOURS[i % PATH_COLOURS.len()];
            let colour = RGBColor(r, g, b);
            // Series side by side by a hair, so their error bars do not hide each other.
            let shift = (i as f32 - (series.len() as f32 - 1.0) / 2.0) * 0.04;
            let points: Vec<(f32, f32)> = values
                .iter()
                .enumerate()
                .map(|(k, v)| (k as f32 + 1.0 + shift, v.0))
                .collect();
            for (k, &(_, lo, hi)) in values.iter().enumerate() {
                let x = k as f32 + 1.0 + shift;
                let bar = [
                    vec![(x, lo), (x, hi)],
                    vec![(x - 0.03, lo), (x + 0.03, lo)],
                    vec![(x - 0.03, hi), (x + 0.03, hi)],
                ];
                chart
                    .draw_series(
                        bar.into_iter()
                            .map(|p| PathElement::new(p, colour.stroke_width(2))),
                    )
                    .map_err(|e| fail(&e))?;
            }
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(3)))
                .map_err(|e| fail(&e))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 5, colour.filled())))
                .map_err(|e| fail(&e))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
    }
    let img = RgbImage::from_raw(w, h, buf)
        .ok_or_else(|| VizError::Draw("the plot's buffer does not fit its size".to_owned()))?;
    write_png(&img, out)
}

/// Encodes an image as PNG and writes it atomically.
pub fn write_png(img: &RgbImage, out: &Path) -> Result<(), VizError> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| VizError::Draw(format!("cannot encode PNG: {e}")))?;
    oon_config::files::write_atomic(out, &bytes).map_err(|cause| VizError::Write {
        file: out.to_owned(),
        cause,
    })
}
