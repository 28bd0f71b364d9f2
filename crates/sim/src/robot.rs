//! The simulated robot: moves along paths on the navigable grid, renders and perceives.

use glam::Vec2;
use oon_config::{PerceptionConfig, RobotConfig};
use oon_geom::PinholeIntrinsics;
use oon_nav::{Observation, Robot, RobotPose, Traversal};

use oon_config::files::FileError;

use crate::recording::RecordingWriter;
use crate::render::camera_pose;
use crate::{NavGrid, Perception, Renderer, Scene};

/// Why the simulated robot cannot do what it was asked.
#[derive(Debug, thiserror::Error)]
pub enum SimRobotError {
    /// The requested start is not a navigable place.
    #[error("({x:.2}, {y:.2}) is not navigable for the robot")]
    NotNavigable {
        /// World x.
        x: f32,
        /// World y.
        y: f32,
    },
    /// The scene has no navigable floor near its first door or floor centre to start from.
    #[error("{0}: no navigable place to start from")]
    NoStart(String),
}

/// A simulated robot in a scene: [`Robot`] over the renderer, the perception model and the
/// navigable grid. Frames are numbered in the order they are taken, which seeds their noise.
/// Its only error is failing to write a recording it was asked to keep.
pub struct SimRobot<'a> {
    scene: &'a Scene,
    nav: &'a NavGrid,
    renderer: Renderer,
    perception: Perception,
    intrinsics: PinholeIntrinsics,
    cfg: RobotConfig,
    pose: RobotPose,
    frames: u64,
    time_s: f64,
    recorder: Option<RecordingWriter>,
    seen: Option<crate::SeenLog>,
}

impl<'a> SimRobot<'a> {
    /// A robot standing at `start` in `scene`, with its camera and perception from the config.
    pub fn new(
        scene: &'a Scene,
        nav: &'a NavGrid,
        robot: &RobotConfig,
        perception: &PerceptionConfig,
        start: RobotPose,
    ) -> Result<Self, SimRobotError> {
        let cell = nav.grid.cell_at(start.position_in_world);
        if !cell.is_some_and(|c| nav.grid.is_free(c)) {
            return Err(SimRobotError::NotNavigable {
                x: start.position_in_world.x,
                y: start.position_in_world.y,
            });
        }
        Ok(Self {
            scene,
            nav,
            renderer: Renderer::new(scene, (robot.depth_min_m, robot.depth_max_m)),
            perception: Perception::new(perception),
            intrinsics: PinholeIntrinsics::from_hfov(
                robot.image_width,
                robot.image_height,
                robot.hfov_deg,
            ),
            cfg: robot.clone(),
            pose: start,
            frames: 0,
            time_s: 0.0,
            recorder: None,
            seen: None,
        })
    }

    /// A robot at the start of a scan ([`crate::scan_start`]), facing +x, with `perception`.
    pub fn at_scan_start(
        scene: &'a Scene,
        nav: &'a NavGrid,
        robot: &RobotConfig,
        perception: &PerceptionConfig,
    ) -> Result<Self, SimRobotError> {
        let start = crate::scan_start(scene, nav)
            .ok_or_else(|| SimRobotError::NoStart(scene.name.clone()))?;
        Self::new(
            scene,
            nav,
            robot,
            perception,
            RobotPose {
                position_in_world: start,
                yaw: 0.0,
            },
        )
    }

    /// Writes every frame the robot takes from now on, with its ground-truth instance image,
    /// into `writer`.
    pub fn record_into(&mut self, writer: RecordingWriter) {
        self.recorder = Some(writer);
    }

    /// The recording, if one is being written: call at the end to finish it.
    pub fn take_recorder(&mut self) -> Option<RecordingWriter> {
        self.recorder.take()
    }

    /// Frames taken so far.
    pub fn frames_taken(&self) -> u64 {
        self.frames
    }

    /// From now on, log what every frame shows of each scene object (ground truth for
    /// evaluation; the method never reads it), pooling points in voxels of `voxel_m`.
    pub fn keep_seen_log(&mut self, voxel_m: f32) {
        self.seen = Some(crate::SeenLog::new(self.scene.objects.len(), voxel_m));
    }

    /// The log started by [`SimRobot::keep_seen_log`].
    pub fn seen_log(&self) -> Option<&crate::SeenLog> {
        self.seen.as_ref()
    }

    fn free(&self, p: Vec2) -> bool {
        self.nav
            .grid
            .cell_at(p)
            .is_some_and(|c| self.nav.grid.is_free(c))
    }

    fn take(&mut self) -> Result<Observation, FileError> {
        let pose = camera_pose(
            self.pose.position_in_world,
            self.pose.yaw,
            self.cfg.camera_height_m,
        );
        let mut frame = self.renderer.forward(&self.intrinsics, &pose);
        frame.rgbd.time_s = self.time_s;
        let detections = self.perception.forward(self.scene, &frame, self.frames);
        self.frames += 1;
        if let Some(log) = self.seen.as_mut() {
            log.add(&frame.rgbd, &frame.instance);
        }
        if let Some(w) = self.recorder.as_mut() {
            w.push(&frame, &detections)?;
        }
        Ok(Observation {
            frame: frame.rgbd,
            detections,
        })
    }
}

impl Robot for SimRobot<'_> {
    type Error = FileError;

    fn pose(&self) -> RobotPose {
        self.pose
    }

    fn move_along(&mut self, path_in_world: &[Vec2]) -> Result<Traversal, Self::Error> {
        let step = 0.05f32;
        let mut observations = Vec::new();
        let mut distance = 0.0f32;
        let mut since_obs = 0.0f32;
        for &target in path_in_world {
            let mut here = self.pose.position_in_world;
            let leg = target - here;
            let len = leg.length();
            if len < 1e-6 {
                continue;
            }
            let dir = leg / len;
            self.pose.yaw = dir.y.atan2(dir.x);
            let mut done = 0.0;
            while done < len {
                let d = step.min(len - done);
                let next = here + dir * d;
                if !self.free(next) {
                    return Ok(Traversal {
                        observations,
                        distance_m: distance,
                        reached: false,
                    });
                }
                here = next;
                done += d;
                distance += d;
                since_obs += d;
                self.pose.position_in_world = here;
                self.time_s += f64::from(d / self.cfg.speed_mps);
                if since_obs + 1e-6 >= self.cfg.observe_every_m {
                    since_obs = 0.0;
                    observations.push(self.take()?);
                }
            }
        }
        Ok(Traversal {
            observations,
            distance_m: distance,
            reached: true,
        })
    }

    fn observe(&mut self) -> Result<Observation, Self::Error> {
        self.take()
    }

    fn look_around(&mut self, steps: usize) -> Result<Vec<Observation>, Self::Error> {
        let start = self.pose.yaw;
        let steps = steps.max(1);
        let mut out = Vec::with_capacity(steps);
        for k in 0..steps {
            self.pose.yaw = start + std::f32::consts::TAU * k as f32 / steps as f32;
            out.push(self.take()?);
        }
        self.pose.yaw = start;
        Ok(out)
    }
}
