//! One instance prepared for scoring: its scene, the official id → name map
//! and object list, and its goals (none of it depends on the reply).

use super::ScoreError;
use crate::data::{Instance, VhEdgeGoal, VhNodeGoal, VhScene};
use crate::sim::virtualhome::Scene;
use crate::task::vh_action_sequencing::script_and_scene;
use crate::task::vh_scene_cache::ScoringScene;
use std::collections::HashMap;

/// Everything about one instance that does not depend on the reply.
#[derive(Debug, Clone)]
pub struct SgInstance {
    /// `scene_1_27_2`.
    pub id: String,
    pub(super) scene: Scene,
    /// `planner.id_to_name`: initial nodes, then nodes only in the final graph.
    pub(super) id_to_name: HashMap<u32, String>,
    pub(super) objects: Vec<String>,
    pub(super) node_goals: Vec<VhNodeGoal>,
    pub(super) edge_goals: Vec<VhEdgeGoal>,
    pub(super) raw_edge_goals: usize,
    pub(super) action_goals: Vec<String>,
    pub(super) tl_goal: Option<String>,
}

impl SgInstance {
    /// Prepares an instance from its parsed scene file.
    pub fn new(instance: &Instance, vh: &VhScene) -> Result<SgInstance, ScoreError> {
        let scene = ScoringScene::from_scene(vh).map_err(|source| ScoreError::Scene {
            id: instance.id.to_string(),
            source,
        })?;
        SgInstance::from_scoring(instance, &scene)
    }

    /// Prepares an instance from what the scorer reads of its scene (the
    /// derived scene cache holds these).
    pub fn from_scoring(instance: &Instance, vh: &ScoringScene) -> Result<SgInstance, ScoreError> {
        let id = instance.id.to_string();
        let (script, scene) = script_and_scene(instance, vh, &id)?;
        let mut id_to_name = HashMap::new();
        let mut objects = Vec::new();
        let finals = vh.final_nodes.iter().map(|n| (n.id, n.class_name.as_str()));
        let initial = scene
            .node_ids()
            .iter()
            .map(|&i| (i, scene.class_name(i).unwrap_or("")));
        for (i, name) in initial.chain(finals) {
            if let std::collections::hash_map::Entry::Vacant(e) = id_to_name.entry(i) {
                e.insert(name.to_string());
                objects.push(format!("{name}.{i}"));
            }
        }
        let mut edge_goals: Vec<VhEdgeGoal> = Vec::new();
        for g in &script.goal.edges {
            if !edge_goals.contains(g) {
                edge_goals.push(g.clone());
            }
        }
        Ok(SgInstance {
            id,
            scene,
            id_to_name,
            objects,
            node_goals: script.goal.nodes.clone(),
            raw_edge_goals: script.goal.edges.len(),
            edge_goals,
            action_goals: script.goal.actions.clone(),
            tl_goal: script.tl_goal.clone(),
        })
    }
}
