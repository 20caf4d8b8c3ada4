//! VirtualHome scene graphs (initial and final state of a script) and the
//! "relevant objects" the official code derives from their difference.

use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeSet, HashMap, HashSet};

/// The initial and final graph of one script (`init_and_final_graphs/.../file<ID>.json`).
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct VhScene {
    #[serde(rename = "init_graph")]
    pub initial: SceneGraph,
    #[serde(rename = "final_graph")]
    pub final_state: SceneGraph,
}

/// Nodes and edges of one VirtualHome state.
#[derive(Debug, Clone, Deserialize, Serialize)]
pub struct SceneGraph {
    pub nodes: Vec<GraphNode>,
    pub edges: Vec<GraphEdge>,
}

/// An object of the scene with its properties and states.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
pub struct GraphNode {
    pub id: u32,
    pub class_name: String,
    #[serde(default)]
    pub category: Option<String>,
    #[serde(default)]
    pub properties: Vec<String>,
    #[serde(default)]
    pub states: Vec<String>,
    #[serde(default)]
    pub prefab_name: Option<String>,
    #[serde(default)]
    pub bounding_box: Option<Value>,
}

/// A directed relation: `soap.1002 INSIDE washing_machine.1001`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, Serialize)]
pub struct GraphEdge {
    pub from_id: u32,
    pub relation_type: String,
    pub to_id: u32,
}

impl SceneGraph {
    pub fn node(&self, id: u32) -> Option<&GraphNode> {
        self.nodes.iter().find(|n| n.id == id)
    }
}

/// A node as the official diff compares it: properties and states sorted.
type NodeKey<'a> = (
    u32,
    &'a str,
    Option<&'a str>,
    Vec<&'a str>,
    Vec<&'a str>,
    Option<&'a str>,
    Option<&'a Value>,
);

impl GraphNode {
    fn key(&self) -> NodeKey<'_> {
        fn sorted(v: &[String]) -> Vec<&str> {
            let mut v: Vec<&str> = v.iter().map(String::as_str).collect();
            v.sort_unstable();
            v
        }
        (
            self.id,
            &self.class_name,
            self.category.as_deref(),
            sorted(&self.properties),
            sorted(&self.states),
            self.prefab_name.as_deref(),
            self.bounding_box.as_ref(),
        )
    }
}

/// What `MotionPlanner.filter_unique_subdicts(init, final)` finds, and the ids derived from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneDiff {
    /// Nodes that differ in any field (properties and states compared sorted):
    /// the organizers' `existing_nodes`. Ascending ids.
    pub changed: Vec<u32>,
    /// Changed nodes and both ends of every edge present in only one graph. Ascending.
    pub relevant: Vec<u32>,
    /// Edges only in the initial graph, in file order, without repeats.
    pub initial_only_edges: Vec<GraphEdge>,
    /// Edges only in the final graph, in file order, without repeats.
    pub final_only_edges: Vec<GraphEdge>,
}

impl VhScene {
    /// The difference of the initial and the final graph. The organizers keep
    /// it in Python sets (hash-seeded order); here every list has a fixed order.
    pub fn diff(&self) -> SceneDiff {
        // Equal nodes have equal ids: compare each node only with the other
        // side's nodes of the same id.
        fn keys(nodes: &[GraphNode]) -> HashMap<u32, Vec<NodeKey<'_>>> {
            let mut m: HashMap<u32, Vec<NodeKey<'_>>> = HashMap::new();
            for n in nodes {
                m.entry(n.id).or_default().push(n.key());
            }
            m
        }
        let (initial, last) = (keys(&self.initial.nodes), keys(&self.final_state.nodes));
        let mut changed = BTreeSet::new();
        for (side, other) in [(&initial, &last), (&last, &initial)] {
            for (id, nodes) in side {
                let same = other.get(id).map(Vec::as_slice).unwrap_or(&[]);
                if nodes.iter().any(|n| !same.contains(n)) {
                    changed.insert(*id);
                }
            }
        }
        let only_in = |a: &SceneGraph, b: &SceneGraph| -> Vec<GraphEdge> {
            let other: HashSet<&GraphEdge> = b.edges.iter().collect();
            let mut seen = HashSet::new();
            a.edges
                .iter()
                .filter(|e| !other.contains(e) && seen.insert(*e))
                .cloned()
                .collect()
        };
        let initial_only_edges = only_in(&self.initial, &self.final_state);
        let final_only_edges = only_in(&self.final_state, &self.initial);
        let mut relevant = changed.clone();
        for e in initial_only_edges.iter().chain(&final_only_edges) {
            relevant.insert(e.from_id);
            relevant.insert(e.to_id);
        }
        SceneDiff {
            changed: changed.into_iter().collect(),
            relevant: relevant.into_iter().collect(),
            initial_only_edges,
            final_only_edges,
        }
    }

    /// Ids of the objects that change between the initial and the final graph
    /// ([`SceneDiff::relevant`]), ascending.
    pub fn relevant_ids(&self) -> Vec<u32> {
        self.diff().relevant
    }

    /// Edges of the initial graph whose two ends are both among `ids`.
    pub fn initial_edges_among<'a>(
        &'a self,
        ids: &'a [u32],
    ) -> impl Iterator<Item = &'a GraphEdge> {
        self.initial
            .edges
            .iter()
            .filter(move |e| ids.contains(&e.from_id) && ids.contains(&e.to_id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn scene(init: Value, last: Value) -> VhScene {
        serde_json::from_value(json!({"init_graph": init, "final_graph": last})).unwrap()
    }

    #[test]
    fn relevant_objects_are_the_changed_nodes_and_edge_ends() {
        let node = |id: u32, states: Value| {
            json!({"id": id, "class_name": format!("c{id}"), "category": "X",
                   "properties": ["B", "A"], "states": states,
                   "prefab_name": null, "bounding_box": null})
        };
        let s = scene(
            json!({"nodes": [node(1, json!(["OFF", "CLOSED"])), node(2, json!([])), node(3, json!([])), node(4, json!([]))],
                   "edges": [{"from_id": 2, "relation_type": "ON", "to_id": 4}]}),
            json!({"nodes": [node(1, json!(["CLOSED", "ON"])), node(2, json!([])), node(3, json!([])), node(4, json!([]))],
                   "edges": [{"from_id": 2, "relation_type": "INSIDE", "to_id": 3}]}),
        );
        assert_eq!(s.relevant_ids(), vec![1, 2, 3, 4]);
        let d = s.diff();
        assert_eq!(d.changed, vec![1]);
        assert_eq!(d.initial_only_edges.len(), 1);
        assert_eq!(d.final_only_edges[0].relation_type, "INSIDE");
    }

    #[test]
    fn state_order_alone_is_no_change() {
        let n = |states: Value| json!({"id": 7, "class_name": "tv", "states": states});
        let s = scene(
            json!({"nodes": [n(json!(["ON", "PLUGGED_IN"]))], "edges": []}),
            json!({"nodes": [n(json!(["PLUGGED_IN", "ON"]))], "edges": []}),
        );
        assert!(s.relevant_ids().is_empty());
    }
}
