//! Verification (paper Sec. III-C, σ2): is an object seen on the explored carrier the target?
//!
//! Two checks, combined as the paper combines SBERT with GPT-4o's image comparison:
//! - the text check: SBERT similarity of the object's captions to the target's reference;
//! - an image check ([`ImageCheck`]) on the pixels the object was seen with. The offline one
//!   is [`ColourCheck`]: the seen colour against the goal's (from the goal picture, the colour
//!   word of the goal, or the colour the target's node was seen with, else its captions'
//!   colour word), allowing for shading, and for the
//!   colour and brightness of the light by white-balancing against the frame itself (the
//!   frame's brightest surroundings, [`frame_white`], are taken to be white). It sees what
//!   a wrong caption gets wrong ("a white mug" for the black one) and tells same-category
//!   distractors apart by colour; it abstains when the goal names no colour. The paper's
//!   is `oon_bench::LlmImageCheck`: a vision chat model compares the object's best view with the
//!   goal picture (or words), once per object and visit.
//!
//! [`Verification`] says which checks count: both must agree (`ours`: the lower of the two
//! scores), text only (`ours-text`), or the image check only (`ours-llm`). When the image
//! check abstains, the text check stands in.

use oon_config::NavConfig;
pub use oon_core::protocol::{GoalLook, balanced, frame_white, median_rgb, seen_colour};
use oon_mapping::RgbdFrame;

/// Which checks decide whether an object is the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verification {
    /// Both checks must pass: the lower of the two scores (the text check alone when the
    /// image check abstains).
    Combined,
    /// SBERT only.
    TextOnly,
    /// The image check only (the text check when it abstains).
    ImageOnly,
}

impl Verification {
    /// The combined score from the text check `text` and the image check `image`.
    pub fn score(self, text: f32, image: Option<f32>) -> f32 {
        match (self, image) {
            (Self::TextOnly, _) | (_, None) => text,
            (Self::Combined, Some(i)) => text.min(i),
            (Self::ImageOnly, Some(i)) => i,
        }
    }
}

/// An object as one frame showed it: the frame and the object's mask in it.
#[derive(Debug, Clone, Copy)]
pub struct SeenView<'a> {
    /// The frame.
    pub frame: &'a RgbdFrame,
    /// The object's pixels (row-major indices).
    pub mask: &'a [u32],
}

/// An image comparison of a seen object with the goal: a score in [0, 1], or `None` when it
/// cannot say. The navigator asks it once per object and visit, on the object's best view
/// (the frame that showed most of it). Shared by runs in parallel, so `Send + Sync`.
pub trait ImageCheck: Send + Sync {
    /// A short name for traces.
    fn name(&self) -> &str;

    /// How much `seen` looks like the goal.
    fn score_view(&self, goal: &GoalLook, seen: &SeenView<'_>) -> Option<f32>;
}

/// The offline image check: seen colour against the goal's colour, both white-balanced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourCheck {
    /// τ: the distance scored 1/e.
    pub tolerance: f32,
    /// The darkest and brightest a balanced surface looks relative to its colour.
    pub shading_min: f32,
    /// See `shading_min`.
    pub shading_max: f32,
    /// The quantile of a frame's pixels taken as its white ([`frame_white`]).
    pub white_quantile: f32,
}

impl ColourCheck {
    /// A check with the `colour_*` parameters of `cfg`.
    pub fn new(cfg: &NavConfig) -> Self {
        Self {
            tolerance: cfg.colour_tolerance,
            shading_min: cfg.colour_shading_min,
            shading_max: cfg.colour_shading_max,
            white_quantile: cfg.colour_white_quantile,
        }
    }

    /// The seen colour of `seen`, white-balanced by the rest of its frame: the median of
    /// its pixels over the frame's white ([`frame_white`] of the pixels outside the mask).
    /// `None` for an empty mask or a frame with no white.
    pub fn seen_colour(&self, seen: &SeenView<'_>) -> Option<[f32; 3]> {
        seen_colour(&seen.frame.rgb, seen.mask, self.white_quantile, None)
    }

    /// The goal's colour as the check compares it: a word's colour as it is, a picture's
    /// balanced by the picture's white.
    pub fn goal_colour(goal: &GoalLook) -> Option<[f32; 3]> {
        let c = goal.colour_rgb?;
        Some(goal.white_rgb.map_or(c, |w| balanced(c, w)))
    }

    /// `exp(−d²/τ²)` with `d` the distance from `seen` (balanced) to the goal colour under
    /// the best shading `s ∈ [shading_min, shading_max]`.
    pub fn score(&self, goal_rgb: [f32; 3], seen_rgb: [f32; 3]) -> f32 {
        let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let gg = dot(goal_rgb, goal_rgb);
        let s = if gg > 0.0 {
            (dot(goal_rgb, seen_rgb) / gg).clamp(self.shading_min, self.shading_max)
        } else {
            1.0
        };
        let d2: f32 = (0..3)
            .map(|i| (s * goal_rgb[i] - seen_rgb[i]).powi(2))
            .sum();
        (-d2 / (self.tolerance * self.tolerance)).exp()
    }
}

impl ImageCheck for ColourCheck {
    fn name(&self) -> &str {
        "colour"
    }

    fn score_view(&self, goal: &GoalLook, seen: &SeenView<'_>) -> Option<f32> {
        let goal_rgb = Self::goal_colour(goal)?;
        let seen_rgb = self.seen_colour(seen)?;
        Some(self.score(goal_rgb, seen_rgb))
    }
}

#[cfg(test)]
mod tests {
    use oon_core::RgbImage;
    use oon_core::names::COLOURS;

    use super::*;

    fn rgb(name: &str) -> [f32; 3] {
        COLOURS
            .iter()
            .find(|c| c.0 == name)
            .map(|c| c.1)
            .expect("colour")
    }

    fn shaded(c: [f32; 3], s: f32) -> [f32; 3] {
        c.map(|x| x * s)
    }

    #[test]
    fn colour_check_allows_for_shading_and_tells_colours_apart() {
        let check = ColourCheck::new(&NavConfig::default());
        let (lo, hi) = (check.shading_min, check.shading_max);
        for s in [lo, (lo + hi) / 2.0, hi] {
            assert!(check.score(rgb("red"), shaded(rgb("red"), s)) > 0.99);
        }
        for (goal, seen) in [("black", "red"), ("red", "orange"), ("blue", "green")] {
            let v = check.score(rgb(goal), shaded(rgb(seen), 1.2));
            assert!(v < 0.2, "{goal} vs {seen}: {v}");
        }
        assert!(check.score(rgb("black"), shaded(rgb("black"), lo)) > 0.9);
    }

    /// A frame of `n` pixels: the object's `object` pixels first, the rest walls of albedo
    /// 0.86, all lit by `light` (linear, per channel).
    fn lit_frame(object: [f32; 3], light: [f32; 3], n: usize) -> RgbdFrame {
        let px = |c: [f32; 3]| {
            [0, 1, 2].map(|i| ((c[i] * light[i]).clamp(0.0, 1.0) * 255.0).round() as u8)
        };
        let mut rgb = vec![px(object); n / 4];
        rgb.resize(n, px([0.86; 3]));
        RgbdFrame {
            intrinsics: oon_geom::PinholeIntrinsics::from_hfov(n as u32, 1, 90.0),
            world_from_camera: oon_geom::Pose::IDENTITY,
            rgb: rgb.into(),
            depth_m: vec![1.0; n].into(),
            time_s: 0.0,
        }
    }

    #[test]
    fn white_balance_tells_a_white_thing_under_a_warm_light_from_an_orange_one() {
        let check = ColourCheck::new(&NavConfig::default());
        let mask: Vec<u32> = (0..25).collect();
        let white = GoalLook::from_words("the white mug", &[]);
        let orange = GoalLook::from_words("the orange mug", &[]);
        // 2700 K at intensity 0.7, and a cool bright light.
        for light in [[0.7, 0.46, 0.25], [1.2, 1.2, 1.15]] {
            let frame = lit_frame(rgb("white"), light, 100);
            let seen = SeenView {
                frame: &frame,
                mask: &mask,
            };
            let w = check.score_view(&white, &seen).expect("a colour");
            let o = check.score_view(&orange, &seen).expect("a colour");
            assert!(w > 0.9 && o < 0.2, "{light:?}: white {w}, orange {o}");
        }
        // Unbalanced, the warm white is nearer orange than white.
        let frame = lit_frame(rgb("white"), [0.7, 0.46, 0.25], 100);
        let raw = median_rgb(&frame.rgb[..25]).expect("pixels");
        assert!(check.score(rgb("orange"), raw) > check.score(rgb("white"), raw));
    }

    #[test]
    fn goal_colour_comes_from_the_goal_words_then_the_captions() {
        assert_eq!(
            GoalLook::from_words("the Black mug", &[]).colour_rgb,
            Some(rgb("black"))
        );
        let look = GoalLook::from_words("the mug on the table", &["grey ceramic mug"]);
        assert_eq!(look.colour_rgb, Some(rgb("gray")));
        assert_eq!(GoalLook::from_words("a mug", &["mug"]).colour_rgb, None);
    }

    #[test]
    fn a_goal_pictures_colour_is_its_captions_colour_word_first() {
        let pixels = [[140u8, 130, 20]; 4];
        let picture = RgbImage::filled(1, 1, [0; 3]);
        // A dim brown surround as the picture's white would turn yellow into green.
        let brown = Some([0.45, 0.28, 0.18]);
        let look = GoalLook::from_picture("yellow pillow", &pixels, brown, picture.clone());
        assert_eq!(
            (look.colour_rgb, look.white_rgb),
            (Some(rgb("yellow")), None)
        );
        let look = GoalLook::from_picture("pillow", &pixels, brown, picture);
        assert_eq!(look.white_rgb, brown);
        assert_eq!(look.colour_rgb, median_rgb(&pixels));
    }

    #[test]
    fn verification_modes_combine_as_documented() {
        assert_eq!(Verification::Combined.score(0.8, Some(0.2)), 0.2);
        assert_eq!(Verification::Combined.score(0.7, Some(0.9)), 0.7);
        assert_eq!(Verification::Combined.score(0.8, None), 0.8);
        assert_eq!(Verification::TextOnly.score(0.8, Some(0.2)), 0.8);
        assert_eq!(Verification::ImageOnly.score(0.8, Some(0.2)), 0.2);
        assert_eq!(Verification::ImageOnly.score(0.8, None), 0.8);
    }

    #[test]
    fn the_check_reads_the_masked_pixels_and_abstains_without_a_goal_colour() {
        let frame = RgbdFrame {
            intrinsics: oon_geom::PinholeIntrinsics::from_hfov(6, 1, 90.0),
            world_from_camera: oon_geom::Pose::IDENTITY,
            rgb: vec![
                [200, 20, 20],
                [200, 20, 20],
                [10, 10, 10],
                [10, 10, 10],
                [230, 230, 230],
                [230, 230, 230],
            ]
            .into(),
            depth_m: vec![1.0; 6].into(),
            time_s: 0.0,
        };
        let check = ColourCheck::new(&NavConfig::default());
        let red = GoalLook::from_words("the red mug", &[]);
        let red_px = SeenView {
            frame: &frame,
            mask: &[0, 1],
        };
        let dark_px = SeenView {
            frame: &frame,
            mask: &[2, 3],
        };
        assert!(check.score_view(&red, &red_px).is_some_and(|v| v > 0.9));
        assert!(check.score_view(&red, &dark_px).is_some_and(|v| v < 0.1));
        assert_eq!(check.score_view(&GoalLook::default(), &red_px), None);
        assert_eq!(
            check.score_view(
                &red,
                &SeenView {
                    frame: &frame,
                    mask: &[]
                }
            ),
            None
        );
    }
}
