//! What the live node does between messages, apart from DDS (pure, tested alone):
//! [`FrameAssembler`] pairs the newest colour image with its depth and the camera's pose from
//! `tf` into a frame; [`Places`] turns a navigator's visit into the poses the base is sent to
//! (Nav2 goal poses) and tells when each is reached.

use std::collections::VecDeque;
use std::f32::consts::TAU;

use glam::Vec2;
use oon_config::RosConfig;
use oon_geom::PinholeIntrinsics;
use oon_mapping::RgbdFrame;
use oon_nav::{RobotPose, Visit};
use oon_rosbag::frames::{frame_of, intrinsics_of, pose_of};
use oon_rosbag::msgs::{CameraInfo, Image, TransformStamped};
use oon_rosbag::tf::TfBuffer;

/// The world frame of the live node: `ros.world_frame`, else `map`.
pub fn world_frame(cfg: &RosConfig) -> &str {
    if cfg.world_frame.is_empty() {
        "map"
    } else {
        &cfg.world_frame
    }
}

/// What became of a colour image.
#[derive(Debug, Clone, PartialEq)]
pub enum Assembled {
    /// A frame to map.
    Frame(RgbdFrame),
    /// The image cannot be a frame (no depth near it, no pose, an encoding not read); why,
    /// with its stamp.
    Skipped {
        /// The colour image's stamp, ns.
        stamp_ns: i64,
        /// Why.
        reason: String,
    },
}

/// Colour, depth, camera info and `tf` in; posed frames out.
#[derive(Debug)]
pub struct FrameAssembler {
    cfg: RosConfig,
    intrinsics: Option<PinholeIntrinsics>,
    tf: TfBuffer,
    /// The newest colour image not yet made a frame.
    colour: Option<Image>,
    /// Recent depth images, oldest first.
    depth: VecDeque<Image>,
    /// The stamp of the last colour image made a frame (or skipped), ns.
    last_ns: Option<i64>,
    /// Colour images replaced by a newer one before they could be made frames.
    dropped: usize,
}

/// Depth images kept to pair with.
const DEPTH_KEPT: usize = 8;

impl FrameAssembler {
    /// Tolerances, frames and the frame period from `cfg`.
    pub fn new(cfg: &RosConfig) -> Self {
        Self {
            cfg: cfg.clone(),
            intrinsics: None,
            tf: TfBuffer::new(cfg.pose_tolerance_s),
            colour: None,
            depth: VecDeque::new(),
            last_ns: None,
            dropped: 0,
        }
    }

    /// The camera, once a camera info has come.
    pub fn intrinsics(&self) -> Option<PinholeIntrinsics> {
        self.intrinsics
    }

    /// The `tf` buffer.
    pub fn tf(&self) -> &TfBuffer {
        &self.tf
    }

    /// Colour images that a newer one replaced before they became frames.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// A camera info; an error (the message is kept out) when it is no pinhole camera.
    pub fn camera_info(&mut self, info: &CameraInfo) -> Result<(), String> {
        self.intrinsics = Some(intrinsics_of(info)?);
        Ok(())
    }

    /// Transforms from `/tf` (`fixed`: `/tf_static`); old samples are forgotten past
    /// `ros.tf_buffer_s` behind the newest.
    pub fn transforms(&mut self, transforms: &[TransformStamped], fixed: bool) {
        for t in transforms {
            self.tf.add(t, fixed);
        }
        if let Some(latest) = self.tf.latest_ns() {
            self.tf
                .forget_before(latest - (self.cfg.tf_buffer_s * 1e9) as i64);
        }
    }

    /// A colour image: it waits for its depth and pose, replacing any older one waiting.
    /// One within `ros.frame_period_s` after the last frame is let go.
    pub fn colour(&mut self, img: Image) {
        let stamp = img.header.stamp.nanos();
        let period = (self.cfg.frame_period_s * 1e9) as i64;
        if self.last_ns.is_some_and(|last| stamp < last + period) {
            return;
        }
        if self.colour.replace(img).is_some() {
            self.dropped += 1;
        }
    }

    /// A depth image.
    pub fn depth(&mut self, img: Image) {
        self.depth.push_back(img);
        while self.depth.len() > DEPTH_KEPT {
            self.depth.pop_front();
        }
    }

    /// The waiting colour image as a frame, once its depth and the `tf` up to its stamp are
    /// here; `None` while it waits (or none waits). It is skipped (with the reason) when no
    /// depth image came within `ros.pairing_tolerance_s` of it though a later one did, when
    /// `tf` has passed its stamp without a pose for it, or when it cannot be decoded.
    pub fn assemble(&mut self) -> Option<Assembled> {
        let colour = self.colour.as_ref()?;
        let k = self.intrinsics?;
        let stamp = colour.header.stamp.nanos();
        let tol = (self.cfg.pairing_tolerance_s * 1e9) as i64;
        let nearest = self
            .depth
            .iter()
            .min_by_key(|d| (d.header.stamp.nanos() - stamp).abs());
        let depth = match nearest {
            Some(d) if (d.header.stamp.nanos() - stamp).abs() <= tol => d,
            _ => {
                let later = self
                    .depth
                    .back()
                    .is_some_and(|d| d.header.stamp.nanos() > stamp + tol);
                if !later {
                    return None;
                }
                return Some(self.skip(
                    stamp,
                    format!("no depth image within {} s", self.cfg.pairing_tolerance_s),
                ));
            }
        };
        let camera = if self.cfg.camera_frame.is_empty() {
            colour.header.frame_id.clone()
        } else {
            self.cfg.camera_frame.clone()
        };
        let world = world_frame(&self.cfg).to_owned();
        let pose = match self.tf.lookup(&world, &camera, stamp) {
            Ok(r) => pose_of(&r),
            Err(e) => {
                // tf may still be on its way: wait until it has passed the stamp.
                let tol = (self.cfg.pose_tolerance_s * 1e9) as i64;
                if self.tf.latest_ns().is_none_or(|t| t <= stamp + tol) {
                    return None;
                }
                Err(format!("no pose of {camera:?} in {world:?}: {e}"))
            }
        };
        let made = pose.and_then(|pose| frame_of(colour, depth, k, pose, stamp as f64 / 1e9));
        self.colour = None;
        self.last_ns = Some(stamp);
        Some(match made {
            Ok(frame) => Assembled::Frame(frame),
            Err(reason) => Assembled::Skipped {
                stamp_ns: stamp,
                reason,
            },
        })
    }

    fn skip(&mut self, stamp_ns: i64, reason: String) -> Assembled {
        self.colour = None;
        self.last_ns = Some(stamp_ns);
        Assembled::Skipped { stamp_ns, reason }
    }

    /// Where the robot stands: `tf` from the world frame to `ros.base_frame` at the newest
    /// sample.
    pub fn robot_pose(&self) -> Option<RobotPose> {
        let t = self.tf.latest_ns()?;
        let r = self
            .tf
            .lookup(world_frame(&self.cfg), &self.cfg.base_frame, t)
            .ok()?;
        let forward = r.rotation * glam::DVec3::X;
        Some(RobotPose {
            position_in_world: Vec2::new(r.translation.x as f32, r.translation.y as f32),
            yaw: forward.y.atan2(forward.x) as f32,
        })
    }
}

/// A pose for the base: where, facing which way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// World x–y.
    pub position_in_world: Vec2,
    /// Heading, radians from +x.
    pub yaw: f32,
}

/// The difference of two headings, in (−π, π].
fn yaw_gap(a: f32, b: f32) -> f32 {
    let d = (a - b).rem_euclid(TAU);
    if d > std::f32::consts::PI { TAU - d } else { d }
}

/// What [`Places::update`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaceProgress {
    /// Still on the way to place `k`.
    Going(usize),
    /// Place `k` was reached, or given up after `ros.place_timeout_s`; the next is `k + 1`.
    Next(usize),
    /// The last place was reached or given up: the visit is carried out.
    Done,
}

/// A visit as the poses the base is sent to: the path's end (facing along its last leg),
/// then the look-around's headings there, then a heading towards each point to look at.
#[derive(Debug, Clone)]
pub struct Places {
    places: Vec<Place>,
    next: usize,
    since_s: f64,
    distance_m: f32,
    yaw_rad: f32,
    timeout_s: f64,
    /// Places given up.
    pub timed_out: usize,
}

impl Places {
    /// The places of `visit` for a robot standing at `from`, at time `now_s`.
    pub fn new(cfg: &RosConfig, visit: &Visit, from: RobotPose, now_s: f64) -> Self {
        let path = &visit.path_in_world;
        let end = path.last().copied().unwrap_or(from.position_in_world);
        let before = if path.len() >= 2 {
            path[path.len() - 2]
        } else {
            from.position_in_world
        };
        let leg = end - before;
        let heading = if leg.length() > 1e-3 {
            leg.y.atan2(leg.x)
        } else {
            from.yaw
        };
        let mut places = vec![Place {
            position_in_world: end,
            yaw: heading,
        }];
        // The look-around: `steps` evenly spaced headings, the first the arrival's.
        for k in 1..visit.look_steps {
            places.push(Place {
                position_in_world: end,
                yaw: heading + TAU * k as f32 / visit.look_steps as f32,
            });
        }
        for p in &visit.look_at_in_world {
            let d = p.truncate() - end;
            places.push(Place {
                position_in_world: end,
                yaw: if d.length() > 1e-3 {
                    d.y.atan2(d.x)
                } else {
                    heading
                },
            });
        }
        for p in &mut places {
            p.yaw = (p.yaw + std::f32::consts::PI).rem_euclid(TAU) - std::f32::consts::PI;
        }
        Self {
            places,
            next: 0,
            since_s: now_s,
            distance_m: cfg.arrive_distance_m as f32,
            yaw_rad: cfg.arrive_yaw_rad as f32,
            timeout_s: cfg.place_timeout_s,
            timed_out: 0,
        }
    }

    /// The places, in order.
    pub fn all(&self) -> &[Place] {
        &self.places
    }

    /// The place the base is sent to now, `None` when all are done.
    pub fn current(&self) -> Option<(usize, Place)> {
        self.places.get(self.next).map(|p| (self.next, *p))
    }

    /// Where the robot stands at `now_s`: whether it reached the current place (or gave it
    /// up), and so moves on.
    pub fn update(&mut self, pose: RobotPose, now_s: f64) -> PlaceProgress {
        let Some(p) = self.places.get(self.next) else {
            return PlaceProgress::Done;
        };
        let near = (pose.position_in_world - p.position_in_world).length() <= self.distance_m;
        let facing = yaw_gap(pose.yaw, p.yaw) <= self.yaw_rad;
        let late = now_s - self.since_s > self.timeout_s;
        let arrived = near && facing;
        if !arrived && !late {
            return PlaceProgress::Going(self.next);
        }
        if !arrived {
            self.timed_out += 1;
            tracing::warn!(place = self.next, "place not reached in time: given up");
        }
        let reached = self.next;
        self.next += 1;
        self.since_s = now_s;
        if self.next >= self.places.len() {
            PlaceProgress::Done
        } else {
            PlaceProgress::Next(reached)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DQuat, Vec3};
    use oon_nav::Action;
    use oon_rosbag::msgs::{Header, Time};

    fn cfg() -> RosConfig {
        RosConfig {
            frame_period_s: 0.0,
            ..RosConfig::default()
        }
    }

    fn info() -> CameraInfo {
        CameraInfo {
            header: Header::default(),
            height: 2,
            width: 2,
            distortion_model: "plumb_bob".to_owned(),
            d: Vec::new(),
            k: [1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0],
            r: [0.0; 9],
            p: [0.0; 12],
        }
    }

    fn image(t_ns: i64, encoding: &str) -> Image {
        let bpp = if encoding == "16UC1" { 2 } else { 3 };
        Image {
            header: Header {
                stamp: Time::from_nanos(t_ns),
                frame_id: "camera".to_owned(),
            },
            height: 2,
            width: 2,
            encoding: encoding.to_owned(),
            is_bigendian: false,
            step: 2 * bpp,
            data: (0..4 * bpp).map(|b| b as u8).collect(),
        }
    }

    fn tf(parent: &str, child: &str, t_ns: i64, x: f64, yaw: f64) -> TransformStamped {
        let q = DQuat::from_rotation_z(yaw);
        TransformStamped {
            header: Header {
                stamp: Time::from_nanos(t_ns),
                frame_id: parent.to_owned(),
            },
            child_frame_id: child.to_owned(),
            translation: [x, 0.0, 0.0],
            rotation: [q.x, q.y, q.z, q.w],
        }
    }

    const MS: i64 = 1_000_000;

    #[test]
    fn a_colour_image_waits_for_depth_and_tf_then_becomes_a_posed_frame() {
        let mut a = FrameAssembler::new(&cfg());
        a.colour(image(100 * MS, "rgb8"));
        assert_eq!(a.assemble(), None, "no camera info yet");
        a.camera_info(&info()).expect("a pinhole camera");
        assert_eq!(a.assemble(), None, "no depth yet");
        a.depth(image(105 * MS, "16UC1"));
        assert_eq!(a.assemble(), None, "no tf past the stamp yet");
        a.transforms(&[tf("map", "camera", 0, 0.0, 0.0)], false);
        a.transforms(&[tf("map", "camera", 200 * MS, 2.0, 0.0)], false);
        let Some(Assembled::Frame(f)) = a.assemble() else {
            panic!("a frame")
        };
        // Halfway between the two samples.
        assert!((f.world_from_camera.translation.x - 1.0).abs() < 1e-6);
        assert_eq!(f.depth_m[1], f32::from(u16::from_le_bytes([2, 3])) / 1000.0);
        assert_eq!(f.rgb[1], [3, 4, 5]);
        assert!((f.time_s - 0.1).abs() < 1e-12);
        assert_eq!(a.assemble(), None, "made once");
    }

    #[test]
    fn frames_without_depth_or_pose_are_skipped_with_the_reason_and_newer_ones_replace_older() {
        let mut a = FrameAssembler::new(&cfg());
        a.camera_info(&info()).expect("a pinhole camera");
        a.transforms(&[tf("map", "base", 0, 0.0, 0.0)], false);
        a.transforms(&[tf("map", "base", 1_000 * MS, 0.0, 0.0)], false);
        // No depth near it, but a later depth came: skipped.
        a.colour(image(100 * MS, "rgb8"));
        a.depth(image(300 * MS, "16UC1"));
        match a.assemble() {
            Some(Assembled::Skipped { reason, stamp_ns }) => {
                assert_eq!(stamp_ns, 100 * MS);
                assert!(reason.contains("no depth image within 0.02 s"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
        // Depth, but the camera frame is not in tf's tree (and tf is past the stamp).
        a.colour(image(300 * MS, "rgb8"));
        match a.assemble() {
            Some(Assembled::Skipped { reason, .. }) => {
                assert!(
                    reason.contains("no pose of \"camera\" in \"map\""),
                    "{reason}"
                );
            }
            other => panic!("{other:?}"),
        }
        // An encoding not read.
        a.transforms(&[tf("base", "camera", 0, 0.0, 0.0)], true);
        a.depth(image(500 * MS, "16UC1"));
        a.colour(image(500 * MS, "yuv422"));
        match a.assemble() {
            Some(Assembled::Skipped { reason, .. }) => {
                assert!(
                    reason.contains("colour encoding yuv422 is not supported"),
                    "{reason}"
                )
            }
            other => panic!("{other:?}"),
        }
        // A newer colour image replaces one still waiting.
        a.colour(image(2_000 * MS, "rgb8"));
        a.colour(image(2_100 * MS, "rgb8"));
        assert_eq!(a.dropped(), 1);
    }

    #[test]
    fn the_frame_period_lets_frames_go_between() {
        let mut a = FrameAssembler::new(&RosConfig::default());
        a.camera_info(&info()).expect("a pinhole camera");
        a.transforms(&[tf("map", "camera", 0, 0.0, 0.0)], true);
        a.transforms(&[tf("map", "base", 5_000 * MS, 0.0, 0.0)], false);
        let mut made = 0;
        for k in 0..20 {
            a.depth(image(k * 100 * MS, "16UC1"));
            a.colour(image(k * 100 * MS, "rgb8"));
            if let Some(Assembled::Frame(_)) = a.assemble() {
                made += 1;
            }
        }
        // 2 s at 10 Hz, one frame per 0.5 s.
        assert_eq!(made, 4);
    }

    #[test]
    fn the_robot_pose_is_tf_to_the_base_at_the_newest_sample() {
        let mut a = FrameAssembler::new(&cfg());
        assert_eq!(a.robot_pose(), None);
        a.transforms(&[tf("map", "odom", 0, 1.0, 0.0)], true);
        a.transforms(&[tf("odom", "base_link", 100 * MS, 2.0, 0.5)], false);
        let p = a.robot_pose().expect("a pose");
        assert!((p.position_in_world - Vec2::new(3.0, 0.0)).length() < 1e-6);
        assert!((p.yaw - 0.5).abs() < 1e-6);
    }

    fn visit(path: Vec<Vec2>, look_steps: usize, look_at: Vec<Vec3>) -> Visit {
        Visit {
            path_in_world: path,
            look_steps,
            look_at_in_world: look_at,
            action: Action::Explore(3),
        }
    }

    fn pose(x: f32, y: f32, yaw: f32) -> RobotPose {
        RobotPose {
            position_in_world: Vec2::new(x, y),
            yaw,
        }
    }

    #[test]
    fn a_visit_is_its_end_facing_along_the_last_leg_then_the_look_around_then_the_look_ats() {
        let v = visit(
            vec![Vec2::ZERO, Vec2::new(2.0, 0.0), Vec2::new(2.0, 3.0)],
            4,
            vec![Vec3::new(1.0, 3.0, 0.3)],
        );
        let p = Places::new(&cfg(), &v, pose(0.0, 0.0, 0.0), 0.0);
        let yaws: Vec<f32> = p.all().iter().map(|q| q.yaw).collect();
        let want = [
            std::f32::consts::FRAC_PI_2,
            std::f32::consts::PI,
            -std::f32::consts::FRAC_PI_2,
            0.0,
            std::f32::consts::PI,
        ];
        assert_eq!(yaws.len(), want.len());
        for (a, b) in yaws.iter().zip(want) {
            assert!(yaw_gap(*a, b) < 1e-5, "{yaws:?}");
        }
        assert!(
            p.all()
                .iter()
                .all(|q| q.position_in_world == Vec2::new(2.0, 3.0))
        );
    }

    #[test]
    fn places_are_reached_by_distance_and_heading_or_given_up_after_the_timeout() {
        let c = cfg();
        let v = visit(vec![Vec2::ZERO, Vec2::new(2.0, 0.0)], 2, Vec::new());
        let mut p = Places::new(&c, &v, pose(0.0, 0.0, 0.0), 0.0);
        assert_eq!(p.update(pose(1.0, 0.0, 0.0), 1.0), PlaceProgress::Going(0));
        assert_eq!(p.update(pose(1.8, 0.1, 0.2), 2.0), PlaceProgress::Next(0));
        // Facing the wrong way at the second heading (π): still going, then given up.
        assert_eq!(p.update(pose(2.0, 0.0, 0.0), 3.0), PlaceProgress::Going(1));
        assert_eq!(
            p.update(pose(2.0, 0.0, 0.0), 2.0 + c.place_timeout_s + 0.1),
            PlaceProgress::Done
        );
        assert_eq!(p.timed_out, 1);
        assert_eq!(p.current(), None);
    }
}
