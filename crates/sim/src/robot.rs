//! The simulated robot: moves along paths on the navigable grid, renders and perceives.

use std::cell::RefCell;
use std::collections::HashMap;

use glam::{Vec2, Vec3};
use oon_config::{PerceptionConfig, RobotConfig};
use oon_geom::{PinholeIntrinsics, Pose};
use oon_nav::{Observation, Robot, RobotPose, Traversal};

use oon_config::files::FileError;

use crate::recording::RecordingWriter;
use crate::render::tilted_camera_pose;
use crate::sightings::{self, Sightings, Visible};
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

/// The seed of the perception noise of a view from `world_from_camera`: the same view gives
/// the same detections, as a deterministic segmenter and captioner would.
pub fn view_seed(world_from_camera: &Pose) -> u64 {
    let bits = pose_bits(world_from_camera);
    bits.iter()
        .fold(0x6A09_E667_F3BC_C908, |h, &b| splitmix64(h ^ u64::from(b)))
}

fn pose_bits(p: &Pose) -> [u32; 7] {
    let (q, t) = (p.rotation, p.translation);
    [q.x, q.y, q.z, q.w, t.x, t.y, t.z].map(f32::to_bits)
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A view's observation, with what it showed when a robot logging sightings took it.
type CachedView = (Observation, Option<Visible>);

/// Observations of one unchanging scene by pose, shared by the robots of several methods
/// walking through it (robots made with [`SimRobot::with_frame_cache`]): a view seen again is
/// not rendered and perceived again (navigators sharing an `oon_nav::DerivationCache` then
/// derive from it once). An observation is a function of the
/// scene and the camera pose only (its noise is seeded by [`view_seed`]), so a cache changes
/// no result. It keeps at most `capacity` views, the first ones taken.
pub struct FrameCache<'s> {
    scene: &'s Scene,
    views: RefCell<HashMap<[u32; 7], CachedView>>,
    capacity: usize,
    /// Views served from the cache, and views rendered.
    hits: std::cell::Cell<u64>,
    misses: std::cell::Cell<u64>,
}

impl Drop for FrameCache<'_> {
    fn drop(&mut self) {
        tracing::debug!(
            hits = self.hits.get(),
            misses = self.misses.get(),
            views = self.views.borrow().len(),
            "frame cache"
        );
    }
}

impl<'s> FrameCache<'s> {
    /// An empty cache of views of `scene`, for at most `capacity` of them.
    pub fn new(scene: &'s Scene, capacity: usize) -> Self {
        Self {
            scene,
            views: RefCell::new(HashMap::new()),
            capacity,
            hits: std::cell::Cell::new(0),
            misses: std::cell::Cell::new(0),
        }
    }

    /// Views held.
    pub fn len(&self) -> usize {
        self.views.borrow().len()
    }

    /// Whether it holds no view.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A simulated robot in a scene: [`Robot`] over the renderer, the perception model and the
/// navigable grid. Each frame's noise is seeded by its camera pose ([`view_seed`]). Its only
/// error is failing to write a recording it was asked to keep.
pub struct SimRobot<'a> {
    scene: &'a Scene,
    nav: &'a NavGrid,
    renderer: Renderer,
    perception: Perception,
    intrinsics: PinholeIntrinsics,
    cfg: RobotConfig,
    pose: RobotPose,
    /// The camera's tilt down, radians (0 but while [`Robot::look_at`] observes).
    tilt: f32,
    frames: u64,
    time_s: f64,
    recorder: Option<RecordingWriter>,
    seen: Option<crate::SeenLog>,
    sightings: Option<Sightings>,
    cache: Option<&'a FrameCache<'a>>,
    camera_on: bool,
}

impl<'a> SimRobot<'a> {
    /// Looks around at `steps` headings between [`Robot::look_around`]'s (offset by half a
    /// step) with the camera tilted down by `tilt_rad` (clamped to the robot's
    /// `tilt_max_deg`): the scan's second ring, which sees low surfaces near the robot from
    /// above. The camera is level again after.
    pub fn look_around_tilted(
        &mut self,
        steps: usize,
        tilt_rad: f32,
    ) -> Result<Vec<Observation>, FileError> {
        let max = self.cfg.tilt_max_deg.to_radians();
        self.ring(steps, 0.5, tilt_rad.clamp(-max, max))
    }

    /// One frame at each of `steps` headings, the k-th at `(k + offset) / steps` of a turn
    /// from the robot's heading, with the camera tilted down by `tilt`; heading and tilt are
    /// as before after (also when a frame fails).
    fn ring(
        &mut self,
        steps: usize,
        offset: f32,
        tilt: f32,
    ) -> Result<Vec<Observation>, FileError> {
        let (yaw, tilt_before) = (self.pose.yaw, self.tilt);
        let steps = steps.max(1);
        self.tilt = tilt;
        let mut out = Vec::with_capacity(steps);
        let mut failed = None;
        for k in 0..steps {
            self.pose.yaw = yaw + std::f32::consts::TAU * (k as f32 + offset) / steps as f32;
            match self.take() {
                Ok(o) => out.push(o),
                Err(e) => {
                    failed = Some(e);
                    break;
                }
            }
        }
        (self.pose.yaw, self.tilt) = (yaw, tilt_before);
        failed.map_or(Ok(out), Err)
    }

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
            renderer: Renderer::new(scene, robot),
            perception: Perception::new(perception),
            intrinsics: PinholeIntrinsics::from_hfov(
                robot.image_width,
                robot.image_height,
                robot.hfov_deg,
            ),
            cfg: robot.clone(),
            pose: start,
            tilt: 0.0,
            frames: 0,
            time_s: 0.0,
            recorder: None,
            seen: None,
            sightings: None,
            cache: None,
            camera_on: true,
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

    /// Takes views from `cache` and adds the ones it renders to it, when it caches this
    /// robot's scene (the same scene, not an equal one); the robots sharing it must have the
    /// same camera and perception settings. Not used while a recording or a seen log is kept
    /// (they need every rendered frame).
    pub fn with_frame_cache(mut self, cache: &'a FrameCache<'a>) -> Self {
        if std::ptr::eq(cache.scene, self.scene) {
            self.cache = Some(cache);
        }
        self
    }

    /// Takes no pictures while moving (a robot only walking paths, as the oracle does, has no
    /// use for them); it still observes when asked to.
    pub fn without_camera_on_the_way(mut self) -> Self {
        self.camera_on = false;
        self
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

    /// From now on, log what every frame shows and perception detects of the objects `ids`
    /// ([`Sightings`]; ground truth for explaining failures, the method never reads it).
    /// Works with a frame cache.
    pub fn log_sightings(&mut self, ids: &[&str]) {
        self.sightings = Some(Sightings::new(self.scene, ids));
    }

    /// The log started by [`SimRobot::log_sightings`].
    pub fn sightings(&self) -> Option<&Sightings> {
        self.sightings.as_ref()
    }

    fn free(&self, p: Vec2) -> bool {
        self.nav
            .grid
            .cell_at(p)
            .is_some_and(|c| self.nav.grid.is_free(c))
    }

    fn take(&mut self) -> Result<Observation, FileError> {
        let pose = tilted_camera_pose(
            self.pose.position_in_world,
            self.pose.yaw,
            self.tilt,
            self.cfg.camera_height_m,
        );
        self.frames += 1;
        let cache = self
            .cache
            .filter(|_| self.seen.is_none() && self.recorder.is_none());
        let key = pose_bits(&pose);
        let wants_visible = self.sightings.is_some();
        let cached = cache.and_then(|c| c.views.borrow().get(&key).cloned());
        // A view cached without what it showed is rendered again for a sightings log.
        if let Some((mut obs, visible)) = cached.filter(|(_, v)| v.is_some() || !wants_visible) {
            obs.frame.time_s = self.time_s;
            if let (Some(log), Some(v)) = (self.sightings.as_mut(), visible) {
                log.add(self.scene, &v, &obs.detections, pose.translation.truncate());
            }
            if let Some(c) = cache {
                c.hits.set(c.hits.get() + 1);
            }
            return Ok(obs);
        }
        if let Some(c) = cache {
            c.misses.set(c.misses.get() + 1);
        }
        let mut frame = self.renderer.render(&self.intrinsics, &pose);
        frame.rgbd.time_s = self.time_s;
        let detections = self.perception.detect(self.scene, &frame, view_seed(&pose));
        if let Some(log) = self.seen.as_mut() {
            log.add(&frame.rgbd, &frame.instance);
        }
        if let Some(w) = self.recorder.as_mut() {
            w.push(&frame, &detections)?;
        }
        let visible =
            wants_visible.then(|| sightings::visible(&frame.instance, self.scene.objects.len()));
        let obs = Observation::new(frame.rgbd, detections);
        if let (Some(log), Some(v)) = (self.sightings.as_mut(), &visible) {
            log.add(self.scene, v, &obs.detections, pose.translation.truncate());
        }
        if let Some(c) = cache {
            let mut views = c.views.borrow_mut();
            if views.len() < c.capacity || views.contains_key(&key) {
                views.insert(key, (obs.clone(), visible));
            }
        }
        Ok(obs)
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
                if self.camera_on && since_obs + 1e-6 >= self.cfg.observe_every_m {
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

    fn look_at(&mut self, point_in_world: Vec3) -> Result<Observation, Self::Error> {
        let to = point_in_world.truncate() - self.pose.position_in_world;
        let (yaw, tilt) = (self.pose.yaw, self.tilt);
        if to.length() > 1e-6 {
            self.pose.yaw = to.y.atan2(to.x);
        }
        let max = self.cfg.tilt_max_deg.to_radians();
        self.tilt = (self.cfg.camera_height_m - point_in_world.z)
            .atan2(to.length())
            .clamp(-max, max);
        let obs = self.take();
        (self.pose.yaw, self.tilt) = (yaw, tilt);
        obs
    }

    fn look_around(&mut self, steps: usize) -> Result<Vec<Observation>, Self::Error> {
        self.ring(steps, 0.0, self.tilt)
    }
}
