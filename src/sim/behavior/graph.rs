//! The evolving-graph state of behavior_eval (`GraphState`): unary attributes
//! per addressable object, the directed relation edges (`OnFloor`, `Under`,
//! `NextTo`; one relation per ordered pair as in a networkx `DiGraph`), the
//! `INSIDE`/`ONTOP` relation tree (`GraphRelationTree`), the two-hand
//! inventory, and the derived state dict the official goal check reads
//! (direct-parent tree relations only, sliced wholes as the intersection of
//! their parts).

use super::goal::{Goal, Lit, evaluate};
use super::vocab::{NodeInfo, Prop, Rel};
use serde::Serialize;
use std::collections::{HashMap, HashSet};

/// The link of a tree node to its parent (`TeleportType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum Link {
    OnTop,
    Inside,
}

/// Hands of the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Hand {
    Right,
    Left,
}

impl Hand {
    pub fn other(self) -> Hand {
        match self {
            Hand::Right => Hand::Left,
            Hand::Left => Hand::Right,
        }
    }

    pub fn key(self) -> &'static str {
        match self {
            Hand::Right => "right_hand",
            Hand::Left => "left_hand",
        }
    }
}

/// One evolving-graph state.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphState {
    pub names: Vec<String>,
    index: HashMap<String, usize>,
    /// Per node, the value of each state it has.
    pub attrs: Vec<Vec<(Prop, bool)>>,
    /// `(from, to, relation)` in networkx insertion order.
    pub edges: Vec<(usize, usize, Rel)>,
    /// Tree: `Some` for every non-floor node.
    pub tree: Vec<Option<TreeNode>>,
    /// Children of the root, in order.
    pub roots: Vec<usize>,
    pub right: Option<usize>,
    pub left: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TreeNode {
    pub parent: Option<usize>,
    pub link: Option<Link>,
    pub children: Vec<usize>,
}

impl GraphState {
    /// `EvolvingGraph.build_graph` + `GraphRelationTree` over `nodes`.
    pub fn build(
        nodes: &[NodeInfo],
        unary: &[(String, Prop, bool)],
        relations: &[(Rel, String, String)],
    ) -> GraphState {
        let names: Vec<String> = nodes.iter().map(|n| n.name.clone()).collect();
        let index: HashMap<String, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        let mut attrs: Vec<Vec<(Prop, bool)>> = nodes
            .iter()
            .map(|n| n.props.iter().map(|&p| (p, false)).collect())
            .collect();
        for (name, prop, v) in unary {
            if let Some(&i) = index.get(name)
                && let Some(slot) = attrs[i].iter_mut().find(|(p, _)| p == prop)
            {
                slot.1 = *v;
            }
        }
        let has = |a: usize, b: usize, rel: Rel| {
            relations
                .iter()
                .any(|(r, x, y)| *r == rel && *x == names[a] && *y == names[b])
        };
        let mut s = GraphState {
            names: names.clone(),
            index,
            attrs,
            edges: Vec::new(),
            tree: vec![None; nodes.len()],
            roots: Vec::new(),
            right: None,
            left: None,
        };
        let n = nodes.len();
        for a in 0..n {
            for b in 0..n {
                for rel in [Rel::OnFloor, Rel::Under, Rel::NextTo] {
                    if has(a, b, rel) {
                        s.add_edge(a, b, rel);
                        if rel == Rel::NextTo {
                            s.add_edge(b, a, rel);
                        }
                    }
                }
            }
        }
        // teleport_relation_dict[a][b]: a is inside / on top of b (OnTop wins).
        let urdf: Vec<usize> = (0..n).filter(|&i| !nodes[i].is_floor).collect();
        let mut tele: HashMap<(usize, usize), Link> = HashMap::new();
        for &a in &urdf {
            for &b in &urdf {
                if a == b {
                    continue;
                }
                if has(a, b, Rel::Inside) {
                    tele.insert((a, b), Link::Inside);
                }
                if has(a, b, Rel::OnTop) {
                    tele.insert((a, b), Link::OnTop);
                }
            }
        }
        // is_ancestor(p, c): c is inside / on top of p.
        let is_anc = |p: usize, c: usize| tele.get(&(c, p)).copied();
        let mut successors: Vec<(usize, Vec<usize>)> = urdf
            .iter()
            .map(|&p| {
                (
                    p,
                    urdf.iter()
                        .copied()
                        .filter(|&c| c != p && is_anc(p, c).is_some())
                        .collect(),
                )
            })
            .collect();
        let mut levels: Vec<Vec<usize>> = Vec::new();
        while !successors.is_empty() {
            let level: Vec<usize> = successors
                .iter()
                .filter(|(_, v)| v.is_empty())
                .map(|(k, _)| *k)
                .collect();
            if level.is_empty() {
                // A cycle: the official loop would never end; leave the rest at the root.
                levels.push(successors.iter().map(|(k, _)| *k).collect());
                break;
            }
            for (_, v) in successors.iter_mut() {
                v.retain(|c| !level.contains(c));
            }
            successors.retain(|(k, _)| !level.contains(k));
            levels.push(level);
        }
        for &i in &urdf {
            s.tree[i] = Some(TreeNode {
                parent: None,
                link: None,
                children: Vec::new(),
            });
        }
        let mut leaves: Vec<usize> = levels.first().cloned().unwrap_or_default();
        for level in levels.iter().skip(1) {
            let mut next = Vec::new();
            for &leaf in &leaves {
                match level.iter().find(|&&p| is_anc(p, leaf).is_some()) {
                    Some(&p) => {
                        s.node_mut(leaf).parent = Some(p);
                        s.node_mut(p).children.push(leaf);
                    }
                    None => next.push(leaf),
                }
            }
            next.extend(level.iter().copied());
            leaves = next;
        }
        s.roots = leaves;
        for &i in &urdf {
            if let Some(p) = s.node(i).parent {
                s.node_mut(i).link = is_anc(p, i);
            }
        }
        s
    }

    pub fn idx(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    pub fn node(&self, i: usize) -> &TreeNode {
        self.tree[i].as_ref().expect("tree node")
    }

    fn node_mut(&mut self, i: usize) -> &mut TreeNode {
        self.tree[i].as_mut().expect("tree node")
    }

    pub fn in_tree(&self, i: usize) -> bool {
        self.tree[i].is_some()
    }

    /// `networkx.DiGraph.add_edge`: an existing pair keeps its place, new relation.
    pub fn add_edge(&mut self, a: usize, b: usize, rel: Rel) {
        match self.edges.iter_mut().find(|(x, y, _)| *x == a && *y == b) {
            Some(e) => e.2 = rel,
            None => self.edges.push((a, b, rel)),
        }
    }

    pub fn successors(&self, a: usize) -> Vec<(usize, Rel)> {
        self.edges
            .iter()
            .filter(|(x, _, _)| *x == a)
            .map(|&(_, y, r)| (y, r))
            .collect()
    }

    pub fn has_edges(&self, a: usize) -> bool {
        self.edges.iter().any(|(x, y, _)| *x == a || *y == a)
    }

    /// Removes every edge from or to `a`.
    pub fn remove_edges_of(&mut self, a: usize) {
        self.edges.retain(|(x, y, _)| *x != a && *y != a);
    }

    pub fn attr(&self, i: usize, p: Prop) -> Option<bool> {
        self.attrs[i].iter().find(|(q, _)| *q == p).map(|(_, v)| *v)
    }

    pub fn set_attr(&mut self, i: usize, p: Prop, v: bool) {
        if let Some(slot) = self.attrs[i].iter_mut().find(|(q, _)| *q == p) {
            slot.1 = v;
        } else {
            self.attrs[i].push((p, v));
        }
    }

    pub fn hand(&self, h: Hand) -> Option<usize> {
        match h {
            Hand::Right => self.right,
            Hand::Left => self.left,
        }
    }

    pub fn set_hand(&mut self, h: Hand, v: Option<usize>) {
        match h {
            Hand::Right => self.right = v,
            Hand::Left => self.left = v,
        }
    }

    /// `remove_ancestor`: detach `i` to the root (its subtree stays).
    pub fn to_root(&mut self, i: usize) {
        self.detach(i);
        self.node_mut(i).parent = None;
        self.node_mut(i).link = None;
        self.roots.push(i);
    }

    /// `change_ancestor`: `i` becomes the last child of `p` with `link`.
    pub fn reparent(&mut self, i: usize, p: usize, link: Option<Link>) {
        self.detach(i);
        self.node_mut(i).parent = Some(p);
        self.node_mut(i).link = link;
        self.node_mut(p).children.push(i);
    }

    fn detach(&mut self, i: usize) {
        match self.node(i).parent {
            Some(p) => self.node_mut(p).children.retain(|&c| c != i),
            None => self.roots.retain(|&c| c != i),
        }
    }

    /// Ancestors of `i` from its parent up, each with the link of the node below it.
    pub fn ancestors(&self, i: usize) -> Vec<(usize, Option<Link>)> {
        let mut out = Vec::new();
        if !self.in_tree(i) {
            return out;
        }
        let mut cur = i;
        while let Some(p) = self.node(cur).parent {
            out.push((p, self.node(cur).link));
            cur = p;
            if out.len() > self.names.len() {
                break;
            }
        }
        out
    }

    /// `get_all_inhand_objects`: the held object and its subtree.
    pub fn inhand_objects(&self, h: Hand) -> HashSet<usize> {
        let mut out = HashSet::new();
        if let Some(i) = self.hand(h) {
            let mut stack = vec![i];
            while let Some(x) = stack.pop() {
                out.insert(x);
                if let Some(n) = &self.tree[x] {
                    stack.extend(n.children.iter().copied());
                }
            }
        }
        out
    }

    /// `get_state_dict`: what the goal check reads.
    pub fn state_dict(&self) -> StateDict {
        let mut nodes: HashMap<String, NodeState> = HashMap::new();
        for (i, name) in self.names.iter().enumerate() {
            let mut props: HashSet<String> = self.attrs[i]
                .iter()
                .map(|(p, _)| p.name().to_string())
                .collect();
            if self.in_tree(i) {
                for p in ["inhandofrobot", "inlefthandofrobot", "inrighthandofrobot"] {
                    props.insert(p.to_string());
                }
            }
            let mut states: HashSet<String> = self.attrs[i]
                .iter()
                .filter(|(_, v)| *v)
                .map(|(p, _)| p.name().to_string())
                .collect();
            if self.left == Some(i) {
                states.insert("inlefthandofrobot".into());
                states.insert("inhandofrobot".into());
            } else if self.right == Some(i) {
                states.insert("inrighthandofrobot".into());
                states.insert("inhandofrobot".into());
            }
            nodes.insert(name.clone(), NodeState { states, props });
        }
        let mut edges: Vec<(String, String, String)> = self
            .edges
            .iter()
            .map(|&(a, b, r)| {
                (
                    self.names[a].clone(),
                    r.name().to_string(),
                    self.names[b].clone(),
                )
            })
            .collect();
        // Direct parents only: the official transitive-`inside` loop compares a
        // stale variable and never fires (with no edge at all it would raise;
        // the reference run guards that case the same way).
        for (i, t) in self.tree.iter().enumerate() {
            let Some(t) = t else { continue };
            let Some(p) = t.parent else { continue };
            let rel = match t.link {
                Some(Link::OnTop) => "ontop",
                Some(Link::Inside) => "inside",
                None => continue,
            };
            edges.push((
                self.names[i].clone(),
                rel.to_string(),
                self.names[p].clone(),
            ));
        }
        for name in &self.names {
            if name.contains("_part_") || !nodes[name].states.contains("sliced") {
                continue;
            }
            let (p0, p1) = (format!("{name}_part_0"), format!("{name}_part_1"));
            let (Some(s0), Some(s1)) = (nodes.get(&p0), nodes.get(&p1)) else {
                continue;
            };
            let states: HashSet<String> = s0.states.intersection(&s1.states).cloned().collect();
            let of = |n: &str| -> HashSet<(String, String)> {
                edges
                    .iter()
                    .filter(|(f, _, _)| f == n)
                    .map(|(_, r, t)| (r.clone(), t.clone()))
                    .collect()
            };
            let shared: HashSet<(String, String)> =
                of(&p0).intersection(&of(&p1)).cloned().collect();
            edges.retain(|(f, _, _)| f != name);
            edges.extend(shared.into_iter().map(|(r, t)| (name.clone(), r, t)));
            nodes.get_mut(name).expect("node").states = states;
        }
        StateDict {
            nodes,
            edges: edges.into_iter().collect(),
        }
    }
}

#[derive(Debug, Clone)]
pub struct NodeState {
    pub states: HashSet<String>,
    pub props: HashSet<String>,
}

/// The official state dict: node states / properties and relation edges.
#[derive(Debug, Clone)]
pub struct StateDict {
    pub nodes: HashMap<String, NodeState>,
    /// `(from, relation, to)`.
    pub edges: HashSet<(String, String, String)>,
}

/// Why the official goal check raises.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckError {
    #[error("goal literal {0:?}: AssertionError (object lacks the state)")]
    NoSuchState(Vec<String>),
    #[error("goal literal {0:?}: KeyError (object not in the scene)")]
    UnknownObject(Vec<String>),
    #[error("goal literal {0:?}: AssertionError (unexpected length)")]
    Length(Vec<String>),
}

/// `GraphState.check_success`: per top-level goal, whether any official option holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalCheck {
    pub success: bool,
    pub subgoal_success: Vec<bool>,
}

impl StateDict {
    fn lit_holds(
        &self,
        lit: &Lit,
        ig: &dyn Fn(&str) -> Option<String>,
    ) -> Result<bool, CheckError> {
        let tokens: Vec<String> = lit.tokens().iter().map(|s| s.to_string()).collect();
        let err_obj = || CheckError::UnknownObject(tokens.clone());
        let negated = tokens.iter().any(|t| t == "not");
        let body = if negated { &tokens[1..] } else { &tokens[..] };
        let state = |s: &str| {
            if s == "toggled_on" {
                "toggledon".to_string()
            } else {
                s.to_string()
            }
        };
        let v = match body.len() {
            2 => {
                let node = ig(&body[1]).ok_or_else(err_obj)?;
                let n = self.nodes.get(&node).ok_or_else(err_obj)?;
                let st = state(&body[0]);
                if !n.props.contains(&st) {
                    return Err(CheckError::NoSuchState(tokens.clone()));
                }
                n.states.contains(&st)
            }
            3 => {
                let from = ig(&body[1]).ok_or_else(err_obj)?;
                let to = ig(&body[2]).ok_or_else(err_obj)?;
                self.edges.contains(&(from, state(&body[0]), to))
            }
            _ => return Err(CheckError::Length(tokens.clone())),
        };
        Ok(v != negated)
    }

    /// The official graph check over the truncated options.
    pub fn check(
        &self,
        goals: &[Goal],
        ig: &dyn Fn(&str) -> Option<String>,
    ) -> Result<GoalCheck, CheckError> {
        let mut subgoal_success = Vec::new();
        for g in goals {
            let mut ok = false;
            for option in &g.options {
                let mut all = true;
                for lit in option {
                    if !self.lit_holds(lit, ig)? {
                        all = false;
                        break;
                    }
                }
                if all {
                    ok = true;
                    break;
                }
            }
            subgoal_success.push(ok);
        }
        Ok(GoalCheck {
            success: subgoal_success.iter().all(|&b| b),
            subgoal_success,
        })
    }

    /// Full BDDL semantics on this state (the stand-in for iGibson's physical
    /// `task.check_success()`): indexes of satisfied goals.
    pub fn full_check(&self, goals: &[Goal], ig: &dyn Fn(&str) -> Option<String>) -> Vec<bool> {
        let atom = |l: &Lit| -> bool {
            let names: Option<Vec<String>> = l.args.iter().map(|a| ig(a)).collect();
            let Some(names) = names else { return false };
            match names.as_slice() {
                [o] => {
                    let st = if l.pred == "toggled_on" {
                        "toggledon"
                    } else {
                        l.pred.as_str()
                    };
                    self.nodes.get(o).is_some_and(|n| n.states.contains(st))
                }
                [a, b] => self.edges.contains(&(a.clone(), l.pred.clone(), b.clone())),
                _ => false,
            }
        };
        goals.iter().map(|g| evaluate(&g.cond, &atom)).collect()
    }
}
