//! The episode loop: a [`Navigator`] driven by explicit [`Event`]s.
//!
//! Whoever drives the robot (the simulator's runner, a real robot's node) sends a
//! [`Event::Goal`], then [`Event::Step`] with the robot's pose; the navigator answers with a
//! [`Command`] — visit a place (follow a path, then look around) or the goal is over. While
//! the robot carries a visit out, every frame it takes comes back as an
//! [`Event::Observation`]; then the next `Step`. [`run_goal`] is that loop over a [`Robot`].
//!
//! Each observation is fused on its own ([`oon_mapping::Fusion::observe`]) and adapts the
//! graph ([`oon_crsg::Adapter`]) — on the way, not only at goals — and is folded into the
//! step's outcome ([`StepJudge`]); at the next `Step` the outcome is verified (σ2), the MDP
//! moves on (Eq. 7–8) and the policy decides (Eq. 6). The graph persists across goals.
//! Every decision and outcome is a [`TraceRecord`].

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use glam::{Vec2, Vec3};
use oon_config::Config;
use oon_core::{Commonsense, EmbedError, ImageEncoder, TextEncoder};
use oon_crsg::{Adapter, CameraView, Crsg, ObjectNode};
use oon_geom::plan::FieldCache;
use oon_geom::{Cell, OccupancyGrid};
use oon_mapping::{FeaturedDetection, Fusion, Mapper, RgbdFrame};

use crate::derivation::{DerivationCache, DerivedView};
use crate::inspect::Inspection;
use crate::observe::StepJudge;
use crate::picker::{CommonsensePicker, NearestPicker, RandomPicker};
use crate::place::GoalPlace;
use crate::planner::GridPlanner;
use crate::policy::StepOutcome;
use crate::policy::{Action, Candidate, CarrierPicker, Decision, MdpState, Policy, Reason};
use crate::robot::{Observation, Robot, RobotPose};
use crate::target::{
    GoalInput, GoalWords, OthersOfKind, Target, TargetLookup, is_relational, strip_article,
};
use crate::verify::{ColourCheck, GoalLook, ImageCheck, SeenView, Verification};

use crate::method::Method;
use crate::protocol::{Command, EndReason, Event, Goal, GoalEnd, Visit};
use crate::trace::{ActionKind, TraceAction, TraceCandidate, TraceRecord};

/// What can stop the navigator.
#[derive(Debug, thiserror::Error)]
pub enum NavError {
    /// The text encoder failed.
    #[error(transparent)]
    Embed(#[from] EmbedError),
    /// The goal could not be looked up.
    #[error(transparent)]
    Lookup(#[from] oon_crsg::CrsgError),
    /// A `Step` or `Observation` came with no goal.
    #[error("no goal: send Event::Goal first")]
    NoGoal,
    /// The oracle needs the ground truth.
    #[error("the oracle needs the true target: the simulator's runner runs it")]
    Oracle,
}

/// The models and backends a navigator (and every run of the benchmark) uses.
#[derive(Clone, Copy)]
pub struct Models<'a> {
    /// SBERT (wrap it in a cache: captions repeat).
    pub text: &'a dyn TextEncoder,
    /// CLIP, when configured: image goals are then looked up by CLIP.
    pub image: Option<&'a dyn ImageEncoder>,
    /// Rule 3's backend.
    pub commonsense: &'a dyn Commonsense,
    /// The image check of verification; `None`: the offline [`ColourCheck`] of `[nav]`.
    pub image_check: Option<&'a dyn ImageCheck>,
}

struct GoalRun {
    index: usize,
    target: Target,
    look: GoalLook,
    /// What the commonsense backend is asked about.
    ask: String,
    state: MdpState,
    pending: Option<Action>,
    final_approach: bool,
    /// The goal asks for any object of a category ("a mug").
    any_of_category: bool,
    /// Objects of a category goal's kind found with no free cell within reach: never
    /// accepted again this goal.
    out_of_reach: BTreeSet<u32>,
    outcome: StepOutcome,
    /// The objects seen on carriers this goal (this visit, for a method that does not adapt).
    checked: BTreeSet<u32>,
    /// How much of each carrier this goal's frames have seen.
    inspection: Inspection,
    /// Explore visits per carrier this goal.
    visits: BTreeMap<u32, usize>,
    /// The second look at the carriers not fully seen has begun ([`oon_config::NavConfig::second_look`]).
    second_look: bool,
    /// The carriers at a relational goal's place, searched first
    /// ([`oon_config::NavConfig::place_first`]).
    place: BTreeSet<u32>,
    /// What the goal says, for the text check of verification.
    words: GoalWords,
    /// For a relational goal, the other objects of its kind, where the scan saw them.
    others: OthersOfKind,
    /// Each object of `checked`'s best view (the frame and the object's pixels in it), for
    /// the image check when a visit ends.
    best_views: BTreeMap<u32, (RgbdFrame, Vec<u32>)>,
    observations: usize,
    added: Vec<(u32, u32)>,
    removed: Vec<(u32, u32)>,
    actions: usize,
    explorations: usize,
    /// Actions counted against `max_actions`: visits, but one for consecutive visits to the
    /// same carrier (one Explore from several standpoints).
    budget_spent: usize,
    last_action: Option<Action>,
}

/// The online navigator: graph, MDP and adaptation.
pub struct Navigator<'a> {
    cfg: Config,
    method: Method,
    models: Models<'a>,
    grid: &'a OccupancyGrid,
    mapper: Mapper<'a>,
    adapter: Adapter,
    judge: StepJudge,
    /// The offline image check, used when [`Models::image_check`] is `None`.
    colour_check: ColourCheck,
    policy: Policy,
    graph: Crsg,
    scanned: Crsg,
    /// For a method that does not adapt ([`Method::adapts`]): the scan's graph with the
    /// current visit's frames matched into it, to verify what the explored carrier holds
    /// (made afresh at every visit; the navigator's graph stays the scan's).
    visit_view: Option<Crsg>,
    /// The view of the visit before the current one, kept for
    /// [`Navigator::concluded_graph`].
    concluded_view: Option<Crsg>,
    /// This goal's detections too small to be objects alone, pooled over its visits' frames
    /// (over one visit's, without [`oon_config::NavConfig::pool_over_goal`]).
    visit_pool: Fusion,
    /// The objects the last observation's detections completed in [`Self::visit_pool`].
    last_pooled: Vec<ObjectNode>,
    floor_z: f32,
    seed: u64,
    goals: usize,
    run: Option<GoalRun>,
    trace: Vec<TraceRecord>,
    skipped_frames: usize,
    /// Geodesic fields shared with other navigators on the same grid, if given.
    fields: Option<&'a FieldCache<'a>>,
    /// Derived views shared with other navigators of the same settings and models, if given
    /// one that serves these.
    derivations: Option<&'a DerivationCache<'a>>,
    /// What was derived from the last observation.
    last_derived: Option<Arc<DerivedView>>,
}

/// The floor height of a graph: the median bottom of its carriers (furniture stands on the
/// floor), or the lowest object bottom when it has no carriers (0 for an empty graph).
pub fn floor_of(graph: &Crsg) -> f32 {
    let mut bottoms: Vec<f32> = graph.carriers().map(|c| c.bbox.z_interval().0).collect();
    if bottoms.is_empty() {
        return graph
            .objects
            .iter()
            .map(|o| o.bbox.z_interval().0)
            .reduce(f32::min)
            .unwrap_or(0.0);
    }
    bottoms.sort_by(f32::total_cmp);
    bottoms[bottoms.len() / 2]
}

impl<'a> Navigator<'a> {
    /// A navigator over `graph` (as scanned), planning on `grid` (free cells already
    /// inflated by the robot's radius), running `method`; `seed` seeds every random choice.
    pub fn new(
        cfg: &Config,
        method: Method,
        models: Models<'a>,
        grid: &'a OccupancyGrid,
        graph: Crsg,
        seed: u64,
    ) -> Self {
        let mut mapper = Mapper::new(&cfg.mapping, models.text);
        if let Some(image) = models.image {
            mapper = mapper.with_image_encoder(image);
        }
        Self {
            cfg: cfg.clone(),
            method,
            models,
            grid,
            mapper,
            adapter: Adapter::new(&cfg.crsg),
            judge: StepJudge::new(&cfg.nav),
            colour_check: ColourCheck::new(&cfg.nav),
            policy: Policy::new(&cfg.nav),
            floor_z: floor_of(&graph),
            scanned: graph.clone(),
            visit_view: None,
            concluded_view: None,
            visit_pool: Fusion::new(&cfg.mapping),
            last_pooled: Vec::new(),
            graph,
            seed,
            goals: 0,
            run: None,
            trace: Vec::new(),
            skipped_frames: 0,
            derivations: None,
            last_derived: None,
            fields: None,
        }
    }

    /// Plans with the geodesic fields of `fields` (when it caches this navigator's grid),
    /// shared with other navigators, instead of computing each itself.
    pub fn with_field_cache(mut self, fields: &'a FieldCache<'a>) -> Self {
        self.fields = Some(fields);
        self
    }

    /// Shares what it derives from observations (features, one-frame fusion) through
    /// `cache` with the other navigators given it, when the cache was made for this one's
    /// settings and models ([`DerivationCache::serves`]); else derives alone.
    pub fn with_derivation_cache(mut self, cache: &'a DerivationCache<'a>) -> Self {
        if cache.serves(&self.cfg, &self.models) {
            self.derivations = Some(cache);
        } else {
            tracing::warn!("a derivation cache made for other settings or models is not used");
        }
        self
    }

    /// The graph as it is now.
    pub fn graph(&self) -> &Crsg {
        &self.graph
    }

    /// Takes the trace records written since the last call.
    pub fn take_trace(&mut self) -> Vec<TraceRecord> {
        std::mem::take(&mut self.trace)
    }

    /// The objects one-frame fusion made of the last observation (each with the
    /// ground-truth `source_id` its detection carried, for evaluation: what fusion kept of
    /// each detection); none when it was skipped.
    pub fn last_fused(&self) -> &[ObjectNode] {
        self.last_derived
            .as_ref()
            .map_or(&[], |d| d.nodes.as_slice())
    }

    /// The objects the last observation completed by pooling small detections over the
    /// visit (a pen seen in several frames; each with its detections' `source_id`, for
    /// evaluation), beside what one-frame fusion made of it ([`Self::last_fused`]).
    pub fn last_pooled(&self) -> &[ObjectNode] {
        &self.last_pooled
    }

    /// Frames that could not be fused (wrong size, masks outside the image) and were skipped.
    pub fn skipped_frames(&self) -> usize {
        self.skipped_frames
    }

    /// Handles one event; a `Step` always gets a command.
    pub fn handle(&mut self, event: Event) -> Result<Option<Command>, NavError> {
        match event {
            Event::Goal(goal) => self.start(goal).map(|()| None),
            Event::Observation(obs) => self.observe(obs).map(|()| None),
            Event::Step(pose) => self.step(pose).map(Some),
        }
    }

    /// An empty pool of small detections: kept for the whole goal
    /// ([`oon_config::NavConfig::pool_over_goal`]), or for one visit.
    fn new_pool(&self) -> Fusion {
        let pool = Fusion::new(&self.cfg.mapping);
        if self.cfg.nav.pool_over_goal {
            pool.keeping_fragments()
        } else {
            pool
        }
    }

    fn start(&mut self, goal: Goal) -> Result<(), NavError> {
        if self.method == Method::Oracle {
            return Err(NavError::Oracle);
        }
        if self.method == Method::ResetEachGoal {
            self.graph = self.scanned.clone();
        }
        self.visit_view = None;
        self.concluded_view = None;
        self.visit_pool = self.new_pool();
        let lookup = TargetLookup::new(
            &self.graph,
            self.models.text,
            &self.cfg.query,
            self.cfg.nav.target_min_score,
        );
        let mut target = lookup.find(&goal.input)?;
        // A relational goal names its target by where the scan saw it ("the book on the side
        // table", since moved): it is looked up in the scan's graph, and is that node now if
        // the graph still holds it.
        // An image goal's picture was taken at the scan too: what it shows the object resting
        // on names it the same way ("the black pillow on the bed").
        let relation = match &goal.input {
            GoalInput::Text(_) => Some(goal.input.clone())
                .filter(|g| is_relational(g, &self.cfg.query.relation_words)),
            GoalInput::ImageClip(_) | GoalInput::ImageCaptions(_) => goal
                .resting_on
                .as_deref()
                .filter(|_| !goal.look.description.is_empty())
                .map(|on| {
                    GoalInput::Text(format!(
                        "the {} on the {}",
                        strip_article(&goal.look.description),
                        strip_article(on)
                    ))
                })
                .filter(|g| is_relational(g, &self.cfg.query.relation_words)),
        };
        let words = GoalWords::new(
            &goal.input,
            &goal.look.description,
            self.models.text,
            &self.cfg.query.relation_words,
        )?;
        let mut remembered = None;
        if let Some(relation) = &relation {
            let memory = TargetLookup::new(
                &self.scanned,
                self.models.text,
                &self.cfg.query,
                self.cfg.nav.target_min_score,
            )
            .find(relation)?;
            // A text goal's scan node is the one of the goal's kind the scan saw at the goal's
            // place, not a best match of another kind or at another place. (An image goal's
            // picture shows its target: its resting place only ranks the scan's matches.)
            let at_place =
                self.cfg.nav.relational_target_at_place && matches!(goal.input, GoalInput::Text(_));
            let node = if at_place {
                let ranked: Vec<u32> = memory.hits.iter().map(|h| h.object_id).collect();
                crate::target::relational_node(
                    relation,
                    &words,
                    &ranked,
                    &self.scanned,
                    self.models.text,
                    &self.cfg.query,
                    &self.cfg.nav,
                    self.cfg.crsg.carrier_top_captions,
                )?
            } else {
                memory.object_id
            };
            match node.and_then(|id| self.scanned.object(id)) {
                Some(o) => {
                    match self.graph.object(o.id) {
                        Some(now) => {
                            target.object_id = Some(o.id);
                            target.reference = now.text_feature.clone();
                        }
                        None => {
                            target.object_id = None;
                            target.reference = o.text_feature.clone();
                            remembered = Some(o);
                        }
                    }
                    target.hits = memory.hits;
                }
                // The scan saw nothing of the kind there: no node is the target, and the
                // goal's own object words stand for it.
                None if at_place => {
                    if let GoalInput::Text(t) = relation {
                        let object =
                            crate::target::object_phrase(t, &self.cfg.query.relation_words);
                        target.object_id = None;
                        target.reference = self.models.text.encode(&object)?;
                        target.hits = memory.hits;
                    }
                }
                None => {}
            }
        }
        // `O_target` of a plain text goal is of the kind the goal names ("the pink cd" is no
        // pink pepper shaker, however close the colour brings them): such a node is neither
        // gone to nor asked about, and the goal's own words stand for the target. (A
        // relational goal's node is named by its place as well, which outweighs a caption
        // the scan got wrong.)
        if let GoalInput::Text(t) = &goal.input
            && self.cfg.nav.target_of_kind
            && relation.is_none()
            && crate::target::category_of(t).is_none()
            && let Some(o) = target.object_id.and_then(|id| self.graph.object(id))
            && words.kind_similarity(o, self.models.text, self.cfg.crsg.carrier_top_captions)?
                <= self.cfg.nav.success_score
        {
            tracing::debug!(goal = %t, caption = o.caption(), "O_target not of the goal's kind");
            target.object_id = None;
            let object = crate::target::object_phrase(t, &self.cfg.query.relation_words);
            target.reference = self.models.text.encode(&object)?;
        }
        let sigma1 = self.cfg.nav.candidate_similarity;
        let candidates = match self.method {
            m if !m.uses_candidates() => Vec::new(),
            Method::NearestUnexplored => lookup
                .candidates(&target, sigma1)
                .into_iter()
                .filter(|c| Some(c.object) == target.object_id)
                .collect(),
            _ => lookup.candidates(&target, sigma1),
        };
        let target_node = target
            .object_id
            .and_then(|id| self.graph.object(id))
            .or(remembered);
        let target_caption = target_node.map(|o| o.caption().to_owned());
        // "a mug": any mug will do, so the looks of the one ranked first are not the goal's.
        let any_of_category = match &goal.input {
            GoalInput::Text(t) => crate::target::category_of(t).is_some(),
            _ => false,
        };
        let mut look = goal.look;
        if look.colour_rgb.is_none()
            && !any_of_category
            && let Some(o) = target_node
        {
            look = borrowed_look(look, o, self.cfg.crsg.carrier_top_captions);
        }
        let ask = target_caption
            .clone()
            .filter(|_| !any_of_category)
            .unwrap_or_else(|| look.description.clone());
        let others = OthersOfKind::new(
            relation.as_ref().unwrap_or(&goal.input),
            &words,
            target_node.map(|o| (o.id, o.bbox.center)),
            &self.scanned,
            self.models.text,
            &self.cfg.query,
            &self.cfg.nav,
            self.cfg.crsg.carrier_top_captions,
        )?;
        // Another object of the kind still where the scan saw it is not the target.
        let candidates: Vec<_> = candidates
            .into_iter()
            .filter(|c| !others.rules_out(&self.graph, c.object, target.object_id))
            .collect();
        let place = match &relation {
            Some(GoalInput::Text(t)) if self.cfg.nav.place_first => GoalPlace::new(
                t,
                &self.graph,
                self.models.text,
                &self.cfg.query,
                self.cfg.nav.relation_margin,
                self.cfg.crsg.carrier_top_captions,
            )?
            .carriers(&self.graph),
            _ => BTreeSet::new(),
        };
        let carriers: Vec<u32> = self.graph.carriers().map(|c| c.id).collect();
        let state = MdpState::initial(Vec2::ZERO, carriers.iter().copied(), candidates);
        let index = self.goals;
        self.goals += 1;
        self.trace.push(TraceRecord::Goal {
            goal: index,
            description: look.description.clone(),
            lookup: target.path,
            target: target.object_id,
            target_caption,
            hits: target.hits.iter().take(3).cloned().collect(),
            carriers: state.unexplored.len(),
            candidates: state.candidates.iter().map(|c| c.object).collect(),
            others: others.others.iter().map(|o| o.0).collect(),
            place: place.iter().copied().collect(),
            method: self.method,
        });
        self.run = Some(GoalRun {
            index,
            target,
            look,
            ask,
            state,
            pending: None,
            final_approach: false,
            any_of_category,
            out_of_reach: BTreeSet::new(),
            outcome: StepOutcome::default(),
            checked: BTreeSet::new(),
            place,
            words,
            others,
            inspection: Inspection::new(&self.cfg.nav),
            visits: BTreeMap::new(),
            second_look: false,
            best_views: BTreeMap::new(),
            observations: 0,
            added: Vec::new(),
            removed: Vec::new(),
            actions: 0,
            explorations: 0,
            budget_spent: 0,
            last_action: None,
        });
        Ok(())
    }

    /// Featurises `obs` and fuses it on its own, as graph nodes; `None` when fusion refuses
    /// the frame.
    fn derive(&self, obs: &Observation) -> Result<Option<DerivedView>, NavError> {
        // Only captioned detections can be featurised: keep their indices.
        let (captioned, kept): (Vec<usize>, Vec<_>) = obs
            .detections
            .iter()
            .enumerate()
            .filter(|(_, d)| !d.captions.is_empty())
            .map(|(i, d)| (i, d.clone()))
            .unzip();
        let detections: Vec<FeaturedDetection> = self.mapper.featurize(&obs.frame, kept)?;
        let seen = match Fusion::observe(&self.cfg.mapping, &obs.frame, &detections) {
            Ok(s) => s,
            Err(e) => {
                tracing::warn!(%e, "observation skipped");
                return Ok(None);
            }
        };
        let (origins, nodes): (Vec<usize>, Vec<ObjectNode>) = seen
            .iter()
            .map(|(i, m)| {
                let node = ObjectNode::from_map_object(m, self.cfg.crsg.graph_voxel_m);
                (captioned[*i], node)
            })
            .unzip();
        let made: BTreeSet<usize> = seen.iter().map(|(i, _)| *i).collect();
        let (unfused_origins, unfused) = detections
            .into_iter()
            .enumerate()
            .filter(|(i, _)| !made.contains(i))
            .map(|(i, d)| (captioned[i], d))
            .unzip();
        Ok(Some(DerivedView {
            time_s: obs.frame.time_s,
            origins,
            nodes,
            unfused,
            unfused_origins,
        }))
    }

    fn observe(&mut self, obs: Observation) -> Result<(), NavError> {
        self.last_pooled.clear();
        // Only a cache that serves this navigator is kept (`with_derivation_cache`).
        let slot = self.derivations.map(|c| c.slot(&obs));
        let derived: Arc<DerivedView> = match slot.as_ref().and_then(|s| s.get()) {
            Some(d) => d.clone(),
            None => {
                let Some(d) = self.derive(&obs)? else {
                    self.skipped_frames += 1;
                    self.last_derived = None;
                    return Ok(());
                };
                // The first navigator to derive it shares what it derived.
                match &slot {
                    Some(slot) => slot.get_or_init(|| Arc::new(d)).clone(),
                    None => Arc::new(d),
                }
            }
        };
        self.last_derived = Some(derived.clone());
        // Made at another moment: only the time the objects were last seen differs.
        let retimed: Vec<ObjectNode>;
        let nodes: &[ObjectNode] = if derived.time_s == obs.frame.time_s {
            &derived.nodes
        } else {
            retimed = derived
                .nodes
                .iter()
                .map(|n| ObjectNode {
                    last_seen_s: obs.frame.time_s,
                    ..n.clone()
                })
                .collect();
            &retimed
        };
        // Evidence over a goal: detections too small to be objects in one frame (a pen)
        // are pooled over the goal's frames (every visit's), and join this frame's objects
        // once they are as much evidence as one big enough alone.
        let pooled = self.visit_pool.pool(&obs.frame, &derived.unfused);
        // The observation's detection of each node: the frame's own, then the pooled ones'.
        let origins: Vec<usize> = derived
            .origins
            .iter()
            .copied()
            .chain(pooled.iter().map(|(k, _)| derived.unfused_origins[*k]))
            .collect();
        self.last_pooled = pooled
            .iter()
            .map(|(_, m)| ObjectNode {
                last_seen_s: obs.frame.time_s,
                ..ObjectNode::from_map_object(m, self.cfg.crsg.graph_voxel_m)
            })
            .collect();
        let with_pooled: Vec<ObjectNode>;
        let nodes: &[ObjectNode] = if pooled.is_empty() {
            nodes
        } else {
            let mut all = nodes.to_vec();
            all.extend(self.last_pooled.iter().cloned());
            with_pooled = all;
            &with_pooled
        };
        let view = CameraView {
            intrinsics: obs.frame.intrinsics,
            world_from_camera: obs.frame.world_from_camera,
            depth_m: &obs.frame.depth_m,
        };
        let adapts = self.method.adapts();
        let seen_in = if adapts {
            &mut self.graph
        } else {
            // Matched into this visit's view of the scan's graph, never into the graph.
            self.visit_view.get_or_insert_with(|| self.graph.clone())
        };
        let report = self.adapter.adapt(seen_in, nodes, &view, self.floor_z);
        let seen_in: &Crsg = seen_in;
        let Some(run) = self.run.as_mut() else {
            return Ok(());
        };
        run.inspection.observe(seen_in, &view);
        run.observations += 1;
        if adapts {
            run.added.extend_from_slice(&report.added);
            run.removed.extend_from_slice(&report.removed);
            // Furniture the graph just learned is a carrier still to explore.
            run.state
                .unexplored
                .extend(report.added_carriers.iter().copied());
        }
        let camera = obs.frame.world_from_camera.translation.truncate();
        self.judge.observe(
            seen_in,
            &report,
            &run.state,
            &run.target,
            camera,
            &mut run.outcome,
        );
        // Another object of the kind at its scan place is no candidate.
        let (others, target_id) = (&run.others, run.target.object_id);
        run.outcome
            .seen
            .retain(|k| !others.rules_out(seen_in, k.object, target_id));
        if !self.method.uses_candidates() {
            run.outcome.seen.clear();
        }
        if !adapts {
            // No adaptation: candidates are the scan's, none appear and none are gone.
            run.outcome.seen.clear();
            run.outcome.gone.clear();
        }
        // Each object seen is checked once, at the visit's end, on its best view: the frame
        // that showed most of it (nearest, least hidden), where colours and shapes are
        // clearest; a glimpse from afar does not drag an average down.
        let wants_image = crate::method::verification_of(self.method) != Verification::TextOnly;
        for &(i, id) in &report.seen {
            run.checked.insert(id);
            if !wants_image {
                continue;
            }
            let mask = &obs.detections[origins[i]].mask;
            let better = run
                .best_views
                .get(&id)
                .is_none_or(|(_, best)| mask.len() > best.len());
            if better {
                run.best_views.insert(id, (obs.frame.clone(), mask.clone()));
            }
        }
        Ok(())
    }

    /// Ends the goal `run` (the navigator has no goal afterwards).
    fn end(&mut self, run: GoalRun, found: Option<u32>, reason: EndReason) -> Command {
        let end = GoalEnd {
            found,
            reason,
            actions: run.actions,
            explorations: run.explorations,
            lookup: run.target.path,
        };
        self.trace.push(TraceRecord::End(end.clone()));
        Command::Finish(end)
    }

    fn step(&mut self, pose: RobotPose) -> Result<Command, NavError> {
        let Some(mut run) = self.run.take() else {
            return Err(NavError::NoGoal);
        };
        run.state.robot_in_world = pose.position_in_world;
        if run.final_approach {
            let found = run.state.found;
            return Ok(self.end(run, found, EndReason::Found));
        }
        if let Some(action) = run.pending.take() {
            self.conclude(&mut run, action, pose.position_in_world)?;
        }
        let Some(from) = snap(self.grid, pose.position_in_world) else {
            return Ok(self.end(run, None, EndReason::OffGrid));
        };
        let planner = GridPlanner::with_fields(
            self.grid,
            &self.graph,
            from,
            self.cfg.nav.reach_m,
            self.fields,
        );
        let Some(planner) = planner else {
            return Ok(self.end(run, None, EndReason::OffGrid));
        };
        run.state.robot_in_world = from;
        if let Some(found) = run.state.found {
            // Found on the explored carrier: go up to it — to the nearest free cell within
            // reach of its centre as well as of its box (the box is perception's and may be
            // too big: a cell within reach of the box can stand beyond the success radius of
            // the object itself) — unless already there (for a method that does not adapt,
            // the object is in the visit's view of the graph).
            let centre = self
                .seen_graph()
                .object(found)
                .map(|o| o.bbox.center.truncate());
            // `path_near` falls back to the plain approach when no cell is near the centre;
            // with no cell within reach, the robot goes as close as it can. (The path, and
            // whether it ends within reach.)
            let approach = |p: &GridPlanner<'_>| {
                match centre {
                    Some(c) => p.path_near(found, c),
                    None => p.path_to(found),
                }
                .map(|path| (path, true))
                .or_else(|| {
                    p.path_closest(found, CLOSEST_WITHIN_M)
                        .map(|path| (path, false))
                })
            };
            let (path, within_reach) = match &self.visit_view {
                Some(view) => GridPlanner::with_fields(
                    self.grid,
                    view,
                    from,
                    self.cfg.nav.reach_m,
                    self.fields,
                )
                .and_then(|p| approach(&p)),
                None => approach(&planner),
            }
            .unwrap_or_default();
            if within_reach || !run.any_of_category {
                let length: f32 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
                if length <= self.grid.cell_m {
                    return Ok(self.end(run, Some(found), EndReason::Found));
                }
                run.final_approach = true;
                self.run = Some(run);
                return Ok(Command::Visit(Visit {
                    path_in_world: path,
                    look_steps: 0,
                    look_at_in_world: Vec::new(),
                    action: Action::Stop,
                }));
            }
            // "A book": any book will do, so one that no free cell is within reach of (in the
            // middle of a bed) is not stopped short of while others of its kind may be
            // reachable; it is never accepted again this goal.
            run.out_of_reach.insert(found);
            run.state.found = None;
            run.state.candidates.retain(|c| c.object != found);
        }
        let (decision, picker_name, picker_failure) = loop {
            let made = self.decide(&run, &planner);
            // Nothing left (or nothing reachable) and the target not found: before giving up,
            // a second look at each carrier not fully seen (from the side still unseen),
            // once a goal.
            if matches!(made.0.action, Action::Stop)
                && made.0.reason != Reason::Found
                && self.cfg.nav.second_look
                && !run.second_look
            {
                run.second_look = true;
                let again: Vec<u32> = self
                    .seen_graph()
                    .carriers()
                    .map(|c| c.id)
                    .filter(|&c| run.inspection.share_seen(c) < 1.0)
                    .filter(|c| !run.state.unexplored.contains(c))
                    .collect();
                tracing::debug!(goal = run.index, carriers = again.len(), "a second look");
                if !again.is_empty() {
                    for &c in &again {
                        let v = run.visits.entry(c).or_default();
                        *v = (*v).min(self.cfg.nav.inspect_visits.saturating_sub(1));
                    }
                    run.state.unexplored.extend(again);
                    continue;
                }
            }
            break made;
        };
        // Another standpoint by the carrier the last visit explored continues that action.
        let continues = matches!(
            (decision.action, run.last_action),
            (Action::Explore(a), Some(Action::Explore(b))) if a == b
        );
        if !continues
            && !matches!(decision.action, Action::Stop)
            && run.budget_spent >= self.cfg.nav.max_actions
        {
            return Ok(self.end(run, None, EndReason::ActionLimit));
        }
        self.trace
            .push(self.decision_record(&run, &decision, picker_name, picker_failure));
        let target_of = match decision.action {
            Action::Stop => {
                let reason = match decision.reason {
                    Reason::NothingReachable => EndReason::NothingReachable,
                    Reason::Found => EndReason::Found,
                    _ => EndReason::NothingLeft,
                };
                let found = run.state.found;
                return Ok(self.end(run, found, reason));
            }
            Action::Explore(cr) => cr,
            Action::Goto(ct) => ct.object,
        };
        // A carrier partly seen already is approached from the side of what is still unseen.
        let toward = match decision.action {
            Action::Explore(cr) => run.inspection.unseen_centre(cr),
            _ => None,
        };
        let path = match toward {
            Some(p) => planner.path_toward(target_of, p),
            None => planner.path_to(target_of),
        }
        .unwrap_or_default();
        run.actions += 1;
        if matches!(decision.action, Action::Explore(_)) {
            run.explorations += 1;
        }
        if !continues {
            run.budget_spent += 1;
        }
        run.last_action = Some(decision.action);
        run.pending = Some(decision.action);
        // A new visit: its frames are matched into a fresh view of the scan's graph.
        self.concluded_view = self.visit_view.take();
        if !self.cfg.nav.pool_over_goal {
            self.visit_pool = self.new_pool();
        }
        let look_at_in_world = match decision.action {
            Action::Explore(cr) => self.look_down_points(&run, cr, &path, from),
            _ => Vec::new(),
        };
        let visit = Visit {
            path_in_world: path,
            look_steps: self.cfg.nav.look_steps,
            look_at_in_world,
            action: decision.action,
        };
        self.run = Some(run);
        Ok(Command::Visit(visit))
    }

    /// The policy's decision for `run` now, with the picker that named a carrier (if one
    /// was asked) and why it failed (if it did).
    fn decide(
        &self,
        run: &GoalRun,
        planner: &GridPlanner<'_>,
    ) -> (Decision, Option<String>, Option<String>) {
        let policy = &self.policy;
        match self.method {
            Method::OnlyCarriersRandom => {
                let seed = self.seed
                    ^ (run.index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ run.actions as u64;
                let d = policy.act(&run.state, planner, &mut RandomPicker::new(seed));
                (d, Some("random".to_owned()), None)
            }
            Method::NearestUnexplored => (
                policy.act(&run.state, planner, &mut NearestPicker),
                None,
                None,
            ),
            _ => {
                let mut picker = CommonsensePicker::new(
                    self.models.commonsense,
                    &self.graph,
                    run.ask.clone(),
                    self.cfg.crsg.carrier_top_captions,
                )
                .at_place(run.place.clone());
                let d = policy.act(&run.state, planner, &mut picker as &mut dyn CarrierPicker);
                let asked = matches!(d.reason, Reason::Commonsense | Reason::NearestFallback);
                (
                    d,
                    asked.then(|| self.models.commonsense.name().to_owned()),
                    picker.last_failure.take(),
                )
            }
        }
    }

    /// Where to look down at by carrier `cr` from the end of `path` (or `from`): its levels a
    /// level camera does not see from there ([`Inspection::look_down_points`]).
    fn look_down_points(&self, run: &GoalRun, cr: u32, path: &[Vec2], from: Vec2) -> Vec<Vec3> {
        let Some(carrier) = self.graph.object(cr) else {
            return Vec::new();
        };
        let r = &self.cfg.robot;
        let half_vfov = ((r.hfov_deg.to_radians() / 2.0).tan() * r.image_height as f32
            / r.image_width.max(1) as f32)
            .atan();
        run.inspection.look_down_points(
            cr,
            &carrier.bbox,
            path.last().copied().unwrap_or(from),
            r.camera_height_m,
            half_vfov,
            self.cfg.nav.look_down_views,
        )
    }

    /// The graph as the scan built it, which the navigator started from.
    pub fn scanned_graph(&self) -> &Crsg {
        &self.scanned
    }

    /// The graph the last visit the navigator concluded was matched into, as
    /// [`Navigator::seen_graph`] was when it concluded it (between a `Step` and the next
    /// visit's first frame; for evaluation, which reads what a visit left).
    pub fn concluded_graph(&self) -> &Crsg {
        self.visit_view
            .as_ref()
            .or(self.concluded_view.as_ref())
            .unwrap_or(&self.graph)
    }

    /// The graph this visit's frames were matched into: the navigator's graph, or the visit's
    /// view of it for a method that does not adapt (where a node it declared found lives).
    pub fn seen_graph(&self) -> &Crsg {
        self.visit_view.as_ref().unwrap_or(&self.graph)
    }

    /// Whether object `id`, seen this goal, has the colour of one of the goal's other
    /// objects of its kind ([`OthersOfKind`]) when the target's own colour is unknown.
    fn looks_like_another(&self, run: &GoalRun, id: u32) -> bool {
        if run.look.colour_rgb.is_some() || run.others.colours.is_empty() {
            return false;
        }
        let Some((frame, mask)) = run.best_views.get(&id) else {
            return false;
        };
        let Some(seen) = self.colour_check.seen_colour(&SeenView { frame, mask }) else {
            return false;
        };
        let like = run
            .others
            .colours
            .iter()
            .any(|c| self.colour_check.score(*c, seen) > self.cfg.nav.success_score);
        tracing::debug!(id, ?seen, colours = ?run.others.colours, like, "colour of another of the kind");
        like
    }

    /// Verification and the transition after a visit.
    fn conclude(
        &mut self,
        run: &mut GoalRun,
        action: Action,
        robot_in_world: Vec2,
    ) -> Result<(), NavError> {
        let Some(explored) = action.explored_carrier() else {
            return Ok(());
        };
        let seen_in = self.seen_graph();
        // Every object seen on the explored carrier this goal (not only on this visit: a
        // small thing seen on the way may be missed when the robot stands by it) is checked,
        // the image check on its best view.
        let checked: Vec<(u32, Option<f32>)> = run
            .checked
            .iter()
            .filter(|id| {
                seen_in.object(**id).is_some_and(|o| {
                    o.carrier == Some(explored) && !run.others.at_other_place(o.bbox.center)
                })
            })
            .map(|&id| {
                let score = run.best_views.get(&id).and_then(|(frame, mask)| {
                    let view = SeenView { frame, mask };
                    self.models
                        .image_check
                        .unwrap_or(&self.colour_check)
                        .score_view(&run.look, &view)
                });
                (id, score)
            })
            .filter(|(id, _)| !self.looks_like_another(run, *id) && !run.out_of_reach.contains(id))
            .collect();
        let verified = self.judge.verification_scores(
            seen_in,
            explored,
            &checked,
            &run.target,
            &run.words,
            crate::method::verification_of(self.method),
            self.models.text,
            self.cfg.crsg.carrier_top_captions,
        )?;
        let found = self.judge.best(&verified).map(|f| f.0);
        let mut outcome = std::mem::take(&mut run.outcome);
        outcome.robot_in_world = robot_in_world;
        outcome.found = found;
        // Crossed off only when inspected: carriers glimpsed on the way, and the explored
        // one until its visits run out.
        let inspection = &run.inspection;
        outcome
            .observed_without_candidates
            .retain(|c| inspection.inspected(*c));
        let visits = run.visits.entry(explored).or_default();
        *visits += 1;
        if found.is_none()
            && !inspection.inspected(explored)
            && *visits < self.cfg.nav.inspect_visits
        {
            outcome.revisit = Some(explored);
        }
        self.trace.push(TraceRecord::Outcome {
            goal: run.index,
            step: run.actions.saturating_sub(1),
            observations: run.observations,
            added: std::mem::take(&mut run.added),
            removed: std::mem::take(&mut run.removed),
            observed_carriers: outcome
                .observed_without_candidates
                .iter()
                .copied()
                .collect(),
            verified,
            found,
        });
        run.state = self.policy.transition(&run.state, &action, &outcome);
        if !self.method.adapts() {
            // The next visit's view of the scan's graph is made afresh: its new nodes reuse
            // this one's ids.
            run.checked.clear();
            run.best_views.clear();
        }
        run.observations = 0;
        Ok(())
    }

    fn decision_record(
        &self,
        run: &GoalRun,
        d: &Decision,
        picker: Option<String>,
        picker_failure: Option<String>,
    ) -> TraceRecord {
        let caption = |id: u32| self.graph.object(id).map(|o| o.caption().to_owned());
        let action = match d.action {
            Action::Stop => TraceAction {
                kind: ActionKind::Stop,
                id: None,
                caption: None,
            },
            Action::Explore(cr) => TraceAction {
                kind: ActionKind::Explore,
                id: Some(cr),
                caption: caption(cr),
            },
            Action::Goto(ct) => TraceAction {
                kind: ActionKind::Goto,
                id: Some(ct.object),
                caption: caption(ct.object),
            },
        };
        TraceRecord::Decision {
            goal: run.index,
            step: run.actions,
            robot_in_world: run.state.robot_in_world.to_array(),
            unexplored: run.state.unexplored.len(),
            candidates: d
                .ranked
                .iter()
                .map(|r| {
                    let c: Candidate = r.candidate;
                    TraceCandidate {
                        object: c.object,
                        caption: caption(c.object).unwrap_or_default(),
                        carrier: c.carrier,
                        similarity: c.similarity,
                        mean_depth_m: c.mean_depth_m,
                        path_m: r.path_m,
                        priority: r.priority,
                    }
                })
                .collect(),
            unreachable: d.unreachable.clone(),
            action,
            reason: d.reason,
            picker,
            picker_failure,
        }
    }
}

/// The free cell nearest to `p` within a few cells (a robot may stand a little off the
/// grid's free cells after a move), as its centre.
/// The final approach to a found object with no free cell within `nav.reach_m` of it goes
/// to the nearest free cell within this distance, metres.
const CLOSEST_WITHIN_M: f32 = 2.0;

fn snap(grid: &OccupancyGrid, p: Vec2) -> Option<Vec2> {
    let c = grid.cell_at(p)?;
    if grid.is_free(c) {
        return Some(p);
    }
    (1..=6i32).find_map(|r| {
        (-r..=r)
            .flat_map(|dy| (-r..=r).map(move |dx| (dx, dy)))
            .filter(|(dx, dy)| dx.abs() == r || dy.abs() == r)
            .map(|(dx, dy)| Cell::new(c.x + dx, c.y + dy))
            .filter(|n| grid.in_bounds(*n) && grid.is_free(*n))
            .min_by(|a, b| {
                let (da, db) = (
                    grid.cell_center(*a).distance(p),
                    grid.cell_center(*b).distance(p),
                );
                da.total_cmp(&db).then((a.y, a.x).cmp(&(b.y, b.x)))
            })
            .map(|n| grid.cell_center(n))
    })
}

/// Runs one goal on `robot`: the event loop. Returns how it ended and the distance the robot
/// travelled.
pub fn run_goal<R: Robot>(
    navigator: &mut Navigator<'_>,
    robot: &mut R,
    goal: Goal,
) -> Result<(GoalEnd, f32), RunError<R::Error>> {
    run_goal_watched(navigator, robot, goal, &mut ())
}

/// What [`run_goal_watched`] shows as a goal runs (for evaluation: a runner that knows the
/// truth reads what the lookup, each frame and each visit left). Every call does nothing by
/// default.
pub trait GoalWatch {
    /// The navigator has just looked the goal up; `trace` holds the records that wrote (the
    /// [`TraceRecord::Goal`]).
    fn started(&mut self, _navigator: &Navigator<'_>, _trace: &[TraceRecord]) {}
    /// The navigator has just taken in `observation` (what one-frame fusion made of it is
    /// readable through [`Navigator::last_fused`], what the visit's pooling completed with it
    /// through [`Navigator::last_pooled`]).
    fn observed(&mut self, _navigator: &Navigator<'_>, _observation: &Observation) {}
    /// The navigator concluded the visit made for `action` (verified what it saw, crossed
    /// off its carrier); `trace` holds the records that step wrote.
    fn concluded(&mut self, _navigator: &Navigator<'_>, _action: Action, _trace: &[TraceRecord]) {}
}

/// Watches nothing.
impl GoalWatch for () {}

/// [`run_goal`], showing `watch` every frame and every concluded visit.
pub fn run_goal_watched<R: Robot>(
    navigator: &mut Navigator<'_>,
    robot: &mut R,
    goal: Goal,
    watch: &mut impl GoalWatch,
) -> Result<(GoalEnd, f32), RunError<R::Error>> {
    let written = navigator.trace.len();
    navigator.handle(Event::Goal(goal))?;
    watch.started(navigator, &navigator.trace[written..]);
    let mut travelled = 0.0f32;
    let mut visiting: Option<Action> = None;
    loop {
        let written = navigator.trace.len();
        let command = navigator
            .handle(Event::Step(robot.pose()))?
            .ok_or(NavError::NoGoal)?;
        // The step concluded the visit before it.
        if let Some(action) = visiting.take() {
            watch.concluded(navigator, action, &navigator.trace[written..]);
        }
        match command {
            Command::Finish(end) => return Ok((end, travelled)),
            Command::Visit(v) => {
                visiting = Some(v.action);
                let t = robot
                    .move_along(&v.path_in_world)
                    .map_err(RunError::Robot)?;
                travelled += t.distance_m;
                for obs in t.observations {
                    navigator.handle(Event::Observation(obs.clone()))?;
                    watch.observed(navigator, &obs);
                }
                if v.look_steps > 0 {
                    for obs in robot.look_around(v.look_steps).map_err(RunError::Robot)? {
                        navigator.handle(Event::Observation(obs.clone()))?;
                        watch.observed(navigator, &obs);
                    }
                }
                for &p in &v.look_at_in_world {
                    let obs = robot.look_at(p).map_err(RunError::Robot)?;
                    navigator.handle(Event::Observation(obs.clone()))?;
                    watch.observed(navigator, &obs);
                }
            }
        }
    }
}

/// Why [`run_goal`] stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError<E: std::error::Error + 'static> {
    /// The navigator failed.
    #[error(transparent)]
    Nav(#[from] NavError),
    /// The robot failed.
    #[error("robot: {0}")]
    Robot(#[source] E),
}

/// The look of a goal that names no colour, from `node`, the object the lookup takes for its
/// target: the colour `node` was seen with (the median over its views, white-balanced), else
/// the colour word of its `top_captions` captions. A captioner names a colour by its nearest word
/// ("white" for a light blue statue), and the seen colour is what the statue's pixels will
/// look like again.
pub(crate) fn borrowed_look(look: GoalLook, node: &ObjectNode, top_captions: usize) -> GoalLook {
    match node.colour_rgb {
        Some(c) => GoalLook {
            colour_rgb: Some(c),
            white_rgb: None,
            ..look
        },
        None => {
            let captions = node.top_captions(top_captions);
            GoalLook {
                picture: look.picture,
                ..GoalLook::from_words(&look.description, &captions)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_goal_without_a_colour_borrows_the_colour_its_target_was_seen_with() {
        let light_blue_seen = [0.6, 0.73, 1.04];
        let mut statue =
            crate::test_nodes::node(1, Vec3::ZERO, Vec3::splat(0.3), vec![1.0], Some(0));
        statue.captions = vec![oon_mapping::CaptionCount {
            text: "white metal statue".into(),
            count: 3,
        }];
        let goal = GoalLook::from_words("the metal statue", &[]);
        assert_eq!(goal.colour_rgb, None);
        // Without a seen colour: the captions' word, white.
        let words = borrowed_look(goal.clone(), &statue, 3);
        assert_eq!(words.colour_rgb, Some([0.95, 0.95, 0.95]));
        // With one: what the statue's pixels looked like, and the colour check passes them.
        statue.colour_rgb = Some(light_blue_seen);
        let seen = borrowed_look(goal, &statue, 3);
        assert_eq!(
            (seen.colour_rgb, seen.white_rgb),
            (Some(light_blue_seen), None)
        );
        assert_eq!(seen.description, "the metal statue");
        let check = ColourCheck::new(&oon_config::NavConfig::default());
        let again = [0.58, 0.7, 1.0];
        let goal_rgb = ColourCheck::goal_colour(&seen).expect("a colour");
        assert!(
            check.score(goal_rgb, again) > 0.75,
            "{}",
            check.score(goal_rgb, again)
        );
        let word_rgb = ColourCheck::goal_colour(&words).expect("a colour");
        assert!(
            check.score(word_rgb, again) < 0.75,
            "{}",
            check.score(word_rgb, again)
        );
    }
    use crate::test_nodes::{FakeCommonsense, FakeEncoder, node};
    use crate::verify::ColourCheck;
    use glam::Vec3;
    use oon_geom::grid::CellState;

    fn world() -> (OccupancyGrid, Crsg) {
        let grid =
            OccupancyGrid::covering(Vec2::ZERO, Vec2::new(10.0, 4.0), 0.0, 0.1, CellState::Free);
        let f = |t: &str| FakeEncoder.encode(t).expect("encodes");
        let mut g = Crsg::new("test");
        // Tables 1 (x = 2) and 2 (x = 8); a mug listed on table 1; an unreachable table 4.
        g.objects = vec![
            node(
                1,
                Vec3::new(2.0, 2.0, 0.4),
                Vec3::new(1.0, 0.8, 0.8),
                f("table"),
                None,
            ),
            node(
                2,
                Vec3::new(8.0, 2.0, 0.4),
                Vec3::new(1.0, 0.8, 0.8),
                f("table"),
                None,
            ),
            node(
                3,
                Vec3::new(2.0, 2.0, 0.85),
                Vec3::splat(0.1),
                f("red mug"),
                Some(1),
            ),
            node(
                4,
                Vec3::new(30.0, 2.0, 0.4),
                Vec3::new(1.0, 0.8, 0.8),
                f("table"),
                None,
            ),
        ];
        (grid, g)
    }

    fn pose(x: f32) -> RobotPose {
        RobotPose {
            position_in_world: Vec2::new(x, 2.0),
            yaw: 0.0,
        }
    }

    fn goal(text: &str) -> Goal {
        Goal {
            input: GoalInput::Text(text.to_owned()),
            look: GoalLook::from_words(text, &[]),
            resting_on: None,
        }
    }

    #[test]
    fn a_goal_runs_goto_then_explore_to_the_end_and_every_step_is_traced() {
        let (grid, graph) = world();
        // No frames come in this test, so no carrier is ever inspected: one visit each (the
        // paper's rule) and no second look keep the run short.
        let mut cfg = Config::default();
        cfg.nav.inspect_visits = 1;
        cfg.nav.second_look = false;
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(99)); // names no carrier: the nearest is taken
        let models = Models {
            text: &FakeEncoder,
            image: None,
            commonsense: &commonsense,
            image_check: Some(&check),
        };
        let mut nav = Navigator::new(&cfg, Method::Ours, models, &grid, graph, 0);
        assert!(matches!(
            nav.handle(Event::Step(pose(0.5))),
            Err(NavError::NoGoal)
        ));
        assert!(
            nav.handle(Event::Goal(goal("red mug")))
                .expect("starts")
                .is_none()
        );
        // Rule 2: the listed mug.
        let Some(Command::Visit(v)) = nav.handle(Event::Step(pose(0.5))).expect("steps") else {
            panic!("expected a visit");
        };
        assert!(matches!(v.action, Action::Goto(c) if c.object == 3));
        let end = v.path_in_world.last().copied().expect("a path");
        assert!(
            end.distance(Vec2::new(2.0, 2.0)) <= cfg.nav.reach_m + 0.6,
            "{end}"
        );
        // Nothing seen there: carrier 1 is explored, the picker names nothing, the nearest
        // unexplored reachable carrier (2) is explored; the unreachable one is set aside.
        let Some(Command::Visit(v)) = nav.handle(Event::Step(pose(end.x))).expect("steps") else {
            panic!("expected a visit");
        };
        assert_eq!(v.action, Action::Explore(2));
        let end2 = v.path_in_world.last().copied().expect("a path");
        let Some(Command::Finish(done)) = nav.handle(Event::Step(pose(end2.x))).expect("steps")
        else {
            panic!("expected the end");
        };
        assert_eq!(
            (done.found, done.reason),
            (None, EndReason::NothingReachable)
        );
        assert_eq!((done.actions, done.explorations), (2, 1));
        let trace = nav.take_trace();
        let kinds: Vec<&str> = trace
            .iter()
            .map(|t| match t {
                TraceRecord::Goal { .. } => "goal",
                TraceRecord::Decision { .. } => "decision",
                TraceRecord::Outcome { .. } => "outcome",
                TraceRecord::End(_) => "end",
            })
            .collect();
        assert_eq!(
            kinds,
            [
                "goal", "decision", "outcome", "decision", "outcome", "decision", "end"
            ]
        );
        let TraceRecord::Decision {
            reason,
            picker_failure,
            unreachable,
            ..
        } = &trace[3]
        else {
            panic!("a decision");
        };
        assert_eq!(*reason, Reason::NearestFallback);
        assert!(
            picker_failure.as_deref().is_some_and(|f| f.contains("99")),
            "{picker_failure:?}"
        );
        assert_eq!(unreachable, &[4]);
        let line = serde_json::to_string(&trace[1]).expect("serialises");
        assert!(
            line.contains("\"event\":\"decision\"") && line.contains("\"priority\""),
            "{line}"
        );
    }

    /// The carriers a "red mug" goal in [`world`] explores, visit by visit, when no frame
    /// ever comes in (so no carrier is ever inspected).
    fn explored_without_frames(cfg: &Config) -> Vec<Option<u32>> {
        let (grid, graph) = world();
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(99));
        let models = models_of(&FakeEncoder, &commonsense, &check);
        let mut nav = Navigator::new(cfg, Method::Ours, models, &grid, graph, 0);
        nav.handle(Event::Goal(goal("red mug"))).expect("starts");
        let mut at = 0.5;
        let mut explored = Vec::new();
        while let Some(Command::Visit(v)) = nav.handle(Event::Step(pose(at))).expect("steps") {
            explored.push(v.action.explored_carrier());
            at = v.path_in_world.last().copied().expect("a path").x;
        }
        explored
    }

    #[test]
    fn a_carrier_not_inspected_is_not_crossed_off_until_its_visits_run_out() {
        let cfg = Config::default();
        // No frame ever shows table 1 (the mug's, nearest): it is explored again and again,
        // `inspect_visits` times in all, before table 2.
        let explored = explored_without_frames(&cfg);
        assert_eq!(cfg.nav.inspect_visits, 3);
        // Then, before giving up (the table left, 4, is out of reach), a second look at each
        // one not fully seen.
        assert_eq!(
            explored,
            [
                Some(1),
                Some(1),
                Some(1),
                Some(2),
                Some(2),
                Some(2),
                Some(2),
                Some(1)
            ]
        );
    }

    #[test]
    fn the_action_budget_counts_one_carriers_standpoints_as_one_explore() {
        // As above (a Goto to the mug's place on table 1, then table 1 explored from two more
        // standpoints, table 2 from four: its visits and the second look), with room for
        // three actions: the Goto, table 1's Explore, table 2's, and no more.
        let mut cfg = Config::default();
        cfg.nav.max_actions = 3;
        assert_eq!(
            explored_without_frames(&cfg),
            [
                Some(1),
                Some(1),
                Some(1),
                Some(2),
                Some(2),
                Some(2),
                Some(2)
            ]
        );
        cfg.nav.max_actions = 2;
        assert_eq!(explored_without_frames(&cfg), [Some(1), Some(1), Some(1)]);
    }

    #[test]
    fn without_a_second_look_the_search_ends_when_every_carrier_is_crossed_off() {
        let mut cfg = Config::default();
        cfg.nav.second_look = false;
        assert_eq!(
            explored_without_frames(&cfg),
            [Some(1), Some(1), Some(1), Some(2), Some(2), Some(2)]
        );
    }

    /// [`world`] with captions that say what each node is, carrier 2 a "book" shelf.
    fn world_with_a_shelf() -> (OccupancyGrid, Crsg) {
        let (grid, mut graph) = world();
        for (o, caption) in graph
            .objects
            .iter_mut()
            .zip(["table", "book", "red mug", "table"])
        {
            o.captions[0].text = caption.to_owned();
            o.text_feature = FakeEncoder.encode(caption).expect("encodes");
        }
        (grid, graph)
    }

    #[test]
    fn another_object_of_a_relational_goals_kind_at_its_scan_place_is_no_candidate() {
        // Carrier 2 is a "book" shelf: "the red mug on the book" is not the mug on table 1.
        let (grid, graph) = world_with_a_shelf();
        let cfg = Config::default();
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(99));
        let models = models_of(&FakeEncoder, &commonsense, &check);
        let mut nav = Navigator::new(&cfg, Method::Ours, models, &grid, graph, 0);
        nav.handle(Event::Goal(goal("the red mug on the book")))
            .expect("starts");
        let Some(Command::Visit(v)) = nav.handle(Event::Step(pose(0.5))).expect("steps") else {
            panic!("expected a visit");
        };
        assert!(
            matches!(v.action, Action::Explore(_)),
            "the mug on the table is another: {:?}",
            v.action
        );
        let trace = nav.take_trace();
        let TraceRecord::Goal {
            others, candidates, ..
        } = &trace[0]
        else {
            panic!("a goal record");
        };
        assert_eq!((others.as_slice(), candidates.is_empty()), (&[3][..], true));
        // The same mug asked for by its own relation is the candidate.
        let (_, graph) = world_with_a_shelf();
        let models = models_of(&FakeEncoder, &commonsense, &check);
        let mut nav = Navigator::new(&cfg, Method::Ours, models, &grid, graph, 0);
        nav.handle(Event::Goal(goal("the red mug on the table")))
            .expect("starts");
        let Some(Command::Visit(v)) = nav.handle(Event::Step(pose(0.5))).expect("steps") else {
            panic!("expected a visit");
        };
        assert!(
            matches!(v.action, Action::Goto(c) if c.object == 3),
            "{:?}",
            v.action
        );
    }

    #[test]
    fn an_image_goal_names_its_target_by_what_the_picture_shows_it_on() {
        // Two red mugs alike: 3 on table 1 (near the start), 5 on the "book" shelf 2.
        let (grid, mut graph) = world_with_a_shelf();
        let mut mug = graph.objects[2].clone();
        mug.id = 5;
        mug.carrier = Some(2);
        mug.bbox = oon_geom::Obb::upright(Vec3::new(8.0, 2.0, 0.85), Vec3::splat(0.1), 0.0);
        graph.objects.push(mug);
        let cfg = Config::default();
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(99));
        let first_goto = |resting_on: Option<&str>| {
            let models = models_of(&FakeEncoder, &commonsense, &check);
            let mut nav = Navigator::new(&cfg, Method::Ours, models, &grid, graph.clone(), 0);
            let goal = Goal {
                input: GoalInput::ImageCaptions(vec!["red mug".to_owned()]),
                look: GoalLook::from_words("red mug", &[]),
                resting_on: resting_on.map(str::to_owned),
            };
            nav.handle(Event::Goal(goal)).expect("starts");
            match nav.handle(Event::Step(pose(0.5))).expect("steps") {
                Some(Command::Visit(v)) => match v.action {
                    Action::Goto(c) => Some(c.object),
                    _ => None,
                },
                _ => None,
            }
        };
        assert_eq!(first_goto(None), Some(3), "the nearer lookalike");
        assert_eq!(first_goto(Some("book")), Some(5), "the one on the book");
    }

    #[test]
    fn the_oracle_and_baselines_are_told_apart() {
        let (grid, graph) = world();
        let cfg = Config::default();
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(0));
        let models = Models {
            text: &FakeEncoder,
            image: None,
            commonsense: &commonsense,
            image_check: Some(&check),
        };
        let mut oracle = Navigator::new(&cfg, Method::Oracle, models, &grid, graph.clone(), 0);
        assert!(matches!(
            oracle.handle(Event::Goal(goal("red mug"))),
            Err(NavError::Oracle)
        ));
        // Without candidates, the first action explores a carrier even though the mug is
        // listed.
        let mut only = Navigator::new(&cfg, Method::OnlyCarriersLlm, models, &grid, graph, 0);
        only.handle(Event::Goal(goal("red mug"))).expect("starts");
        let Some(Command::Visit(v)) = only.handle(Event::Step(pose(0.5))).expect("steps") else {
            panic!("expected a visit");
        };
        assert!(matches!(v.action, Action::Explore(_)));
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>(), Ok(m));
        }
        assert_eq!(
            "best".parse::<Method>().unwrap_err().to_string(),
            "unknown method \"best\": use one of ours, ours-text, ours-llm, only-carriers-random, \
             only-carriers-llm, no-update, reset-each-goal, nearest-unexplored, oracle"
        );
    }

    fn models_of<'a>(
        text: &'a dyn TextEncoder,
        commonsense: &'a dyn Commonsense,
        image_check: &'a dyn ImageCheck,
    ) -> Models<'a> {
        Models {
            text,
            image: None,
            commonsense,
            image_check: Some(image_check),
        }
    }

    #[test]
    fn navigators_share_derived_views_only_with_the_same_settings_and_models() {
        /// A test encoder with a size, so that two of them have different addresses.
        struct FakeSizedEncoder(#[allow(dead_code)] u64);
        impl TextEncoder for FakeSizedEncoder {
            fn dim(&self) -> usize {
                FakeEncoder.dim()
            }
            fn encode_batch(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>, EmbedError> {
                FakeEncoder.encode_batch(texts)
            }
        }
        let cfg = Config::default();
        let check = ColourCheck::new(&cfg.nav);
        let commonsense = FakeCommonsense(Ok(0));
        static ENCODERS: [FakeSizedEncoder; 2] = [FakeSizedEncoder(1), FakeSizedEncoder(2)];
        let encoders = &ENCODERS;
        let models = |text: &'static FakeSizedEncoder| models_of(text, &commonsense, &check);
        let cache = DerivationCache::new(&cfg, &models(&encoders[0]));
        assert!(cache.serves(&cfg, &models(&encoders[0])));
        let mut coarser = cfg.clone();
        coarser.mapping.voxel_m *= 2.0;
        assert!(!cache.serves(&coarser, &models(&encoders[0])));
        let mut graph_voxel = cfg.clone();
        graph_voxel.crsg.graph_voxel_m *= 2.0;
        assert!(!cache.serves(&graph_voxel, &models(&encoders[0])));
        // Another encoder object (which might be another model) is another derivation.
        assert!(!cache.serves(&cfg, &models(&encoders[1])));
        // What policy and verification use is not part of it: methods share views.
        let mut policy = cfg.clone();
        policy.nav.success_score = 0.9;
        assert!(cache.serves(&policy, &models(&encoders[0])));
    }
}
