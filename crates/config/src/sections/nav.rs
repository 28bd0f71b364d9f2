//! `[nav]`: the navigation MDP (paper Sec. III-C).

use crate::declare::{
    FieldError, Relations, any, at_least, closed, non_negative, positive, section, unit,
};

section! {
    /// The navigation MDP (paper Sec. III-C).
    ///
    /// The candidate priority of Eq. 6 and the thresholds of the transitions. ω1, α and ω2 are
    /// the paper's; the paper gives no values for σ1, σ2 and r, so those are ours.
    pub struct NavConfig in "nav" {
        /// ω1 of Eq. 6: weight of the SBERT similarity.
        omega1: f32 = 3.0, positive(), source "ω1 (Eq. 6)";
        /// α of Eq. 6: how fast confidence falls with the mean depth d̃ a candidate was seen at,
        /// per metre.
        alpha: f32 = 0.1, non_negative(), source "α (Eq. 6)";
        /// ω2 of Eq. 6: weight of the path length d, per metre.
        omega2: f32 = 1.0, non_negative(), source "ω2 (Eq. 6)";
        /// σ1: an object newly seen on an unexplored carrier becomes a candidate when its SBERT
        /// similarity to the target exceeds this.
        candidate_similarity: f32 = 0.5, closed(-1.0, 1.0), source "σ1";
        /// σ2: a carried object on the explored carrier is the target when its combined
        /// verification score exceeds this. The default lies between the SBERT similarity of a
        /// category to the same category in another colour (0.77–0.82 for MiniLM) and of different
        /// categories (below 0.45); the colour check tells colours apart.
        success_score: f32 = 0.75, closed(-1.0, 1.0), source "σ2";
        /// r: carriers seen within this distance of the robot on the way, holding no candidate,
        /// count as explored (CR_observed), metres.
        observe_radius_m: f32 = 1.5, positive(), source "r";
        /// To explore a carrier or check a candidate the robot goes to the nearest free cell within
        /// this distance of its box, metres (the default is inside the 1 m success radius).
        reach_m: f32 = 0.8, positive();
        /// Headings of the look-around at each place the robot goes to.
        look_steps: usize = 8, any();
        /// After the look-around by a carrier it explores, the robot looks down at up to this many
        /// of the carrier's levels a level camera does not see from there (a low table's top from
        /// close by, a lower shelf), one frame each; 0 never looks down.
        look_down_views: usize = 2, any(), source "not in the paper";
        /// The colour check of verification: how far (RGB in [0, 1]) a seen colour may be from the
        /// goal's, after white balance and the best shading, for a score of 1/e. The default is
        /// fitted: `cargo run -p oon-sim --example fit_colour` (docs/navigation.md).
        colour_tolerance: f32 = 0.375, positive();
        /// The colour check: the darkest a white-balanced surface looks relative to its colour
        /// (shading between this and `colour_shading_max` is allowed for). The default is fitted,
        /// as `colour_tolerance`'s.
        colour_shading_min: f32 = 0.9, positive();
        /// The colour check: the brightest a white-balanced surface looks relative to its colour.
        /// The default is fitted, as `colour_tolerance`'s.
        colour_shading_max: f32 = 1.6, positive();
        /// The colour check: a frame's white is this quantile, per channel, of its pixels around
        /// the object (its brightest surroundings, taken to be white, as a camera's white balance
        /// does). The default is fitted, as `colour_tolerance`'s.
        colour_white_quantile: f32 = 0.8, unit();
        /// Target lookup: the best match is `O_target` only when its query score reaches this (else
        /// the graph holds nothing like the goal, and the goal's own SBERT feature is the
        /// reference). The default is σ1's (with MiniLM, "a purple giraffe" reaches 0.47 against
        /// "purple book" through the colour word alone).
        target_min_score: f32 = 0.5, any();
        /// Limit on actions per goal: Gotos and Explores, consecutive visits to one carrier (its
        /// standpoints, up to `inspect_visits`) counting as one Explore, as in the paper's MDP.
        max_actions: usize = 60, at_least(1.0);
        /// Inspection: a carrier's point counts as seen only from a camera within this distance,
        /// metres. At the default a pen (15 × 1.5 cm) covers about 60 pixels with the default 320 ×
        /// 240, 79° camera: twice `perception.min_pixels`.
        inspect_range_m: f32 = 1.2, positive(), source "not in the paper";
        /// Inspection: a carrier is crossed off (explored, or observed on the way) only when this
        /// share of its sample points (its top, and halfway up a tall one) was seen.
        inspect_coverage: f32 = 0.8, unit(), source "not in the paper";
        /// Inspection: a carrier explored this many times is crossed off however much of it was
        /// seen.
        inspect_visits: usize = 3, at_least(1.0), source "not in the paper";
        /// When every carrier is crossed off and the target was not found, explore each carrier not
        /// fully seen once more, from the side still unseen, before giving up (within
        /// `max_actions`).
        second_look: bool = true, any(), source "not in the paper";
        /// Evidence over a goal: a detection too small to be an object alone (`mapping.pool_small`)
        /// pools with the ones like it from every visit of the goal, not only from the same visit's
        /// frames (a pencil seen in one frame on each of four visits); false pools each visit's
        /// frames alone.
        pool_over_goal: bool = true, any(), source "not in the paper";
        /// A relational goal ("the pen on the side table", "the fork in the kitchen", or an image
        /// goal's picture showing what it rests on) is searched for first at the carriers where its
        /// relation holds (within `relation_margin`, as for the others of its kind); the
        /// commonsense choice is made among those while any is left.
        place_first: bool = true, any(), source "not in the paper";
        /// A plain (not relational) text goal's `O_target` must be of the kind the goal names: a
        /// lookup's best match whose top captions, colour and material words aside, are no more
        /// than σ2 (`success_score`) from the goal's ("the pink cd" against "pink metal pepper
        /// shaker") is no `O_target`, and the goal's own words stand for the target.
        target_of_kind: bool = true, any(), source "not in the paper";
        /// A relational text goal's `O_target` is the object of the goal's kind that the scan saw
        /// where the relation holds (by `relation_margin`): the scan lookup's best such match, or
        /// none when the scan saw none there — never a best match of another kind ("the pepper
        /// shaker in the kitchen" against the kitchen's salt shaker) or at another place, which is
        /// then one of the others. (An image goal's picture shows its target; what it rests on only
        /// ranks the scan's matches.)
        relational_target_at_place: bool = true, any(), source "not in the paper";
        /// A relational goal ("the pen on the coffee table") names its target by where the scan saw
        /// it. An object of the goal's kind that the scan saw where the relation does not hold is
        /// another one, and one seen again at its place is not accepted. The relation holds when
        /// the object's carrier (or, for "in", its room) matches the goal's anchor within this
        /// SBERT margin of the best match in the graph.
        relation_margin: f32 = 0.1, closed(0.0, 2.0), source "not in the paper";
        /// Such another object is "at its place" when seen within this distance of where the scan
        /// saw it, metres.
        known_place_m: f32 = 0.3, non_negative(), source "not in the paper";
    }
}

impl Relations for NavConfig {
    fn relations(&self) -> Result<(), FieldError> {
        if self.colour_shading_min > self.colour_shading_max {
            return Err(FieldError::new(
                "nav.colour_shading_min",
                "must be at most nav.colour_shading_max",
            ));
        }
        Ok(())
    }
}
