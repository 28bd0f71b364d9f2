//! The scan of a house, the one way every command and experiment makes it: the simulated
//! robot's coverage tour of every room (8 headings at each standpoint, level and tilted),
//! optionally recorded as an RGB-D dataset, each observation handed on as it is taken.

use std::path::Path;

use oon_config::Config;
use oon_config::files::FileError;
use oon_geom::PinholeIntrinsics;
use oon_nav::Observation;
use oon_sim::{NavGrid, RecordingWriter, Scan, Scene, SeenLog, SimRobot, SimRobotError};

/// Headings the robot looks at from each standpoint.
pub const SCAN_HEADINGS: usize = 8;

/// Why a scan could not run.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
    /// The robot could not be placed.
    #[error(transparent)]
    Robot(#[from] SimRobotError),
    /// The recording could not be written.
    #[error(transparent)]
    File(#[from] FileError),
}

/// How to scan.
#[derive(Debug, Clone, Copy, Default)]
pub struct ScanOptions<'a> {
    /// Perception without its errors (the config's perception model otherwise).
    pub perfect: bool,
    /// Keep what each frame showed ([`SeenLog`], for evaluation).
    pub keep_seen: bool,
    /// Record the frames into this dataset folder ([`RecordingWriter`]).
    pub record_to: Option<&'a Path>,
}

/// A finished scan.
pub struct ScannedHouse {
    /// Frames written to the recording (0 when not recording).
    pub frames: usize,
    /// Rooms visited and skipped, observations taken.
    pub scan: Scan,
    /// What the frames showed, when kept.
    pub seen: Option<SeenLog>,
}

/// Scans `scene` as `options` say with the `[robot]` and `[perception]` settings of `cfg`:
/// `on_room` is told each room as it is started (with the number of rooms of the tour),
/// `on_observation` gets every observation as it is taken.
pub fn run_scan(
    scene: &Scene,
    nav: &NavGrid,
    cfg: &Config,
    options: ScanOptions<'_>,
    on_room: impl FnMut(&str, usize),
    on_observation: impl FnMut(Observation),
) -> Result<ScannedHouse, ScanError> {
    let mut perception = cfg.perception.clone();
    perception.perfect |= options.perfect;
    let mut robot = SimRobot::at_scan_start(scene, nav, &cfg.robot, &perception)?;
    if options.keep_seen {
        robot.keep_seen_log(cfg.mapping.voxel_m);
    }
    if let Some(dir) = options.record_to {
        let k = PinholeIntrinsics::from_hfov(
            cfg.robot.image_width,
            cfg.robot.image_height,
            cfg.robot.hfov_deg,
        );
        robot.record_into(RecordingWriter::create(dir, &k)?);
    }
    let scan = oon_sim::scan(
        &mut robot,
        scene,
        nav,
        SCAN_HEADINGS,
        cfg.robot.scan_tilt_deg.to_radians(),
        cfg.robot.scan_spacing_m,
        on_room,
        on_observation,
    )?;
    if scan.rooms_skipped > 0 {
        tracing::warn!(
            skipped = scan.rooms_skipped,
            "rooms with no reachable free floor near their centre were not visited"
        );
    }
    Ok(ScannedHouse {
        frames: robot.take_recorder().map_or(0, |w| w.len()),
        scan,
        seen: robot.seen_log().cloned(),
    })
}
