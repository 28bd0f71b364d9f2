//! The robot protocol, as plain data: what a robot perceives ([`Observation`]: an RGB-D frame
//! and its detections) and where it stands, the [`Robot`] a navigation loop drives, and the
//! [`Event`]s a robot's driver sends a navigator with the [`Command`]s it answers —
//! the goal (text, or a picture's CLIP feature or captions, with what it looks like), the
//! visits, the end of a goal.

use std::sync::Arc;

use glam::{Vec2, Vec3};
use serde::Serialize;

use crate::Embedding;
use crate::RgbImage;
use crate::frame::{Detection, RgbdFrame};
use crate::names::COLOURS;

/// Where the robot stands: position on the floor and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotPose {
    /// Position in the world's x–y plane, metres.
    pub position_in_world: Vec2,
    /// Heading, radians counter-clockwise from the world's +x.
    pub yaw: f32,
}

/// What the robot perceives at one moment: the RGB-D frame and what its segmenter and
/// captioner made of it. Plain data; what a navigator derives from it is kept apart
/// (a navigator's derivation cache).
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// The frame, with the camera's pose.
    pub frame: RgbdFrame,
    /// The detections in it (shared by the observation's clones).
    pub detections: Arc<[Detection]>,
}

impl Observation {
    /// An observation of `frame` with its `detections`.
    pub fn new(frame: RgbdFrame, detections: Vec<Detection>) -> Self {
        Self {
            frame,
            detections: detections.into(),
        }
    }
}

/// The result of following a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Traversal {
    /// Observations taken on the way, in order.
    pub observations: Vec<Observation>,
    /// Distance actually travelled, metres.
    pub distance_m: f32,
    /// Whether the end of the path was reached (false when the robot had to stop).
    pub reached: bool,
}

/// A robot the navigation loop can drive: the simulator implements it, and so can a real
/// robot (odometry or SLAM for `pose`, its own controller for `move_along`, its camera and
/// segmenter for `observe`).
pub trait Robot {
    /// What can go wrong talking to the robot.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Where the robot is now.
    fn pose(&self) -> RobotPose;

    /// Follows a path of world x–y waypoints, observing on the way. Stops early (and says
    /// so) when the way is blocked.
    fn move_along(&mut self, path_in_world: &[Vec2]) -> Result<Traversal, Self::Error>;

    /// One observation from where the robot stands, facing where it faces.
    fn observe(&mut self) -> Result<Observation, Self::Error>;

    /// Turns on the spot through a full circle, observing at `steps` evenly spaced headings,
    /// and ends facing as it started.
    fn look_around(&mut self, steps: usize) -> Result<Vec<Observation>, Self::Error>;

    /// Turns (and tilts the camera, if it can) to look at `point_in_world` from where the
    /// robot stands, observes once, and ends facing as it started with the camera level:
    /// how a robot looks down at a low table or into a lower shelf.
    fn look_at(&mut self, point_in_world: Vec3) -> Result<Observation, Self::Error>;
}

/// A navigation goal as the lookup takes it.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalInput {
    /// "the black mug", "the mug on the dining table".
    Text(String),
    /// An image goal's CLIP feature.
    ImageClip(Embedding),
    /// An image goal's captions, from the segmenter + captioner (most likely first).
    ImageCaptions(Vec<String>),
}

/// Which way the goal was matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LookupPath {
    /// SBERT of the goal text, relations scored with the carrier and room.
    Text,
    /// CLIP of the goal image against the objects' CLIP features.
    Clip,
    /// SBERT of the goal image's captions.
    Captions,
}

/// What the goal looks like, for image checks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalLook {
    /// The goal in words: the goal text, or the goal picture's caption.
    pub description: String,
    /// Its colour, sRGB in [0, 1], when known.
    pub colour_rgb: Option<[f32; 3]>,
    /// The white of the picture `colour_rgb` was read from (`oon_nav::verify::frame_white`), which the
    /// colour is balanced by; `None` when the colour is a surface's own (from a word).
    pub white_rgb: Option<[f32; 3]>,
    /// The goal picture's crop of the target, for image goals.
    pub picture: Option<RgbImage>,
}

impl GoalLook {
    /// From words: the colour of the first colour word in `texts` (tried in order: the goal,
    /// then the target's captions).
    pub fn from_words(description: &str, texts: &[&str]) -> Self {
        let colour_rgb = std::iter::once(description)
            .chain(texts.iter().copied())
            .find_map(colour_word);
        Self {
            description: description.to_owned(),
            colour_rgb,
            white_rgb: None,
            picture: None,
        }
    }

    /// From a goal picture described as `description` (its caption): the colour of the
    /// caption's colour word, else the median colour of the target's `pixels` in it,
    /// balanced by `white_rgb`, the white of the whole picture (`oon_nav::verify::frame_white`).
    ///
    /// The word comes first because a goal picture is a close-up: the target fills it and
    /// its carrier the rest, so the picture's brightest surroundings are rarely white (a
    /// yellow pillow on a brown sofa balanced by the sofa reads as green, and the true
    /// pillow then fails the check). The colour check is fitted to words.
    pub fn from_picture(
        description: &str,
        pixels: &[[u8; 3]],
        white_rgb: Option<[f32; 3]>,
        picture: RgbImage,
    ) -> Self {
        let (colour_rgb, white_rgb) = match colour_word(description) {
            Some(word) => (Some(word), None),
            None => (median_rgb(pixels), white_rgb),
        };
        Self {
            description: description.to_owned(),
            colour_rgb,
            white_rgb,
            picture: Some(picture),
        }
    }
}

/// The colour named by a word of `text`, if any.
fn colour_word(text: &str) -> Option<[f32; 3]> {
    text.split(|c: char| !c.is_alphanumeric())
        .map(str::to_lowercase)
        .find_map(|w| {
            let w = if w == "grey" { "gray".to_owned() } else { w };
            COLOURS.iter().find(|(n, _)| *n == w).map(|(_, c)| *c)
        })
}

/// Per-channel median of `pixels`, in [0, 1].
pub fn median_rgb(pixels: &[[u8; 3]]) -> Option<[f32; 3]> {
    if pixels.is_empty() {
        return None;
    }
    let mut out = [0.0; 3];
    for (ch, o) in out.iter_mut().enumerate() {
        let mut v: Vec<u8> = pixels.iter().map(|p| p[ch]).collect();
        v.sort_unstable();
        *o = f32::from(v[v.len() / 2]) / 255.0;
    }
    Some(out)
}

/// The white of a picture: per channel, the `quantile` (in [0, 1]) of its `pixels` but
/// those with `skip` set (an object's own), in [0, 1] — the brightest surroundings (walls,
/// ceilings), which a camera's white balance takes to be white. `None` when no pixel counts
/// or a channel is black.
pub fn frame_white(
    pixels: &[[u8; 3]],
    skip: impl Fn(usize) -> bool,
    quantile: f32,
) -> Option<[f32; 3]> {
    let kept = pixels
        .iter()
        .enumerate()
        .filter(|(i, _)| !skip(*i))
        .map(|(_, p)| *p);
    PixelHistogram::counting(kept).white(quantile)
}

/// `rgb` divided by `white`, channel by channel.
pub fn balanced(rgb: [f32; 3], white: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|i| rgb[i] / white[i].max(1.0 / 255.0))
}

/// Per-channel histograms of a picture's pixels, to find its white without an object's own
/// pixels for many objects of one picture at the cost of each object's pixels.
#[derive(Debug, Clone)]
pub struct PixelHistogram {
    hist: Box<[[u32; 256]; 3]>,
    n: u32,
}

impl PixelHistogram {
    /// The histograms of `pixels`.
    pub fn new(pixels: &[[u8; 3]]) -> Self {
        Self::counting(pixels.iter().copied())
    }

    /// The histograms of the pixels `pixels` yields.
    fn counting(pixels: impl Iterator<Item = [u8; 3]>) -> Self {
        let mut hist = Box::new([[0u32; 256]; 3]);
        let mut n = 0u32;
        for p in pixels {
            n += 1;
            for (h, &v) in hist.iter_mut().zip(&p) {
                h[usize::from(v)] += 1;
            }
        }
        Self { hist, n }
    }

    /// The `quantile` (in [0, 1]) of each channel's pixels, in [0, 1]; `None` without pixels
    /// or when a channel's is black.
    fn white(&self, quantile: f32) -> Option<[f32; 3]> {
        let n = self.n;
        if n == 0 {
            return None;
        }
        let rank = ((quantile.clamp(0.0, 1.0) * (n - 1) as f32).round() as u32).min(n - 1);
        let mut out = [0.0; 3];
        for (o, h) in out.iter_mut().zip(self.hist.iter()) {
            let mut seen = 0u32;
            let level = h.iter().position(|&c| {
                seen += c;
                seen > rank
            })?;
            if level == 0 {
                return None;
            }
            *o = level as f32 / 255.0;
        }
        Some(out)
    }

    /// [`frame_white`] of the picture `pixels` (the one this was made of) but the pixels of
    /// `mask` (row-major indices; repeats and indices outside count once or not at all).
    pub fn white_without(
        &self,
        pixels: &[[u8; 3]],
        mask: &[u32],
        quantile: f32,
    ) -> Option<[f32; 3]> {
        let mut own: Vec<u32> = mask
            .iter()
            .copied()
            .filter(|&p| (p as usize) < pixels.len())
            .collect();
        own.sort_unstable();
        own.dedup();
        let mut without = self.clone();
        for &p in &own {
            for (h, &v) in without.hist.iter_mut().zip(&pixels[p as usize]) {
                h[usize::from(v)] -= 1;
            }
        }
        without.n -= own.len() as u32;
        without.white(quantile)
    }
}

/// The white-balanced colour of an object as one picture shows it: the median of its
/// pixels `mask` (row-major indices into `pixels`) divided by the picture's white, the
/// `white_quantile` of the other pixels ([`frame_white`]). `None` without pixels or white.
/// With `histogram` (of `pixels`) the white costs the mask's pixels, not the picture's.
pub fn seen_colour(
    pixels: &[[u8; 3]],
    mask: &[u32],
    white_quantile: f32,
    histogram: Option<&PixelHistogram>,
) -> Option<[f32; 3]> {
    let own: Vec<[u8; 3]> = mask
        .iter()
        .filter_map(|&p| pixels.get(p as usize).copied())
        .collect();
    let median = median_rgb(&own)?;
    let white = match histogram {
        Some(h) => h.white_without(pixels, mask, white_quantile)?,
        None => PixelHistogram::new(pixels).white_without(pixels, mask, white_quantile)?,
    };
    Some(balanced(median, white))
}

/// A candidate target `O_tj ∈ CT_t`: an object on an unexplored carrier that may be the
/// target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The object's graph id.
    pub object: u32,
    /// The carrier it is on.
    pub carrier: u32,
    /// `ss`: its SBERT similarity to the target.
    pub similarity: f32,
    /// `d̃`: the mean camera depth it was seen at, metres.
    pub mean_depth_m: f32,
}

/// An action `a_t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// The task is over: found, or nothing is left to explore.
    Stop,
    /// Go to an unexplored carrier and look at what it carries.
    Explore(u32),
    /// Go to a candidate (and so to its carrier) and look.
    Goto(Candidate),
}

impl Action {
    /// The carrier the action explores: an Explore's, or the Goto candidate's carrier `cr1`.
    pub fn explored_carrier(&self) -> Option<u32> {
        match self {
            Action::Stop => None,
            Action::Explore(cr) => Some(*cr),
            Action::Goto(ct) => Some(ct.carrier),
        }
    }
}

/// A goal as the navigator gets it.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    /// What to look up.
    pub input: GoalInput,
    /// What it looks like, for the image check (its description is also what the
    /// commonsense backend is asked about when the graph holds nothing like the goal).
    pub look: GoalLook,
    /// For an image goal: the caption of what the picture shows the object resting on. The
    /// picture was taken when the house was scanned, so this names the target by where the
    /// scan saw it, as a relational goal does ("the black pillow on the bed" among two
    /// black pillows).
    pub resting_on: Option<String>,
}

/// What the driver tells the navigator.
#[derive(Debug, Clone)]
pub enum Event {
    /// A new goal: look it up, start the MDP.
    Goal(Goal),
    /// A frame the robot took (on the way or looking around).
    Observation(Observation),
    /// The robot is ready for the next command (the last one is done); it stands here.
    Step(RobotPose),
}

/// Go somewhere and look.
#[derive(Debug, Clone, PartialEq)]
pub struct Visit {
    /// The planned path, world x–y, from where the robot stands.
    pub path_in_world: Vec<Vec2>,
    /// Headings of the look-around at the end (0: none).
    pub look_steps: usize,
    /// Points to look at after the look-around, one frame each ([`Robot::look_at`]): the
    /// explored carrier's surfaces below a level camera's view from the path's end.
    pub look_at_in_world: Vec<Vec3>,
    /// What the visit is for: the Explore or Goto it carries out, or `Stop` for the final
    /// approach to a found object.
    pub action: Action,
}

/// How a goal ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// An object passed verification.
    Found,
    /// Every carrier was explored.
    NothingLeft,
    /// The carriers left are out of reach.
    NothingReachable,
    /// `max_actions` ran out.
    ActionLimit,
    /// The robot is not on the navigable grid.
    OffGrid,
}

/// The end of a goal.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct GoalEnd {
    /// The object found (graph id), if any.
    pub found: Option<u32>,
    /// Why it ended.
    pub reason: EndReason,
    /// Actions (visits) taken, the final approach to a found object not counted.
    pub actions: usize,
    /// Of which Explore actions.
    pub explorations: usize,
    /// How the goal was looked up.
    pub lookup: LookupPath,
}

/// The navigator's answer to a `Step`.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Carry this out, sending every frame as an observation, then `Step`.
    Visit(Visit),
    /// The goal is over.
    Finish(GoalEnd),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_histogram_finds_the_white_frame_white_finds() {
        let pixels: Vec<[u8; 3]> = (0..200u32)
            .map(|i| {
                [
                    (i * 7 % 256) as u8,
                    (i * 13 % 256) as u8,
                    (255 - i % 256) as u8,
                ]
            })
            .collect();
        let mask = [3u32, 9, 9, 40, 41, 199, 500];
        let inside = |i: usize| mask.contains(&(i as u32));
        let h = PixelHistogram::new(&pixels);
        for q in [0.0, 0.5, 0.8, 1.0] {
            assert_eq!(
                h.white_without(&pixels, &mask, q),
                frame_white(&pixels, inside, q),
                "quantile {q}"
            );
        }
        let c = seen_colour(&pixels, &mask, 0.8, Some(&h)).expect("a colour");
        assert_eq!(Some(c), seen_colour(&pixels, &mask, 0.8, None));
        let median = median_rgb(&[
            pixels[3],
            pixels[9],
            pixels[9],
            pixels[40],
            pixels[41],
            pixels[199],
        ]);
        let white = frame_white(&pixels, inside, 0.8).expect("white");
        assert_eq!(Some(c), median.map(|m| balanced(m, white)));
        assert_eq!(seen_colour(&pixels, &[], 0.8, None), None, "no pixels");
    }
}
