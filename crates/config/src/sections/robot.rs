//! `[robot]`: the robot's body and camera (Habitat's defaults, as in the paper's experiments).

use crate::declare::{
    FieldError, Relations, any, at_least, below, closed, non_negative, open, positive, section,
};

section! {
    /// The robot's body and camera (Habitat's defaults, as in the paper's experiments).
    pub struct RobotConfig in "robot" {
        /// Radius of the robot's footprint, metres; obstacles are inflated by it.
        radius_m: f32 = 0.18, positive(), source "Habitat";
        /// Height of the camera above the floor, metres: a mobile manipulator's head camera (Fetch,
        /// TIAGo), above kitchen counters (0.9–0.95 m), so what lies flat on one is in view;
        /// Habitat's default agent has 0.88, below them.
        camera_height_m: f32 = 1.1, positive(), source "not in the paper";
        /// Horizontal field of view of the camera, degrees.
        hfov_deg: f32 = 79.0, open(0.0, 180.0), source "Habitat";
        /// How far the camera tilts down (or up) to look at a point, degrees (a pan-tilt head; 0:
        /// it cannot).
        tilt_max_deg: f32 = 60.0, closed(0.0, 90.0);
        /// Simulator only: the scan (`sim record`, and the scans of the benchmarks and the demo)
        /// looks around a second time at each room's stop with the camera tilted down this far,
        /// degrees, at headings between the level ones: low surfaces near the stop (a sofa's seat,
        /// a low table's top) are seen from above and closer, so small things on them cover enough
        /// pixels in enough frames to be mapped. 0: level only.
        scan_tilt_deg: f32 = 40.0, below(0.0, 90.0), source "not in the paper";
        /// Simulator only: the scan stands at one point of a room (the free cell nearest its
        /// centre) when the room fits in a square of this side, metres; a bigger room's bounding
        /// box is cut into the fewest equal cells no longer than this, and the scan looks around at
        /// each cell's centre on the floor — a 40 m² living room is not seen from its middle alone,
        /// where a pen 4 m away covers a few pixels. Not in the paper.
        scan_spacing_m: f32 = 4.5, at_least(1.0), source "not in the paper";
        /// Nearest valid depth, metres.
        depth_min_m: f32 = 0.1, non_negative(), source "Habitat";
        /// Farthest valid depth, metres.
        depth_max_m: f32 = 5.0, positive(), source "Habitat";
        /// The robot takes an observation every this many metres while moving.
        observe_every_m: f32 = 0.25, positive();
        /// Speed along paths, m/s (for the time stamps of observations).
        speed_mps: f32 = 0.5, positive();
        /// Width of the camera image in pixels.
        image_width: u32 = 320, at_least(1.0);
        /// Height of the camera image in pixels.
        image_height: u32 = 240, at_least(1.0);
        /// Simulator only: views kept per goal when several methods run one sequence together, so a
        /// view one has seen is not rendered and perceived again for the next (about 0.6 MB each at
        /// 320×240; results do not depend on it).
        frame_cache_views: usize = 2048, any();
        /// Simulator only: each room's light is a white of a colour temperature drawn uniformly
        /// between `light_kelvin_min` and `light_kelvin_max`, kelvin (2700 K a warm bulb, 6500 K
        /// daylight white).
        light_kelvin_min: f32 = 2700.0, closed(1000.0, 40000.0);
        /// Simulator only: the coolest room light, kelvin.
        light_kelvin_max: f32 = 6500.0, closed(1000.0, 40000.0);
        /// Simulator only: each room's light intensity is drawn uniformly between this and
        /// `light_intensity_max` (1 = the light surfaces' colours are given for).
        light_intensity_min: f32 = 0.6, positive();
        /// Simulator only: the brightest room light.
        light_intensity_max: f32 = 1.3, positive();
        /// Simulator only: the seed of the room lights (hashed with the scene's name and the room's
        /// id, so a scene always renders the same).
        light_seed: u64 = 0, any();
        /// Simulator only: each frame's exposure gain is drawn uniformly from `1 ± this`, seeded by
        /// the camera pose (as the perception noise), so a view renders the same every time.
        exposure_spread: f32 = 0.3, below(0.0, 1.0);
    }
}

impl Relations for RobotConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.depth_min_m >= self.depth_max_m {
            return Err(FieldError::new(
                "robot.depth_min_m",
                "must be below robot.depth_max_m",
            ));
        }
        if self.light_kelvin_min > self.light_kelvin_max {
            return Err(FieldError::new(
                "robot.light_kelvin_min",
                "must be at most robot.light_kelvin_max",
            ));
        }
        if self.light_intensity_min > self.light_intensity_max {
            return Err(FieldError::new(
                "robot.light_intensity_min",
                "must be at most robot.light_intensity_max",
            ));
        }
        if self.scan_tilt_deg > self.tilt_max_deg {
            return Err(FieldError::new(
                "robot.scan_tilt_deg",
                "must be at most robot.tilt_max_deg",
            ));
        }
        Ok(())
    }
}
