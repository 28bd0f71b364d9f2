//! RGB-D datasets with camera poses, as the mapping pipeline reads them: TUM RGB-D, the
//! Replica layout of NICE-SLAM and ConceptGraphs, and a plain folder layout (the real Kinect
//! sample in `../shared/data/rgbd-kinect-5frames`). The simulator's recordings implement the
//! same [`RgbdSource`] trait in `oon-sim`.
//!
//! Opening a dataset reads its index (file lists, poses, intrinsics); frames are read one at a
//! time. A pose that is not a rigid transform (NaN, a quaternion of norm ≠ 1) or a frame file
//! that is missing or unreadable makes that frame an error naming the file and line, and the
//! pipeline skips it and counts it; the other frames are unaffected.

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};
use oon_config::files::FileError;
use oon_geom::{PinholeIntrinsics, Pose};
use serde::Deserialize;

use crate::RgbdFrame;

/// A sequence of posed RGB-D frames.
pub trait RgbdSource {
    /// Number of frames (including ones that will fail to load).
    fn len(&self) -> usize;
    /// Whether there are no frames.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The camera.
    fn intrinsics(&self) -> PinholeIntrinsics;
    /// Frame `i`: colour, depth in metres (0 = no reading), pose and time.
    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError>;
}

/// One indexed frame: its files, time and pose (or why the pose is unusable).
#[derive(Debug)]
struct Entry {
    rgb: PathBuf,
    depth: PathBuf,
    time_s: f64,
    pose: Result<Pose, FileError>,
}

/// The dataset layouts this crate reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The real Kinect sample's layout: `camera.toml`, `pose.txt` (line N = frame N,
    /// `tx ty tz qx qy qz qw`, camera-to-world), `color/N.png`, `depth/N.pgm` (16-bit), N from 1.
    Folder,
    /// TUM RGB-D: `rgb.txt` and `depth.txt` (`timestamp file`), `groundtruth.txt` (`timestamp
    /// tx ty tz qx qy qz qw`); each depth image is paired with the nearest colour image and the
    /// nearest ground-truth pose within 20 ms. Depth PNGs are 16-bit at 5000 per metre. The
    /// camera comes from a `camera.toml` in the folder, else from the sequence name
    /// (freiburg1/2/3 calibrations published with the dataset).
    Tum,
    /// The Replica layout of NICE-SLAM and ConceptGraphs: `results/frameNNNNNN.jpg`,
    /// `results/depthNNNNNN.png` (16-bit), `traj.txt` (one camera-to-world 4×4 matrix per line,
    /// row-major, OpenCV camera frame). The camera comes from `cam_params.json` in the folder or
    /// its parent (`{"camera": {"w", "h", "fx", "fy", "cx", "cy", "scale"}}`), else Replica's
    /// published one (1200×680, f = 600, depth scale 6553.5).
    Replica,
}

impl Layout {
    /// The layout of `dir`, recognised by its index files, or `None`.
    pub fn detect(dir: &Path) -> Option<Layout> {
        if dir.join("pose.txt").is_file() && dir.join("camera.toml").is_file() {
            Some(Layout::Folder)
        } else if dir.join("rgb.txt").is_file() && dir.join("depth.txt").is_file() {
            Some(Layout::Tum)
        } else if dir.join("traj.txt").is_file() && dir.join("results").is_dir() {
            Some(Layout::Replica)
        } else {
            None
        }
    }
}

/// A posed RGB-D dataset on disk, indexed when opened; frames are read on demand.
#[derive(Debug)]
pub struct RgbdDataset {
    layout: Layout,
    intrinsics: PinholeIntrinsics,
    depth_scale: f32,
    entries: Vec<Entry>,
}

impl RgbdDataset {
    /// Opens `dir` in whichever layout its index files show.
    pub fn open(dir: &Path) -> Result<Self, FileError> {
        match Layout::detect(dir) {
            Some(Layout::Folder) => Self::open_folder(dir),
            Some(Layout::Tum) => Self::open_tum(dir),
            Some(Layout::Replica) => Self::open_replica(dir),
            None => Err(FileError::invalid(
                dir,
                ".",
                "not an RGB-D dataset: expected pose.txt + camera.toml, rgb.txt + depth.txt \
                 (TUM) or traj.txt + results/ (Replica)",
            )),
        }
    }

    /// Which layout it was read from.
    pub fn layout(&self) -> Layout {
        self.layout
    }
}

impl RgbdSource for RgbdDataset {
    fn len(&self) -> usize {
        self.entries.len()
    }

    fn intrinsics(&self) -> PinholeIntrinsics {
        self.intrinsics
    }

    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError> {
        let e = self.entries.get(i).ok_or_else(|| {
            FileError::invalid(
                Path::new("(dataset)"),
                format!("frame {i}"),
                format!("only {} frames", self.entries.len()),
            )
        })?;
        let world_from_camera = e.pose.as_ref().map_err(FileError::again).copied()?;
        let k = self.intrinsics;
        let rgb = read_rgb(&e.rgb, k)?;
        let depth_m = read_depth(&e.depth, k, self.depth_scale)?;
        Ok(RgbdFrame {
            intrinsics: k,
            world_from_camera,
            rgb: rgb.into(),
            depth_m: depth_m.into(),
            time_s: e.time_s,
        })
    }
}

/// `camera.toml`: pinhole intrinsics and the depth scale (depth value / scale = metres).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    width: u32,
    height: u32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    depth_scale: f32,
}

fn read_camera_toml(file: &Path) -> Result<(PinholeIntrinsics, f32), FileError> {
    let text = read_text(file)?;
    let c: CameraFile = toml::from_str(&text)
        .map_err(|e| FileError::invalid(file, "(toml)", e.message().to_owned()))?;
    let k = PinholeIntrinsics {
        width: c.width,
        height: c.height,
        fx: c.fx,
        fy: c.fy,
        cx: c.cx,
        cy: c.cy,
    };
    check_intrinsics(file, &k, c.depth_scale)?;
    Ok((k, c.depth_scale))
}

fn check_intrinsics(file: &Path, k: &PinholeIntrinsics, depth_scale: f32) -> Result<(), FileError> {
    if k.width == 0 || k.height == 0 {
        return Err(FileError::invalid(
            file,
            "width",
            "the image needs at least one pixel",
        ));
    }
    for (field, v) in [("fx", k.fx), ("fy", k.fy), ("depth_scale", depth_scale)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(FileError::invalid(
                file,
                field,
                format!("must be a positive number, got {v}"),
            ));
        }
    }
    Ok(())
}

fn read_text(file: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(file).map_err(|cause| FileError::Read {
        file: file.to_owned(),
        cause,
    })
}

/// The numbers of a whitespace-separated line, or why not.
fn numbers(line: &str) -> Result<Vec<f64>, String> {
    line.split_whitespace()
        .map(|w| {
            w.parse::<f64>()
                .map_err(|e| format!("{w:?} is not a number: {e}"))
        })
        .collect()
}

/// A pose from `tx ty tz qx qy qz qw`.
fn tum_pose(v: &[f64], file: &Path, at: &str) -> Result<Pose, FileError> {
    let f: Vec<f32> = v.iter().map(|&x| x as f32).collect();
    let arr: [f32; 7] = f.try_into().map_err(|_| {
        FileError::invalid(file, at, "a pose needs 7 numbers: tx ty tz qx qy qz qw")
    })?;
    Pose::from_tum(arr).map_err(|e| FileError::invalid(file, at, e.to_string()))
}

impl RgbdDataset {
    /// Opens a folder in [`Layout::Folder`].
    pub fn open_folder(dir: &Path) -> Result<Self, FileError> {
        let (intrinsics, depth_scale) = read_camera_toml(&dir.join("camera.toml"))?;
        let poses_file = dir.join("pose.txt");
        let text = read_text(&poses_file)?;
        let mut entries = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let frame = entries.len() + 1;
            let at = format!("line {}", n + 1);
            let pose = numbers(line)
                .map_err(|r| FileError::invalid(&poses_file, at.clone(), r))
                .and_then(|v| tum_pose(&v, &poses_file, &at));
            entries.push(Entry {
                rgb: dir.join("color").join(format!("{frame}.png")),
                depth: dir.join("depth").join(format!("{frame}.pgm")),
                time_s: (frame - 1) as f64,
                pose,
            });
        }
        Ok(Self {
            layout: Layout::Folder,
            intrinsics,
            depth_scale,
            entries,
        })
    }
}

/// Largest time difference when pairing TUM streams, seconds.
const TUM_MAX_DT_S: f64 = 0.02;

impl RgbdDataset {
    /// Opens a TUM RGB-D sequence folder ([`Layout::Tum`]).
    pub fn open_tum(dir: &Path) -> Result<Self, FileError> {
        let (intrinsics, depth_scale) = if dir.join("camera.toml").exists() {
            read_camera_toml(&dir.join("camera.toml"))?
        } else {
            let name = dir.to_string_lossy();
            let (fx, fy, cx, cy) = if name.contains("freiburg2") {
                (520.9, 521.0, 325.1, 249.7)
            } else if name.contains("freiburg3") {
                (535.4, 539.2, 320.1, 247.6)
            } else {
                (517.3, 516.5, 318.6, 255.3)
            };
            (
                PinholeIntrinsics {
                    width: 640,
                    height: 480,
                    fx,
                    fy,
                    cx,
                    cy,
                },
                5000.0,
            )
        };
        let list = |name: &str| -> Result<Vec<(f64, Vec<String>)>, FileError> {
            let file = dir.join(name);
            let text = read_text(&file)?;
            let mut out = Vec::new();
            for (n, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                let mut words = line.split_whitespace();
                let t = words.next().unwrap_or_default();
                let t: f64 = t.parse().map_err(|_| {
                    FileError::invalid(
                        &file,
                        format!("line {}", n + 1),
                        format!("{t:?} is not a timestamp"),
                    )
                })?;
                out.push((t, words.map(str::to_owned).collect()));
            }
            Ok(out)
        };
        let rgb = list("rgb.txt")?;
        let depth = list("depth.txt")?;
        let gt_file = dir.join("groundtruth.txt");
        let gt = list("groundtruth.txt")?;
        let nearest = |items: &[(f64, Vec<String>)], t: f64| -> Option<usize> {
            let i = items.partition_point(|x| x.0 < t);
            [i.checked_sub(1), Some(i)]
                .into_iter()
                .flatten()
                .filter(|&j| j < items.len())
                .min_by(|&a, &b| (items[a].0 - t).abs().total_cmp(&(items[b].0 - t).abs()))
                .filter(|&j| (items[j].0 - t).abs() <= TUM_MAX_DT_S)
        };
        let t0 = depth.first().map_or(0.0, |d| d.0);
        let mut entries = Vec::new();
        for (t, words) in &depth {
            let (Some(ri), Some(dfile)) = (nearest(&rgb, *t), words.first()) else {
                continue;
            };
            let Some(rfile) = rgb[ri].1.first() else {
                continue;
            };
            let pose = match nearest(&gt, *t) {
                None => Err(FileError::invalid(
                    &gt_file,
                    format!("t = {t:.4}"),
                    "no ground-truth pose within 20 ms",
                )),
                Some(gi) => {
                    let at = format!("t = {:.4}", gt[gi].0);
                    gt[gi]
                        .1
                        .iter()
                        .map(|w| w.parse::<f64>())
                        .collect::<Result<Vec<f64>, _>>()
                        .map_err(|e| FileError::invalid(&gt_file, at.clone(), e.to_string()))
                        .and_then(|v| tum_pose(&v, &gt_file, &at))
                }
            };
            entries.push(Entry {
                rgb: dir.join(rfile),
                depth: dir.join(dfile),
                time_s: t - t0,
                pose,
            });
        }
        Ok(Self {
            layout: Layout::Tum,
            intrinsics,
            depth_scale,
            entries,
        })
    }
}

/// The Replica layout of NICE-SLAM and ConceptGraphs: `results/frameNNNNNN.jpg`,
/// `results/depthNNNNNN.png` (16-bit), `traj.txt` (one camera-to-world 4×4 matrix per line,
/// row-major, OpenCV camera frame). The camera comes from `cam_params.json` in the folder or
/// its parent (`{"camera": {"w", "h", "fx", "fy", "cx", "cy", "scale"}}`), else Replica's
/// published one (1200×680, f = 600, depth scale 6553.5).

#[derive(Debug, Deserialize)]
struct ReplicaCamFile {
    camera: ReplicaCam,
}

#[derive(Debug, Deserialize)]
struct ReplicaCam {
    w: u32,
    h: u32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    scale: f32,
}

impl RgbdDataset {
    /// Opens a Replica scene folder, the one holding `results/` and `traj.txt`
    /// ([`Layout::Replica`]).
    pub fn open_replica(dir: &Path) -> Result<Self, FileError> {
        let cam_file = [dir.join("cam_params.json"), dir.join("../cam_params.json")]
            .into_iter()
            .find(|p| p.exists());
        let (intrinsics, depth_scale) = match cam_file {
            Some(file) => {
                let c: ReplicaCamFile = oon_config::files::read_json(&file)?;
                let k = PinholeIntrinsics {
                    width: c.camera.w,
                    height: c.camera.h,
                    fx: c.camera.fx,
                    fy: c.camera.fy,
                    cx: c.camera.cx,
                    cy: c.camera.cy,
                };
                check_intrinsics(&file, &k, c.camera.scale)?;
                (k, c.camera.scale)
            }
            None => (
                PinholeIntrinsics {
                    width: 1200,
                    height: 680,
                    fx: 600.0,
                    fy: 600.0,
                    cx: 599.5,
                    cy: 339.5,
                },
                6553.5,
            ),
        };
        let traj = dir.join("traj.txt");
        let text = read_text(&traj)?;
        let mut entries = Vec::new();
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let i = entries.len();
            let at = format!("line {}", n + 1);
            let pose = numbers(line)
                .map_err(|r| FileError::invalid(&traj, at.clone(), r))
                .and_then(|v| {
                    if v.len() != 16 {
                        return Err(FileError::invalid(
                            &traj,
                            at.clone(),
                            format!("a 4×4 matrix needs 16 numbers, got {}", v.len()),
                        ));
                    }
                    let m = |r: usize, c: usize| v[r * 4 + c] as f32;
                    let rotation = Mat3::from_cols(
                        Vec3::new(m(0, 0), m(1, 0), m(2, 0)),
                        Vec3::new(m(0, 1), m(1, 1), m(2, 1)),
                        Vec3::new(m(0, 2), m(1, 2), m(2, 2)),
                    );
                    // A rotation has orthonormal columns and determinant +1.
                    let det = rotation.determinant();
                    if (det - 1.0).abs() > 0.05 {
                        return Err(FileError::invalid(
                            &traj,
                            at.clone(),
                            format!("the rotation's determinant is {det}, not 1"),
                        ));
                    }
                    Pose::from_rotation_matrix(rotation, Vec3::new(m(0, 3), m(1, 3), m(2, 3)))
                        .map_err(|e| FileError::invalid(&traj, at.clone(), e.to_string()))
                });
            entries.push(Entry {
                rgb: dir.join("results").join(format!("frame{i:06}.jpg")),
                depth: dir.join("results").join(format!("depth{i:06}.png")),
                time_s: i as f64,
                pose,
            });
        }
        Ok(Self {
            layout: Layout::Replica,
            intrinsics,
            depth_scale,
            entries,
        })
    }
}

fn image_error(file: &Path, e: impl std::fmt::Display) -> FileError {
    FileError::invalid(file, "(image)", e.to_string())
}

fn check_size(file: &Path, (w, h): (u32, u32), k: PinholeIntrinsics) -> Result<(), FileError> {
    if (w, h) != (k.width, k.height) {
        return Err(FileError::invalid(
            file,
            "(image)",
            format!("{w}×{h} pixels, the camera has {}×{}", k.width, k.height),
        ));
    }
    Ok(())
}

/// A colour image (PNG or JPEG) as sRGB pixels, row-major.
fn read_rgb(file: &Path, k: PinholeIntrinsics) -> Result<Vec<[u8; 3]>, FileError> {
    let bytes = std::fs::read(file).map_err(|cause| FileError::Read {
        file: file.to_owned(),
        cause,
    })?;
    let img = image::load_from_memory(&bytes)
        .map_err(|e| image_error(file, e))?
        .to_rgb8();
    check_size(file, img.dimensions(), k)?;
    Ok(img.pixels().map(|p| p.0).collect())
}

/// A 16-bit depth image (PNG, or binary PGM `P5` with maxval > 255, big-endian) in metres;
/// 0 stays 0 (no reading).
fn read_depth(file: &Path, k: PinholeIntrinsics, depth_scale: f32) -> Result<Vec<f32>, FileError> {
    let bytes = std::fs::read(file).map_err(|cause| FileError::Read {
        file: file.to_owned(),
        cause,
    })?;
    let raw: Vec<u16> = if bytes.starts_with(b"P5") {
        let (w, h, values) = parse_pgm16(&bytes).map_err(|r| image_error(file, r))?;
        check_size(file, (w, h), k)?;
        values
    } else {
        let img = image::load_from_memory(&bytes).map_err(|e| image_error(file, e))?;
        let img = match img {
            image::DynamicImage::ImageLuma16(i) => i,
            other => {
                return Err(image_error(
                    file,
                    format!("depth must be a 16-bit grey image, got {:?}", other.color()),
                ));
            }
        };
        check_size(file, img.dimensions(), k)?;
        img.into_raw()
    };
    Ok(raw
        .into_iter()
        .map(|d| f32::from(d) / depth_scale)
        .collect())
}

/// Width, height and values of a binary 16-bit PGM.
fn parse_pgm16(bytes: &[u8]) -> Result<(u32, u32, Vec<u16>), String> {
    // Header: "P5", width, height, maxval, separated by whitespace (and # comments), then
    // one whitespace byte before the data.
    let mut fields = Vec::new();
    let mut i = 2;
    while fields.len() < 3 {
        while i < bytes.len() && (bytes[i].is_ascii_whitespace() || bytes[i] == b'#') {
            if bytes[i] == b'#' {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            i += 1;
        }
        let start = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let word = std::str::from_utf8(&bytes[start..i]).map_err(|e| e.to_string())?;
        fields.push(
            word.parse::<u32>()
                .map_err(|_| "a PGM header needs width, height and maxval".to_owned())?,
        );
    }
    i += 1;
    let (w, h, maxval) = (fields[0], fields[1], fields[2]);
    if !(256..=65535).contains(&maxval) {
        return Err(format!("a 16-bit PGM has maxval 256..65535, got {maxval}"));
    }
    let n = w as usize * h as usize;
    let data = bytes.get(i..i + 2 * n).ok_or_else(|| {
        format!(
            "{w}×{h} pixels need {} bytes of data, the file has {}",
            2 * n,
            bytes.len().saturating_sub(i)
        )
    })?;
    Ok((
        w,
        h,
        data.chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect(),
    ))
}

/// Another source's frames re-expressed in a world whose up is +z: the rotation about the
/// origin that takes the source's `world_up` to +z (the shortest arc) is applied to every
/// pose (`level_from_world`). The graph's layers assume z up (the floor at a constant z), so a
/// dataset whose world is otherwise (the real Kinect sample's up is about −y) is mapped
/// through this.
pub struct Levelled<'a> {
    source: &'a dyn RgbdSource,
    level_from_world: Pose,
}

impl<'a> Levelled<'a> {
    /// `source` turned so that `world_up` (any length but zero) points along +z.
    pub fn new(source: &'a dyn RgbdSource, world_up: Vec3) -> Self {
        let up = world_up.normalize_or(Vec3::Z);
        let rotation = glam::Quat::from_rotation_arc(up, Vec3::Z);
        Self {
            source,
            level_from_world: Pose::new(rotation, Vec3::ZERO),
        }
    }

    /// The rotation applied to every pose.
    pub fn level_from_world(&self) -> Pose {
        self.level_from_world
    }
}

impl RgbdSource for Levelled<'_> {
    fn len(&self) -> usize {
        self.source.len()
    }

    fn intrinsics(&self) -> PinholeIntrinsics {
        self.source.intrinsics()
    }

    fn frame(&self, i: usize) -> Result<RgbdFrame, FileError> {
        let mut frame = self.source.frame(i)?;
        frame.world_from_camera = self.level_from_world.then(&frame.world_from_camera);
        Ok(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pgm16_parses_and_rejects_truncation() {
        let mut bytes = b"P5\n# comment\n3 2\n65535\n".to_vec();
        for v in [0u16, 1, 2, 1000, 65535, 7] {
            bytes.extend(v.to_be_bytes());
        }
        let (w, h, v) = parse_pgm16(&bytes).expect("parses");
        assert_eq!((w, h), (3, 2));
        assert_eq!(v, vec![0, 1, 2, 1000, 65535, 7]);
        assert!(parse_pgm16(&bytes[..bytes.len() - 1]).is_err());
        assert!(
            parse_pgm16(b"P5\n3 2\n255\n\0\0\0\0\0\0").is_err(),
            "8-bit is not depth"
        );
    }

    /// A source whose world's up is −y: turned, the camera's up (−y in OpenCV's camera
    /// frame, for a level camera) points along +z, and the turn is a rotation alone.
    #[test]
    fn levelled_turns_the_worlds_up_to_z() {
        struct One(RgbdFrame);
        impl RgbdSource for One {
            fn len(&self) -> usize {
                1
            }
            fn intrinsics(&self) -> PinholeIntrinsics {
                self.0.intrinsics
            }
            fn frame(&self, _: usize) -> Result<RgbdFrame, FileError> {
                Ok(self.0.clone())
            }
        }
        let k = PinholeIntrinsics {
            width: 2,
            height: 1,
            fx: 1.0,
            fy: 1.0,
            cx: 1.0,
            cy: 0.5,
        };
        // A level camera in a y-down world (the camera frame itself), 1.5 m above its floor.
        let frame = RgbdFrame {
            intrinsics: k,
            world_from_camera: Pose::new(glam::Quat::IDENTITY, Vec3::new(0.0, -1.5, 0.0)),
            rgb: vec![[0; 3]; 2].into(),
            depth_m: vec![1.0; 2].into(),
            time_s: 0.0,
        };
        let source = One(frame);
        let level = Levelled::new(&source, Vec3::new(0.0, -2.0, 0.0));
        let f = level.frame(0).expect("a frame");
        let up_in_world = f
            .world_from_camera
            .transform_vector(Vec3::new(0.0, -1.0, 0.0));
        assert!(up_in_world.abs_diff_eq(Vec3::Z, 1e-6), "{up_in_world}");
        assert!((f.world_from_camera.translation.z - 1.5).abs() < 1e-6);
        assert_eq!(level.len(), 1);
        assert_eq!(level.level_from_world().translation, Vec3::ZERO);
    }
}
