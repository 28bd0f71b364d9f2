//! The light a simulated camera sees by: each room its own lamp colour and brightness, each
//! frame its own exposure.
//!
//! A room's light is a colour temperature (a white between warm and cool) and an intensity,
//! drawn uniformly from the `[robot]` ranges (`light_kelvin_*`, `light_intensity_*`) by a
//! hash of `light_seed`, the scene's name and the room's id: the same scene always renders
//! the same, and two rooms of it (almost always) differently. A frame's exposure gain is
//! drawn uniformly from `1 ± exposure_spread` by the view's seed ([`crate::view_seed`], as
//! the perception noise is), so a view renders bit-identically every time and the frame
//! cache still holds.
//!
//! The colour of a temperature is Tanner Helland's fit to the black-body colours, divided by
//! its value at 6500 K (so 6500 K is exactly white) and scaled so that its strongest channel
//! is 1: a warm 2700 K light is about (1.00, 0.66, 0.35) times its intensity.

use glam::Vec3;
use oon_config::RobotConfig;

/// The ranges lights and exposures are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    kelvin: (f32, f32),
    intensity: (f32, f32),
    exposure_spread: f32,
    seed: u64,
}

/// One room's light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoomLight {
    /// Colour temperature, kelvin.
    pub kelvin: f32,
    /// Intensity (1 = the light a white surface was designed to be seen by).
    pub intensity: f32,
}

impl RoomLight {
    /// What a surface's linear RGB is multiplied by under this light.
    pub fn rgb(&self) -> Vec3 {
        kelvin_tint(self.kelvin) * self.intensity
    }
}

impl Lighting {
    /// The ranges of `cfg` (`light_*`, `exposure_spread`).
    pub fn new(cfg: &RobotConfig) -> Self {
        Self {
            kelvin: (cfg.light_kelvin_min, cfg.light_kelvin_max),
            intensity: (cfg.light_intensity_min, cfg.light_intensity_max),
            exposure_spread: cfg.exposure_spread,
            seed: cfg.light_seed,
        }
    }

    /// The light of room `room_id` of the scene named `scene_name`.
    pub fn room_light(&self, scene_name: &str, room_id: &str) -> RoomLight {
        let mut h = splitmix64(self.seed ^ 0x4C49_4748_5453_0001);
        for b in scene_name
            .bytes()
            .chain(std::iter::once(0xff))
            .chain(room_id.bytes())
        {
            h = splitmix64(h ^ u64::from(b));
        }
        let u1 = unit(splitmix64(h));
        let u2 = unit(splitmix64(h ^ 0x5555_5555_5555_5555));
        RoomLight {
            kelvin: lerp(self.kelvin, u1),
            intensity: lerp(self.intensity, u2),
        }
    }

    /// The exposure gain of the view whose seed is `view_seed`, in `1 ± exposure_spread`.
    pub fn exposure(&self, view_seed: u64) -> f32 {
        let u = unit(splitmix64(view_seed ^ 0x4558_504F_5355_5245));
        1.0 + self.exposure_spread * (2.0 * u - 1.0)
    }
}

/// The colour of a black-body light of `kelvin` (clamped to 1000–40000 K), white at 6500 K,
/// its strongest channel 1.
pub fn kelvin_tint(kelvin: f32) -> Vec3 {
    let c = helland(kelvin) / helland(6500.0);
    c / c.max_element().max(1e-6)
}

/// Tanner Helland's fit of black-body colour (sRGB, 0–255) to temperature.
fn helland(kelvin: f32) -> Vec3 {
    let t = f64::from(kelvin.clamp(1000.0, 40000.0)) / 100.0;
    let r = if t <= 66.0 {
        255.0
    } else {
        329.698_727_446 * (t - 60.0).powf(-0.133_204_759_2)
    };
    let g = if t <= 66.0 {
        99.470_802_586_1 * t.ln() - 161.119_568_166_1
    } else {
        288.122_169_528_3 * (t - 60.0).powf(-0.075_514_849_2)
    };
    let b = if t >= 66.0 {
        255.0
    } else if t <= 19.0 {
        0.0
    } else {
        138.517_731_223_1 * (t - 10.0).ln() - 305.044_792_730_7
    };
    Vec3::new(
        r.clamp(1.0, 255.0) as f32,
        g.clamp(1.0, 255.0) as f32,
        b.clamp(1.0, 255.0) as f32,
    )
}

fn lerp((lo, hi): (f32, f32), u: f32) -> f32 {
    lo + (hi - lo) * u
}

/// A uniform number in [0, 1) from 64 random bits.
fn unit(bits: u64) -> f32 {
    ((bits >> 40) as f32) / (1u64 << 24) as f32
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temperatures_run_from_warm_to_white() {
        assert!((kelvin_tint(6500.0) - Vec3::ONE).abs().max_element() < 1e-6);
        let warm = kelvin_tint(2700.0);
        assert!(warm.x == 1.0 && warm.y < 0.75 && warm.z < 0.45, "{warm}");
        let cool = kelvin_tint(9000.0);
        assert!(cool.z == 1.0 && cool.x < 1.0, "{cool}");
    }

    #[test]
    fn lights_and_exposures_stay_in_their_ranges_and_repeat() {
        let l = Lighting::new(&RobotConfig::default());
        let cfg = RobotConfig::default();
        let mut kelvins = Vec::new();
        for room in 0..50 {
            let a = l.room_light("house_3", &format!("room|{room}"));
            assert_eq!(a, l.room_light("house_3", &format!("room|{room}")));
            assert!((cfg.light_kelvin_min..=cfg.light_kelvin_max).contains(&a.kelvin));
            assert!((cfg.light_intensity_min..=cfg.light_intensity_max).contains(&a.intensity));
            kelvins.push(a.kelvin);
        }
        kelvins.sort_by(f32::total_cmp);
        assert!(kelvins[49] - kelvins[0] > 2000.0, "{kelvins:?}");
        for s in 0..50u64 {
            let g = l.exposure(s);
            assert!((g - 1.0).abs() <= cfg.exposure_spread + 1e-6, "{g}");
        }
        assert_ne!(l.exposure(1), l.exposure(2));
    }
}
