//! The one configuration struct of openobject-nav, and the file-system conventions every
//! crate shares (the asset home, atomic writes).
//!
//! Every threshold, weight and size that the method uses lives here, in one [`Config`]
//! loadable from TOML. The defaults are the paper's values (OpenObject-NAV, Tang et al.) or,
//! where the paper is silent, the values of the systems it builds on (ConceptGraphs, Habitat).
//! Each field's doc comment names its symbol in the paper where it has one.
//!
//! A TOML file only needs the fields it changes: every section and field has a default.
//!
//! ```
//! let cfg = oon_config::Config::from_toml_str("[robot]\nradius_m = 0.2\n", "inline").unwrap();
//! assert_eq!(cfg.robot.radius_m, 0.2);
//! assert_eq!(cfg.grid.cell_m, 0.05);
//! ```

use std::path::{Path, PathBuf};

pub mod assets;
pub mod files;
pub use assets::{AssetHome, MissingAsset, data_dir};

use serde::{Deserialize, Serialize};

/// Errors from reading a configuration file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for [`Config`] (unknown field, wrong type, …).
    #[error("invalid config {origin}: {message}")]
    Parse {
        /// Where the text came from (a path, or a label).
        origin: String,
        /// What is wrong, with the field's location.
        message: String,
    },
    /// A value parsed but is out of its allowed range.
    #[error("invalid config {origin}: field `{field}`: {reason}")]
    Invalid {
        /// Where the text came from.
        origin: String,
        /// The dotted field name, e.g. `robot.radius_m`.
        field: &'static str,
        /// Why the value is rejected.
        reason: String,
    },
}

/// All parameters of openobject-nav. Sections follow the crates that use them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The text encoder (SBERT).
    pub embed: EmbedConfig,
    /// The robot's body and camera (Habitat defaults, as in the paper's experiments).
    pub robot: RobotConfig,
    /// The 2D navigation grid.
    pub grid: GridConfig,
    /// Ground-truth instance maps made from scenes.
    pub gt_map: GtMapConfig,
    /// Building the Carrier-Relationship Scene Graph (paper Sec. III-B).
    pub crsg: CrsgConfig,
    /// Answering queries against the graph.
    pub query: QueryConfig,
    /// The offline commonsense backend.
    pub commonsense: CommonsenseConfig,
    /// The procedural house generator.
    pub house: HouseConfig,
    /// The simulated segmenter + captioner.
    pub perception: PerceptionConfig,
    /// Task sequences: goals and how the house changes between them.
    pub tasks: TasksConfig,
    /// RGB-D mapping: fusing detections into an instance map (ConceptGraphs' defaults).
    pub mapping: MappingConfig,
    /// Comparing an instance map with a scene's ground truth.
    pub map_eval: MapEvalConfig,
    /// The navigation MDP (paper Sec. III-C).
    pub nav: NavConfig,
    /// The LLM backends of the commonsense questions.
    pub llm: LlmConfig,
    /// The paper's experiments as one run (`bench paper`).
    pub paper: PaperConfig,
}

/// The paper's experiments (Sec. IV) as one run: which scenes, how many task sequences and
/// object queries, and the quick run's smaller counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PaperConfig {
    /// Seeds of the generated houses among the scenes. Default [1, 2].
    pub generated_houses: Vec<u64>,
    /// Whether the ProcTHOR house (the shared data's `procthor_train_1.json`) is a scene too.
    /// Default true.
    pub procthor_house: bool,
    /// Task sequences per scene (the paper ran 13–16; 50 keeps the full run under 15 min on
    /// 2 cores with every method searching). Default 50.
    pub sequences_per_scene: usize,
    /// Of those, the first this many per scene are run by the ablation (Fig. 5's no-update:
    /// the scan's graph, never adapted), the slowest method (it walks 2–3 times ours' path
    /// searching for what moved); its interval is the wider for it. Default 25.
    pub ablation_sequences_per_scene: usize,
    /// Object queries of each kind per scene (Table I; the paper asked 50 in all).
    /// Default 6.
    pub queries_per_kind: usize,
    /// `--quick`: task sequences per scene. Default 1.
    pub quick_sequences_per_scene: usize,
    /// `--quick`: object queries of each kind per scene. Default 2.
    pub quick_queries_per_kind: usize,
    /// `--quick`: rooms of its one scene, the first generated house made this small.
    /// Default 3.
    pub quick_house_rooms: usize,
    /// The VLMaps-style baseline's top-down grid cell, metres. Default 0.05.
    pub feature_grid_cell_m: f32,
    /// A place answer (the grid baseline's) is right within this distance of the right
    /// object's footprint, metres. Default 0.1.
    pub place_tolerance_m: f32,
    /// The baselines' relation distance, metres: an object is "on" or "in" an anchor object
    /// (ConceptGraphs-style) when its box centre lies within this of the anchor's box
    /// footprint and its bottom between the anchor's bottom and top (each widened by this);
    /// a target component is "on" or "in" an anchor component (VLMaps-style) when a cell of
    /// one lies within this of a cell of the other. Default 0.15.
    pub baseline_relation_m: f32,
    /// The baselines' room radius, metres: with no room layer, "X in the kitchen" scores an
    /// object (a grid component) by the mean similarity of the room word to the caption
    /// features of the objects (the grid cells) within this of it. Default 2.0.
    pub baseline_room_radius_m: f32,
}

impl Default for PaperConfig {
    fn default() -> Self {
        Self {
            generated_houses: vec![1, 2],
            procthor_house: true,
            sequences_per_scene: 50,
            ablation_sequences_per_scene: 25,
            queries_per_kind: 6,
            quick_sequences_per_scene: 1,
            quick_queries_per_kind: 2,
            quick_house_rooms: 3,
            feature_grid_cell_m: 0.05,
            place_tolerance_m: 0.1,
            baseline_relation_m: 0.15,
            baseline_room_radius_m: 2.0,
        }
    }
}

/// The LLM backends of the commonsense questions: which one answers, and how the
/// OpenAI-compatible HTTP client talks to its server.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmConfig {
    /// `prior` (ProcTHOR's statistics, offline), `local` (a GGUF model on the CPU,
    /// `local_model`) or `openai` (any OpenAI-compatible chat server). Default `prior`.
    pub backend: String,
    /// The local backend's GGUF file, relative to the asset home unless absolute. Default
    /// `models/smollm2/SmolLM2-135M-Instruct.Q4_1.gguf` (fetched by scripts/fetch-assets.sh).
    pub local_model: String,
    /// How the local backend scores a carrier: `likelihood` (each option's mean token
    /// likelihood after the question) or `pmi` (that, divided by the option's likelihood
    /// after the same question about "something": how much the object raises it,
    /// domain-conditional PMI). Default `likelihood`.
    pub local_scoring: String,
    /// The server's base URL, up to `/v1`; `$OPENAI_BASE_URL` overrides it. Default
    /// `https://api.openai.com/v1` (https needs the `tls` cargo feature).
    pub base_url: String,
    /// The model asked. Default `gpt-4o` (the paper's).
    pub model: String,
    /// The environment variable holding the API key (sent as a bearer token when set).
    /// Default `OPENAI_API_KEY`.
    pub api_key_env: String,
    /// Timeout of one request, seconds. Default 30.
    pub timeout_s: f32,
    /// Retries after a connection error, a timeout, a 429 or a 5xx. Default 3.
    pub max_retries: u32,
    /// Wait before the first retry, seconds; doubled for each further one. Default 0.5.
    pub backoff_s: f32,
    /// The longest `Retry-After` honoured, seconds. Default 30.
    pub max_retry_after_s: f32,
    /// The response cache: `off`, `read` (use cached answers, store nothing) or `write`
    /// (use and store). Default `write`.
    pub cache: String,
    /// Where cached responses live; empty: `llm-cache` in the asset home. Default empty.
    pub cache_dir: String,
}

impl Default for LlmConfig {
    fn default() -> Self {
        Self {
            backend: "prior".to_owned(),
            local_model: "models/smollm2/SmolLM2-135M-Instruct.Q4_1.gguf".to_owned(),
            local_scoring: "likelihood".to_owned(),
            base_url: "https://api.openai.com/v1".to_owned(),
            model: "gpt-4o".to_owned(),
            api_key_env: "OPENAI_API_KEY".to_owned(),
            timeout_s: 30.0,
            max_retries: 3,
            backoff_s: 0.5,
            max_retry_after_s: 30.0,
            cache: "write".to_owned(),
            cache_dir: String::new(),
        }
    }
}

/// The navigation MDP (paper Sec. III-C): the candidate priority of Eq. 6 and the thresholds
/// of the transitions. ω1, α and ω2 are the paper's; it gives no values for σ1, σ2 and r,
/// so those are ours.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavConfig {
    /// ω1 of Eq. 6: weight of the SBERT similarity. Default 3.
    pub omega1: f32,
    /// α of Eq. 6: how fast confidence falls with the mean depth d̃ a candidate was seen at,
    /// per metre. Default 0.1.
    pub alpha: f32,
    /// ω2 of Eq. 6: weight of the path length d, per metre. Default 1.
    pub omega2: f32,
    /// σ1: an object newly seen on an unexplored carrier becomes a candidate when its SBERT
    /// similarity to the target exceeds this. Default 0.5.
    pub candidate_similarity: f32,
    /// σ2: a carried object on the explored carrier is the target when its combined
    /// verification score exceeds this. Default 0.75 (between the SBERT similarity of a
    /// category to the same category in another colour, 0.77–0.82 for MiniLM, and of
    /// different categories, below 0.45; the colour check tells colours apart).
    pub success_score: f32,
    /// r: carriers seen within this distance of the robot on the way, holding no candidate,
    /// count as explored (CR_observed), metres. Default 1.5.
    pub observe_radius_m: f32,
    /// To explore a carrier or check a candidate the robot goes to the nearest free cell
    /// within this distance of its box, metres. Default 0.8 (inside the 1 m success radius).
    pub reach_m: f32,
    /// Headings of the look-around at each place the robot goes to. Default 8.
    pub look_steps: usize,
    /// After the look-around by a carrier it explores, the robot looks down at up to this
    /// many of the carrier's levels a level camera does not see from there (a low table's
    /// top from close by, a lower shelf), one frame each. Default 2; 0 never looks down.
    pub look_down_views: usize,
    /// The colour check of verification: how far (RGB in [0, 1]) a seen colour may be from
    /// the goal's, after white balance and the best shading, for a score of 1/e. Default
    /// 0.375 (fitted: `cargo run -p oon-sim --example fit_colour`, docs/navigation.md).
    pub colour_tolerance: f32,
    /// The colour check: the darkest a white-balanced surface looks relative to its colour
    /// (shading between this and `colour_shading_max` is allowed for). Default 0.9 (fitted).
    pub colour_shading_min: f32,
    /// The colour check: the brightest a white-balanced surface looks relative to its
    /// colour. Default 1.6 (fitted).
    pub colour_shading_max: f32,
    /// The colour check: a frame's white is this quantile, per channel, of its pixels
    /// around the object (its brightest surroundings, taken to be white, as a camera's white
    /// balance does). Default 0.8 (fitted).
    pub colour_white_quantile: f32,
    /// Target lookup: the best match is `O_target` only when its query score reaches this
    /// (else the graph holds nothing like the goal, and the goal's own SBERT feature is the
    /// reference). Default 0.5, as σ1 (with MiniLM, "a purple giraffe" reaches 0.47 against
    /// "purple book" through the colour word alone).
    pub target_min_score: f32,
    /// Limit on actions per goal: Gotos and Explores, consecutive visits to one carrier (its
    /// standpoints, up to `inspect_visits`) counting as one Explore, as in the paper's MDP.
    /// Default 60.
    pub max_actions: usize,
    /// Inspection: a carrier's point counts as seen only from a camera within this distance,
    /// metres. Default 1.2 (a pen, 15 × 1.5 cm, covers about 60 pixels there with the default
    /// 320 × 240, 79° camera: twice `perception.min_pixels`).
    pub inspect_range_m: f32,
    /// Inspection: a carrier is crossed off (explored, or observed on the way) only when this
    /// share of its sample points (its top, and halfway up a tall one) was seen. Default 0.8.
    pub inspect_coverage: f32,
    /// Inspection: a carrier explored this many times is crossed off however much of it was
    /// seen. Default 3.
    pub inspect_visits: usize,
    /// When every carrier is crossed off and the target was not found, explore each carrier
    /// not fully seen once more, from the side still unseen, before giving up (within
    /// `max_actions`). Default true.
    pub second_look: bool,
    /// Evidence over a goal: a detection too small to be an object alone
    /// (`mapping.pool_small`) pools with the ones like it from every visit of the goal, not
    /// only from the same visit's frames (a pencil seen in one frame on each of four visits).
    /// Default true; false pools each visit's frames alone.
    pub pool_over_goal: bool,
    /// A relational goal ("the pen on the side table", "the fork in the kitchen", or an image
    /// goal's picture showing what it rests on) is searched for first at the carriers where
    /// its relation holds (within `relation_margin`, as for the others of its kind); the
    /// commonsense choice is made among those while any is left. Default true.
    pub place_first: bool,
    /// A plain (not relational) text goal's `O_target` must be of the kind the goal names: a
    /// lookup's best match
    /// whose top captions, colour and material words aside, are no more than σ2
    /// (`success_score`) from the goal's ("the pink cd" against "pink metal pepper shaker")
    /// is no `O_target`, and the goal's own words stand for the target. Default true.
    pub target_of_kind: bool,
    /// A relational text goal's `O_target` is the object of the goal's kind that the scan
    /// saw where the relation holds (by `relation_margin`): the scan lookup's best such
    /// match, or none when the scan saw none there — never a best match of another kind
    /// ("the pepper shaker in the kitchen" against the kitchen's salt shaker) or at another
    /// place, which is then one of the others. (An image goal's picture shows its target;
    /// what it rests on only ranks the scan's matches.) Default true.
    pub relational_target_at_place: bool,
    /// A relational goal ("the pen on the coffee table") names its target by where the scan
    /// saw it. An object of the goal's kind that the scan saw where the relation does not
    /// hold is another one, and one seen again at its place is not accepted. The relation
    /// holds when the object's carrier (or, for "in", its room) matches the goal's anchor
    /// within this SBERT margin of the best match in the graph. Default 0.1.
    pub relation_margin: f32,
    /// Such another object is "at its place" when seen within this distance of where the
    /// scan saw it, metres. Default 0.3.
    pub known_place_m: f32,
}

impl Default for NavConfig {
    fn default() -> Self {
        Self {
            omega1: 3.0,
            alpha: 0.1,
            omega2: 1.0,
            candidate_similarity: 0.5,
            success_score: 0.75,
            observe_radius_m: 1.5,
            reach_m: 0.8,
            look_steps: 8,
            look_down_views: 2,
            colour_tolerance: 0.375,
            colour_shading_min: 0.9,
            colour_shading_max: 1.6,
            colour_white_quantile: 0.8,
            target_min_score: 0.5,
            max_actions: 60,
            inspect_range_m: 1.2,
            inspect_coverage: 0.8,
            inspect_visits: 3,
            second_look: true,
            pool_over_goal: true,
            place_first: true,
            target_of_kind: true,
            relational_target_at_place: true,
            relation_margin: 0.1,
            known_place_m: 0.3,
        }
    }
}

/// How `map eval` compares an instance map with the scene it was made of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MapEvalConfig {
    /// Only objects whose box is larger than this along some axis count, metres. Default 0.1.
    pub min_size_m: f32,
    /// A map object matches a scene object when its box centre is within this distance of
    /// the object's, metres … Default 0.25.
    pub match_radius_m: f32,
    /// … and at least this share of its points lies in the object's box grown by
    /// `box_margin_m`. Default 0.5.
    pub min_inside_share: f32,
    /// Margin around a scene object's box for the inside test, metres. Default 0.05.
    pub box_margin_m: f32,
    /// With a recording, an object counts only when it shows at least this many pixels …
    /// Default 200.
    pub visible_min_pixels: usize,
    /// … in at least this many frames. Default 3 (the mapping's `min_detections`).
    pub visible_min_frames: usize,
}

impl Default for MapEvalConfig {
    fn default() -> Self {
        Self {
            min_size_m: 0.1,
            match_radius_m: 0.25,
            min_inside_share: 0.5,
            box_margin_m: 0.05,
            visible_min_pixels: 200,
            visible_min_frames: 3,
        }
    }
}

/// RGB-D mapping (DESIGN.md, "Instance map"): back-projection, per-detection denoising,
/// association with the map's objects and merging. The defaults are ConceptGraphs', the system
/// the paper extends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MappingConfig {
    /// Use every n-th frame. Default 1.
    pub frame_stride: usize,
    /// Depth readings nearer than this are ignored, metres. Default 0.1.
    pub depth_min_m: f32,
    /// Depth readings farther than this are ignored, metres. Default 5.0.
    pub depth_max_m: f32,
    /// Voxel side for downsampling every point cloud, metres. Default 0.025.
    pub voxel_m: f32,
    /// DBSCAN neighbourhood radius for denoising a detection or an object, metres. Default 0.1.
    pub dbscan_eps_m: f32,
    /// DBSCAN density (neighbours including the point). Default 10.
    pub dbscan_min_points: usize,
    /// A detection with fewer points after denoising does not start an object alone.
    /// Default 16.
    pub min_points: usize,
    /// Evidence over frames: a detection too small to start an object alone is pooled with
    /// the small detections like it (overlapping, alike) of other frames — over the scan, and
    /// over each visit of a navigation — and they become an object once their points, summed,
    /// reach `min_points` (a pen seen in five frames). Default true; false drops them.
    pub pool_small: bool,
    /// Detections whose mask covers more of the image are dropped. Default 0.5.
    pub max_mask_fraction: f32,
    /// A detection joins the object with the highest `spatial + appearance` similarity when
    /// it exceeds this; otherwise it starts a new object. Spatial = share of its points within
    /// one voxel of the object's; appearance = CLIP cosine when both have CLIP features, else
    /// the SBERT cosine of the captions. Default 1.2.
    pub association_threshold: f32,
    /// An object keeps at most this many points (re-downsampled beyond). Default 5000.
    pub max_points_per_object: usize,
    /// Every this many processed frames, objects are denoised and near-duplicates merged.
    /// Default 20.
    pub merge_every_frames: usize,
    /// Two objects merge when the share of the smaller one's points within one voxel of the
    /// other's exceeds this … Default 0.7.
    pub merge_overlap: f32,
    /// … and their CLIP cosine (when both have one) exceeds this … Default 0.7.
    pub merge_visual_similarity: f32,
    /// … and their caption (SBERT) cosine exceeds this. Default 0.7.
    pub merge_text_similarity: f32,
    /// Objects made of fewer detections are dropped at the end. Default 3.
    pub min_detections: usize,
    /// Structure (floor and wall) points are taken from every n-th pixel, in both directions,
    /// outside the detections. Default 4.
    pub structure_pixel_stride: u32,
    /// Voxel side of the structure points, metres. Default 0.05.
    pub structure_voxel_m: f32,
    /// A structure pixel's normal comes from its neighbours a stride away; when their depth
    /// differs by more than this share, they are on another surface and it gets none.
    /// Default 0.15 (a floor seen at a grazing angle changes this fast).
    pub structure_max_depth_jump: f32,
    /// The world frame's up direction. Default `[0, 0, 1]` (the simulator's and imported
    /// houses' frame).
    pub world_up: [f32; 3],
    /// A structure point whose surface normal is this close to up (cosine) is horizontal.
    /// Default 0.9.
    pub horizontal_min_cos: f32,
    /// … and one whose normal is at most this close to up (|cosine|) is vertical: a wall.
    /// Default 0.25.
    pub vertical_max_cos: f32,
    /// Horizontal points this close to the floor level (the lowest well-populated level)
    /// are floor, metres. Default 0.05.
    pub floor_tolerance_m: f32,
    /// Furniture seen from one side only is extended back to a wall behind it: only objects
    /// at least this tall, metres … Default 0.3.
    pub extrude_min_height_m: f32,
    /// … at most this deep along the direction they were seen from, metres … Default 0.3.
    pub extrude_max_thickness_m: f32,
    /// … by at most this much, metres … Default 1.0.
    pub extrude_max_m: f32,
    /// … when at least this many wall points lie behind them. Default 5.
    pub extrude_wall_min_points: usize,
    /// A detection's image crop for CLIP is its mask's box grown by this share of its size on
    /// each side. Default 0.1.
    pub crop_padding: f32,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            frame_stride: 1,
            depth_min_m: 0.1,
            depth_max_m: 5.0,
            voxel_m: 0.025,
            dbscan_eps_m: 0.1,
            dbscan_min_points: 10,
            min_points: 16,
            pool_small: true,
            max_mask_fraction: 0.5,
            association_threshold: 1.2,
            max_points_per_object: 5000,
            merge_every_frames: 20,
            merge_overlap: 0.7,
            merge_visual_similarity: 0.7,
            merge_text_similarity: 0.7,
            min_detections: 3,
            structure_pixel_stride: 4,
            structure_voxel_m: 0.05,
            structure_max_depth_jump: 0.15,
            world_up: [0.0, 0.0, 1.0],
            horizontal_min_cos: 0.9,
            vertical_max_cos: 0.25,
            floor_tolerance_m: 0.05,
            extrude_min_height_m: 0.3,
            extrude_max_thickness_m: 0.3,
            extrude_max_m: 1.0,
            extrude_wall_min_points: 5,
            crop_padding: 0.1,
        }
    }
}

/// Task sequences (paper Sec. IV-C): 4–5 goals of three kinds, the targets moved after the
/// scan, more objects moved between goals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TasksConfig {
    /// Fewest goals in a sequence. Default 4 (the paper's sequences have 4 or 5).
    pub goals_min: usize,
    /// Most goals in a sequence. Default 5.
    pub goals_max: usize,
    /// Chance that each target is moved to another carrier after the scan, before the
    /// sequence starts. Default 1.0 (the paper moves them all).
    pub target_move_probability: f64,
    /// Other carried objects moved before each goal. Default 2.
    pub moves_per_goal: usize,
    /// Chance, before each goal, that a new instance of the goal's category (another colour)
    /// appears somewhere. Default 0.25.
    pub new_distractor_probability: f64,
    /// Chance that each goal of a sequence is a category goal ("a mug": any object of the
    /// category counts) rather than an instance goal (text, relational or image: only that
    /// one object counts). Default 0.25 (one goal in four).
    pub category_share: f64,
    /// How moved objects choose their carrier: `people` (where people put things away or
    /// leave them out, from the Housekeep study's votes; the simulator alone reads them),
    /// `uniform` (any carrier, as the paper) or `prior` (ProcTHOR's receptacle frequencies,
    /// which the `prior` commonsense backend also ranks by). Default `people`.
    pub move_policy: String,
    /// Image goals are views from this close to the target, metres. Default 0.7.
    pub image_view_min_m: f32,
    /// … and at most this far. Default 1.8.
    pub image_view_max_m: f32,
    /// An image goal's view must show at least this many pixels of the target at the
    /// robot's image size. Default 300.
    pub image_view_min_pixels: usize,
    /// A goal is reached on a navigable cell within this distance of the target's footprint,
    /// metres; targets no such cell can be reached from the start are not chosen.
    /// Default 1.0 (Habitat ObjectNav's success distance).
    pub success_radius_m: f32,
}

impl Default for TasksConfig {
    fn default() -> Self {
        Self {
            goals_min: 4,
            goals_max: 5,
            target_move_probability: 1.0,
            moves_per_goal: 2,
            new_distractor_probability: 0.25,
            category_share: 0.25,
            move_policy: "people".to_owned(),
            image_view_min_m: 0.7,
            image_view_max_m: 1.8,
            image_view_min_pixels: 300,
            success_radius_m: 1.0,
        }
    }
}

/// The simulated perception model: how a segmenter + captioner fails. Miss and caption-error
/// chances grow with distance beyond `clear_range_m` and with how little of the object is
/// visible; every draw is seeded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionConfig {
    /// No noise at all: every visible object is detected with its true caption. Default false.
    pub perfect: bool,
    /// Seed of the noise. Default 0.
    pub seed: u64,
    /// Masks smaller than this many pixels are not detected. Default 30.
    pub min_pixels: usize,
    /// Masks covering more than this share of the image are dropped (as ConceptGraphs does).
    /// Default 0.5.
    pub max_mask_fraction: f32,
    /// Up to this distance the detector is at its best, metres. Default 1.5.
    pub clear_range_m: f32,
    /// Chance of missing a fully visible object within the clear range. Default 0.03.
    pub miss_base: f32,
    /// Added miss chance per metre beyond the clear range. Default 0.05.
    pub miss_per_m: f32,
    /// Added miss chance for an object that is not visible at all (scaled by the hidden share).
    /// Default 0.4.
    pub miss_occlusion: f32,
    /// Chance of a wrong caption for a fully visible object within the clear range. Default 0.05.
    pub caption_error_base: f32,
    /// Added caption-error chance per metre beyond the clear range. Default 0.06.
    pub caption_error_per_m: f32,
    /// Added caption-error chance scaled by the hidden share. Default 0.3.
    pub caption_error_occlusion: f32,
    /// Of caption errors, the share that names a wrong colour… Default 0.5.
    pub error_colour_share: f32,
    /// …a synonym (the rest name a confusable category). Default 0.3.
    pub error_synonym_share: f32,
    /// Chance per frame of one false positive on walls or floor. Default 0.05.
    pub false_positive_rate: f32,
}

impl Default for PerceptionConfig {
    fn default() -> Self {
        Self {
            perfect: false,
            seed: 0,
            min_pixels: 30,
            max_mask_fraction: 0.5,
            clear_range_m: 1.5,
            miss_base: 0.03,
            miss_per_m: 0.05,
            miss_occlusion: 0.4,
            caption_error_base: 0.05,
            caption_error_per_m: 0.06,
            caption_error_occlusion: 0.3,
            error_colour_share: 0.5,
            error_synonym_share: 0.3,
            false_positive_rate: 0.05,
        }
    }
}

/// Parameters of procedurally generated houses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HouseConfig {
    /// Fewest rooms a generated house has (when `--rooms` is not given). Default 3.
    pub rooms_min: usize,
    /// Most rooms a generated house has. Default 12.
    pub rooms_max: usize,
    /// Height of every wall, metres. Default 2.6 (ProcTHOR's houses: 2.61).
    pub wall_height_m: f32,
    /// Width of a doorway, metres. Default 0.9.
    pub door_width_m: f32,
    /// Height of a doorway, metres. Default 2.1.
    pub door_height_m: f32,
    /// No room is narrower than this, metres. Default 1.8.
    pub min_room_side_m: f32,
    /// Chance that two adjacent rooms get a door beyond the ones that connect the house.
    /// Default 0.25.
    pub extra_door_probability: f64,
    /// Furniture covers at most this share of a room's floor. Default 0.3.
    pub furniture_max_cover: f32,
    /// Floor kept clear in front of each door, metres. Default 0.8.
    pub door_clearance_m: f32,
    /// Expected small objects per square metre of carrier surface. Default 3.0.
    pub items_per_m2: f32,
    /// At most this many small objects on one surface. Default 8.
    pub max_items_per_surface: usize,
    /// Categories that get same-category distractors of other colours (a black and a white
    /// cup). Default 4.
    pub distractor_categories: usize,
}

impl Default for HouseConfig {
    fn default() -> Self {
        Self {
            rooms_min: 3,
            rooms_max: 12,
            wall_height_m: 2.6,
            door_width_m: 0.9,
            door_height_m: 2.1,
            min_room_side_m: 1.8,
            extra_door_probability: 0.25,
            furniture_max_cover: 0.3,
            door_clearance_m: 0.8,
            items_per_m2: 3.0,
            max_items_per_surface: 8,
            distractor_categories: 4,
        }
    }
}

/// Parameters of the offline commonsense backend (ProcTHOR's receptacle and placement data).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommonsenseConfig {
    /// A caption that names no known object type is read as the most similar known type when
    /// the SBERT cosine reaches this. Default 0.45.
    pub backoff_min_similarity: f32,
    /// Add-α smoothing of receptacle counts, so that a pairing never seen is unlikely, not
    /// impossible. Default 0.5.
    pub smoothing: f32,
    /// The knowledge base: weight `β` of the furniture prior against an object's evidence
    /// (`P(r | o) = (Σ_s P_s(r | o) + β π(r)) / (K(o) + β)`, `K(o)` the sources knowing the
    /// object). Default 1 (the prior counts as one more source).
    pub kb_prior_weight: f32,
    /// The knowledge base: a caption matches a kind of the table with its SBERT cosine as
    /// confidence, and not at all below this. Default 0.5.
    pub kb_min_similarity: f32,
    /// The knowledge base: an object named by no kind of the table takes the evidence of this
    /// many nearest kinds (SBERT, at or above `kb_min_similarity`), weighted by cosine.
    /// Default 5.
    pub kb_neighbours: usize,
}

impl Default for CommonsenseConfig {
    fn default() -> Self {
        Self {
            backoff_min_similarity: 0.45,
            smoothing: 0.5,
            kb_prior_weight: 1.0,
            kb_min_similarity: 0.5,
            kb_neighbours: 5,
        }
    }
}

/// Parameters of the SBERT text encoder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EmbedConfig {
    /// Texts encoded in one forward pass. Default 32.
    pub batch_size: usize,
    /// Inputs longer than this many tokens are truncated (all-MiniLM-L6-v2 was trained at
    /// 256). Default 256.
    pub max_tokens: usize,
}

impl Default for EmbedConfig {
    fn default() -> Self {
        Self {
            batch_size: 32,
            max_tokens: 256,
        }
    }
}

/// The robot's body and sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotConfig {
    /// Radius of the robot's footprint, metres; obstacles are inflated by it. Default 0.18.
    pub radius_m: f32,
    /// Height of the camera above the floor, metres: a mobile manipulator's head camera
    /// (Fetch, TIAGo), above kitchen counters (0.9–0.95 m), so what lies flat on one is in
    /// view; Habitat's default agent has 0.88, below them. Default 1.1.
    pub camera_height_m: f32,
    /// Horizontal field of view of the camera, degrees. Default 79.
    pub hfov_deg: f32,
    /// How far the camera tilts down (or up) to look at a point, degrees (a pan-tilt head;
    /// 0: it cannot). Default 60.
    pub tilt_max_deg: f32,
    /// Simulator only: the scan (`sim record`, and the scans of the benchmarks and the demo)
    /// looks around a second time at each room's stop with the camera tilted down this far,
    /// degrees, at headings between the level ones: low surfaces near the stop (a sofa's
    /// seat, a low table's top) are seen from above and closer, so small things on them
    /// cover enough pixels in enough frames to be mapped. 0: level only. Default 40.
    pub scan_tilt_deg: f32,
    /// Simulator only: the scan stands at one point of a room (the free cell nearest its
    /// centre) when the room fits in a square of this side, metres; a bigger room's bounding
    /// box is cut into the fewest equal cells no longer than this, and the scan looks around
    /// at each cell's centre on the floor — a 40 m² living room is not seen from its middle
    /// alone, where a pen 4 m away covers a few pixels. Not in the paper. Default 4.5.
    pub scan_spacing_m: f32,
    /// Nearest valid depth, metres. Default 0.1.
    pub depth_min_m: f32,
    /// Farthest valid depth, metres. Default 5.0.
    pub depth_max_m: f32,
    /// The robot takes an observation every this many metres while moving. Default 0.25.
    pub observe_every_m: f32,
    /// Speed along paths, m/s (for the time stamps of observations). Default 0.5.
    pub speed_mps: f32,
    /// Width of the camera image in pixels. Default 320.
    pub image_width: u32,
    /// Height of the camera image in pixels. Default 240.
    pub image_height: u32,
    /// Simulator only: views kept per goal when several methods run one sequence together,
    /// so a view one has seen is not rendered and perceived again for the next (about 0.6 MB
    /// each at 320×240; results do not depend on it). Default 2048.
    pub frame_cache_views: usize,
    /// Simulator only: each room's light is a white of a colour temperature drawn uniformly
    /// between `light_kelvin_min` and `light_kelvin_max`, kelvin (2700 K a warm bulb, 6500 K
    /// daylight white). Default 2700.
    pub light_kelvin_min: f32,
    /// Simulator only: the coolest room light, kelvin. Default 6500.
    pub light_kelvin_max: f32,
    /// Simulator only: each room's light intensity is drawn uniformly between this and
    /// `light_intensity_max` (1 = the light surfaces' colours are given for). Default 0.6.
    pub light_intensity_min: f32,
    /// Simulator only: the brightest room light. Default 1.3.
    pub light_intensity_max: f32,
    /// Simulator only: the seed of the room lights (hashed with the scene's name and the
    /// room's id, so a scene always renders the same). Default 0.
    pub light_seed: u64,
    /// Simulator only: each frame's exposure gain is drawn uniformly from `1 ± this`, seeded
    /// by the camera pose (as the perception noise), so a view renders the same every time.
    /// Default 0.3.
    pub exposure_spread: f32,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius_m: 0.18,
            camera_height_m: 1.1,
            hfov_deg: 79.0,
            tilt_max_deg: 60.0,
            scan_tilt_deg: 40.0,
            scan_spacing_m: 4.5,
            depth_min_m: 0.1,
            depth_max_m: 5.0,
            observe_every_m: 0.25,
            speed_mps: 0.5,
            image_width: 320,
            image_height: 240,
            frame_cache_views: 2048,
            light_kelvin_min: 2700.0,
            light_kelvin_max: 6500.0,
            light_intensity_min: 0.6,
            light_intensity_max: 1.3,
            light_seed: 0,
            exposure_spread: 0.3,
        }
    }
}

/// The 2D occupancy grid used for planning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Side of one grid cell, metres. Default 0.05.
    pub cell_m: f32,
    /// Geodesic distance fields (one per place planned from, 8 bytes per cell) kept while
    /// several methods run one sequence together, so each is computed once; results do not
    /// depend on it. Default 128.
    pub field_cache_fields: usize,
}

impl Default for GridConfig {
    fn default() -> Self {
        Self {
            cell_m: 0.05,
            field_cache_fields: 128,
        }
    }
}

/// How a ground-truth instance map is sampled from a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GtMapConfig {
    /// Spacing of the points sampled on each object's box surface, metres. Default 0.025
    /// (the instance map's voxel size).
    pub surface_spacing_m: f32,
    /// At most this many points per object; the spacing grows to fit. Default 5000
    /// (ConceptGraphs' cap).
    pub max_points_per_object: usize,
    /// Spacing of wall and floor structure points, metres. Default 0.05.
    pub structure_spacing_m: f32,
    /// The mean depth d̃ recorded for every object (it was not seen by a camera), metres.
    /// Default 2.0.
    pub nominal_depth_m: f32,
}

impl Default for GtMapConfig {
    fn default() -> Self {
        Self {
            surface_spacing_m: 0.025,
            max_points_per_object: 5000,
            structure_spacing_m: 0.05,
            nominal_depth_m: 2.0,
        }
    }
}

/// Parameters of the graph's three layers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CrsgConfig {
    /// Room layer: wall points from this height above the floor… Default 0.3 m.
    pub wall_band_min_m: f32,
    /// …up to this height are projected to the room grid. Default 2.0 m.
    pub wall_band_max_m: f32,
    /// Cell size of the room-segmentation grid, metres. Default 0.05.
    pub room_cell_m: f32,
    /// Adaptation: an observed object is a graph carrier when its centre is this close to the
    /// carrier's box in x–y (0 inside), metres … Default 0.6.
    pub adapt_carrier_distance_m: f32,
    /// … a carried object seen again when within this distance of where it is listed,
    /// metres … Default 0.3.
    pub adapt_object_distance_m: f32,
    /// … and both need at least this appearance similarity (CLIP, else SBERT). Default 0.5.
    pub adapt_min_similarity: f32,
    /// … and sizes that agree: the larger box diagonal at most this many times the smaller
    /// (one view sees part of an object, so only roughly). Default 2.5.
    pub adapt_max_size_ratio: f32,
    /// A listed object whose place the camera saw through (its centre in view, the depth
    /// there at least this far beyond its centre: what is behind it, not the object itself)
    /// without detecting it there is removed, metres. Default 0.03.
    pub adapt_visible_margin_m: f32,
    /// Adaptation: a carrier matched by an observation grows its box (in its own axes) to hold
    /// what the observation saw of it (the scan may have seen one end of a bed), by at most
    /// `adapt_max_size_ratio` times its diagonal at once. Not in the paper. Default true.
    pub adapt_grow_carriers: bool,
    /// Adaptation: furniture the graph does not know — an observed object passing Eq. 4's
    /// size-and-floor test, away from every known carrier — becomes a carrier when something
    /// else observed rests on it (Eq. 5), and what rests on it is added on it. Default true.
    pub adapt_add_carriers: bool,
    /// Wall cells are grown by this many cells before flood fill, closing gaps between
    /// sparse wall points. Default 1.
    pub wall_dilate_cells: u32,
    /// Text that door objects are found by (SBERT similarity of their captions). Default
    /// "door".
    pub door_query: String,
    /// An object whose caption feature has cosine above this with `door_query` is a door.
    /// Default 0.6.
    pub door_sim_threshold: f32,
    /// Free regions smaller than this are not rooms (wall thickness, closets of noise), m².
    /// Default 1.0.
    pub min_room_area_m2: f32,
    /// With floor points, grid cells farther than this from seen floor are not free (never
    /// seen: outside, behind a window), metres. Default 0.3.
    pub room_known_radius_m: f32,
    /// When the map has no door objects, rooms are split where the free space is narrower
    /// than twice this (a doorway), metres; 0 turns the split off. Default 0.45 (half of
    /// ProcTHOR's 0.9 m doors).
    pub room_split_radius_m: f32,
    /// Objects whose centre falls on a wall cell are assigned to the nearest room within
    /// this distance, metres. Default 0.5.
    pub room_assign_radius_m: f32,
    /// The room types the commonsense backend chooses from.
    pub room_types: Vec<String>,
    /// T̃ of Eq. 2: the text carriers are compared with. Default "furniture for holding
    /// objects".
    pub carrier_query: String,
    /// σ of Eq. 3: objects whose caption feature has cosine above this with T̃ go on to the
    /// commonsense filter. Default 0.1: SBERT alone ranks "teddy bear" (0.32) above "bed"
    /// (0.17) and "sink" (0.12), so this only drops the clearly unrelated.
    pub carrier_sim_threshold: f32,
    /// How many of an object's most frequent captions the commonsense filter sees. Default 3.
    pub carrier_top_captions: usize,
    /// `f` of Eq. 4: a carrier's x–y footprint is at least this, m². Default 0.08.
    pub carrier_min_footprint_m2: f32,
    /// `f` of Eq. 4: a carrier is at least this tall, metres. Default 0.25.
    pub carrier_min_height_m: f32,
    /// `f` of Eq. 4: a carrier's bottom is at most this far above the floor (it stands on
    /// it), metres. Default 0.1.
    pub carrier_max_floor_gap_m: f32,
    /// Furniture seen only from its top (legs too thin to map, its box floating above the
    /// floor) is a carrier when something rests on it: a candidate that passes Eq. 2–3, the
    /// commonsense filter and Eq. 4's size but not its floor contact becomes one when an
    /// object no carrier holds rests on it (Eq. 5). Default true (not in the paper).
    pub carrier_by_holding: bool,
    /// `h` of Eq. 5, size: a carried object's footprint is at most this multiple of its
    /// carrier's. Default 1.5: a television is often wider than the stand it stands on.
    pub carried_max_footprint_ratio: f32,
    /// `h` of Eq. 5, closest distance between the two point sets, metres. Default 0.1.
    pub carried_max_distance_m: f32,
    /// `h` of Eq. 5, overlap: at least this fraction of the carried object's x–y footprint
    /// lies over the carrier's. Default 0.5.
    pub carried_min_xy_overlap: f32,
    /// `h` of Eq. 5, support "on top": the object's bottom is at most this far above the
    /// carrier's top, metres. Default 0.08 (ProcTHOR objects float up to 6 cm).
    pub support_above_m: f32,
    /// `h` of Eq. 5, support "on top": …and at most this far below it (a raised rim, a soft
    /// top). Default 0.08.
    pub support_below_m: f32,
    /// `h` of Eq. 5, support "inside" (a shelf, a mattress below a headboard): the object's
    /// box lies within the carrier's, up to this margin, metres. Default 0.05.
    pub inside_margin_m: f32,
    /// Objects whose bottom is within this of the floor stand on it and are not carried,
    /// metres. Default 0.02.
    pub carried_min_floor_gap_m: f32,
    /// Points kept per graph object are downsampled to this voxel, metres. Default 0.05.
    pub graph_voxel_m: f32,
}

impl Default for CrsgConfig {
    fn default() -> Self {
        Self {
            wall_band_min_m: 0.3,
            wall_band_max_m: 2.0,
            room_cell_m: 0.05,
            adapt_carrier_distance_m: 0.6,
            adapt_object_distance_m: 0.3,
            adapt_min_similarity: 0.5,
            adapt_max_size_ratio: 2.5,
            adapt_visible_margin_m: 0.03,
            adapt_grow_carriers: true,
            adapt_add_carriers: true,
            wall_dilate_cells: 1,
            door_query: "door".to_owned(),
            door_sim_threshold: 0.6,
            min_room_area_m2: 1.0,
            room_known_radius_m: 0.3,
            room_split_radius_m: 0.45,
            room_assign_radius_m: 0.5,
            room_types: ["Kitchen", "LivingRoom", "Bedroom", "Bathroom"]
                .map(str::to_owned)
                .to_vec(),
            carrier_query: "furniture for holding objects".to_owned(),
            carrier_sim_threshold: 0.1,
            carrier_top_captions: 3,
            carrier_min_footprint_m2: 0.08,
            carrier_min_height_m: 0.25,
            carrier_max_floor_gap_m: 0.1,
            carrier_by_holding: true,
            carried_max_footprint_ratio: 1.5,
            carried_max_distance_m: 0.1,
            carried_min_xy_overlap: 0.5,
            support_above_m: 0.08,
            support_below_m: 0.08,
            inside_margin_m: 0.05,
            carried_min_floor_gap_m: 0.02,
            graph_voxel_m: 0.05,
        }
    }
}

/// Parameters of graph queries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QueryConfig {
    /// How many ranked results a query returns. Default 5.
    pub top_k: usize,
    /// Words that split a relational query into target and anchors ("the cup **on** the
    /// table **in** the kitchen").
    pub relation_words: Vec<String>,
}

impl Default for QueryConfig {
    fn default() -> Self {
        Self {
            top_k: 5,
            relation_words: ["on top of", "inside", "on", "in", "at", "from"]
                .map(str::to_owned)
                .to_vec(),
        }
    }
}

impl Config {
    /// Parses a TOML text. `origin` names where it came from, for error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Reads and parses a TOML file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The configuration as TOML, every field written out (for `config show` and reports).
    pub fn to_toml_string(&self) -> String {
        // Serialising plain structs of numbers cannot fail.
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// Checks value ranges that the type system does not.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let bad = |field: &'static str, reason: &str| ConfigError::Invalid {
            origin: origin.to_owned(),
            field,
            reason: reason.to_owned(),
        };
        let positive = [
            ("gt_map.surface_spacing_m", self.gt_map.surface_spacing_m),
            (
                "gt_map.structure_spacing_m",
                self.gt_map.structure_spacing_m,
            ),
            ("crsg.room_cell_m", self.crsg.room_cell_m),
            ("crsg.graph_voxel_m", self.crsg.graph_voxel_m),
            ("crsg.min_room_area_m2", self.crsg.min_room_area_m2),
            ("robot.radius_m", self.robot.radius_m),
            ("robot.camera_height_m", self.robot.camera_height_m),
            ("robot.depth_max_m", self.robot.depth_max_m),
            ("robot.observe_every_m", self.robot.observe_every_m),
            ("robot.speed_mps", self.robot.speed_mps),
            ("grid.cell_m", self.grid.cell_m),
            ("tasks.success_radius_m", self.tasks.success_radius_m),
            ("mapping.depth_max_m", self.mapping.depth_max_m),
            ("mapping.voxel_m", self.mapping.voxel_m),
            ("mapping.dbscan_eps_m", self.mapping.dbscan_eps_m),
            ("mapping.structure_voxel_m", self.mapping.structure_voxel_m),
            ("mapping.floor_tolerance_m", self.mapping.floor_tolerance_m),
            ("nav.omega1", self.nav.omega1),
            ("nav.observe_radius_m", self.nav.observe_radius_m),
            ("nav.reach_m", self.nav.reach_m),
            ("nav.inspect_range_m", self.nav.inspect_range_m),
            ("llm.timeout_s", self.llm.timeout_s),
            ("nav.colour_tolerance", self.nav.colour_tolerance),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, &format!("must be a positive number, got {v}")));
            }
        }
        if !(self.robot.hfov_deg > 0.0 && self.robot.hfov_deg < 180.0) {
            return Err(bad("robot.hfov_deg", "must be in (0, 180)"));
        }
        if !(self.robot.depth_min_m >= 0.0 && self.robot.depth_min_m < self.robot.depth_max_m) {
            return Err(bad(
                "robot.depth_min_m",
                "must be non-negative and below robot.depth_max_m",
            ));
        }
        let r = &self.robot;
        if !(1000.0 <= r.light_kelvin_min
            && r.light_kelvin_min <= r.light_kelvin_max
            && r.light_kelvin_max <= 40000.0)
        {
            return Err(bad(
                "robot.light_kelvin_min",
                "must be at most robot.light_kelvin_max, both in [1000, 40000] K",
            ));
        }
        let intensities_ok = 0.0 < r.light_intensity_min
            && r.light_intensity_min <= r.light_intensity_max
            && r.light_intensity_max.is_finite();
        if !intensities_ok {
            return Err(bad(
                "robot.light_intensity_min",
                "must be positive and at most robot.light_intensity_max",
            ));
        }
        if !(0.0..1.0).contains(&r.exposure_spread) {
            return Err(bad("robot.exposure_spread", "must be in [0, 1)"));
        }
        if !(0.0..90.0).contains(&r.scan_tilt_deg) || r.scan_tilt_deg > r.tilt_max_deg {
            return Err(bad(
                "robot.scan_tilt_deg",
                "must be in [0, 90) degrees and at most robot.tilt_max_deg",
            ));
        }
        if !(r.scan_spacing_m.is_finite() && r.scan_spacing_m >= 1.0) {
            return Err(bad("robot.scan_spacing_m", "must be at least 1 metre"));
        }
        if self.crsg.wall_band_min_m >= self.crsg.wall_band_max_m {
            return Err(bad(
                "crsg.wall_band_min_m",
                "must be below crsg.wall_band_max_m",
            ));
        }
        for (field, v) in [
            ("crsg.door_sim_threshold", self.crsg.door_sim_threshold),
            (
                "crsg.carrier_sim_threshold",
                self.crsg.carrier_sim_threshold,
            ),
            (
                "crsg.carried_min_xy_overlap",
                self.crsg.carried_min_xy_overlap,
            ),
        ] {
            if !(-1.0..=1.0).contains(&v) {
                return Err(bad(field, &format!("must be in [-1, 1], got {v}")));
            }
        }
        if self.crsg.room_types.is_empty() {
            return Err(bad("crsg.room_types", "needs at least one room type"));
        }
        if !(1 <= self.house.rooms_min && self.house.rooms_min <= self.house.rooms_max) {
            return Err(bad(
                "house.rooms_min",
                "must be at least 1 and at most house.rooms_max",
            ));
        }
        if !(0.0..=1.0).contains(&self.house.extra_door_probability) {
            return Err(bad("house.extra_door_probability", "must be in [0, 1]"));
        }
        if self.house.door_width_m + 0.2 > self.house.min_room_side_m {
            return Err(bad(
                "house.door_width_m",
                "must leave 0.2 m of wall in the narrowest room",
            ));
        }
        if self.query.top_k == 0 {
            return Err(bad("query.top_k", "must be at least 1"));
        }
        if !(1 <= self.tasks.goals_min && self.tasks.goals_min <= self.tasks.goals_max) {
            return Err(bad(
                "tasks.goals_min",
                "must be at least 1 and at most tasks.goals_max",
            ));
        }
        for (field, v) in [
            (
                "tasks.target_move_probability",
                self.tasks.target_move_probability,
            ),
            (
                "tasks.new_distractor_probability",
                self.tasks.new_distractor_probability,
            ),
            ("tasks.category_share", self.tasks.category_share),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(field, &format!("must be in [0, 1], got {v}")));
            }
        }
        if !matches!(
            self.tasks.move_policy.as_str(),
            "people" | "uniform" | "prior"
        ) {
            return Err(bad(
                "tasks.move_policy",
                "must be \"people\", \"uniform\" or \"prior\"",
            ));
        }
        if !(0.0 < self.tasks.image_view_min_m
            && self.tasks.image_view_min_m < self.tasks.image_view_max_m)
        {
            return Err(bad(
                "tasks.image_view_min_m",
                "must be positive and below tasks.image_view_max_m",
            ));
        }
        if self.gt_map.max_points_per_object < 8 {
            return Err(bad("gt_map.max_points_per_object", "must be at least 8"));
        }
        if self.robot.image_width == 0 || self.robot.image_height == 0 {
            return Err(bad(
                "robot.image_width",
                "the image needs at least one pixel",
            ));
        }
        if !(self.nav.colour_shading_min > 0.0
            && self.nav.colour_shading_min <= self.nav.colour_shading_max
            && self.nav.colour_shading_max.is_finite())
        {
            return Err(bad(
                "nav.colour_shading_min",
                "must be positive and at most nav.colour_shading_max",
            ));
        }
        if !(0.0..=1.0).contains(&self.nav.colour_white_quantile) {
            return Err(bad("nav.colour_white_quantile", "must be in [0, 1]"));
        }
        let c = &self.commonsense;
        if !(c.kb_prior_weight.is_finite() && c.kb_prior_weight >= 0.0) {
            return Err(bad(
                "commonsense.kb_prior_weight",
                &format!("must be a non-negative number, got {}", c.kb_prior_weight),
            ));
        }
        if !(0.0..=1.0).contains(&c.kb_min_similarity) {
            return Err(bad("commonsense.kb_min_similarity", "must be in [0, 1]"));
        }
        if c.kb_neighbours == 0 {
            return Err(bad("commonsense.kb_neighbours", "must be at least 1"));
        }
        if !["kb", "prior", "local", "openai"].contains(&self.llm.backend.as_str()) {
            return Err(bad("llm.backend", "must be kb, prior, local or openai"));
        }
        if !["likelihood", "pmi"].contains(&self.llm.local_scoring.as_str()) {
            return Err(bad("llm.local_scoring", "must be likelihood or pmi"));
        }
        if !["off", "read", "write"].contains(&self.llm.cache.as_str()) {
            return Err(bad("llm.cache", "must be off, read or write"));
        }
        if !(self.llm.backoff_s >= 0.0 && self.llm.max_retry_after_s >= 0.0) {
            return Err(bad(
                "llm.backoff_s",
                "backoff_s and max_retry_after_s must not be negative",
            ));
        }
        if self.paper.sequences_per_scene == 0 || self.paper.quick_sequences_per_scene == 0 {
            return Err(bad(
                "paper.sequences_per_scene",
                "sequences_per_scene and quick_sequences_per_scene must be at least 1",
            ));
        }
        if self.paper.quick_house_rooms == 0 {
            return Err(bad("paper.quick_house_rooms", "must be at least 1"));
        }
        if !(self.paper.feature_grid_cell_m > 0.0 && self.paper.place_tolerance_m >= 0.0) {
            return Err(bad(
                "paper.feature_grid_cell_m",
                "the cell must be positive and place_tolerance_m not negative",
            ));
        }
        if !(self.paper.baseline_relation_m >= 0.0 && self.paper.baseline_relation_m.is_finite()) {
            return Err(bad(
                "paper.baseline_relation_m",
                "must be a finite distance, not negative",
            ));
        }
        if !(self.paper.baseline_room_radius_m > 0.0
            && self.paper.baseline_room_radius_m.is_finite())
        {
            return Err(bad(
                "paper.baseline_room_radius_m",
                "must be a finite distance above 0",
            ));
        }
        if self.nav.max_actions == 0 {
            return Err(bad("nav.max_actions", "must be at least 1"));
        }
        if self.nav.inspect_visits == 0 {
            return Err(bad("nav.inspect_visits", "must be at least 1"));
        }
        if !(0.0..=1.0).contains(&self.nav.inspect_coverage) {
            return Err(bad("nav.inspect_coverage", "must be in [0, 1]"));
        }
        if !(0.0..=2.0).contains(&self.nav.relation_margin) {
            return Err(bad("nav.relation_margin", "must be in [0, 2]"));
        }
        if !(self.nav.known_place_m >= 0.0 && self.nav.known_place_m.is_finite()) {
            return Err(bad(
                "nav.known_place_m",
                "must be a finite distance, not negative",
            ));
        }
        if !(self.nav.alpha >= 0.0 && self.nav.omega2 >= 0.0) {
            return Err(bad("nav.alpha", "alpha and omega2 must not be negative"));
        }
        for (field, v) in [
            ("nav.candidate_similarity", self.nav.candidate_similarity),
            ("nav.success_score", self.nav.success_score),
        ] {
            if !(-1.0..=1.0).contains(&v) {
                return Err(bad(field, &format!("must be in [-1, 1], got {v}")));
            }
        }
        let m = &self.mapping;
        if m.frame_stride == 0 || m.merge_every_frames == 0 || m.structure_pixel_stride == 0 {
            return Err(bad(
                "mapping.frame_stride",
                "frame_stride, merge_every_frames and structure_pixel_stride must be at least 1",
            ));
        }
        if !(m.depth_min_m >= 0.0 && m.depth_min_m < m.depth_max_m) {
            return Err(bad(
                "mapping.depth_min_m",
                "must be non-negative and below mapping.depth_max_m",
            ));
        }
        if !(m.max_mask_fraction > 0.0 && m.max_mask_fraction <= 1.0) {
            return Err(bad("mapping.max_mask_fraction", "must be in (0, 1]"));
        }
        if !(m.crop_padding >= 0.0 && m.crop_padding <= 2.0) {
            return Err(bad("mapping.crop_padding", "must be in [0, 2]"));
        }
        if m.extrude_wall_min_points == 0 {
            return Err(bad("mapping.extrude_wall_min_points", "must be at least 1"));
        }
        if m.max_points_per_object < 8 {
            return Err(bad("mapping.max_points_per_object", "must be at least 8"));
        }
        let up = m.world_up;
        if !(up.iter().all(|x| x.is_finite()) && up.iter().map(|x| x * x).sum::<f32>() > 0.25) {
            return Err(bad(
                "mapping.world_up",
                "must be a finite direction (it is normalised)",
            ));
        }
        if self.embed.batch_size == 0 {
            return Err(bad("embed.batch_size", "must be at least 1"));
        }
        if self.embed.max_tokens < 2 {
            return Err(bad(
                "embed.max_tokens",
                "must be at least 2 ([CLS] and [SEP])",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_toml() {
        let cfg = Config::default();
        let text = cfg.to_toml_string();
        let back = Config::from_toml_str(&text, "roundtrip").expect("parses");
        assert_eq!(cfg, back);
    }

    #[test]
    fn unknown_field_is_named() {
        let err = Config::from_toml_str("[robot]\nradius = 0.2\n", "x.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("x.toml") && msg.contains("radius"), "{msg}");
    }

    #[test]
    fn each_llm_backend_is_accepted_and_others_are_named() {
        for backend in ["kb", "prior", "local", "openai"] {
            let text = format!("[llm]\nbackend = \"{backend}\"\n");
            let cfg = Config::from_toml_str(&text, "x.toml").expect("accepted");
            assert_eq!(cfg.llm.backend, backend);
        }
        let err = Config::from_toml_str("[llm]\nbackend = \"gpt\"\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("llm.backend"), "{err}");
        let err = Config::from_toml_str("[llm]\nlocal_scoring = \"pmu\"\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("llm.local_scoring"), "{err}");
        let cfg = Config::from_toml_str("[llm]\nlocal_scoring = \"pmi\"\n", "x.toml").expect("ok");
        assert_eq!(cfg.llm.local_scoring, "pmi");
    }

    #[test]
    fn knowledge_base_parameters_out_of_range_are_named() {
        for (text, field) in [
            (
                "[commonsense]\nkb_prior_weight = -1.0\n",
                "commonsense.kb_prior_weight",
            ),
            (
                "[commonsense]\nkb_min_similarity = 1.5\n",
                "commonsense.kb_min_similarity",
            ),
        ] {
            let err = Config::from_toml_str(text, "x.toml").unwrap_err();
            assert!(err.to_string().contains(field), "{err}");
        }
    }

    #[test]
    fn out_of_range_value_is_named() {
        let err = Config::from_toml_str("[grid]\ncell_m = -1.0\n", "x.toml").unwrap_err();
        assert!(err.to_string().contains("grid.cell_m"), "{err}");
        for bad in [
            "scan_tilt_deg = -5.0",
            "scan_tilt_deg = 70.0",
            "scan_tilt_deg = nan",
        ] {
            let err = Config::from_toml_str(&format!("[robot]\n{bad}\n"), "x.toml").unwrap_err();
            assert!(
                err.to_string().contains("robot.scan_tilt_deg"),
                "{bad}: {err}"
            );
        }
        assert!(Config::from_toml_str("[robot]\nscan_tilt_deg = 0.0\n", "x.toml").is_ok());
    }
}

#[cfg(test)]
mod doc_tests {
    use super::*;

    /// Every field of the config is listed in docs/configuration.md, under its section.
    #[test]
    fn every_field_is_documented() {
        let doc = include_str!("../../../docs/configuration.md");
        let value: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("toml");
        for (section, fields) in &value {
            let heading = format!("## `[{section}]`");
            let start = doc
                .find(&heading)
                .unwrap_or_else(|| panic!("no section {heading}"));
            let body = &doc[start + heading.len()..];
            let body = &body[..body.find("\n## ").unwrap_or(body.len())];
            for (field, _) in fields.as_table().expect("section is a table") {
                assert!(
                    body.contains(&format!("| `{field}` |")),
                    "{section}.{field} is not documented"
                );
            }
        }
    }

    /// The README's configuration reference lists every field with its default as
    /// `config show` prints it.
    #[test]
    fn the_readme_reference_has_every_field_and_its_default() {
        let readme = include_str!("../../../README.md");
        let value: toml::Table = toml::from_str(&Config::default().to_toml_string()).expect("toml");
        for (section, fields) in &value {
            for (field, default) in fields.as_table().expect("section is a table") {
                let row = format!("| `{section}.{field}` | `{default}` |");
                assert!(
                    readme.contains(&row),
                    "README.md has no row starting {row:?}"
                );
            }
        }
    }
}
