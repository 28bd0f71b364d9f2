//! Recorded RGB-D datasets: what `sim record` writes and the mapping pipeline reads.
//!
//! Layout of a recording folder:
//! - `intrinsics.json`: `{"width", "height", "fx", "fy", "cx", "cy", "depth_scale"}`
//!   (depth PNG value / `depth_scale` = metres);
//! - `poses.txt`: one line per frame, TUM order `time tx ty tz qx qy qz qw`, camera-to-world
//!   (OpenCV camera frame), `#` comments allowed;
//! - `rgb/NNNNNN.png` (8-bit RGB), `depth/NNNNNN.png` (16-bit millimetres, 0 = no reading),
//!   `instance/NNNNNN.png` (16-bit: 1 + scene object index, 0 = none);
//! - `detections/NNNNNN.png` + `detections/NNNNNN.json`: the simulated segmenter's output in
//!   the detection-file format of [`oon_mapping::segment`] (a label image and captions), so a
//!   recording reads like a dataset with an external segmenter's files.

use std::io::Write;
use std::path::{Path, PathBuf};

use image::{ImageBuffer, Luma, Rgb, RgbImage};
use oon_config::files::{FileError, read_json, write_atomic, write_json};
use oon_geom::{PinholeIntrinsics, Pose};
use oon_mapping::{Detection, FileSegmenter, RgbdFrame};
use serde::{Deserialize, Serialize};

use crate::Frame;

/// Depth PNG units per metre.
pub const DEPTH_SCALE: f32 = 1000.0;

#[derive(Serialize, Deserialize)]
struct IntrinsicsFile {
    #[serde(flatten)]
    intrinsics: PinholeIntrinsics,
    depth_scale: f32,
}

/// Writes frames of a recording one by one. A frame's pose line is appended to `poses.txt`
/// only after its images and detections are in place, so an interrupted recording is a valid,
/// shorter one.
pub struct RecordingWriter {
    dir: PathBuf,
    poses: std::fs::File,
    count: usize,
}

fn io(file: &Path) -> impl Fn(std::io::Error) -> FileError + '_ {
    move |cause| FileError::Write {
        file: file.to_owned(),
        cause,
    }
}

fn png_bytes<P: image::Pixel<Subpixel = S> + image::PixelWithColorType, S: image::Primitive>(
    img: &ImageBuffer<P, Vec<S>>,
    file: &Path,
) -> Result<Vec<u8>, FileError>
where
    [S]: image::EncodableLayout,
{
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .map_err(|e| FileError::invalid(file, ".", format!("cannot encode PNG: {e}")))?;
    Ok(bytes)
}

impl RecordingWriter {
    /// Starts a recording in `dir` (created if needed) for a camera with `intrinsics`.
    pub fn create(dir: &Path, intrinsics: &PinholeIntrinsics) -> Result<Self, FileError> {
        for sub in ["rgb", "depth", "instance", "detections"] {
            std::fs::create_dir_all(dir.join(sub)).map_err(io(&dir.join(sub)))?;
        }
        write_json(
            &dir.join("intrinsics.json"),
            &IntrinsicsFile {
                intrinsics: *intrinsics,
                depth_scale: DEPTH_SCALE,
            },
            true,
        )?;
        let poses = dir.join("poses.txt");
        write_atomic(
            &poses,
            b"# time tx ty tz qx qy qz qw (camera-to-world, OpenCV camera frame)\n",
        )
        .map_err(io(&poses))?;
        Ok(Self {
            dir: dir.to_owned(),
            poses: std::fs::OpenOptions::new()
                .append(true)
                .open(&poses)
                .map_err(io(&poses))?,
            count: 0,
        })
    }

    /// Appends one frame and its detections.
    pub fn push(&mut self, frame: &Frame, detections: &[Detection]) -> Result<(), FileError> {
        let name = format!("{:06}", self.count);
        let k = &frame.rgbd.intrinsics;
        let rgb = RgbImage::from_fn(k.width, k.height, |u, v| {
            Rgb(frame.rgbd.rgb[(v * k.width + u) as usize])
        });
        let depth: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_fn(k.width, k.height, |u, v| {
                let d = frame.rgbd.depth_m[(v * k.width + u) as usize];
                Luma([if d.is_finite() && d > 0.0 {
                    (d * DEPTH_SCALE).round().min(65535.0) as u16
                } else {
                    0
                }])
            });
        let instance: ImageBuffer<Luma<u16>, Vec<u16>> =
            ImageBuffer::from_fn(k.width, k.height, |u, v| {
                Luma([frame.instance[(v * k.width + u) as usize].min(65535) as u16])
            });
        for (sub, bytes) in [
            ("rgb", png_bytes(&rgb, &self.dir)?),
            ("depth", png_bytes(&depth, &self.dir)?),
            ("instance", png_bytes(&instance, &self.dir)?),
        ] {
            let file = self.dir.join(sub).join(format!("{name}.png"));
            write_atomic(&file, &bytes).map_err(io(&file))?;
        }
        FileSegmenter::new(&self.dir.join("detections"))
            .write(self.count, k.width, k.height, detections)?;
        let p = &frame.rgbd.world_from_camera;
        let (t, q) = (p.translation, p.rotation);
        let line = format!(
            "{:.6} {} {} {} {} {} {} {}\n",
            frame.rgbd.time_s, t.x, t.y, t.z, q.x, q.y, q.z, q.w
        );
        // One write of a whole line: appends of this size are not interleaved or split.
        self.poses
            .write_all(line.as_bytes())
            .map_err(io(&self.dir.join("poses.txt")))?;
        self.count += 1;
        Ok(())
    }

    /// Frames written so far.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether no frame was written yet.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// A recording is an RGB-D dataset like any other (its detections come through
/// [`Recording::frame`]).
impl oon_mapping::RgbdSource for Recording {
    fn len(&self) -> usize {
        Recording::len(self)
    }
    fn intrinsics(&self) -> PinholeIntrinsics {
        self.intrinsics
    }
    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError> {
        Recording::frame(self, i).map(|(f, _)| f)
    }
}

/// A recording on disk, read frame by frame.
pub struct Recording {
    dir: PathBuf,
    intrinsics: PinholeIntrinsics,
    depth_scale: f32,
    /// Per frame: its time and pose, or why its pose line is unusable.
    poses: Vec<Result<(f64, Pose), FileError>>,
}

impl Recording {
    /// Opens a recording folder: reads `intrinsics.json` and `poses.txt`. A pose line that is
    /// not a rigid transform (NaN, a quaternion whose norm is not 1) or not 8 numbers makes
    /// its frame an error naming the line (the other frames load).
    pub fn open(dir: &Path) -> Result<Self, FileError> {
        let k: IntrinsicsFile = read_json(&dir.join("intrinsics.json"))?;
        let poses_file = dir.join("poses.txt");
        let text = std::fs::read_to_string(&poses_file).map_err(|cause| FileError::Read {
            file: poses_file.clone(),
            cause,
        })?;
        let mut poses = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            poses.push(parse_pose_line(
                line,
                &poses_file,
                &format!("line {}", n + 1),
            ));
        }
        Ok(Self {
            dir: dir.to_owned(),
            intrinsics: k.intrinsics,
            depth_scale: k.depth_scale,
            poses,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the recording has no frame.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The camera.
    pub fn intrinsics(&self) -> &PinholeIntrinsics {
        &self.intrinsics
    }

    /// Image `sub/NNNNNN.png` of frame `i`, checked against the intrinsics' size.
    fn image(&self, sub: &str, i: usize) -> Result<image::DynamicImage, FileError> {
        let file = self.dir.join(sub).join(format!("{i:06}.png"));
        let img = image::open(&file)
            .map_err(|e| FileError::invalid(&file, ".", format!("cannot read image: {e}")))?;
        let k = self.intrinsics;
        if (img.width(), img.height()) != (k.width, k.height) {
            return Err(FileError::invalid(
                &file,
                ".",
                format!(
                    "{}×{} image, intrinsics say {}×{}",
                    img.width(),
                    img.height(),
                    k.width,
                    k.height
                ),
            ));
        }
        Ok(img)
    }

    /// The ground-truth instance image of frame `i`: per pixel, 1 + the index of the scene
    /// object it shows, 0 for none.
    pub fn instance(&self, i: usize) -> Result<Vec<u32>, FileError> {
        Ok(self
            .image("instance", i)?
            .into_luma16()
            .into_raw()
            .into_iter()
            .map(u32::from)
            .collect())
    }

    /// Frame `i` and its detections. A missing or unreadable image names its file; a bad
    /// pose names its line.
    pub fn frame(&self, i: usize) -> Result<(RgbdFrame, Vec<Detection>), FileError> {
        let (time_s, world_from_camera) = match self.poses.get(i) {
            None => {
                return Err(FileError::invalid(
                    &self.dir.join("poses.txt"),
                    format!("frame {i}"),
                    "no such frame",
                ));
            }
            Some(Err(e)) => return Err(e.again()),
            Some(Ok(p)) => *p,
        };
        let k = self.intrinsics;
        let open = |sub: &str| self.image(sub, i);
        let rgb: Vec<[u8; 3]> = open("rgb")?.to_rgb8().pixels().map(|p| p.0).collect();
        let depth_m: Vec<f32> = open("depth")?
            .to_luma16()
            .pixels()
            .map(|p| {
                if p.0[0] == 0 {
                    0.0
                } else {
                    f32::from(p.0[0]) / self.depth_scale
                }
            })
            .collect();
        let detections =
            FileSegmenter::new(&self.dir.join("detections")).read(i, k.width, k.height)?;
        Ok((
            RgbdFrame {
                intrinsics: k,
                world_from_camera,
                rgb: rgb.into(),
                depth_m: depth_m.into(),
                time_s,
            },
            detections,
        ))
    }
}

/// A coverage tour for recording the "pre-collected RGB-D data": from `start`, visit every
/// room (breadth-first over the doors from the room holding `start`) and stand at its
/// standpoints ([`room_standpoints`]) to look around. Returns, per room, the legs to walk:
/// each the waypoints to one standpoint from the last (none when the room has no reachable
/// free cell near a standpoint).
pub fn coverage_tour(
    scene: &crate::Scene,
    nav: &crate::NavGrid,
    start: glam::Vec2,
    spacing_m: f32,
) -> Vec<(String, Vec<Vec<glam::Vec2>>)> {
    use std::collections::{BTreeSet, VecDeque};
    let first = scene
        .room_at(start)
        .map(|r| r.id.clone())
        .or_else(|| scene.rooms.first().map(|r| r.id.clone()));
    let mut order = Vec::new();
    let mut seen = BTreeSet::new();
    let mut queue: VecDeque<String> = first.into_iter().collect();
    while let Some(r) = queue.pop_front() {
        if !seen.insert(r.clone()) {
            continue;
        }
        order.push(r.clone());
        for d in &scene.doors {
            for (a, b) in [(&d.rooms[0], &d.rooms[1]), (&d.rooms[1], &d.rooms[0])] {
                if *a == r && !seen.contains(b) {
                    queue.push_back(b.clone());
                }
            }
        }
    }
    for r in &scene.rooms {
        if !seen.contains(&r.id) {
            order.push(r.id.clone());
        }
    }
    let mut here = start;
    order
        .into_iter()
        .map(|id| {
            let mut left = scene
                .rooms
                .iter()
                .find(|r| r.id == id)
                .map(|r| room_standpoints(r, nav, spacing_m))
                .unwrap_or_default();
            let mut legs = Vec::new();
            // The nearest standpoint left next (the lower index on a tie).
            while let Some(k) = (0..left.len()).min_by(|&a, &b| {
                left[a]
                    .distance(here)
                    .total_cmp(&left[b].distance(here))
                    .then(a.cmp(&b))
            }) {
                let to = left.remove(k);
                if let Some(path) = nav.path(here, to) {
                    let waypoints = path.points_in_world(&nav.grid);
                    if let Some(last) = waypoints.last() {
                        here = *last;
                    }
                    legs.push(waypoints);
                }
            }
            (id, legs)
        })
        .collect()
}

/// Where the scan stands in `room`: the free cell nearest its centre (within 2 m) when the
/// room fits in a square of side `spacing_m`; else the room's bounding box is cut into the
/// fewest equal cells no side longer than `spacing_m`, and the robot stands at the free cell
/// nearest each cell's centre that lies on the floor (within half the cell's shorter side),
/// so that nothing on the floor's furniture is much farther than `spacing_m` / √2 from a
/// standpoint. World x–y, in cell order (row by row).
pub fn room_standpoints(
    room: &crate::Room,
    nav: &crate::NavGrid,
    spacing_m: f32,
) -> Vec<glam::Vec2> {
    use glam::Vec2;
    let poly = &room.floor_polygon;
    let centre_cell = || {
        let n = poly.len().max(1) as f32;
        let centre = poly.iter().copied().sum::<Vec2>() / n;
        nav.nearest_free(centre, 2.0)
            .map(|c| nav.grid.cell_center(c))
    };
    let Some((lo, hi)) = oon_geom::polygon::bounds(poly.iter().copied()) else {
        return centre_cell().into_iter().collect();
    };
    let size = hi - lo;
    let cells = |side: f32| (side / spacing_m).ceil().max(1.0) as usize;
    let (nx, ny) = (cells(size.x), cells(size.y));
    if nx * ny <= 1 {
        return centre_cell().into_iter().collect();
    }
    let cell = size / Vec2::new(nx as f32, ny as f32);
    let mut out: Vec<Vec2> = Vec::new();
    for iy in 0..ny {
        for ix in 0..nx {
            let p = lo + cell * Vec2::new(ix as f32 + 0.5, iy as f32 + 0.5);
            if !oon_geom::polygon::contains(poly, p) {
                continue;
            }
            if let Some(c) = nav.nearest_free(p, cell.min_element() * 0.5) {
                let q = nav.grid.cell_center(c);
                if !out.contains(&q) {
                    out.push(q);
                }
            }
        }
    }
    if out.is_empty() {
        return centre_cell().into_iter().collect();
    }
    out
}

/// One `poses.txt` line: `time tx ty tz qx qy qz qw`.
fn parse_pose_line(line: &str, file: &Path, at: &str) -> Result<(f64, Pose), FileError> {
    let v: Vec<f64> = line
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|e| FileError::invalid(file, at, format!("not a number: {e}")))?;
    if v.len() != 8 {
        return Err(FileError::invalid(
            file,
            at,
            format!(
                "expected 8 values (time tx ty tz qx qy qz qw), got {}",
                v.len()
            ),
        ));
    }
    let f = |i: usize| v[i] as f32;
    let pose = Pose::from_tum([f(1), f(2), f(3), f(4), f(5), f(6), f(7)])
        .map_err(|e| FileError::invalid(file, at, e.to_string()))?;
    Ok((v[0], pose))
}

/// Where a scan starts: the free cell nearest the first door (else the middle of the floor).
pub fn scan_start(scene: &crate::Scene, nav: &crate::NavGrid) -> Option<glam::Vec2> {
    let door = scene.doors.first().map(|d| (d.start + d.end) * 0.5);
    let seed_point = door.or_else(|| scene.floor_bounds().map(|(lo, hi)| (lo + hi) * 0.5));
    seed_point
        .and_then(|p| nav.nearest_free(p, 1.0))
        .map(|c| nav.grid.cell_center(c))
}

/// How a scan went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scan {
    /// Observations taken.
    pub observations: usize,
    /// Rooms visited.
    pub rooms_visited: usize,
    /// Rooms with no reachable free floor near their centre, not visited.
    pub rooms_skipped: usize,
}

/// The "pre-collected RGB-D data" of the paper: `robot` walks the [`coverage_tour`] from
/// where it stands and looks around (`look_steps` headings) at every standpoint of every
/// room (one, or one per `spacing_m` cell of a big room: [`room_standpoints`]), level and then,
/// when `tilt_rad` > 0, tilted down by it at the headings between
/// ([`crate::SimRobot::look_around_tilted`]). `on_room` is told
/// each room as it is started, with the number of rooms of the tour; every observation goes to `sink` as it is taken, so a long
/// scan is never held in memory.
#[allow(clippy::too_many_arguments)]
pub fn scan(
    robot: &mut crate::SimRobot<'_>,
    scene: &crate::Scene,
    nav: &crate::NavGrid,
    look_steps: usize,
    tilt_rad: f32,
    spacing_m: f32,
    mut on_room: impl FnMut(&str, usize),
    mut sink: impl FnMut(oon_nav::Observation),
) -> Result<Scan, FileError> {
    use oon_nav::Robot;
    let start = robot.pose().position_in_world;
    let mut out = Scan {
        observations: 0,
        rooms_visited: 0,
        rooms_skipped: 0,
    };
    let tour = coverage_tour(scene, nav, start, spacing_m);
    let rooms = tour.len();
    for (room, mut legs) in tour {
        on_room(&room, rooms);
        if legs.is_empty() {
            if robot.pose().position_in_world.distance(start) > 0.0 {
                out.rooms_skipped += 1;
                continue;
            }
            // Still where it started: it looks around there.
            legs.push(Vec::new());
        }
        for waypoints in legs {
            let walked = robot.move_along(&waypoints)?.observations;
            let level = robot.look_around(look_steps)?;
            let tilted = if tilt_rad > 0.0 {
                robot.look_around_tilted(look_steps, tilt_rad)?
            } else {
                Vec::new()
            };
            for o in walked.into_iter().chain(level).chain(tilted) {
                out.observations += 1;
                sink(o);
            }
        }
        out.rooms_visited += 1;
    }
    Ok(out)
}
