//! The object-name → id map of VirtualHome goal interpretation, exactly as the
//! official code builds it under `PYTHONHASHSEED=0`.
//!
//! The official `MotionPlanner.get_relevant_nodes` diffs `str()` of every
//! node and edge dict between the initial state and the final graph through
//! Python sets, collects `(class_name, id)` tuples of the differences into two
//! more sets, unions them, and fills `name_to_id[class_name] = id` in the
//! union's iteration order. When two relevant objects share a class name,
//! the survivor depends on CPython's set layout; this module replays every one
//! of those set operations with [`PySet`] so the survivor is the same.

use crate::py::hash::{PyKey, PySet, str_hash};
use crate::py::{repr_json, repr_str};
use serde_json::{Map, Value};
use std::collections::HashMap;

/// Problems with a scene file that the official code would also trip over.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("scene graph `{0}` is missing or malformed")]
    Malformed(&'static str),
}

/// The derived-cache kind of these maps; bump the version when their content changes.
pub const CACHE_KIND: &str = "vh_name_to_id-v1";

/// `name_to_id` in Python dict order (first insertion), with the surviving id.
pub fn name_to_id(scene: &Value) -> Result<Vec<(String, i64)>, SceneError> {
    let init = scene
        .get("init_graph")
        .ok_or(SceneError::Malformed("init_graph"))?;
    let last = scene
        .get("final_graph")
        .ok_or(SceneError::Malformed("final_graph"))?;
    let init_nodes = dedup_by(arr(init, "nodes")?, |n| Ok(int(n, "id")?.to_string()))?;
    let init_edges = dedup_by(arr(init, "edges")?, |e| {
        Ok(format!(
            "{}.{}.{}",
            int(e, "from_id")?,
            text(e, "relation_type")?,
            int(e, "to_id")?
        ))
    })?;
    let final_nodes = arr(last, "nodes")?;
    let final_edges = arr(last, "edges")?;

    // id_to_name: initial nodes first, then final-only ones.
    let mut id_to_name: HashMap<i64, String> = HashMap::new();
    for n in &init_nodes {
        id_to_name.insert(int(n, "id")?, text(n, "class_name")?.to_string());
    }
    for n in final_nodes {
        id_to_name
            .entry(int(n, "id")?)
            .or_insert(text(n, "class_name")?.to_string());
    }

    // Nodes: str() of EnvironmentState.to_dict() nodes vs the raw final dicts.
    let mut node_info: HashMap<String, (String, i64)> = HashMap::new();
    let mut set_a = PySet::new();
    for n in &init_nodes {
        let s = init_node_repr(n)?;
        node_info.insert(
            s.clone(),
            (text(n, "class_name")?.to_string(), int(n, "id")?),
        );
        set_a.add(str_hash(&s), s);
    }
    let mut set_b = PySet::new();
    for n in final_nodes {
        let s = final_node_repr(n)?;
        node_info.insert(
            s.clone(),
            (text(n, "class_name")?.to_string(), int(n, "id")?),
        );
        set_b.add(str_hash(&s), s);
    }
    let nodes_a = set_a.difference(&set_b);
    let nodes_b = set_b.difference(&set_a);

    // Edges: the state's edge list (set-ordered) vs the raw final edges.
    let mut edge_ends: HashMap<String, (i64, i64)> = HashMap::new();
    let mut set_a = PySet::new();
    for (from, rel, to) in state_edges(&init_edges)? {
        let s = format!(
            "{{'from_id': {from}, 'relation_type': {}, 'to_id': {to}}}",
            repr_str(&rel)
        );
        edge_ends.insert(s.clone(), (from, to));
        set_a.add(str_hash(&s), s);
    }
    let mut set_b = PySet::new();
    for e in final_edges {
        let s = repr_json(e);
        edge_ends.insert(s.clone(), (int(e, "from_id")?, int(e, "to_id")?));
        set_b.add(str_hash(&s), s);
    }
    let edges_a = set_a.difference(&set_b);
    let edges_b = set_b.difference(&set_a);

    let tuple = |name: &str, id: i64| PyKey::Tuple(vec![PyKey::Str(name.into()), PyKey::Int(id)]);
    let mut existing = PySet::new();
    for diff in [&nodes_a, &nodes_b] {
        for (_, s) in diff.iter() {
            let (name, id) = &node_info[s];
            let k = tuple(name, *id);
            existing.add(k.hash(), k);
        }
    }
    let mut added = PySet::new();
    for diff in [&edges_a, &edges_b] {
        for (_, s) in diff.iter() {
            let (from, to) = edge_ends[s];
            for id in [from, to] {
                let name = id_to_name
                    .get(&id)
                    .ok_or(SceneError::Malformed("edge end without node"))?;
                let k = tuple(name, id);
                added.add(k.hash(), k);
            }
        }
    }
    let mut map: Vec<(String, i64)> = Vec::new();
    for (_, k) in existing.union(&added).iter() {
        let PyKey::Tuple(items) = k else { continue };
        let (PyKey::Str(name), PyKey::Int(id)) = (&items[0], &items[1]) else {
            continue;
        };
        match map.iter_mut().find(|(n, _)| n == name) {
            Some(slot) => slot.1 = *id,
            None => map.push((name.clone(), *id)),
        }
    }
    Ok(map)
}

/// Python-dict dedup of a list by a key: first position, last value.
fn dedup_by(
    items: &[Value],
    key: impl Fn(&Value) -> Result<String, SceneError>,
) -> Result<Vec<&Value>, SceneError> {
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut out: Vec<&Value> = Vec::new();
    for item in items {
        let k = key(item)?;
        match index.get(&k) {
            Some(&i) => out[i] = item,
            None => {
                index.insert(k, out.len());
                out.push(item);
            }
        }
    }
    Ok(out)
}

/// The edges of `EnvironmentState.to_dict()`: (from, relation) pairs in the
/// order of a set of `(int, Relation)` tuples (an enum hashes as its name),
/// and per pair the target ids in the order of a set of ints.
fn state_edges(edges: &[&Value]) -> Result<Vec<(i64, String, i64)>, SceneError> {
    let mut edge_map: Vec<((i64, String), Vec<i64>)> = Vec::new();
    let mut index: HashMap<(i64, String), usize> = HashMap::new();
    for e in edges {
        let key = (int(e, "from_id")?, text(e, "relation_type")?.to_uppercase());
        let to = int(e, "to_id")?;
        let i = *index.entry(key.clone()).or_insert_with(|| {
            edge_map.push((key, Vec::new()));
            edge_map.len() - 1
        });
        if !edge_map[i].1.contains(&to) {
            edge_map[i].1.push(to);
        }
    }
    let mut pairs = PySet::new();
    for (i, ((from, rel), _)) in edge_map.iter().enumerate() {
        let h = crate::py::hash::tuple_hash(
            [crate::py::hash::int_hash(*from), str_hash(rel)].into_iter(),
        );
        pairs.add(h, i);
    }
    let mut out = Vec::new();
    for (_, &i) in pairs.iter() {
        let ((from, rel), tos) = &edge_map[i];
        let mut ids = PySet::new();
        for &to in tos {
            ids.add(crate::py::hash::int_hash(to), to);
        }
        for (_, &to) in ids.iter() {
            out.push((*from, rel.clone(), to));
        }
    }
    Ok(out)
}

fn sorted_upper_set(v: Option<&Value>) -> Result<Vec<String>, SceneError> {
    let mut names: Vec<String> = match v {
        Some(Value::Array(items)) => items
            .iter()
            .map(|s| {
                s.as_str()
                    .map(str::to_uppercase)
                    .ok_or(SceneError::Malformed("property or state"))
            })
            .collect::<Result<_, _>>()?,
        _ => Vec::new(),
    };
    names.sort();
    names.dedup();
    Ok(names)
}

/// `str(GraphNode.to_dict())` with properties and states sorted.
fn init_node_repr(n: &Value) -> Result<String, SceneError> {
    let list = |names: Vec<String>| {
        let items: Vec<String> = names.iter().map(|s| repr_str(s)).collect();
        format!("[{}]", items.join(", "))
    };
    let opt = |k: &str| n.get(k).map(repr_json).unwrap_or_else(|| "None".into());
    let bbox = match n.get("bounding_box") {
        None | Some(Value::Null) => "None".to_string(),
        Some(b) => format!(
            "{{'center': {}, 'size': {}}}",
            b.get("center")
                .map(repr_json)
                .unwrap_or_else(|| "None".into()),
            b.get("size")
                .map(repr_json)
                .unwrap_or_else(|| "None".into())
        ),
    };
    Ok(format!(
        "{{'id': {}, 'class_name': {}, 'category': {}, 'properties': {}, 'states': {}, 'prefab_name': {}, 'bounding_box': {}}}",
        int(n, "id")?,
        repr_str(text(n, "class_name")?),
        opt("category"),
        list(sorted_upper_set(n.get("properties"))?),
        list(sorted_upper_set(n.get("states"))?),
        opt("prefab_name"),
        bbox
    ))
}

/// `str(d)` of a raw final-graph node dict after its properties and states
/// were sorted in place.
fn final_node_repr(n: &Value) -> Result<String, SceneError> {
    let mut m: Map<String, Value> = n
        .as_object()
        .ok_or(SceneError::Malformed("final_graph.nodes"))?
        .clone();
    for key in ["properties", "states"] {
        if let Some(Value::Array(items)) = m.get_mut(key) {
            items.sort_by(|a, b| a.as_str().cmp(&b.as_str()));
        }
    }
    Ok(repr_json(&Value::Object(m)))
}

fn arr<'a>(g: &'a Value, key: &'static str) -> Result<&'a [Value], SceneError> {
    g.get(key)
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .ok_or(SceneError::Malformed(key))
}

fn int(v: &Value, key: &'static str) -> Result<i64, SceneError> {
    v.get(key)
        .and_then(Value::as_i64)
        .ok_or(SceneError::Malformed(key))
}

fn text<'a>(v: &'a Value, key: &'static str) -> Result<&'a str, SceneError> {
    v.get(key)
        .and_then(Value::as_str)
        .ok_or(SceneError::Malformed(key))
}
