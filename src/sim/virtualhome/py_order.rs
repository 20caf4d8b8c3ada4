//! The iteration order of the official `EnvironmentState`'s relation sets.
//!
//! Which object GRAB "comes from" (and so which extra object the character
//! ends up close to), which room an object is in when it is inside several,
//! and the order in which the executors add edges all depend on the order in
//! which CPython iterates the official overlay's `set`s of node ids. That
//! order is a function of each set's history, so this module keeps a faithful
//! copy of the overlay beside [`super::VhState`]'s content:
//!
//! - `base`: the initial graph's `_edge_map[(from, relation)]`, a dict whose
//!   keys keep the order of the edges in the file;
//! - `new`: `_new_edges_from`, one [`PySet`] per `(from, relation)`, created
//!   by `add_edge` for an edge the graph lacks;
//! - `removed`: `_removed_edges_from` (only its content matters);
//! - `changed`: the ids of `_new_nodes` in insertion order, which lead
//!   `get_nodes()`.
//!
//! The official quirk reproduced here: `get_nodes_from` updates the stored
//! `new` set in place with the graph's targets and then discards the removed
//! ones ([`PyOrder::nodes_from`]); `change_state` deep-copies every set
//! (`set(list(s))`, [`PyOrder::deep_copy`]); the evaluation loop's
//! `to_dict()` after each executed step runs `get_node_ids_from` on every key
//! ([`PyOrder::refresh_all`]). The content of the sets is kept by `VhState`; this
//! module only answers "in which order".

use super::types::Rel;
use crate::py::hash::{PySet, int_hash};
use rustc_hash::{FxHashMap as HashMap, FxHashSet as HashSet};
use std::sync::Arc;

type Key = (u32, Rel);

/// The initial graph's targets per `(from, relation)`, in file order, and
/// membership for `has_edge`.
#[derive(Debug, Default)]
pub struct BaseOrder {
    order: HashMap<Key, Vec<u32>>,
    members: HashSet<(u32, Rel, u32)>,
}

impl BaseOrder {
    /// Records an edge of the initial graph; a repeated edge keeps its first
    /// position (`_ensure_unique_nodes_unique_edges` builds a dict).
    pub fn push(&mut self, from: u32, rel: Rel, to: u32) {
        if self.members.insert((from, rel, to)) {
            self.order.entry((from, rel)).or_default().push(to);
        }
    }

    fn has(&self, from: u32, rel: Rel, to: u32) -> bool {
        self.members.contains(&(from, rel, to))
    }

    fn targets(&self, key: Key) -> &[u32] {
        self.order.get(&key).map_or(&[], Vec::as_slice)
    }
}

/// The official overlay, for iteration order.
#[derive(Debug, Clone)]
pub struct PyOrder {
    base: Arc<BaseOrder>,
    new: HashMap<Key, PySet<u32>>,
    removed: HashMap<Key, HashSet<u32>>,
    changed: Vec<u32>,
}

fn h(id: u32) -> i64 {
    int_hash(id as i64)
}

impl PyOrder {
    pub fn new(base: Arc<BaseOrder>) -> PyOrder {
        PyOrder {
            base,
            new: HashMap::default(),
            removed: HashMap::default(),
            changed: Vec::new(),
        }
    }

    /// `EnvironmentState.add_edge`.
    pub fn add_edge(&mut self, from: u32, rel: Rel, to: u32) {
        if let Some(r) = self.removed.get_mut(&(from, rel))
            && r.remove(&to)
        {
            return;
        }
        if !self.base.has(from, rel, to) {
            self.new.entry((from, rel)).or_default().add(h(to), to);
        }
    }

    /// `EnvironmentState.delete_edge`.
    pub fn delete_edge(&mut self, from: u32, rel: Rel, to: u32) {
        if self.base.has(from, rel, to) {
            self.removed.entry((from, rel)).or_default().insert(to);
        } else if let Some(s) = self.new.get_mut(&(from, rel)) {
            s.discard(h(to), &to);
        }
    }

    /// `get_nodes_from` / `get_node_ids_from`: the ids in CPython's order,
    /// updating a stored set in place as the official code does.
    pub fn nodes_from(&mut self, from: u32, rel: Rel) -> Vec<u32> {
        let key = (from, rel);
        let base = Arc::clone(&self.base);
        let removed = self.removed.get(&key);
        match self.new.get_mut(&key) {
            Some(set) => {
                refresh(set, base.targets(key), removed);
                set.iter().map(|(_, &id)| id).collect()
            }
            None => {
                let mut set = PySet::new();
                refresh(&mut set, base.targets(key), removed);
                set.iter().map(|(_, &id)| id).collect()
            }
        }
    }

    /// The order `nodes_from` would give, without changing any set (for
    /// checks, whose `get_nodes_from` calls change no order once `to_dict`
    /// has refreshed every set).
    pub fn peek(&self, from: u32, rel: Rel) -> Vec<u32> {
        let key = (from, rel);
        let mut set = self.new.get(&key).cloned().unwrap_or_default();
        refresh(&mut set, self.base.targets(key), self.removed.get(&key));
        set.iter().map(|(_, &id)| id).collect()
    }

    /// `change_state`'s `copy.deepcopy` of the overlay: every set rebuilt as
    /// `set(list(s))`.
    pub fn deep_copy(&mut self) {
        for set in self.new.values_mut() {
            let mut copy = PySet::new();
            for (hash, &id) in set.iter() {
                copy.add(hash, id);
            }
            *set = copy;
        }
    }

    /// `to_dict()`: `get_node_ids_from` on every stored key.
    pub fn refresh_all(&mut self) {
        let base = Arc::clone(&self.base);
        for (key, set) in self.new.iter_mut() {
            refresh(set, base.targets(*key), self.removed.get(key));
        }
    }

    /// `ChangeNode`: the node joins `_new_nodes` (first change keeps its place).
    pub fn change_node(&mut self, id: u32) {
        if !self.changed.contains(&id) {
            self.changed.push(id);
        }
    }

    /// `get_nodes()`: changed nodes first, in the order they were first
    /// changed, then the graph's nodes in graph order.
    pub fn node_order(&self, graph_order: &[u32]) -> Vec<u32> {
        let mut out = self.changed.clone();
        out.extend(graph_order.iter().filter(|id| !self.changed.contains(id)));
        out
    }
}

/// `id_set.update(graph ids); id_set.difference_update(removed)`.
fn refresh(set: &mut PySet<u32>, base: &[u32], removed: Option<&HashSet<u32>>) {
    for &id in base {
        set.add(h(id), id);
    }
    if let Some(r) = removed {
        for &id in r {
            set.discard(h(id), &id);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // PYTHONHASHSEED=0 python3.11: s = {65}; s.update([232, 231]); list(s) == [232, 65, 231]
    #[test]
    fn a_stored_set_takes_the_graph_targets_in_python_order() {
        let mut base = BaseOrder::default();
        base.push(1000, Rel::Close, 232);
        base.push(1000, Rel::Close, 231);
        let mut o = PyOrder::new(Arc::new(base));
        assert_eq!(o.peek(1000, Rel::Close), vec![232, 231]);
        o.add_edge(1000, Rel::Close, 65);
        assert_eq!(o.nodes_from(1000, Rel::Close), vec![232, 65, 231]);
        o.deep_copy();
        assert_eq!(o.peek(1000, Rel::Close), vec![232, 65, 231]);
    }

    // s = {8, 16, 24} (one bucket), s.discard(8), s.add(32): 32 takes 8's slot.
    #[test]
    fn an_add_reuses_the_first_dummy() {
        let mut o = PyOrder::new(Arc::new(BaseOrder::default()));
        for id in [8, 16, 24] {
            o.add_edge(1, Rel::Close, id);
        }
        o.delete_edge(1, Rel::Close, 8);
        o.add_edge(1, Rel::Close, 32);
        assert_eq!(o.peek(1, Rel::Close), vec![32, 16, 24]);
    }

    // s = set(); s.update([3, 11]); list(s) == [11, 3]
    #[test]
    fn removed_graph_edges_leave_the_order_and_come_back() {
        let mut base = BaseOrder::default();
        base.push(5, Rel::Inside, 3);
        base.push(5, Rel::Inside, 11);
        let mut o = PyOrder::new(Arc::new(base));
        o.delete_edge(5, Rel::Inside, 3);
        assert_eq!(o.peek(5, Rel::Inside), vec![11]);
        o.add_edge(5, Rel::Inside, 3);
        assert_eq!(o.peek(5, Rel::Inside), vec![11, 3]);
    }
}
