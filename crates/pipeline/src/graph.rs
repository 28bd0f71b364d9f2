//! Building a Carrier-Relationship Scene Graph from a file: an instance map, or a scene's
//! ground truth.

use std::path::{Path, PathBuf};

use oon_config::{AssetHome, Config};
use oon_crsg::{Crsg, CrsgBuilder};
use oon_mapping::InstanceMap;
use oon_sim::{GtMapBuilder, Scene};

use crate::{PipelineError, models};

/// What a graph is built from.
#[derive(Debug, Clone)]
pub enum GraphSource {
    /// A scene: the ground-truth instance map of its boxes.
    Scene(PathBuf),
    /// An instance map (`map --frames`).
    Map(PathBuf),
}

/// The graph of `source`, built with SBERT and ProcTHOR's prior from `home`, written to `out`.
pub fn build_graph(
    home: &AssetHome,
    cfg: &Config,
    source: &GraphSource,
    out: &Path,
) -> Result<Crsg, PipelineError> {
    let encoder = models::text_encoder(home, cfg)?;
    let commonsense = models::procthor_prior(home, cfg, encoder.clone())?;
    let map = match source {
        GraphSource::Scene(file) => {
            let scene = Scene::load(file)?;
            GtMapBuilder::new(&cfg.gt_map).build(&scene, encoder.as_ref())?
        }
        GraphSource::Map(file) => InstanceMap::load(file)?,
    };
    let (graph, _report) =
        CrsgBuilder::new(&cfg.crsg).build(&map, encoder.as_ref(), &commonsense)?;
    graph.save(out)?;
    Ok(graph)
}
