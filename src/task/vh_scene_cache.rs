//! The derived VirtualHome scene cache: of each script's ~0.7 MB scene-graph
//! JSON, only what the action-sequencing and subgoal scorers read — the
//! simulator's initial graph ([`CompactGraph`]), the relevant object ids of the
//! initial/final diff, and the final graph's node names and states and its
//! edges — stored in postcard form under `<cache>/derived/<CACHE_KIND>/`,
//! keyed by the wheel's sha256 (a file from another wheel is rebuilt). Built on
//! first use; [`prefetch`] builds the missing ones in parallel with progress.
//! Every scorer path goes through [`ScoringScene`], the JSON one too
//! ([`ScoringScene::from_scene`]), so cached and uncached scores are the same.

use crate::data::{EaiData, VhScene, WHEEL_SHA256};
use crate::sim::virtualhome::{CompactGraph, SceneError};
use serde::{Deserialize, Serialize};

/// The derived-cache kind; bump the version when the content changes.
pub const CACHE_KIND: &str = "vh-scoring-scene-v1";

/// What the simulator-based VirtualHome scorers read of one scene file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScoringScene {
    /// The initial graph as the simulator reads it.
    pub initial: CompactGraph,
    /// [`VhScene::relevant_ids`]: ascending.
    pub relevant: Vec<u32>,
    /// The final graph's nodes in file order (repeats kept).
    pub final_nodes: Vec<FinalNode>,
    /// The final graph's edges in file order; relations index `relations`.
    final_edges: Vec<(u32, u16, u32)>,
    relations: Vec<String>,
}

/// A node of the final graph: what the gold test and the name table read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FinalNode {
    pub id: u32,
    pub class_name: String,
    pub states: Vec<String>,
}

impl ScoringScene {
    /// Reads a parsed scene file; fails where the simulator's loader would.
    pub fn from_scene(vh: &VhScene) -> Result<ScoringScene, SceneError> {
        let initial = CompactGraph::from_graph(&vh.initial)?;
        let final_nodes = vh
            .final_state
            .nodes
            .iter()
            .map(|n| FinalNode {
                id: n.id,
                class_name: n.class_name.clone(),
                states: n.states.clone(),
            })
            .collect();
        let mut relations: Vec<String> = Vec::new();
        let final_edges = vh
            .final_state
            .edges
            .iter()
            .map(|e| {
                let r = match relations.iter().position(|r| *r == e.relation_type) {
                    Some(i) => i,
                    None => {
                        relations.push(e.relation_type.clone());
                        relations.len() - 1
                    }
                };
                (e.from_id, r as u16, e.to_id)
            })
            .collect();
        Ok(ScoringScene {
            initial,
            relevant: vh.relevant_ids(),
            final_nodes,
            final_edges,
            relations,
        })
    }

    /// The final graph's edges as (from, relation, to).
    pub fn final_edges(&self) -> impl Iterator<Item = (u32, &str, u32)> + '_ {
        self.final_edges.iter().map(|&(f, r, t)| {
            let rel = self
                .relations
                .get(usize::from(r))
                .map_or("", String::as_str);
            (f, rel, t)
        })
    }
}

/// Why a scene could not be had: the wheel, or a graph the loader rejects.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Data(#[from] crate::data::DataError),
    #[error("scene graph of {0}: {1}")]
    Scene(String, SceneError),
}

/// The scoring scene of script `file_id`, from the cache, else built from the
/// wheel's JSON and stored.
pub fn load(data: &EaiData, file_id: &str) -> Result<ScoringScene, LoadError> {
    data.derived()
        .get_or_binary(CACHE_KIND, file_id, WHEEL_SHA256, || {
            let vh = data.vh_scene(file_id)?;
            ScoringScene::from_scene(&vh).map_err(|e| LoadError::Scene(file_id.to_string(), e))
        })
}

/// Builds the cache entries of `file_ids` that are missing, on every core;
/// `progress(done, missing)` is told after each. Errors are left for [`load`]
/// to report where the scene is used.
pub fn prefetch(data: &EaiData, file_ids: &[&str], progress: impl Fn(usize, usize) + Sync) {
    let derived = data.derived();
    let mut missing: Vec<&str> = file_ids
        .iter()
        .copied()
        .filter(|id| !derived.has_binary(CACHE_KIND, id, WHEEL_SHA256))
        .collect();
    missing.sort_unstable();
    missing.dedup();
    if missing.is_empty() {
        return;
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    crate::par::map(&missing, |id| {
        let _ = load(data, id);
        progress(
            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
            missing.len(),
        );
    });
}
