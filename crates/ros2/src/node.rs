//! The live node ([`run`]): ros2-client (RustDDS, no ROS install) around the navigator.
//!
//! It subscribes to the camera (colour, depth, camera info: sensor-data QoS, best effort),
//! `/tf` and `/tf_static`, the occupancy grid (`/map`, reliable, transient local) and the
//! goal topics (text as `std_msgs/String`, a picture as `sensor_msgs/Image`). Every frame it
//! assembles is segmented and sent to the navigator as an observation, which keeps the
//! instance map and the CRSG current (adaptation, Sec. III-D) with or without a goal. A goal
//! runs the navigator's MDP: each visit it asks for becomes poses for the base on Nav2's
//! `goal_pose`, one after another as the robot (its `tf` to `ros.base_frame`) reaches them;
//! then the navigator takes the next step. The search's state and each goal's result go out
//! as JSON on `ros.state_topic`, the graph as a `MarkerArray` on `ros.markers_topic`. A
//! message that does not decode is logged with its topic and counted, never fatal.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use glam::Vec2;
use oon_config::Config;
use oon_core::{ImageEncoder, ObjectDetector, RgbImage, RgbImageRef};
use oon_crsg::{Crsg, Layer};
use oon_geom::OccupancyGrid;
use oon_geom::grid::CellState;
use oon_mapping::Segmenter;
use oon_nav::{
    Action, Command, Event, Goal, GoalEnd, GoalInput, GoalLook, Method, Models, NavError,
    Navigator, Observation, RobotPose,
};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use serde::Serialize;

use crate::grid::PlanningGrid;
use crate::live::{Assembled, FrameAssembler, PlaceProgress, Places, world_frame};
use crate::markers::GraphMarkers;
use crate::msgs;

/// What can stop the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// DDS could not be set up (a participant, topic, reader or writer).
    #[error("ROS 2 {what}: {reason}")]
    Dds {
        /// What was being made.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// A topic or node name of `[ros]` is not a ROS 2 name.
    #[error("ros.{field} = {value:?}: {reason}")]
    Name {
        /// The config field.
        field: &'static str,
        /// Its value.
        value: String,
        /// Why.
        reason: String,
    },
    /// The navigator failed.
    #[error(transparent)]
    Nav(#[from] NavError),
    /// The segmenter failed on a frame.
    #[error(transparent)]
    Segment(#[from] oon_mapping::SegmentError),
}

fn dds<E: std::fmt::Debug>(what: impl Into<String>) -> impl FnOnce(E) -> NodeError {
    let what = what.into();
    move |e| NodeError::Dds {
        what,
        reason: format!("{e:?}"),
    }
}

/// The models the node runs.
pub struct NodeModels<'a> {
    /// The navigator's encoders and backends.
    pub nav: Models<'a>,
    /// Makes each frame's detections (a detector's boxes cut to masks with depth).
    pub segmenter: &'a mut dyn Segmenter,
    /// Finds the object in a goal picture.
    pub detector: &'a dyn ObjectDetector,
}

/// How the node runs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The graph to start from (a scan's, or a previous run's).
    pub graph: Crsg,
    /// The navigation method.
    pub method: Method,
    /// Seeds every random choice.
    pub seed: u64,
    /// Stop after this long, seconds (`None`: until `stop` is set).
    pub max_seconds: Option<f64>,
}

/// What a run of the node did.
#[derive(Debug, Clone)]
pub struct NodeSummary {
    /// The graph as it stands at the end.
    pub graph: Crsg,
    /// Frames mapped.
    pub frames: usize,
    /// Colour images that could not be frames (no depth, no pose, an encoding not read).
    pub skipped: usize,
    /// Messages that did not decode.
    pub malformed: usize,
    /// The goals' results, in order.
    pub results: Vec<GoalResult>,
}

/// A goal's result, as published.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalResult {
    /// The goal: its text, or `"picture: <what it shows>"`.
    pub goal: String,
    /// Found, nothing_left, nothing_reachable, action_limit, off_grid, preempted, or
    /// not_understood (the goal names nothing the node can look up).
    pub reason: String,
    /// The object found (graph id).
    pub found: Option<u32>,
    /// Its caption.
    pub caption: Option<String>,
    /// Its centre in the world frame.
    pub position: Option<[f32; 3]>,
    /// Visits made.
    pub actions: usize,
    /// Of which explorations.
    pub explorations: usize,
    /// Poses sent to the base.
    pub poses_sent: usize,
    /// Poses given up (not reached in `ros.place_timeout_s`).
    pub poses_given_up: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
struct VisitState {
    action: &'static str,
    carrier: Option<u32>,
    carrier_caption: Option<String>,
    place: usize,
    places: usize,
    pose: [f32; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
struct GraphCounts {
    rooms: usize,
    carriers: usize,
    objects: usize,
    edges: usize,
}

/// The JSON on `ros.state_topic`.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct State {
    node: String,
    status: &'static str,
    frames: usize,
    skipped: usize,
    malformed: usize,
    map_received: bool,
    graph: GraphCounts,
    goal: Option<String>,
    queued_goals: usize,
    visit: Option<VisitState>,
    last_result: Option<GoalResult>,
}

enum GoalRequest {
    Text(String),
    Picture(oon_rosbag::msgs::Image),
}

struct Search {
    label: String,
    places: Places,
    action: Action,
    actions_seen: usize,
    poses_sent: usize,
    poses_given_up: usize,
}

/// The ROS side: subscriptions, publishers and what has arrived.
struct Ros {
    _node: Node,
    rgb: Subscription<msgs::Image>,
    depth: Subscription<msgs::Image>,
    info: Subscription<msgs::CameraInfo>,
    tf: Subscription<msgs::TfMessage>,
    tf_static: Subscription<msgs::TfMessage>,
    map: Subscription<msgs::OccupancyGrid>,
    goal: Subscription<String>,
    goal_image: Subscription<msgs::Image>,
    goal_pose: Publisher<msgs::PoseStamped>,
    state: Publisher<String>,
    markers: Publisher<msgs::MarkerArray>,
    /// Dropped last: the participant outlives its readers and writers.
    _context: Context,
}

fn name(field: &'static str, value: &str) -> Result<Name, NodeError> {
    Name::parse(value).map_err(|e| NodeError::Name {
        field,
        value: value.to_owned(),
        reason: format!("{e:?}"),
    })
}

fn topic_name<'c>(configured: &'c str, fallback: &'c str) -> (&'static str, &'c str) {
    if configured.is_empty() {
        ("record_topic", fallback)
    } else {
        ("topic", configured)
    }
}

impl Ros {
    fn new(cfg: &oon_config::RosConfig) -> Result<Self, NodeError> {
        let ctx = Context::with_options(ContextOptions::new().domain_id(cfg.domain_id as u16))
            .map_err(dds("participant"))?;
        let mut node = ctx
            .new_node(
                NodeName::new("/", &cfg.node_name).map_err(|e| NodeError::Name {
                    field: "node_name",
                    value: cfg.node_name.clone(),
                    reason: format!("{e:?}"),
                })?,
                NodeOptions::new().enable_rosout(true),
            )
            .map_err(dds("node"))?;
        // Sensor data as ROS 2 cameras publish it: best effort, the newest few.
        let sensor = QosProfile::subscription_default().history(History::KeepLast { depth: 5 });
        let reliable = QosProfile::publisher_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .history(History::KeepLast { depth: 10 });
        let latched = reliable
            .clone()
            .durability(Durability::TransientLocal)
            .history(History::KeepLast { depth: 1 });
        let ty = |pkg: &str, t: &str| MessageTypeName::new(pkg, t);
        let (f, rgb_topic) = topic_name(&cfg.rgb_topic, &cfg.record_rgb_topic);
        let rgb_topic = node
            .create_topic(&name(f, rgb_topic)?, ty("sensor_msgs", "Image"), &sensor)
            .map_err(dds(rgb_topic))?;
        let (f, depth_topic) = topic_name(&cfg.depth_topic, &cfg.record_depth_topic);
        let depth_topic = node
            .create_topic(&name(f, depth_topic)?, ty("sensor_msgs", "Image"), &sensor)
            .map_err(dds(depth_topic))?;
        let (f, info_topic) = topic_name(&cfg.camera_info_topic, &cfg.record_camera_info_topic);
        let info_topic = node
            .create_topic(
                &name(f, info_topic)?,
                ty("sensor_msgs", "CameraInfo"),
                &sensor,
            )
            .map_err(dds(info_topic))?;
        let tf_topic = node
            .create_topic(&name("tf", "/tf")?, ty("tf2_msgs", "TFMessage"), &sensor)
            .map_err(dds("/tf"))?;
        let tf_static_topic = node
            .create_topic(
                &name("tf", "/tf_static")?,
                ty("tf2_msgs", "TFMessage"),
                &latched,
            )
            .map_err(dds("/tf_static"))?;
        let map_topic = node
            .create_topic(
                &name("map_topic", &cfg.map_topic)?,
                ty("nav_msgs", "OccupancyGrid"),
                &latched,
            )
            .map_err(dds(cfg.map_topic.as_str()))?;
        let goal_topic = node
            .create_topic(
                &name("goal_topic", &cfg.goal_topic)?,
                ty("std_msgs", "String"),
                &reliable,
            )
            .map_err(dds(cfg.goal_topic.as_str()))?;
        let goal_image_topic = node
            .create_topic(
                &name("goal_image_topic", &cfg.goal_image_topic)?,
                ty("sensor_msgs", "Image"),
                &reliable,
            )
            .map_err(dds(cfg.goal_image_topic.as_str()))?;
        let goal_pose_topic = node
            .create_topic(
                &name("goal_pose_topic", &cfg.goal_pose_topic)?,
                ty("geometry_msgs", "PoseStamped"),
                &reliable,
            )
            .map_err(dds(cfg.goal_pose_topic.as_str()))?;
        let state_topic = node
            .create_topic(
                &name("state_topic", &cfg.state_topic)?,
                ty("std_msgs", "String"),
                &latched,
            )
            .map_err(dds(cfg.state_topic.as_str()))?;
        let markers_topic = node
            .create_topic(
                &name("markers_topic", &cfg.markers_topic)?,
                ty("visualization_msgs", "MarkerArray"),
                &latched,
            )
            .map_err(dds(cfg.markers_topic.as_str()))?;
        Ok(Self {
            rgb: node
                .create_subscription(&rgb_topic, None)
                .map_err(dds("colour subscription"))?,
            depth: node
                .create_subscription(&depth_topic, None)
                .map_err(dds("depth subscription"))?,
            info: node
                .create_subscription(&info_topic, None)
                .map_err(dds("camera info subscription"))?,
            tf: node
                .create_subscription(&tf_topic, None)
                .map_err(dds("/tf subscription"))?,
            tf_static: node
                .create_subscription(&tf_static_topic, None)
                .map_err(dds("/tf_static subscription"))?,
            map: node
                .create_subscription(&map_topic, None)
                .map_err(dds("map subscription"))?,
            goal: node
                .create_subscription(&goal_topic, None)
                .map_err(dds("goal subscription"))?,
            goal_image: node
                .create_subscription(&goal_image_topic, None)
                .map_err(dds("goal image subscription"))?,
            goal_pose: node
                .create_publisher(&goal_pose_topic, None)
                .map_err(dds("goal pose publisher"))?,
            state: node
                .create_publisher(&state_topic, None)
                .map_err(dds("state publisher"))?,
            markers: node
                .create_publisher(&markers_topic, None)
                .map_err(dds("markers publisher"))?,
            _node: node,
            _context: ctx,
        })
    }
}

/// Takes every message waiting on `sub`; one that does not decode is logged and counted.
fn drain<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<M>,
    topic: &str,
    malformed: &mut usize,
    mut each: impl FnMut(M),
) -> bool {
    let mut any = false;
    // Bounded: a flood on one topic does not starve the others.
    for _ in 0..64 {
        match sub.take() {
            Ok(Some((m, _))) => {
                any = true;
                each(m);
            }
            Ok(None) => break,
            Err(e) => {
                *malformed += 1;
                tracing::warn!(topic, error = ?e, "a message that does not decode was dropped");
                any = true;
            }
        }
    }
    any
}

fn now_stamp() -> msgs::Time {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    msgs::Time::from_nanos(t.as_nanos() as i64)
}

/// The goal a picture shows: the detector's box over the picture's centre (it was aimed at
/// the object; the best such), else the largest; the box just below it names what it rests
/// on. `None` when nothing is detected.
pub fn picture_goal(
    cfg: &Config,
    clip: Option<&dyn ImageEncoder>,
    detector: &dyn ObjectDetector,
    picture: &RgbImage,
) -> Result<Option<(String, Goal)>, String> {
    let view = RgbImageRef {
        width: picture.width,
        height: picture.height,
        pixels: &picture.pixels,
    };
    let boxes = detector.detect(view).map_err(|e| e.to_string())?;
    let (cx, cy) = (picture.width as f32 / 2.0, picture.height as f32 / 2.0);
    let inside = |b: &[f32; 4], x: f32, y: f32| b[0] <= x && x <= b[2] && b[1] <= y && y <= b[3];
    let area = |b: &[f32; 4]| (b[2] - b[0]).max(0.0) * (b[3] - b[1]).max(0.0);
    let Some(target) = boxes
        .iter()
        .filter(|d| inside(&d.box_px, cx, cy))
        .max_by(|a, b| a.score.total_cmp(&b.score))
        .or_else(|| {
            boxes
                .iter()
                .max_by(|a, b| area(&a.box_px).total_cmp(&area(&b.box_px)))
        })
    else {
        return Ok(None);
    };
    let b = target.box_px;
    let (w, h) = (picture.width, picture.height);
    let px = |v: f32, hi: u32| (v.max(0.0) as u32).min(hi.saturating_sub(1));
    let (u0, v0, u1, v1) = (px(b[0], w), px(b[1], h), px(b[2], w), px(b[3], h));
    let mask: Vec<u32> = (v0..=v1)
        .flat_map(|v| (u0..=u1).map(move |u| v * w + u))
        .collect();
    let pixels: Vec<[u8; 3]> = mask
        .iter()
        .filter_map(|&p| picture.pixels.get(p as usize).copied())
        .collect();
    let crop = oon_mapping::crop_rgb(w, h, &picture.pixels, &mask, cfg.mapping.crop_padding);
    let white = oon_nav::verify::frame_white(
        &picture.pixels,
        |p| {
            let (u, v) = (p as u32 % w, p as u32 / w);
            (u0..=u1).contains(&u) && (v0..=v1).contains(&v)
        },
        cfg.nav.colour_white_quantile,
    );
    let below = ((b[0] + b[2]) / 2.0, b[3] + 3.0);
    let resting_on = boxes
        .iter()
        .filter(|d| !std::ptr::eq(*d, target) && inside(&d.box_px, below.0, below.1))
        .max_by(|a, b| a.score.total_cmp(&b.score))
        .map(|d| d.class.clone());
    let clip = clip.and_then(|enc| match enc.encode_images(&[crop.view()]) {
        Ok(mut f) => f.pop(),
        Err(e) => {
            tracing::warn!(%e, "CLIP failed on the goal picture: its caption is used");
            None
        }
    });
    let input = match clip {
        Some(f) => GoalInput::ImageClip(f),
        None => GoalInput::ImageCaptions(vec![target.class.clone()]),
    };
    Ok(Some((
        format!("picture: {}", target.class),
        Goal {
            input,
            look: GoalLook::from_picture(&target.class, &pixels, white, crop),
            resting_on,
        },
    )))
}

/// A grid of unknown cells over the graph: nothing can be planned on it (goals wait for the
/// map), but observations adapt the graph.
fn unknown_grid(graph: &Crsg, cell_m: f32) -> OccupancyGrid {
    let (lo, hi) = graph.objects.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), o| {
            let b = o.bbox.aabb();
            (lo.min(b.min.truncate()), hi.max(b.max.truncate()))
        },
    );
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (Vec2::ZERO, Vec2::ONE)
    };
    OccupancyGrid::covering(lo, hi, 1.0, cell_m, CellState::Unknown)
}

/// Why [`Live::serve`] returned.
enum Served {
    /// A new map came while no goal ran: serve again on it with this graph.
    NewGrid(OccupancyGrid, Crsg),
    /// Told to stop (or out of time).
    Stopped(Crsg),
}

struct Live<'m, 'a> {
    cfg: Config,
    ros: Ros,
    models: &'m mut NodeModels<'a>,
    assembler: FrameAssembler,
    planning: PlanningGrid,
    markers: GraphMarkers,
    queue: VecDeque<GoalRequest>,
    pending_grid: Option<OccupancyGrid>,
    map_received: bool,
    frames: usize,
    skipped: usize,
    malformed: usize,
    results: Vec<GoalResult>,
    started: Instant,
    last_markers: Option<Instant>,
    last_state: Option<(Instant, State)>,
    markers_due: bool,
}

/// Runs the node until `stop` is set or `options.max_seconds` pass, then returns the graph
/// as it stands and what the run did.
pub fn run(
    cfg: &Config,
    options: RunOptions,
    models: &mut NodeModels<'_>,
    stop: &AtomicBool,
) -> Result<NodeSummary, NodeError> {
    let ros = Ros::new(&cfg.ros)?;
    tracing::info!(
        node = %cfg.ros.node_name,
        domain = cfg.ros.domain_id,
        objects = options.graph.objects.len(),
        "ROS 2 node up"
    );
    let mut live = Live {
        cfg: cfg.clone(),
        ros,
        assembler: FrameAssembler::new(&cfg.ros),
        planning: PlanningGrid::new(
            cfg.grid.cell_m,
            cfg.robot.radius_m,
            cfg.ros.occupied_threshold as i8,
        ),
        markers: GraphMarkers::new(world_frame(&cfg.ros)),
        models,
        queue: VecDeque::new(),
        pending_grid: None,
        map_received: false,
        frames: 0,
        skipped: 0,
        malformed: 0,
        results: Vec::new(),
        started: Instant::now(),
        last_markers: None,
        last_state: None,
        markers_due: true,
    };
    let mut grid = unknown_grid(&options.graph, cfg.grid.cell_m);
    let mut graph = options.graph.clone();
    let graph = loop {
        match live.serve(&grid, graph, &options, stop)? {
            Served::NewGrid(g, kept) => {
                grid = g;
                graph = kept;
            }
            Served::Stopped(kept) => break kept,
        }
    };
    Ok(NodeSummary {
        graph,
        frames: live.frames,
        skipped: live.skipped,
        malformed: live.malformed,
        results: live.results,
    })
}

impl Live<'_, '_> {
    fn now_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Takes what has arrived on every topic; true when anything did.
    fn receive(&mut self) -> bool {
        let mut any = false;
        let (ros, a, m) = (&self.ros, &mut self.assembler, &mut self.malformed);
        any |= drain(&ros.tf_static, "/tf_static", m, |t: msgs::TfMessage| {
            let ts: Vec<_> = t.transforms.into_iter().map(|t| t.into_bag()).collect();
            a.transforms(&ts, true);
        });
        any |= drain(&ros.tf, "/tf", m, |t: msgs::TfMessage| {
            let ts: Vec<_> = t.transforms.into_iter().map(|t| t.into_bag()).collect();
            a.transforms(&ts, false);
        });
        let mut bad_info = None;
        any |= drain(&ros.info, "camera_info", m, |i: msgs::CameraInfo| {
            if let Err(e) = a.camera_info(&i.into_bag()) {
                bad_info = Some(e);
            }
        });
        if let Some(e) = bad_info {
            *m += 1;
            tracing::warn!(error = %e, "a camera info message was dropped");
        }
        any |= drain(&ros.depth, "depth", m, |i: msgs::Image| {
            a.depth(i.into_bag())
        });
        any |= drain(&ros.rgb, "colour", m, |i: msgs::Image| {
            a.colour(i.into_bag())
        });
        let (planning, world) = (&self.planning, world_frame(&self.cfg.ros).to_owned());
        let mut grid = None;
        let mut bad = 0;
        any |= drain(&ros.map, "map", m, |g: msgs::OccupancyGrid| {
            if !g.header.frame_id.is_empty() && g.header.frame_id != world {
                bad += 1;
                tracing::warn!(frame = %g.header.frame_id, world = %world, "a map not in the world frame was dropped");
                return;
            }
            match planning.resample(&g) {
                Ok(grid_now) => grid = Some(grid_now),
                Err(e) => {
                    bad += 1;
                    tracing::warn!(error = %e, "a map that is not a grid was dropped");
                }
            }
        });
        *m += bad;
        if let Some(g) = grid {
            tracing::info!(
                width = g.width,
                height = g.height,
                free = g.count(CellState::Free),
                "map received"
            );
            self.pending_grid = Some(g);
            self.map_received = true;
        }
        let queue = &mut self.queue;
        any |= drain(&ros.goal, "goal", m, |s: String| {
            let s = s.trim().to_owned();
            if s.is_empty() {
                tracing::warn!("an empty goal was dropped");
            } else {
                tracing::info!(goal = %s, "goal received");
                queue.push_back(GoalRequest::Text(s));
            }
        });
        any |= drain(&ros.goal_image, "goal_image", m, |i: msgs::Image| {
            tracing::info!(width = i.width, height = i.height, "goal picture received");
            queue.push_back(GoalRequest::Picture(i.into_bag()));
        });
        any
    }

    fn publish_pose(&self, place: crate::live::Place) {
        let msg = msgs::PoseStamped {
            header: msgs::Header {
                stamp: now_stamp(),
                frame_id: world_frame(&self.cfg.ros).to_owned(),
            },
            pose: msgs::Pose {
                position: msgs::Vector3 {
                    x: f64::from(place.position_in_world.x),
                    y: f64::from(place.position_in_world.y),
                    z: 0.0,
                },
                orientation: msgs::Quaternion::from_yaw(f64::from(place.yaw)),
            },
        };
        if let Err(e) = self.ros.goal_pose.publish(msg) {
            tracing::warn!(error = ?e, "goal pose not sent");
        }
    }

    fn publish_markers(&mut self, graph: &Crsg, force: bool) {
        let period = Duration::from_secs_f64(self.cfg.ros.markers_period_s);
        let due = self.last_markers.is_none_or(|t| t.elapsed() >= period);
        if !(force || (due && self.markers_due)) {
            return;
        }
        let m = self.markers.render(graph, now_stamp());
        if let Err(e) = self.ros.markers.publish(m) {
            tracing::warn!(error = ?e, "markers not sent");
        }
        self.last_markers = Some(Instant::now());
        self.markers_due = false;
    }

    fn publish_state(&mut self, graph: &Crsg, search: Option<&Search>) {
        let visit = search.and_then(|s| {
            let (k, p) = s.places.current()?;
            let carrier = s.action.explored_carrier();
            Some(VisitState {
                action: match s.action {
                    Action::Explore(_) => "explore",
                    Action::Goto(_) => "goto",
                    Action::Stop => "approach",
                },
                carrier,
                carrier_caption: carrier
                    .and_then(|c| graph.object(c))
                    .map(|o| o.caption().to_owned()),
                place: k,
                places: s.places.all().len(),
                pose: [p.position_in_world.x, p.position_in_world.y, p.yaw],
            })
        });
        let state = State {
            node: self.cfg.ros.node_name.clone(),
            status: if search.is_some() {
                "searching"
            } else if !self.map_received {
                "waiting_for_map"
            } else {
                "idle"
            },
            frames: self.frames,
            skipped: self.skipped,
            malformed: self.malformed,
            map_received: self.map_received,
            graph: GraphCounts {
                rooms: graph.rooms.len(),
                carriers: graph.carriers().count(),
                objects: graph
                    .objects
                    .iter()
                    .filter(|o| o.layer == Layer::Object)
                    .count(),
                edges: graph.edge_count(),
            },
            goal: search.map(|s| s.label.clone()),
            queued_goals: self.queue.len(),
            visit,
            last_result: self.results.last().cloned(),
        };
        let period = Duration::from_secs_f64(self.cfg.ros.state_period_s);
        let send = match &self.last_state {
            Some((t, last)) => *last != state || t.elapsed() >= period,
            None => true,
        };
        if !send {
            return;
        }
        match serde_json::to_string(&state) {
            Ok(json) => {
                if let Err(e) = self.ros.state.publish(json) {
                    tracing::warn!(error = ?e, "state not sent");
                }
            }
            Err(e) => tracing::warn!(error = %e, "state not serialised"),
        }
        self.last_state = Some((Instant::now(), state));
    }

    /// Ends a goal: the result is kept and published.
    fn finish(&mut self, graph: &Crsg, search: Search, end: Option<GoalEnd>, reason: &str) {
        let found = end.as_ref().and_then(|e| e.found);
        let object = found.and_then(|id| graph.object(id));
        let result = GoalResult {
            goal: search.label,
            reason: reason.to_owned(),
            found,
            caption: object.map(|o| o.caption().to_owned()),
            position: object.map(|o| o.bbox.center.to_array()),
            actions: end.as_ref().map_or(search.actions_seen, |e| e.actions),
            explorations: end.as_ref().map_or(0, |e| e.explorations),
            poses_sent: search.poses_sent,
            poses_given_up: search.poses_given_up,
        };
        tracing::info!(goal = %result.goal, reason, found = ?result.found, caption = ?result.caption, "goal over");
        self.results.push(result);
        self.markers_due = true;
    }

    /// Asks the navigator for its next command at `pose`: a visit to carry out, or the end.
    fn step(
        &mut self,
        nav: &mut Navigator<'_>,
        mut search: Search,
        pose: RobotPose,
    ) -> Result<Option<Search>, NodeError> {
        let command = nav.handle(Event::Step(pose))?.ok_or(NavError::NoGoal)?;
        match command {
            Command::Finish(end) => {
                let reason = serde_json::to_value(end.reason)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default();
                self.finish(nav.graph(), search, Some(end), &reason);
                self.publish_markers(nav.graph(), true);
                Ok(None)
            }
            Command::Visit(v) => {
                search.places = Places::new(&self.cfg.ros, &v, pose, self.now_s());
                search.action = v.action;
                search.actions_seen += 1;
                if let Some((_, p)) = search.places.current() {
                    self.publish_pose(p);
                    search.poses_sent += 1;
                }
                tracing::info!(action = ?v.action, places = search.places.all().len(), "visit");
                Ok(Some(search))
            }
        }
    }

    fn start_goal(
        &mut self,
        nav: &mut Navigator<'_>,
        request: GoalRequest,
        pose: RobotPose,
    ) -> Result<Option<Search>, NodeError> {
        let (label, goal) = match request {
            GoalRequest::Text(text) => {
                let look = GoalLook::from_words(&text, &[]);
                (
                    text.clone(),
                    Goal {
                        input: GoalInput::Text(text),
                        look,
                        resting_on: None,
                    },
                )
            }
            GoalRequest::Picture(img) => {
                let picture = oon_rosbag::frames::colour_pixels(&img).map(|pixels| RgbImage {
                    width: img.width,
                    height: img.height,
                    pixels,
                });
                let made = picture.and_then(|p| {
                    picture_goal(&self.cfg, self.models.nav.image, self.models.detector, &p)
                });
                match made {
                    Ok(Some(g)) => g,
                    Ok(None) | Err(_) => {
                        let why = made.err().unwrap_or_else(|| "nothing detected".to_owned());
                        tracing::warn!(reason = %why, "goal picture not understood");
                        let search = Search {
                            label: "picture".to_owned(),
                            places: Places::new(&self.cfg.ros, &empty_visit(), pose, 0.0),
                            action: Action::Stop,
                            actions_seen: 0,
                            poses_sent: 0,
                            poses_given_up: 0,
                        };
                        self.finish(nav.graph(), search, None, "not_understood");
                        return Ok(None);
                    }
                }
            }
        };
        let search = Search {
            label: label.clone(),
            places: Places::new(&self.cfg.ros, &empty_visit(), pose, self.now_s()),
            action: Action::Stop,
            actions_seen: 0,
            poses_sent: 0,
            poses_given_up: 0,
        };
        match nav.handle(Event::Goal(goal)) {
            Ok(_) => {}
            Err(NavError::Lookup(e)) => {
                tracing::warn!(goal = %label, error = %e, "goal not understood");
                self.finish(nav.graph(), search, None, "not_understood");
                return Ok(None);
            }
            Err(e) => return Err(e.into()),
        }
        tracing::info!(goal = %label, "goal started");
        self.step(nav, search, pose)
    }

    fn serve(
        &mut self,
        grid: &OccupancyGrid,
        graph: Crsg,
        options: &RunOptions,
        stop: &AtomicBool,
    ) -> Result<Served, NodeError> {
        let nav_models = self.models.nav;
        let mut nav = Navigator::new(
            &self.cfg,
            options.method,
            nav_models,
            grid,
            graph,
            options.seed,
        );
        let planned = grid.count(CellState::Free) > 0;
        let mut search: Option<Search> = None;
        loop {
            let out_of_time = options.max_seconds.is_some_and(|s| self.now_s() >= s);
            if stop.load(Ordering::Relaxed) || out_of_time {
                if let Some(s) = search.take() {
                    self.finish(nav.graph(), s, None, "stopped");
                }
                self.publish_state(nav.graph(), None);
                return Ok(Served::Stopped(nav.graph().clone()));
            }
            let mut busy = self.receive();
            if search.is_none()
                && let Some(g) = self.pending_grid.take()
            {
                return Ok(Served::NewGrid(g, nav.graph().clone()));
            }
            if let Some(made) = self.assembler.assemble() {
                busy = true;
                match made {
                    Assembled::Frame(frame) => {
                        let index = self.frames + self.skipped;
                        let started = Instant::now();
                        match self.models.segmenter.segment(index, &frame) {
                            Ok(dets) => {
                                let detections = dets.len();
                                nav.handle(Event::Observation(Observation::new(frame, dets)))?;
                                self.frames += 1;
                                tracing::debug!(
                                    frame = self.frames,
                                    detections,
                                    ms = started.elapsed().as_millis() as u64,
                                    "frame mapped"
                                );
                                self.markers_due = true;
                            }
                            Err(e) => {
                                self.skipped += 1;
                                tracing::warn!(error = %e, "frame not segmented: skipped");
                            }
                        }
                    }
                    Assembled::Skipped { stamp_ns, reason } => {
                        self.skipped += 1;
                        tracing::warn!(stamp_ns, %reason, "frame skipped");
                    }
                }
            }
            let pose = self.assembler.robot_pose();
            match (search.take(), pose) {
                (Some(mut s), Some(pose)) => {
                    if !self.queue.is_empty() {
                        // A newer goal replaces the one running.
                        self.finish(nav.graph(), s, None, "preempted");
                    } else {
                        let before = s.places.timed_out;
                        match s.places.update(pose, self.now_s()) {
                            PlaceProgress::Going(_) => search = Some(s),
                            PlaceProgress::Next(_) => {
                                s.poses_given_up += s.places.timed_out - before;
                                if let Some((_, p)) = s.places.current() {
                                    self.publish_pose(p);
                                    s.poses_sent += 1;
                                }
                                search = Some(s);
                            }
                            PlaceProgress::Done => {
                                s.poses_given_up += s.places.timed_out - before;
                                busy = true;
                                search = self.step(&mut nav, s, pose)?;
                            }
                        }
                    }
                }
                (s, _) => search = s,
            }
            if search.is_none()
                && planned
                && let Some(pose) = pose
                && let Some(request) = self.queue.pop_front()
            {
                busy = true;
                search = self.start_goal(&mut nav, request, pose)?;
                self.publish_markers(nav.graph(), true);
            }
            self.publish_markers(nav.graph(), false);
            self.publish_state(nav.graph(), search.as_ref());
            if !busy {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

fn empty_visit() -> oon_nav::Visit {
    oon_nav::Visit {
        path_in_world: Vec::new(),
        look_steps: 0,
        look_at_in_world: Vec::new(),
        action: Action::Stop,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use oon_core::{BoxDetection, DetectorError};

    /// A test double: the same boxes whatever the picture.
    struct FakeFixedDetector(Vec<BoxDetection>);

    impl ObjectDetector for FakeFixedDetector {
        fn detect(&self, _: RgbImageRef<'_>) -> Result<Vec<BoxDetection>, DetectorError> {
            Ok(self.0.clone())
        }
    }

    fn boxed(class: &str, score: f32, box_px: [f32; 4]) -> BoxDetection {
        BoxDetection {
            class: class.to_owned(),
            score,
            box_px,
        }
    }

    /// 40 × 30: grey, a red block over the centre.
    fn picture() -> RgbImage {
        let (w, h) = (40u32, 30u32);
        let pixels = (0..w * h)
            .map(|p| {
                let (u, v) = (p % w, p / w);
                if (12..28).contains(&u) && (8..20).contains(&v) {
                    [200, 30, 30]
                } else {
                    [128, 128, 128]
                }
            })
            .collect();
        RgbImage {
            width: w,
            height: h,
            pixels,
        }
    }

    #[test]
    fn a_picture_goal_is_the_box_over_the_centre_resting_on_the_box_below_it() {
        let cfg = Config::default();
        let detector = FakeFixedDetector(vec![
            boxed("chair", 0.9, [0.0, 0.0, 8.0, 29.0]),
            boxed("dining table", 0.8, [0.0, 20.0, 39.0, 29.0]),
            boxed("mug", 0.6, [12.0, 8.0, 27.0, 19.0]),
        ]);
        let (label, goal) = picture_goal(&cfg, None, &detector, &picture())
            .expect("no error")
            .expect("a goal");
        assert_eq!(label, "picture: mug");
        assert_eq!(goal.resting_on.as_deref(), Some("dining table"));
        match goal.input {
            GoalInput::ImageCaptions(c) => assert_eq!(c, vec!["mug".to_owned()]),
            other => panic!("without CLIP the goal is its caption, not {other:?}"),
        }
    }

    #[test]
    fn off_centre_the_largest_box_is_the_goal_and_nothing_detected_is_none() {
        let cfg = Config::default();
        let detector = FakeFixedDetector(vec![
            boxed("book", 0.9, [0.0, 0.0, 5.0, 5.0]),
            boxed("vase", 0.4, [25.0, 0.0, 39.0, 12.0]),
        ]);
        let (label, goal) = picture_goal(&cfg, None, &detector, &picture())
            .expect("no error")
            .expect("a goal");
        assert_eq!(label, "picture: vase");
        assert_eq!(goal.resting_on, None);
        let none =
            picture_goal(&cfg, None, &FakeFixedDetector(Vec::new()), &picture()).expect("no error");
        assert!(none.is_none());
    }
}
