//! Task sequences, as in the paper's long-sequence experiment (Sec. IV-C): 4–5 goals in a
//! house, each a carried object given as text ("the black mug"), as a relation ("the mug on
//! the dining table", "the mug in the kitchen") or as an image (a rendered view of it) — an
//! instance goal, only that object counts — or by its category alone ("a mug": any mug
//! counts), with same-category distractors present. The targets are moved after the scan,
//! more objects are moved before every goal, and new instances of a goal's category may
//! appear.
//!
//! Descriptions and goal images are made from the scene as it was scanned — what a user who
//! last saw the object there would say — and each instance goal names its target uniquely
//! in that scene.
//! Everything follows from the scene, the config and the seed.

use std::collections::{BTreeMap, BTreeSet};

use glam::{Vec2, Vec3};
use oon_config::{RobotConfig, TasksConfig};
use oon_core::names::type_phrase;
use oon_geom::plan::GeodesicField;
use oon_geom::{Cell, PinholeIntrinsics, Pose};
use rand::seq::{IndexedRandom, SliceRandom};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::attributes::{COLOURS, colour_name, material_adjective};
use crate::furniture::{Form, form};
use crate::render::{Frame, look_at_pose};
use crate::{Change, Dynamics, HousePriors, MovePolicy, NavGrid, Renderer, Scene, SceneObject};

/// How a goal is given to the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalKind {
    /// Attributes and category: "the black mug".
    Text,
    /// The object by where it was: "the mug on the dining table", "the mug in the kitchen".
    Relational,
    /// A picture of the object.
    Image,
    /// The category alone: "a mug" — any object of the category counts.
    Category,
}

impl GoalKind {
    /// Every kind, in table order.
    pub const ALL: [GoalKind; 4] = [
        GoalKind::Category,
        GoalKind::Text,
        GoalKind::Relational,
        GoalKind::Image,
    ];

    /// Its name in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            GoalKind::Text => "text",
            GoalKind::Relational => "relational",
            GoalKind::Image => "image",
            GoalKind::Category => "category",
        }
    }

    /// What counts as reached: any object of the category, or the one instance.
    pub fn level(self) -> GoalLevel {
        match self {
            GoalKind::Category => GoalLevel::Category,
            GoalKind::Text | GoalKind::Relational | GoalKind::Image => GoalLevel::Instance,
        }
    }
}

/// What a goal asks for (the paper's semantic and instance levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalLevel {
    /// Any object of the target's category ("a mug").
    Category,
    /// That one object ("the white mug", "the mug on the desk", a picture of it).
    Instance,
}

impl GoalLevel {
    /// Both levels, in table order.
    pub const ALL: [GoalLevel; 2] = [GoalLevel::Category, GoalLevel::Instance];

    /// Its name in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            GoalLevel::Category => "category",
            GoalLevel::Instance => "instance",
        }
    }
}

/// Where an image goal's picture is taken in the scanned scene: a camera at the robot's
/// camera height, aimed at the target's centre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImageView {
    /// The camera's position, world frame.
    pub camera_in_world: Vec3,
    /// The point it looks at (the target's centre), world frame.
    pub look_at_in_world: Vec3,
    /// Pixels of the target in the picture at the robot's image size.
    pub target_pixels: usize,
}

impl ImageView {
    /// The camera pose.
    pub fn world_from_camera(&self) -> Pose {
        look_at_pose(self.camera_in_world, self.look_at_in_world)
    }
}

/// One goal of a task sequence, with the ground truth it is scored by (the target, what
/// moved). The robot is given only what `oon_nav::Goal` holds: the text, or the picture.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskGoal {
    /// Text, relational, image or category.
    pub kind: GoalKind,
    /// The instruction for text, relational and category goals.
    pub text: Option<String>,
    /// The picture's pose for image goals ([`TaskSequence::goal_image`] renders it).
    pub image_view: Option<ImageView>,
    /// A full description of the target for people and logs (never given to the robot).
    pub label: String,
    /// The scene object to find (for a category goal, the instance the goal was drawn for:
    /// it or any of `distractor_ids` counts).
    pub target_id: String,
    /// Other objects of the target's category in the house when the goal is given.
    pub distractor_ids: Vec<String>,
    /// What changed in the house since the previous goal (since the scan, for the first).
    pub changes_before: Vec<Change>,
}

/// A sequence of goals in one house.
#[derive(Debug, Clone, Serialize)]
pub struct TaskSequence {
    /// The seed it was made from.
    pub seed: u64,
    /// Where the robot starts, world x–y.
    pub start_in_world: Vec2,
    /// Its heading at the start, radians.
    pub start_yaw: f32,
    /// The goals, in order.
    pub goals: Vec<TaskGoal>,
    /// The house as scanned, and as it is when each goal is given.
    #[serde(skip)]
    scanned: Scene,
    #[serde(skip)]
    scenes: Vec<Scene>,
    #[serde(skip)]
    pictures: BTreeMap<usize, GoalPicture>,
}

/// The picture of an image goal with what the segmenter + captioner made of it.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalPicture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour, row-major.
    pub rgb: Vec<[u8; 3]>,
    /// The detections in it.
    pub detections: Vec<oon_mapping::Detection>,
    /// What the segmenter found too big to be the goal's object (more than the perception's
    /// `max_mask_fraction` of the picture: a close-up's sofa, a bed's cover): never the
    /// target, but what it may rest on.
    pub background: Vec<oon_mapping::Detection>,
}

impl GoalPicture {
    /// The goal's object in the picture: the detection covering its centre (the picture was
    /// aimed at the target), else the largest; `None` when nothing was detected.
    pub fn target_detection(&self) -> Option<&oon_mapping::Detection> {
        let centre = (self.height / 2) * self.width + self.width / 2;
        self.detections
            .iter()
            .find(|d| d.mask.binary_search(&centre).is_ok())
            .or_else(|| self.detections.iter().max_by_key(|d| d.mask.len()))
    }

    /// What the goal's object rests on in the picture: of the other detections and the
    /// background, the one that covers most of the pixels just below the target's (within 3
    /// rows of the lowest target pixel of each column); `None` when nothing is there.
    pub fn support_detection(&self) -> Option<&oon_mapping::Detection> {
        let target = self.target_detection()?;
        let w = self.width.max(1);
        let mut lowest: BTreeMap<u32, u32> = BTreeMap::new();
        for &p in &target.mask {
            let (u, v) = (p % w, p / w);
            let e = lowest.entry(u).or_insert(v);
            *e = (*e).max(v);
        }
        let others: Vec<&oon_mapping::Detection> = self
            .detections
            .iter()
            .filter(|d| !std::ptr::eq(*d, target))
            .chain(&self.background)
            .collect();
        let mut votes = vec![0usize; others.len()];
        for (&u, &v) in &lowest {
            for dv in 1..=3 {
                let p = (v + dv) * w + u;
                if v + dv >= self.height {
                    break;
                }
                if let Some(k) = others.iter().position(|d| d.mask.binary_search(&p).is_ok()) {
                    votes[k] += 1;
                    break;
                }
            }
        }
        let (k, &n) = votes
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))?;
        (n > 0).then(|| others[k])
    }
}

impl TaskGoal {
    /// Whether standing by object `id` meets the goal: the target itself, or for a category
    /// goal also any other object of its category in the house when the goal is given.
    pub fn counts(&self, id: &str) -> bool {
        id == self.target_id
            || (self.kind.level() == GoalLevel::Category
                && self.distractor_ids.iter().any(|d| d == id))
    }
}

impl TaskSequence {
    /// Whether goal `i` is met where the sequence starts: an object it counts
    /// ([`TaskGoal::counts`]) lies, in the house as that goal is given, within `radius_m` of the
    /// start (the success test's footprint distance).
    pub fn met_at_start(&self, i: usize, radius_m: f32) -> bool {
        let (Some(goal), Some(scene)) = (self.goals.get(i), self.scenes.get(i)) else {
            return false;
        };
        scene.objects.iter().any(|o| {
            goal.counts(&o.id)
                && NavGrid::footprint_distance(&o.bbox, self.start_in_world) <= radius_m
        })
    }

    /// The house as it was scanned (what descriptions and goal images show).
    pub fn scanned(&self) -> &Scene {
        &self.scanned
    }

    /// The house when goal `i` is given: after its `changes_before`.
    pub fn scene_at(&self, i: usize) -> Option<&Scene> {
        self.scenes.get(i)
    }

    /// Gives image goals their pictures (goal index → picture), for goals given from outside
    /// (`navigate --image-goal`) rather than rendered.
    pub fn with_goal_pictures(mut self, pictures: Vec<(usize, GoalPicture)>) -> Self {
        self.pictures.extend(pictures);
        self
    }

    /// The picture of image goal `i` and its detections: the one given, else rendered in the
    /// scanned house with the robot's camera and perceived by the perception model (its
    /// noise drawn for frame index `u64::MAX / 2 + i`, apart from the robot's own frames).
    pub fn goal_picture(
        &self,
        i: usize,
        robot: &RobotConfig,
        perception: &oon_config::PerceptionConfig,
    ) -> Option<GoalPicture> {
        let frame_index = u64::MAX / 2 + i as u64;
        if let Some(p) = self.pictures.get(&i) {
            return Some(p.clone());
        }
        let frame = self.goal_image(i, robot)?;
        let detections =
            crate::Perception::new(perception).detect(&self.scanned, &frame, frame_index);
        // The segmenter's big masks, which mapping drops, kept apart for what the target
        // rests on (perceived in a second pass, so the detections' noise stays as it was).
        let all = oon_config::PerceptionConfig {
            max_mask_fraction: 1.0,
            ..perception.clone()
        };
        let n_pixels = frame.instance.len() as f32;
        let background = crate::Perception::new(&all)
            .detect(&self.scanned, &frame, frame_index)
            .into_iter()
            .filter(|d| d.mask.len() as f32 > perception.max_mask_fraction * n_pixels)
            .collect();
        Some(GoalPicture {
            width: frame.rgbd.intrinsics.width,
            height: frame.rgbd.intrinsics.height,
            rgb: frame.rgbd.rgb.to_vec(),
            detections,
            background,
        })
    }

    /// The picture of image goal `i`, rendered in the scanned house with the robot's camera.
    pub fn goal_image(&self, i: usize, robot: &RobotConfig) -> Option<Frame> {
        let view = self.goals.get(i)?.image_view?;
        let renderer = Renderer::new(&self.scanned, robot);
        let k = PinholeIntrinsics::from_hfov(robot.image_width, robot.image_height, robot.hfov_deg);
        Some(renderer.render(&k, &view.world_from_camera()))
    }
}

/// Why no sequence could be made.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// The house has too few reachable carried objects.
    #[error("the house has {found} reachable carried objects; a sequence needs {needed}")]
    TooFewTargets {
        /// Goals asked for.
        needed: usize,
        /// Reachable carried objects found.
        found: usize,
    },
    /// No navigable cell to start from.
    #[error("the house has no navigable cell to start from")]
    NoStart,
    /// `tasks.move_policy` names no policy.
    #[error("tasks.move_policy {0:?}: use \"people\", \"uniform\" or \"prior\"")]
    UnknownMovePolicy(String),
    /// People's moves without people's placements.
    #[error(
        "tasks.move_policy = \"people\" needs the Housekeep placements at {}: set \
         OPENOBJECT_NAV_DATA to the data folder holding housekeep-placements/, or use \
         move_policy \"uniform\"",
        .0.display()
    )]
    NoPeoplePlacements(std::path::PathBuf),
}

/// Makes task sequences from the config's `[tasks]` and `[robot]` sections.
pub struct TaskGenerator<'a> {
    cfg: &'a TasksConfig,
    robot: &'a RobotConfig,
    priors: &'a HousePriors,
}

impl<'a> TaskGenerator<'a> {
    /// A generator with ProcTHOR's priors (for moving and adding objects).
    pub fn new(cfg: &'a TasksConfig, robot: &'a RobotConfig, priors: &'a HousePriors) -> Self {
        Self { cfg, robot, priors }
    }

    /// The move policy of the config, when it can be used with these priors (an unknown
    /// name, or `people` without people's placements, is an error).
    pub fn policy(&self) -> Result<MovePolicy, TaskError> {
        let p = MovePolicy::from_name(&self.cfg.move_policy)
            .ok_or_else(|| TaskError::UnknownMovePolicy(self.cfg.move_policy.clone()))?;
        if p == MovePolicy::People && self.priors.people.is_none() {
            return Err(TaskError::NoPeoplePlacements(
                crate::PeoplePlacements::default_path(),
            ));
        }
        Ok(p)
    }

    /// The sequence of `seed` in `scene` (as scanned), on its navigable grid `nav`.
    pub fn generate(
        &self,
        scene: &Scene,
        nav: &NavGrid,
        seed: u64,
    ) -> Result<TaskSequence, TaskError> {
        self.policy()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7A5C_0F5E_u64.rotate_left(17));
        let (start_cell, field) = Self::start(nav, &mut rng)?;
        let reachable = |s: &Scene, o: &SceneObject| {
            nav.reach_cell(&o.bbox, self.cfg.success_radius_m, &field)
                .is_some()
                && s.object(o.parent.as_deref().unwrap_or("")).is_some()
        };
        let (candidates, n) = self.candidates(scene, &reachable, &mut rng)?;
        // Category goals by their share; the instance kinds in turn for the rest.
        let categories = (0..n)
            .filter(|_| rng.random_bool(self.cfg.category_share))
            .count();
        let mut kinds: Vec<GoalKind> = [GoalKind::Text, GoalKind::Relational, GoalKind::Image]
            .into_iter()
            .cycle()
            .take(n - categories)
            .chain(std::iter::repeat_n(GoalKind::Category, categories))
            .collect();
        kinds.shuffle(&mut rng);
        let renderer = Renderer::new(scene, self.robot);
        // The first candidates that can be named uniquely (or shown), in the kinds drawn.
        let mut goals: Vec<TaskGoal> = Vec::with_capacity(n);
        for ti in candidates {
            if goals.len() == n {
                break;
            }
            let kind = kinds[goals.len()];
            if let Some(g) = self.describe(scene, &renderer, nav, ti, kind, &mut rng) {
                goals.push(g);
            }
        }
        if goals.len() < self.cfg.goals_min {
            return Err(TaskError::TooFewTargets {
                needed: self.cfg.goals_min,
                found: goals.len(),
            });
        }
        let start_yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        // A first goal met where the robot stands (a category's other instance within the
        // success radius of the start, say) asks nothing: the goals are rotated until the
        // first one is not (the others start where a method stopped, so they stay).
        let make = |goals: &[TaskGoal]| {
            self.sequence(
                scene,
                nav,
                seed,
                goals.to_vec(),
                (start_cell, start_yaw),
                &field,
            )
        };
        let mut seq = make(&goals);
        for _ in 1..goals.len() {
            if !seq.met_at_start(0, self.cfg.success_radius_m) {
                break;
            }
            goals.rotate_left(1);
            seq = make(&goals);
        }
        Ok(seq)
    }

    /// A sequence of the given goals (their kinds, texts and targets as given; distractors
    /// and changes are filled in) from a seeded start, with the house changing between goals
    /// as [`TaskGenerator::generate`] changes it.
    pub fn with_goals(
        &self,
        scene: &Scene,
        nav: &NavGrid,
        seed: u64,
        goals: Vec<TaskGoal>,
    ) -> Result<TaskSequence, TaskError> {
        self.policy()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7A5C_0F5E_u64.rotate_left(17));
        let (start_cell, field) = Self::start(nav, &mut rng)?;
        let start_yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        Ok(self.sequence(scene, nav, seed, goals, (start_cell, start_yaw), &field))
    }

    /// A start from which most of the house is reachable (not a closet cut off by
    /// furniture), with its geodesic field.
    fn start(nav: &NavGrid, rng: &mut ChaCha8Rng) -> Result<(Cell, GeodesicField), TaskError> {
        let free: Vec<usize> = (0..nav.grid.len())
            .filter(|&i| nav.grid.is_free(nav.grid.cell_of_index(i)))
            .collect();
        (0..8)
            .filter_map(|_| {
                let c = nav.grid.cell_of_index(*free.choose(rng)?);
                let f = GeodesicField::new(&nav.grid, c);
                let reached = free
                    .iter()
                    .filter(|&&i| f.reachable(nav.grid.cell_of_index(i)))
                    .count();
                Some((reached, c, f))
            })
            .max_by_key(|t| t.0)
            .map(|(_, c, f)| (c, f))
            .ok_or(TaskError::NoStart)
    }

    /// The house changing along `goals`: targets moved after the scan, other objects and new
    /// distractors before every goal.
    fn sequence(
        &self,
        scene: &Scene,
        nav: &NavGrid,
        seed: u64,
        mut goals: Vec<TaskGoal>,
        (start_cell, start_yaw): (Cell, f32),
        field: &GeodesicField,
    ) -> TaskSequence {
        let reachable = |s: &Scene, o: &SceneObject| {
            nav.reach_cell(&o.bbox, self.cfg.success_radius_m, field)
                .is_some()
                && s.object(o.parent.as_deref().unwrap_or("")).is_some()
        };
        // The house changes: targets after the scan, other objects and new distractors
        // before every goal.
        let dynamics = Dynamics::new(self.priors);
        let policy = self.policy().unwrap_or(MovePolicy::Uniform);
        let mut house = scene.clone();
        let mut scenes = Vec::with_capacity(goals.len());
        for gi in 0..goals.len() {
            let mut rng = Dynamics::rng(seed, gi as u64);
            let mut changes = Vec::new();
            if gi == 0 {
                for g in &goals {
                    if rng.random_bool(self.cfg.target_move_probability) {
                        changes.extend(dynamics.move_item(
                            &mut house,
                            &g.target_id,
                            policy,
                            &mut rng,
                        ));
                    }
                }
            }
            let target = goals[gi].target_id.clone();
            let others: Vec<String> = house
                .objects
                .iter()
                .filter(|o| o.parent.is_some() && o.pickupable && o.id != target)
                .map(|o| o.id.clone())
                .collect();
            for id in others.choose_multiple(&mut rng, self.cfg.moves_per_goal) {
                changes.extend(dynamics.move_item(&mut house, id, policy, &mut rng));
            }
            if rng.random_bool(self.cfg.new_distractor_probability)
                && let Some(o) = self.new_instance(&house, &target, gi, seed, &mut rng)
            {
                changes.extend(dynamics.add_item(&mut house, o, policy, &mut rng));
            }
            // A target moved out of reach is moved on (a few times at most).
            for _ in 0..5 {
                let o = house.object(&target).cloned();
                if o.as_ref().is_none_or(|o| reachable(&house, o)) {
                    break;
                }
                changes.extend(dynamics.move_item(&mut house, &target, policy, &mut rng));
            }
            let ttype = scene.object(&target).map(|o| o.object_type.clone());
            goals[gi].distractor_ids = house
                .objects
                .iter()
                .filter(|o| Some(&o.object_type) == ttype.as_ref() && o.id != target)
                .map(|o| o.id.clone())
                .collect();
            goals[gi].changes_before = changes;
            scenes.push(house.clone());
        }
        TaskSequence {
            seed,
            start_in_world: nav.grid.cell_center(start_cell),
            start_yaw,
            goals,
            scanned: scene.clone(),
            scenes,
            pictures: BTreeMap::new(),
        }
    }

    /// Candidate targets in the order to try them — reachable carried objects, one per
    /// category while categories last, categories with distractors first — and how many
    /// goals to make.
    fn candidates(
        &self,
        scene: &Scene,
        reachable: &dyn Fn(&Scene, &SceneObject) -> bool,
        rng: &mut ChaCha8Rng,
    ) -> Result<(Vec<usize>, usize), TaskError> {
        let mut by_type: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
        for (i, o) in scene.objects.iter().enumerate() {
            if o.pickupable && o.parent.is_some() && reachable(scene, o) {
                by_type.entry(&o.object_type).or_default().push(i);
            }
        }
        let found: usize = by_type.values().map(Vec::len).sum();
        let n = rng.random_range(self.cfg.goals_min..=self.cfg.goals_max);
        if found < self.cfg.goals_min {
            return Err(TaskError::TooFewTargets {
                needed: self.cfg.goals_min,
                found,
            });
        }
        let mut groups: Vec<Vec<usize>> = by_type.into_values().collect();
        groups.shuffle(rng);
        for g in &mut groups {
            g.shuffle(rng);
        }
        // Categories with distractors first (stable, so the shuffle decides among equals).
        groups.sort_by_key(|g| usize::from(g.len() < 2));
        let mut out = Vec::with_capacity(found);
        let longest = groups.iter().map(Vec::len).max().unwrap_or(0);
        for round in 0..longest {
            out.extend(groups.iter().filter_map(|g| g.get(round)));
        }
        // The goal order is not the order of preference.
        out[..n.min(found)].shuffle(rng);
        Ok((out, n))
    }

    /// The goal for target `ti` of the wanted kind, or of another kind when that one cannot
    /// name it uniquely (or, for an image, no good view exists); `None` when none can.
    fn describe(
        &self,
        scene: &Scene,
        renderer: &Renderer,
        nav: &NavGrid,
        ti: usize,
        kind: GoalKind,
        rng: &mut ChaCha8Rng,
    ) -> Option<TaskGoal> {
        let o = &scene.objects[ti];
        let order: &[GoalKind] = match kind {
            GoalKind::Text => &[GoalKind::Text, GoalKind::Relational, GoalKind::Image],
            GoalKind::Relational => &[GoalKind::Relational, GoalKind::Text, GoalKind::Image],
            GoalKind::Image => &[GoalKind::Image, GoalKind::Text, GoalKind::Relational],
            GoalKind::Category => &[GoalKind::Category],
        };
        let on_carrier_first = rng.random_bool(0.5);
        let mut goal = TaskGoal {
            kind: GoalKind::Text,
            text: None,
            image_view: None,
            label: label(scene, o),
            target_id: o.id.clone(),
            distractor_ids: Vec::new(),
            changes_before: Vec::new(),
        };
        for &k in order {
            match k {
                GoalKind::Category => {
                    goal.kind = k;
                    goal.text = Some(category_goal(o));
                    return Some(goal);
                }
                GoalKind::Text => {
                    if let Some(t) = text_goal(scene, o) {
                        goal.kind = k;
                        goal.text = Some(t);
                        return Some(goal);
                    }
                }
                GoalKind::Relational => {
                    if let Some(t) = relational_goal(scene, o, on_carrier_first) {
                        goal.kind = k;
                        goal.text = Some(t);
                        return Some(goal);
                    }
                }
                GoalKind::Image => {
                    if !image_goal_distinct(scene, o) {
                        continue;
                    }
                    if let Some(v) = self.image_view(renderer, nav, ti, o) {
                        goal.kind = k;
                        goal.image_view = Some(v);
                        return Some(goal);
                    }
                }
            }
        }
        None
    }

    /// The pose near `o` from which the robot's camera, aimed at it, sees most of it with the
    /// picture's centre on it (what a person holding up a photo of the thing would show, and
    /// what [`GoalPicture::target_detection`] reads the goal's object by); `None` when no
    /// pose shows it at the centre (another object in front of it) or shows too little.
    fn image_view(
        &self,
        renderer: &Renderer,
        nav: &NavGrid,
        ti: usize,
        o: &SceneObject,
    ) -> Option<ImageView> {
        // Search on a small image; the pixel threshold scales with the area.
        const SEARCH_W: u32 = 80;
        let r = self.robot;
        let search_h = (SEARCH_W * r.image_height / r.image_width).max(1);
        let k_small = PinholeIntrinsics::from_hfov(SEARCH_W, search_h, r.hfov_deg);
        let scale = (r.image_width * r.image_height) as f32 / (SEARCH_W * search_h) as f32;
        let instance = ti as u32 + 1;
        let look_at = o.bbox.center;
        let target = look_at.truncate();
        let centre_of = |w: u32, h: u32| ((h / 2) * w + w / 2) as usize;
        let small_centre = centre_of(SEARCH_W, search_h);
        let mut best: Option<(usize, Vec3)> = None;
        let mut d = self.cfg.image_view_min_m;
        while d <= self.cfg.image_view_max_m + 1e-4 {
            for a in 0..24 {
                let angle = a as f32 * std::f32::consts::TAU / 24.0;
                let at = target + Vec2::from_angle(angle) * d;
                if !nav.grid.cell_at(at).is_some_and(|c| nav.grid.is_free(c)) {
                    continue;
                }
                let eye = at.extend(r.camera_height_m);
                let f = renderer.render(&k_small, &look_at_pose(eye, look_at));
                if f.instance.get(small_centre) != Some(&instance) {
                    continue;
                }
                let n = f.instance.iter().filter(|&&i| i == instance).count();
                if best.is_none_or(|b| n > b.0) {
                    best = Some((n, eye));
                }
            }
            d += 0.25;
        }
        let (n, eye) = best?;
        if (n as f32 * scale) < self.cfg.image_view_min_pixels as f32 {
            return None;
        }
        let k = PinholeIntrinsics::from_hfov(r.image_width, r.image_height, r.hfov_deg);
        let f = renderer.render(&k, &look_at_pose(eye, look_at));
        let target_pixels = f.instance.iter().filter(|&&i| i == instance).count();
        let centred = f.instance.get(centre_of(r.image_width, r.image_height)) == Some(&instance);
        (centred && target_pixels >= self.cfg.image_view_min_pixels).then_some(ImageView {
            camera_in_world: eye,
            look_at_in_world: look_at,
            target_pixels,
        })
    }

    /// A new object of the target's category, in a colour none of its kind has, to put
    /// somewhere in the house.
    fn new_instance(
        &self,
        house: &Scene,
        target_id: &str,
        goal: usize,
        seed: u64,
        rng: &mut ChaCha8Rng,
    ) -> Option<SceneObject> {
        let t = house.object(target_id)?;
        let used: BTreeSet<&str> = house
            .objects
            .iter()
            .filter(|o| o.object_type == t.object_type)
            .filter_map(|o| o.color_rgb.map(colour_name))
            .collect();
        let fresh: Vec<&(&str, [f32; 3])> =
            COLOURS.iter().filter(|(n, _)| !used.contains(n)).collect();
        let (_, rgb) = fresh.choose(rng)?;
        let assets = self.priors.assets.assets_of_type(&t.object_type);
        let asset = assets.choose(rng)?;
        let info = self.priors.assets.get(asset)?;
        Some(SceneObject {
            id: format!("{}|new|{seed}|{goal}", t.object_type),
            object_type: t.object_type.clone(),
            asset_id: Some(asset.clone()),
            bbox: oon_geom::Obb::upright(t.bbox.center, info.size, 0.0),
            parent: None,
            room: None,
            pickupable: true,
            color_rgb: Some(*rgb),
            materials: info.materials.clone(),
            openness: None,
        })
    }
}

/// "black ceramic mug": colour, material and category.
fn full_noun(o: &SceneObject) -> String {
    let mut words: Vec<String> = Vec::new();
    if let Some(rgb) = o.color_rgb {
        words.push(colour_name(rgb).to_owned());
    }
    if let Some(m) = o.materials.iter().find_map(|m| material_adjective(m)) {
        words.push(m.to_owned());
    }
    words.push(type_phrase(&o.object_type));
    words.join(" ")
}

/// "the black ceramic mug on the dining table in the kitchen".
fn label(scene: &Scene, o: &SceneObject) -> String {
    let mut s = format!("the {}", full_noun(o));
    if let Some(c) = o.parent.as_deref().and_then(|p| scene.object(p)) {
        s += &format!(" {} the {}", preposition(c), type_phrase(&c.object_type));
    }
    if let Some(r) = scene.room_of(o) {
        s += &format!(" in the {}", type_phrase(&r.room_type));
    }
    s
}

/// Others of `o`'s category in the scene.
fn same_kind<'s>(scene: &'s Scene, o: &'s SceneObject) -> impl Iterator<Item = &'s SceneObject> {
    scene
        .objects
        .iter()
        .filter(move |x| x.object_type == o.object_type && x.id != o.id)
}

/// "a mug", "an apple": the category alone, with its indefinite article.
pub(crate) fn category_goal(o: &SceneObject) -> String {
    let noun = type_phrase(&o.object_type);
    let article = if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {noun}")
}

/// The shortest of "the black mug", "the ceramic mug", "the black ceramic mug" that no other
/// object of the scene fits (attributes and category; `None` without a unique one).
pub(crate) fn text_goal(scene: &Scene, o: &SceneObject) -> Option<String> {
    let noun = type_phrase(&o.object_type);
    let material = |x: &SceneObject| x.materials.iter().find_map(|m| material_adjective(m));
    let (c, m) = (colour_word(o), material(o));
    let options = [(c, None), (None, m), (c, m)];
    // Another object fits a colour word when the word is its nearest colour (a person could
    // call it that), clear or not.
    options
        .into_iter()
        .filter(|&(wc, wm)| wc.is_some() || wm.is_some())
        .find(|&(wc, wm)| {
            !same_kind(scene, o).any(|x| {
                wc.is_none_or(|w| colour(x) == Some(w)) && wm.is_none_or(|w| material(x) == Some(w))
            })
        })
        .map(|(wc, wm)| {
            let words: Vec<&str> = [wc, wm].into_iter().flatten().collect();
            format!("the {} {noun}", words.join(" "))
        })
}

/// Whether a picture of `o` can name it uniquely: no other object of its kind has its
/// colour and rests on a piece of furniture of the type it rests on (its twin would show the
/// same in the picture, on the same kind of furniture: either would answer the goal).
pub(crate) fn image_goal_distinct(scene: &Scene, o: &SceneObject) -> bool {
    !same_kind(scene, o)
        .any(|x| colour(x) == colour(o) && carrier_type(scene, x) == carrier_type(scene, o))
}

/// The nearest colour word of `x`'s colour (what a picture of it shows, for telling twins
/// apart), if it has a colour.
fn colour(x: &SceneObject) -> Option<&'static str> {
    x.color_rgb.map(colour_name)
}

/// The colour word a goal may use for `x`: only a colour `x` plainly has
/// ([`oon_core::names::clear_colour_name`]; a light blue statue is no "white statue").
fn colour_word(x: &SceneObject) -> Option<&'static str> {
    x.color_rgb.and_then(oon_core::names::clear_colour_name)
}

/// The type of the piece of furniture `x` rests on, if it rests on one.
fn carrier_type<'s>(scene: &'s Scene, x: &SceneObject) -> Option<&'s str> {
    x.parent
        .as_deref()
        .and_then(|p| scene.object(p))
        .map(|c| c.object_type.as_str())
}

/// "the mug on the dining table" or "the mug in the kitchen", whichever is unique (the
/// carrier first when `on_carrier_first`).
pub(crate) fn relational_goal(
    scene: &Scene,
    o: &SceneObject,
    on_carrier_first: bool,
) -> Option<String> {
    let noun = type_phrase(&o.object_type);
    let room_type = |x: &SceneObject| scene.room_of(x).map(|r| r.room_type.clone());
    let on = carrier_type(scene, o)
        .filter(|&t| !same_kind(scene, o).any(|x| carrier_type(scene, x) == Some(t)));
    let on = on.and_then(|_| {
        let c = scene.object(o.parent.as_deref()?)?;
        Some(format!(
            "the {noun} {} the {}",
            preposition(c),
            type_phrase(&c.object_type)
        ))
    });
    let room = room_type(o)
        .filter(|t| !same_kind(scene, o).any(|x| room_type(x).as_ref() == Some(t)))
        .map(|t| format!("the {noun} in the {}", type_phrase(&t)));
    if on_carrier_first {
        on.or(room)
    } else {
        room.or(on)
    }
}

/// "in" a fridge, sink or box; "on" anything else.
fn preposition(carrier: &SceneObject) -> &'static str {
    let closed = matches!(
        carrier.object_type.as_str(),
        "Fridge" | "Cabinet" | "Drawer" | "Microwave" | "Box" | "Safe"
    );
    if closed || form(&carrier.object_type) == Form::Basin {
        "in"
    } else {
        "on"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn statue(id: &str, rgb: [f32; 3], material: Option<&str>) -> SceneObject {
        let mut o = crate::scene::test_piece("Statue", 0.0, 0.0, glam::Vec3::splat(0.3), 0.0);
        o.id = id.to_owned();
        o.pickupable = true;
        o.color_rgb = Some(rgb);
        o.materials = material.into_iter().map(str::to_owned).collect();
        o
    }

    #[test]
    fn a_text_goal_names_only_a_colour_its_target_plainly_has() {
        let light_blue = [0.57, 0.7, 0.99];
        let mut scene = Scene::empty("test");
        scene.objects = vec![
            statue("A", light_blue, None),
            statue("B", [0.15, 0.65, 0.2], None),
        ];
        // Nearest named colour "white", but as near pink: no colour word, no material, so
        // no text goal at all (the category is not unique).
        assert_eq!(colour(&scene.objects[0]), Some("white"));
        assert_eq!(text_goal(&scene, &scene.objects[0]), None);
        assert_eq!(
            text_goal(&scene, &scene.objects[1]).as_deref(),
            Some("the green statue")
        );
        // With a material it is named by the material alone.
        scene.objects[0] = statue("A", light_blue, Some("Metal"));
        let goal = text_goal(&scene, &scene.objects[0]).expect("a goal");
        assert!(!goal.contains("white"), "{goal}");
        assert!(goal.ends_with(" statue"), "{goal}");
        // A clear colour another object could also be called (its nearest colour) is not
        // unique: a white statue beside the light blue one is named otherwise.
        scene.objects[1] = statue("B", [0.95, 0.95, 0.95], Some("Ceramic"));
        assert_ne!(
            text_goal(&scene, &scene.objects[1]).as_deref(),
            Some("the white statue")
        );
    }
}
