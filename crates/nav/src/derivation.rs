//! What a navigator derives from an observation before adapting its graph to it — the
//! detections with their features, and the objects one-frame fusion makes of them — and the
//! cache that lets navigators with the same settings and models share that work.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use oon_config::{Config, MappingConfig};
use oon_crsg::ObjectNode;
use oon_mapping::Detection;

use crate::episode::Models;
use crate::robot::Observation;

/// What one navigator derived from one observation.
pub(crate) struct DerivedView {
    /// The observation's time when it was made: the nodes' `last_seen_s`.
    pub(crate) time_s: f64,
    /// Per node, the index in the observation's detections of the one it came from.
    pub(crate) origins: Vec<usize>,
    /// The objects one-frame fusion made, as graph nodes.
    pub(crate) nodes: Vec<ObjectNode>,
    /// The featurised detections that made no node of their own: pooled over a visit
    /// ([`oon_mapping::Fusion::pool`]).
    pub(crate) unfused: Vec<oon_mapping::FeaturedDetection>,
    /// Per detection of `unfused`, its index in the observation's detections.
    pub(crate) unfused_origins: Vec<usize>,
}

/// One observation's entry: its detections (held, so the key stays theirs) and what was
/// derived from them, once.
struct Entry {
    _detections: Arc<[Detection]>,
    view: Arc<OnceLock<Arc<DerivedView>>>,
}

/// Derived views shared by the navigators given it ([`crate::Navigator::with_derivation_cache`]):
/// a robot that hands out the same observation more than once (the simulator running several
/// methods through the same views hands out clones of one) saves every navigator after the
/// first that work. Made for one config's mapping settings and one pair of encoders: a
/// navigator with other ones does not use it. An observation is known by its detections'
/// allocation (clones share it); the cache keeps them alive until [`Self::clear`]ed (the
/// benchmark clears it at every goal, when its frame cache goes).
pub struct DerivationCache<'a> {
    mapping: MappingConfig,
    graph_voxel_m: f32,
    text: &'a dyn oon_core::TextEncoder,
    image: Option<&'a dyn oon_core::ImageEncoder>,
    entries: Mutex<HashMap<usize, Entry>>,
}

impl<'a> DerivationCache<'a> {
    /// An empty cache for navigators running with `cfg`'s mapping settings and graph voxel
    /// and `models`' encoders.
    pub fn new(cfg: &Config, models: &Models<'a>) -> Self {
        Self {
            mapping: cfg.mapping.clone(),
            graph_voxel_m: cfg.crsg.graph_voxel_m,
            text: models.text,
            image: models.image,
            entries: Mutex::new(HashMap::new()),
        }
    }

    /// Whether a navigator with `cfg` and `models` derives what this cache holds.
    pub fn serves(&self, cfg: &Config, models: &Models<'_>) -> bool {
        let same_image = match (self.image, models.image) {
            (None, None) => true,
            (Some(a), Some(b)) => std::ptr::addr_eq(a, b),
            _ => false,
        };
        self.mapping == cfg.mapping
            && self.graph_voxel_m.to_bits() == cfg.crsg.graph_voxel_m.to_bits()
            && std::ptr::addr_eq(self.text, models.text)
            && same_image
    }

    /// The slot of `obs`'s derived view, filled or not.
    pub(crate) fn slot(&self, obs: &Observation) -> Arc<OnceLock<Arc<DerivedView>>> {
        let key = obs.detections.as_ptr() as usize;
        let mut entries = self.entries.lock().unwrap_or_else(PoisonError::into_inner);
        entries
            .entry(key)
            .or_insert_with(|| Entry {
                _detections: obs.detections.clone(),
                view: Arc::new(OnceLock::new()),
            })
            .view
            .clone()
    }

    /// Forgets every observation (when the views it caches are gone: a goal's end).
    pub fn clear(&self) {
        self.entries
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clear();
    }

    /// Observations it holds a slot for.
    pub fn len(&self) -> usize {
        self.entries
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use oon_mapping::RgbdFrame;

    use super::*;
    use crate::test_nodes::FakeEncoder;

    fn observation() -> Observation {
        let frame = RgbdFrame {
            intrinsics: oon_geom::PinholeIntrinsics::from_hfov(4, 1, 90.0),
            world_from_camera: oon_geom::Pose::IDENTITY,
            rgb: vec![[0, 0, 0]; 4].into(),
            depth_m: vec![1.0; 4].into(),
            time_s: 0.0,
        };
        Observation::new(frame, Vec::new())
    }

    #[test]
    fn clones_of_an_observation_share_a_slot_others_do_not_and_clear_forgets() {
        let cfg = Config::default();
        let commonsense = crate::test_nodes::FakeCommonsense(Ok(0));
        let models = Models {
            text: &FakeEncoder,
            image: None,
            commonsense: &commonsense,
            image_check: None,
        };
        let cache = DerivationCache::new(&cfg, &models);
        let (a, b) = (observation(), observation());
        let slot = cache.slot(&a);
        assert!(slot.get().is_none());
        let view = DerivedView {
            time_s: 0.0,
            origins: Vec::new(),
            nodes: Vec::new(),
            unfused: Vec::new(),
            unfused_origins: Vec::new(),
        };
        assert!(slot.set(Arc::new(view)).is_ok());
        // A clone is the same observation: what was derived from it is there.
        assert!(cache.slot(&a.clone()).get().is_some());
        // An equal but separate observation is another one.
        assert_eq!(a, b);
        assert!(cache.slot(&b).get().is_none());
        assert_eq!(cache.len(), 2);
        cache.clear();
        assert!(cache.is_empty());
        assert!(cache.slot(&a).get().is_none());
    }
}
