//! The scene of one instance (immutable object data) and the evolving state
//! (object states, relations, GRAB bookkeeping) the actions change.
//!
//! The official `EnvironmentState` is an overlay over the initial graph whose
//! visible content is plain set semantics; this port keeps a full copy of the
//! relation sets instead, so a state is cheap to clone and to compare, plus
//! the overlay's CPython iteration order ([`super::py_order`]) wherever the
//! official code's result depends on it.

use super::py_order::{BaseOrder, PyOrder};
use super::types::{Prop, Rel, St};
use crate::data::SceneGraph;
use rustc_hash::FxHashMap as HashMap;
use serde::{Deserialize, Serialize};
use smallvec::SmallVec;
use std::collections::BTreeMap;
use std::sync::Arc;
use thiserror::Error;

/// Why a graph cannot be loaded (the official loader raises `KeyError`).
#[derive(Debug, Error)]
pub enum SceneError {
    #[error(
        "node {id}: unknown {what} `{name}` (the official loader raises KeyError); fix the scene graph"
    )]
    UnknownName {
        id: u32,
        what: &'static str,
        name: String,
    },
    #[error(
        "edge {from} {rel} {to}: {problem} (the official loader raises KeyError); fix the scene graph"
    )]
    BadEdge {
        from: u32,
        rel: String,
        to: u32,
        problem: &'static str,
    },
    #[error("the scene graph has no `character` node")]
    NoCharacter,
}

/// Immutable object data of a scene: ids, class names, categories, properties.
#[derive(Debug, Clone)]
pub struct Scene {
    ids: Vec<u32>,
    index: HashMap<u32, usize>,
    class: Vec<String>,
    rooms: Vec<bool>,
    props: Vec<u32>,
    char_id: u32,
    initial: VhState,
}

/// The mutable part of a simulation state.
#[derive(Debug, Clone)]
pub struct VhState {
    states: Vec<u32>,
    out: HashMap<(u32, Rel), Ids>,
    inc: HashMap<(u32, Rel), Ids>,
    /// `executor_data[(GRAB, id)]`: where a grabbed object came from.
    grabbed_from: BTreeMap<u32, (u32, Rel)>,
    log: Vec<Op>,
    order: PyOrder,
}

/// The targets (or sources) of one node and relation: ascending ids without
/// repeats. A handful at most, so a sorted vector kept inline: states are
/// cloned at every step of a search, and a copy that allocates nothing
/// beats a tree.
#[derive(Debug, Clone, Default)]
struct Ids(SmallVec<[u32; 4]>);

impl Ids {
    fn insert(&mut self, id: u32) -> bool {
        match self.0.binary_search(&id) {
            Ok(_) => false,
            Err(at) => {
                self.0.insert(at, id);
                true
            }
        }
    }

    fn remove(&mut self, id: u32) -> bool {
        match self.0.binary_search(&id) {
            Ok(at) => {
                self.0.remove(at);
                true
            }
            Err(_) => false,
        }
    }

    fn contains(&self, id: u32) -> bool {
        self.0.binary_search(&id).is_ok()
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Op {
    Edge {
        from: u32,
        rel: Rel,
        to: u32,
        was: bool,
    },
    States {
        idx: usize,
        was: u32,
    },
}

/// A relation that appeared or disappeared.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, PartialOrd, Ord)]
pub struct EdgeChange {
    pub from_id: u32,
    pub relation_type: Rel,
    pub to_id: u32,
}

/// The states an object gained and lost.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct NodeChange {
    pub id: u32,
    pub class_name: String,
    pub added: Vec<St>,
    pub removed: Vec<St>,
}

/// The net effect of one executed action.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct StepChange {
    pub edges_added: Vec<EdgeChange>,
    pub edges_removed: Vec<EdgeChange>,
    pub nodes: Vec<NodeChange>,
}

/// What [`Scene::new`] keeps of a graph, names parsed: the last node per id
/// (in first-appearance order), edges in file order with their relation's
/// index in [`Rel::ALL`]. Small and serializable, so the derived scene cache
/// can store it instead of the graph's JSON.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompactGraph {
    nodes: Vec<CompactNode>,
    edges: Vec<(u32, u8, u32)>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct CompactNode {
    id: u32,
    class: String,
    room: bool,
    props: u32,
    states: u32,
}

impl CompactGraph {
    /// Reads a graph like `EnvironmentGraph(init_graph)`: the last node per id
    /// wins; unknown names and edges to no node are the loader's `KeyError`s.
    pub fn from_graph(graph: &SceneGraph) -> Result<CompactGraph, SceneError> {
        let mut index = HashMap::default();
        let mut slot: Vec<usize> = Vec::new();
        for (i, n) in graph.nodes.iter().enumerate() {
            match index.get(&n.id) {
                Some(&k) => slot[k] = i,
                None => {
                    index.insert(n.id, slot.len());
                    slot.push(i);
                }
            }
        }
        let mut nodes = Vec::with_capacity(slot.len());
        for &i in &slot {
            let n = &graph.nodes[i];
            let unknown = |what, name: &String| SceneError::UnknownName {
                id: n.id,
                what,
                name: name.clone(),
            };
            let mut props = 0;
            for name in &n.properties {
                props |= Prop::parse(name)
                    .ok_or_else(|| unknown("property", name))?
                    .bit();
            }
            let mut states = 0;
            for name in &n.states {
                states |= St::parse(name).ok_or_else(|| unknown("state", name))?.bit();
            }
            nodes.push(CompactNode {
                id: n.id,
                class: n.class_name.clone(),
                room: n.category.as_deref() == Some("Rooms"),
                props,
                states,
            });
        }
        let mut edges = Vec::with_capacity(graph.edges.len());
        for e in &graph.edges {
            let bad = |problem| SceneError::BadEdge {
                from: e.from_id,
                rel: e.relation_type.clone(),
                to: e.to_id,
                problem,
            };
            let rel = Rel::parse(&e.relation_type).ok_or_else(|| bad("unknown relation"))?;
            if !index.contains_key(&e.to_id) {
                return Err(bad("target is not a node"));
            }
            edges.push((e.from_id, rel as u8, e.to_id));
        }
        Ok(CompactGraph { nodes, edges })
    }
}

impl Scene {
    /// Builds the scene from an initial graph like `EnvironmentGraph(init_graph)`:
    /// the last node per id wins, duplicate edges collapse.
    pub fn new(graph: &SceneGraph) -> Result<Scene, SceneError> {
        Scene::from_compact(&CompactGraph::from_graph(graph)?)
    }

    /// Builds the scene from a graph [`CompactGraph::from_graph`] read.
    pub fn from_compact(graph: &CompactGraph) -> Result<Scene, SceneError> {
        let n = graph.nodes.len();
        let (mut ids, mut index) = (
            Vec::with_capacity(n),
            HashMap::with_capacity_and_hasher(n, Default::default()),
        );
        let (mut class, mut rooms) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let (mut props, mut states) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for node in &graph.nodes {
            index.insert(node.id, ids.len());
            ids.push(node.id);
            class.push(node.class.clone());
            rooms.push(node.room);
            props.push(node.props);
            states.push(node.states);
        }
        let mut initial = VhState {
            states,
            out: HashMap::default(),
            inc: HashMap::default(),
            grabbed_from: BTreeMap::new(),
            log: Vec::new(),
            order: PyOrder::new(Arc::new(BaseOrder::default())),
        };
        let mut base = BaseOrder::default();
        for &(from, rel, to) in &graph.edges {
            let bad = |rel: String, problem| SceneError::BadEdge {
                from,
                rel,
                to,
                problem,
            };
            let rel = *Rel::ALL
                .get(usize::from(rel))
                .ok_or_else(|| bad(format!("#{rel}"), "unknown relation"))?;
            if !index.contains_key(&to) {
                return Err(bad(rel.name().to_string(), "target is not a node"));
            }
            initial.insert_raw(from, rel, to);
            base.push(from, rel, to);
        }
        initial.order = PyOrder::new(Arc::new(base));
        let char_id = ids
            .iter()
            .zip(&class)
            .filter(|(_, c)| c.as_str() == "character")
            .map(|(&id, _)| id)
            .min()
            .ok_or(SceneError::NoCharacter)?;
        Ok(Scene {
            ids,
            index,
            class,
            rooms,
            props,
            char_id,
            initial,
        })
    }

    /// The state before any action.
    pub fn initial_state(&self) -> VhState {
        self.initial.clone()
    }

    /// The state before any action, borrowed.
    pub fn initial(&self) -> &VhState {
        &self.initial
    }

    /// The acting character (the `character` node with the lowest id).
    pub fn character(&self) -> u32 {
        self.char_id
    }

    /// Node ids in graph order.
    pub fn node_ids(&self) -> &[u32] {
        &self.ids
    }

    pub fn contains(&self, id: u32) -> bool {
        self.index.contains_key(&id)
    }

    pub(crate) fn idx(&self, id: u32) -> Option<usize> {
        self.index.get(&id).copied()
    }

    pub fn class_name(&self, id: u32) -> Option<&str> {
        self.idx(id).map(|i| self.class[i].as_str())
    }

    pub fn is_room(&self, id: u32) -> bool {
        self.idx(id).is_some_and(|i| self.rooms[i])
    }

    pub fn has_prop(&self, id: u32, p: Prop) -> bool {
        self.idx(id).is_some_and(|i| self.props[i] & p.bit() != 0)
    }
}

impl VhState {
    fn insert_raw(&mut self, from: u32, rel: Rel, to: u32) -> bool {
        let added = self.out.entry((from, rel)).or_default().insert(to);
        self.inc.entry((to, rel)).or_default().insert(from);
        added
    }

    fn remove_raw(&mut self, from: u32, rel: Rel, to: u32) -> bool {
        let removed = self.out.get_mut(&(from, rel)).is_some_and(|s| s.remove(to));
        if let Some(s) = self.inc.get_mut(&(to, rel)) {
            s.remove(from);
        }
        removed
    }

    pub fn has(&self, from: u32, rel: Rel, to: u32) -> bool {
        self.out.get(&(from, rel)).is_some_and(|s| s.contains(to))
    }

    /// Targets of `from --rel-->`, ascending ids.
    pub fn targets(&self, from: u32, rel: Rel) -> impl Iterator<Item = u32> + '_ {
        self.out
            .get(&(from, rel))
            .into_iter()
            .flat_map(|s| s.0.iter().copied())
    }

    /// Sources of `--rel--> to`, ascending ids.
    pub fn sources(&self, to: u32, rel: Rel) -> impl Iterator<Item = u32> + '_ {
        self.inc
            .get(&(to, rel))
            .into_iter()
            .flat_map(|s| s.0.iter().copied())
    }

    pub fn any_target(&self, from: u32, rel: Rel) -> bool {
        self.out.get(&(from, rel)).is_some_and(|s| !s.0.is_empty())
    }

    /// All relations, for goal checks and displays.
    pub fn edges(&self) -> impl Iterator<Item = (u32, Rel, u32)> + '_ {
        self.out
            .iter()
            .flat_map(|(&(f, r), tos)| tos.0.iter().map(move |&t| (f, r, t)))
    }

    pub fn states(&self, scene: &Scene, id: u32) -> Option<u32> {
        scene.idx(id).map(|i| self.states[i])
    }

    pub fn has_state(&self, scene: &Scene, id: u32, s: St) -> bool {
        self.states(scene, id).is_some_and(|m| m & s.bit() != 0)
    }

    /// `add_edge`: the content, and the overlay's order.
    pub(crate) fn add(&mut self, from: u32, rel: Rel, to: u32) {
        self.order.add_edge(from, rel, to);
        if self.insert_raw(from, rel, to) {
            self.log.push(Op::Edge {
                from,
                rel,
                to,
                was: false,
            });
        }
    }

    pub(crate) fn add_both(&mut self, a: u32, rel: Rel, b: u32) {
        self.add(a, rel, b);
        self.add(b, rel, a);
    }

    /// `delete_edge`: the content, and the overlay's order.
    pub(crate) fn delete(&mut self, from: u32, rel: Rel, to: u32) {
        self.order.delete_edge(from, rel, to);
        if self.remove_raw(from, rel, to) {
            self.log.push(Op::Edge {
                from,
                rel,
                to,
                was: true,
            });
        }
    }

    /// `DeleteEdges(NodeInstance(id), rels, AnyNode(), delete_reverse)`: only
    /// edges whose other end is a node of the scene are enumerated.
    pub(crate) fn delete_with_any(&mut self, scene: &Scene, id: u32, rels: &[Rel], reverse: bool) {
        for &rel in rels {
            let outs: Vec<u32> = self
                .targets(id, rel)
                .filter(|&t| scene.contains(t))
                .collect();
            for t in outs {
                self.delete(id, rel, t);
            }
            if reverse && scene.contains(id) {
                let ins: Vec<u32> = self
                    .sources(id, rel)
                    .filter(|&s| scene.contains(s))
                    .collect();
                for s in ins {
                    self.delete(s, rel, id);
                }
            }
        }
    }

    /// `ChangeNode`: the node's states, and its place in `get_nodes()`.
    pub(crate) fn change_states(&mut self, scene: &Scene, id: u32, remove: &[St], add: &[St]) {
        self.order.change_node(id);
        if let Some(idx) = scene.idx(id) {
            let was = self.states[idx];
            let mut now = was;
            for s in remove {
                now &= !s.bit();
            }
            for s in add {
                now |= s.bit();
            }
            if now != was {
                self.log.push(Op::States { idx, was });
                self.states[idx] = now;
            }
        }
    }

    /// Targets of `from --rel-->` in the official iteration order, as a
    /// check sees them (`get_nodes_from` in an executor's preconditions).
    pub(crate) fn targets_py(&self, from: u32, rel: Rel) -> Vec<u32> {
        self.order.peek(from, rel)
    }

    /// Targets of `from --rel-->` in the official order, updating the
    /// overlay as `get_nodes_from` does inside `change_state`'s changers.
    pub(crate) fn nodes_from_py(&mut self, from: u32, rel: Rel) -> Vec<u32> {
        self.order.nodes_from(from, rel)
    }

    /// `state.get_nodes()`: node ids in the official order.
    pub(crate) fn node_order_py(&self, scene: &Scene) -> Vec<u32> {
        self.order.node_order(scene.node_ids())
    }

    /// `change_state`'s deep copy of the overlay, before the changers run.
    pub(crate) fn copy_for_change(&mut self) {
        self.order.deep_copy();
    }

    /// `state.to_dict()`, which the official evaluation loop calls after
    /// every executed step (it refreshes every stored set's order).
    pub fn refresh_py_order(&mut self) {
        self.order.refresh_all();
    }

    pub(crate) fn grabbed_from(&self, id: u32) -> Option<(u32, Rel)> {
        self.grabbed_from.get(&id).copied()
    }

    pub(crate) fn set_grabbed_from(&mut self, id: u32, v: Option<(u32, Rel)>) {
        match v {
            Some(v) => self.grabbed_from.insert(id, v),
            None => self.grabbed_from.remove(&id),
        };
    }

    /// Starts recording changes for [`VhState::take_change`].
    pub(crate) fn begin(&mut self) {
        self.log.clear();
    }

    /// The net change since [`VhState::begin`].
    pub(crate) fn take_change(&mut self, scene: &Scene) -> StepChange {
        let mut edges: BTreeMap<(u32, Rel, u32), bool> = BTreeMap::new();
        let mut nodes: BTreeMap<usize, u32> = BTreeMap::new();
        for op in self.log.drain(..) {
            match op {
                Op::Edge { from, rel, to, was } => {
                    edges.entry((from, rel, to)).or_insert(was);
                }
                Op::States { idx, was } => {
                    nodes.entry(idx).or_insert(was);
                }
            }
        }
        let mut change = StepChange::default();
        for ((from, rel, to), was) in edges {
            let now = self.has(from, rel, to);
            let e = EdgeChange {
                from_id: from,
                relation_type: rel,
                to_id: to,
            };
            match (was, now) {
                (false, true) => change.edges_added.push(e),
                (true, false) => change.edges_removed.push(e),
                _ => {}
            }
        }
        for (idx, was) in nodes {
            let now = self.states[idx];
            if now != was {
                change.nodes.push(NodeChange {
                    id: scene.ids[idx],
                    class_name: scene.class[idx].clone(),
                    added: super::types::states_of(now & !was),
                    removed: super::types::states_of(was & !now),
                });
            }
        }
        change
    }
}
