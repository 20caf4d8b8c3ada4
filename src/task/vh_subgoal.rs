//! VirtualHome subgoal decomposition, scored like eai-eval 1.0.5
//! (`evaluation/subgoal_decomposition/`): the half-JSON reply, the TL syntax
//! and semantic checks, the translation of each subgoal into candidate
//! action lists, the breadth-first search over them in the simulator with
//! the official error analysis, the TL goal check on the trajectory, the goal
//! counts, and the summary (fractions, not percentages).
//!
//! The official code catches every exception of an instance and reports it
//! as `NotParseable`; so does this port (the message names the exception),
//! so no input makes it fail. Differences, each flagged on the result: the official code picks one
//! alternative of an `or` with `random.choice` (unseeded); this port takes
//! the first and sets `nondeterministic` when the alternatives differ.
//! Every Python exception the official code catches is `NotParseable` here too.

use super::limits::MAX_SEARCH_NODES;
use super::vh_action_sequencing::{GoalCheck, GoalChecks};
use super::vh_scene_cache::ScoringScene;
use super::vh_tl::{Prim, Tl, TlAction, TlError, TlState, TlVocab, eval_trajectory, parse_tl};
use crate::data::{DataError, EaiData, Instance, VhEdgeGoal, VhNodeGoal, VhScene};
use crate::py::hash::{PySet, str_hash};
use crate::sim::virtualhome::{
    ErrorCode, Rel, Scene, St, StepChange, VhState, execute, parse_script_line,
    relabel_temporal_order_in,
};
use regex::Regex;
use serde::Serialize;
use serde_json::Value;
use std::collections::{HashMap, VecDeque};
use std::rc::Rc;
use std::sync::OnceLock;

pub use super::vh_action_sequencing::ScoreError;

/// `resources/vocabulary.json` as the SG checker uses it.
#[derive(Debug, Clone)]
pub struct SgVocab {
    predicates: Vec<String>,
    actions: Vec<String>,
    action_arity: HashMap<String, i64>,
    predicate_arity: HashMap<String, i64>,
}

/// The vocabulary the official SG checker reads (not
/// `resources/virtualhome/vocabulary.json`, which lacks `WIPE`).
pub const VOCABULARY: &str = "virtualhome_eval/resources/vocabulary.json";

impl SgVocab {
    /// The package's [`VOCABULARY`], read and checked.
    pub fn load(data: &EaiData) -> Result<SgVocab, DataError> {
        let v: Value = data.package().read_json(VOCABULARY)?;
        Self::from_json(&v).ok_or_else(|| {
            data.package()
                .format_error(VOCABULARY, "not the vocabulary shape the scorer expects")
        })
    }

    /// From the parsed `virtualhome_eval/resources/vocabulary.json`.
    pub fn from_json(v: &Value) -> Option<SgVocab> {
        let strs = |k: &str| -> Option<Vec<String>> {
            v.get(k)?
                .as_array()?
                .iter()
                .map(|x| x.as_str().map(str::to_string))
                .collect()
        };
        let map = |k: &str| -> Option<HashMap<String, String>> {
            v.get(k)?
                .as_object()?
                .iter()
                .map(|(a, b)| b.as_str().map(|b| (a.clone(), b.to_string())))
                .collect()
        };
        let predicates = strs("tl_predicates")?;
        let (props, states, rels) = (
            strs("properties")?,
            strs("vh_states")?,
            strs("vh_relations")?,
        );
        let (to_vh, st_tl, rel_tl) = (
            map("tl_predicates_to_vh")?,
            map("vh_states_to_tl")?,
            map("vh_relations_to_tl")?,
        );
        let mut predicate_arity = HashMap::new();
        for p in &predicates {
            let vh = to_vh.get(p)?;
            let n = if props.contains(vh) || (states.contains(vh) && st_tl.get(vh) == Some(p)) {
                1
            } else if rels.contains(vh) && rel_tl.get(vh) == Some(p) {
                2
            } else {
                -1
            };
            predicate_arity.insert(p.clone(), n);
        }
        let acts = v.get("subgoal_actions")?.as_object()?;
        Some(SgVocab {
            predicates,
            actions: acts.keys().cloned().collect(),
            action_arity: acts
                .iter()
                .map(|(k, n)| n.as_i64().map(|n| (k.clone(), n)))
                .collect::<Option<_>>()?,
            predicate_arity,
        })
    }

    fn tl(&self) -> TlVocab<'_> {
        TlVocab {
            predicates: &self.predicates,
            actions: &self.actions,
        }
    }
}

/// Everything about one instance that does not depend on the reply.
#[derive(Debug, Clone)]
pub struct SgInstance {
    /// `scene_1_27_2`.
    pub id: String,
    scene: Scene,
    /// `planner.id_to_name`: initial nodes, then nodes only in the final graph.
    id_to_name: HashMap<u32, String>,
    objects: Vec<String>,
    node_goals: Vec<VhNodeGoal>,
    edge_goals: Vec<VhEdgeGoal>,
    raw_edge_goals: usize,
    action_goals: Vec<String>,
    tl_goal: Option<String>,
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
        let script = instance
            .data
            .vh_script()
            .ok_or_else(|| ScoreError::NotVirtualHome(id.clone()))?;
        let scene = Scene::from_compact(&vh.initial).map_err(|source| ScoreError::Scene {
            id: id.clone(),
            source,
        })?;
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

/// The official report kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SgCategory {
    NotParseable,
    Hallucination,
    Runtime,
    GoalUnreachable,
    Correct,
}

/// One error entry of the reported branch.
#[derive(Debug, Clone, Serialize)]
pub struct SgError {
    /// `MISSING_STEP`, ..., `GOAL_FAILED`.
    pub error_type: String,
    pub subgoal: Option<String>,
    pub action: Option<String>,
    pub messages: Vec<String>,
}

/// Goal counts of the chosen action list (`my_scene_evaluate`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SgGoalCounts {
    pub node_tot: usize,
    pub node_success: usize,
    pub edge_tot: usize,
    pub edge_success: usize,
    pub action_tot: usize,
    pub action_success: usize,
}

/// One action of the reported branch replayed from the initial state, with
/// the state change it caused.
#[derive(Debug, Clone, Serialize)]
pub struct SgStep {
    pub action: String,
    pub ok: bool,
    pub error_type: Option<String>,
    pub change: StepChange,
}

/// The result of one instance.
#[derive(Debug, Clone, Serialize)]
pub struct SgResult {
    pub id: String,
    pub category: SgCategory,
    /// The exception text (NotParseable) or the check that failed.
    pub message: String,
    pub executable: bool,
    pub incorrect_param_length: bool,
    pub object_not_in_scene: bool,
    pub unknown_primitive: bool,
    /// The subgoals after parsing, one per line of `output`.
    pub subgoals: Vec<String>,
    /// The reported branch: its actions and errors.
    pub actions: Vec<String>,
    pub errors: Vec<SgError>,
    /// The reported actions replayed from the initial state (what the goal counts see).
    pub steps: Vec<SgStep>,
    /// Counts for Runtime / GoalUnreachable / Correct; raw goal totals with 0
    /// successes otherwise.
    pub goals: SgGoalCounts,
    /// Each goal and whether the official count includes it (action goals up
    /// to the first unmet one); empty where the reply never reached the check.
    pub goal_checks: GoalChecks,
    /// An `or` with differing alternatives (the official pick is random).
    pub nondeterministic: bool,
}

impl SgResult {
    fn new(inst: &SgInstance, category: SgCategory, message: String) -> SgResult {
        SgResult {
            id: inst.id.clone(),
            category,
            message,
            executable: false,
            incorrect_param_length: false,
            object_not_in_scene: false,
            unknown_primitive: false,
            subgoals: Vec::new(),
            actions: Vec::new(),
            errors: Vec::new(),
            steps: Vec::new(),
            goals: SgGoalCounts {
                node_tot: inst.node_goals.len(),
                edge_tot: inst.raw_edge_goals,
                action_tot: inst.action_goals.len(),
                ..SgGoalCounts::default()
            },
            goal_checks: GoalChecks::default(),
            nondeterministic: false,
        }
    }
}

fn py_space(c: char) -> bool {
    c.is_whitespace() || ('\u{1c}'..='\u{1f}').contains(&c)
}

fn object_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"\{[^{}]*\}").expect("static regex"))
}

/// `re.search(r"\w+\(.*?\)", line)` with Python's `\w` (letters, numbers,
/// `_`; the regex crate's `\w` also takes marks and connector punctuation).
fn call_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"[\p{L}\p{N}_]+\(.*?\)").expect("static regex"))
}

/// `SubgoalPlanHalfJson`: the subgoal lines and whether an `or` was ambiguous.
fn read_plan(reply: &str) -> Result<(Vec<String>, bool), String> {
    if let Some(why) = super::limits::reply_too_large(reply) {
        return Err(why);
    }
    let s = reply.trim_matches(py_space).replace("}}", "}");
    let fail = || format!("Failed to extract json object from the plan string: {reply}");
    let m = object_re().find(&s).ok_or_else(fail)?;
    let v: Value = serde_json::from_str(m.as_str()).map_err(|_| fail())?;
    let lines = v.get("output").and_then(Value::as_array).ok_or_else(fail)?;
    let mut plan = Vec::new();
    let mut nondet = false;
    for l in lines {
        let l = l
            .as_str()
            .ok_or_else(|| "AttributeError: object has no attribute 'strip'".to_string())?
            .trim_matches(py_space);
        if l.is_empty() {
            continue;
        }
        if matches!(l, "SLEEP" | "WAKEUP" | "STANDUP") {
            plan.push(format!("{l}()"));
            continue;
        }
        if !call_re().is_match(l) {
            continue;
        }
        let alts: Vec<&str> = l.split(" or ").collect();
        nondet |= alts.iter().any(|a| *a != alts[0]);
        plan.push(alts[0].to_string());
    }
    Ok((plan, nondet))
}

/// `sample_a_determined_path_from_tl_expr` (first alternative of an `or`).
fn sample(t: &Tl, nondet: &mut bool) -> Result<Vec<Tl>, String> {
    Ok(match t {
        Tl::Prim(_) => vec![t.clone()],
        Tl::Then(items) | Tl::And(items) => {
            let mut out = Vec::new();
            for i in items {
                out.extend(sample(i, nondet)?);
            }
            out
        }
        Tl::Not(x) => match x.as_ref() {
            Tl::Prim(_) => vec![t.clone()],
            Tl::Not(y) => match y.as_ref() {
                Tl::Not(z) if matches!(z.as_ref(), Tl::Prim(_)) => vec![y.as_ref().clone()],
                Tl::Not(_) => sample(y, nondet)?,
                _ => return Err("AttributeError: object has no attribute 'arg'".into()),
            },
            Tl::Then(_) => {
                return Err(
                    "ValueError: De Morgan's law is not applicable to temporal order.".into(),
                );
            }
            Tl::ForN(..) => {
                return Err(
                    "NotImplementedError: De Morgan's law is not implemented for ForN.".into(),
                );
            }
            _ => return Err("AttributeError: object has no attribute 'arg'".into()),
        },
        Tl::Or(items) => {
            *nondet |= items.iter().any(|i| i != &items[0]);
            sample(&items[0], nondet)?
        }
        _ => return Err("ValueError: Unknown expression type.".into()),
    })
}

/// A TL state view of a simulator state.
struct View<'a> {
    inst: &'a SgInstance,
    state: &'a VhState,
}

impl View<'_> {
    fn object(&self, arg: &str) -> Option<u32> {
        let (name, id) = arg.rsplit_once('.')?;
        let id: u32 = id.parse().ok()?;
        (self.inst.id_to_name.get(&id).map(String::as_str) == Some(name)).then_some(id)
    }
}

impl TlState for View<'_> {
    fn holds(&self, p: &Prim) -> bool {
        let scene = &self.inst.scene;
        match p.args.as_slice() {
            [a] => {
                let Some(st) = St::parse(&p.name).filter(|s| s.name() == p.name) else {
                    return false;
                };
                let Some((name, id)) = a.rsplit_once('.') else {
                    return false;
                };
                let Ok(id) = id.parse::<u32>() else {
                    return false;
                };
                scene.class_name(id) == Some(name) && self.state.has_state(scene, id, st)
            }
            [a, b] => {
                let rel = match p.name.as_str() {
                    "ONTOP" => Rel::On,
                    "INSIDE" => Rel::Inside,
                    "BETWEEN" => Rel::Between,
                    "NEXT_TO" => Rel::Close,
                    "FACING" => Rel::Facing,
                    "HOLDS_RH" => Rel::HoldsRh,
                    "HOLDS_LH" => Rel::HoldsLh,
                    "SITTING" => Rel::Sitting,
                    _ => return false,
                };
                match (self.object(a), self.object(b)) {
                    (Some(f), Some(t)) => self.state.has(f, rel, t),
                    _ => false,
                }
            }
            _ => false,
        }
    }

    fn objects(&self) -> &[String] {
        &self.inst.objects
    }
}

/// One candidate action: the script line and its TL form.
#[derive(Clone)]
struct Act {
    line: String,
    tl: TlAction,
}

fn split_obj(arg: &str) -> Result<(String, u32), String> {
    let parts: Vec<&str> = arg.split('.').collect();
    match parts.as_slice() {
        [name, id] => id
            .parse()
            .map(|id| (name.to_string(), id))
            .map_err(|_| format!("ValueError: invalid literal for int(): '{id}'")),
        _ => Err(format!("ValueError: cannot split `{arg}` into name and id")),
    }
}

fn act(name: &str, objs: &[(String, u32)]) -> Act {
    let mut line = format!("[{name}]");
    for (n, i) in objs {
        line.push_str(&format!(" <{n}> ({i})"));
    }
    Act {
        line,
        tl: TlAction {
            name: name.to_string(),
            args: objs
                .iter()
                .map(|(n, i)| format!("{}.{i}", n.to_lowercase().replace(' ', "_")))
                .collect(),
        },
    }
}

/// `StateActionTranslator.map_primitive_to_action_set`.
fn candidates(sub: &Tl, state: &VhState, c: u32) -> Result<Vec<Vec<Act>>, String> {
    let Tl::Prim(p) = sub else {
        return Err(
            "AttributeError: 'SimpleTLNot' object has no attribute 'prop_or_action'".into(),
        );
    };
    let holding = |id: u32| state.has(c, Rel::HoldsRh, id) || state.has(c, Rel::HoldsLh, id);
    let name = p.name.as_str();
    if p.is_action {
        let objs = p
            .args
            .iter()
            .map(|a| split_obj(a))
            .collect::<Result<Vec<_>, _>>()?;
        let mut set = Vec::new();
        if matches!(name, "DRINK" | "EAT" | "READ") && !holding(split_obj(&p.args[0])?.1) {
            let o = &objs[0..1];
            set.extend([act("FIND", o), act("GRAB", o), act(name, &objs)]);
        } else if matches!(name, "LOOKAT" | "WATCH") {
            let o = &objs[0..1];
            set.extend([act("FIND", o), act("TURNTO", o), act(name, &objs)]);
        } else {
            match objs.len() {
                0 => set.push(act(name, &[])),
                1 => set.extend([act("FIND", &objs), act(name, &objs)]),
                2 => set.extend([
                    act("FIND", &objs[0..1]),
                    act("FIND", &objs[1..2]),
                    act(name, &objs),
                ]),
                _ => return Err("UnboundLocalError: core_action".into()),
            }
        }
        return Ok(vec![set]);
    }
    let objs = match p.args.len() {
        1 | 2 => p
            .args
            .iter()
            .map(|a| split_obj(a))
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Ok(Vec::new()),
    };
    let find = |o: &(String, u32)| act("FIND", std::slice::from_ref(o));
    let one = |a: &str, o: &(String, u32)| act(a, std::slice::from_ref(o));
    if let [o] = objs.as_slice() {
        let simple = match name {
            "CLOSED" => Some("CLOSE"),
            "OPEN" => Some("OPEN"),
            "ON" => Some("SWITCHON"),
            "OFF" => Some("SWITCHOFF"),
            "PLUGGED_IN" => Some("PLUGIN"),
            "PLUGGED_OUT" => Some("PLUGOUT"),
            _ => None,
        };
        return Ok(match (simple, name) {
            (Some(a), _) => vec![vec![find(o), one(a, o)]],
            (None, "CLEAN") => vec![vec![find(o), one("WIPE", o)], vec![find(o), one("WASH", o)]],
            _ => Vec::new(),
        });
    }
    let (a, b) = (&objs[0], &objs[1]);
    let grab_first = |set: &mut Vec<Act>| {
        if !holding(a.1) {
            set.extend([find(a), one("GRAB", a)]);
        }
    };
    Ok(match name {
        "ONTOP" if a.1 == c => vec![vec![find(b), one("SIT", b)], vec![find(b), one("LIE", b)]],
        "ONTOP" if b.1 == c => vec![vec![one("PUTON", a)]],
        "ONTOP" => {
            let mut set = Vec::new();
            grab_first(&mut set);
            set.extend([find(b), act("PUTBACK", &objs)]);
            vec![set]
        }
        "INSIDE" if a.1 == c => vec![vec![one("WALK", b)]],
        "INSIDE" => {
            let mut set = Vec::new();
            grab_first(&mut set);
            set.push(find(b));
            let mut s1 = set.clone();
            s1.push(act("PUTIN", &objs));
            set.push(act("POUR", &objs));
            vec![s1, set]
        }
        "NEXT_TO" if a.1 == c => vec![vec![find(b)]],
        "FACING" => vec![vec![find(b), one("TURNTO", b)]],
        "HOLDS_RH" | "HOLDS_LH" => vec![vec![find(b), one("GRAB", b)]],
        _ => Vec::new(),
    })
}

struct Node {
    state: VhState,
    actions: Vec<Act>,
    next: usize,
    history: Vec<Rc<VhState>>,
    errors: Vec<SgError>,
}

struct Search {
    executable: bool,
    feasible: Vec<(Vec<Act>, Vec<SgError>)>,
    failed: Vec<(Vec<Act>, Vec<SgError>)>,
}

/// `SubgoalRuntimeChecker.execute_subgoal_plan`.
fn search(inst: &SgInstance, subgoals: &[Tl], goal: &Tl) -> Result<Search, String> {
    let scene = &inst.scene;
    let c = scene.character();
    let mut out = Search {
        executable: false,
        feasible: Vec::new(),
        failed: Vec::new(),
    };
    let mut queue = VecDeque::new();
    queue.push_back(Node {
        state: scene.initial_state(),
        actions: Vec::new(),
        next: 0,
        history: vec![Rc::new(scene.initial_state())],
        errors: Vec::new(),
    });
    let mut nodes = 1usize;
    while let Some(mut node) = queue.pop_front() {
        if node.next == subgoals.len() {
            out.executable = true;
            let views: Vec<View> = node
                .history
                .iter()
                .map(|s| View { inst, state: s })
                .collect();
            let refs: Vec<&View> = views.iter().collect();
            let tl_actions: Vec<TlAction> = node.actions.iter().map(|a| a.tl.clone()).collect();
            if eval_trajectory(goal, &refs, &tl_actions) {
                out.feasible.push((node.actions, node.errors));
            } else {
                node.errors.push(SgError {
                    error_type: "GOAL_FAILED".into(),
                    subgoal: None,
                    action: None,
                    messages: vec!["Final goal not satisfied".into()],
                });
                out.failed.push((node.actions, node.errors));
            }
            continue;
        }
        let sub = &subgoals[node.next];
        let cands = candidates(sub, &node.state, c)?;
        if cands.is_empty() {
            node.next += 1;
            queue.push_back(node);
            continue;
        }
        for cand in cands {
            let mut state = node.state.clone();
            let mut errors = node.errors.clone();
            let mut done: Vec<Act> = Vec::new();
            let mut hist: Vec<Rc<VhState>> = Vec::new();
            let mut ok = true;
            for a in cand {
                let line =
                    parse_script_line(&a.line).map_err(|e| format!("ScriptParseException: {e}"))?;
                match execute(scene, &mut state, &line) {
                    Ok(_) => {
                        done.push(a);
                        hist.push(Rc::new(state.clone()));
                    }
                    Err(f) => {
                        if let Some(crash) = &f.official_crash {
                            return Err(crash.clone());
                        }
                        let states: Vec<&VhState> = node
                            .history
                            .iter()
                            .chain(hist.iter())
                            .map(|s| s.as_ref())
                            .collect();
                        let f =
                            relabel_temporal_order_in(scene, &states, f).map_err(str::to_string)?;
                        let code = f
                            .code
                            .ok_or_else(|| "AssertionError: Unknown error code None".to_string())?;
                        errors.push(SgError {
                            error_type: code.name().into(),
                            subgoal: Some(sub_str(sub)),
                            action: Some(a.line.clone()),
                            messages: f.messages,
                        });
                        if code != ErrorCode::AdditionalStep {
                            let mut seq = node.actions.clone();
                            seq.extend(done.iter().cloned());
                            out.failed.push((seq, errors.clone()));
                            ok = false;
                            break;
                        }
                    }
                }
            }
            if ok {
                nodes += 1;
                if nodes > MAX_SEARCH_NODES {
                    return Err(format!(
                        "the subgoal search passed eaiw's limit of {MAX_SEARCH_NODES} nodes: scored as unparseable"
                    ));
                }
                let mut actions = node.actions.clone();
                actions.extend(done);
                let mut history = node.history.clone();
                history.extend(hist);
                queue.push_back(Node {
                    state,
                    actions,
                    next: node.next + 1,
                    history,
                    errors,
                });
            }
        }
    }
    Ok(out)
}

fn sub_str(t: &Tl) -> String {
    match t {
        Tl::Prim(p) => p.to_string(),
        Tl::Not(x) => format!("Not({})", sub_str(x)),
        other => format!("{other:?}"),
    }
}

/// `get_action_seq_rst`: replay the actions from the initial state and count goals.
fn goal_counts(
    inst: &SgInstance,
    actions: &[Act],
) -> Result<(SgGoalCounts, GoalChecks, Vec<SgStep>), String> {
    let scene = &inst.scene;
    let mut state = scene.initial_state();
    let mut steps = Vec::new();
    for a in actions {
        let line = parse_script_line(&a.line).map_err(|e| format!("ScriptParseException: {e}"))?;
        let outcome = execute(scene, &mut state, &line);
        steps.push(SgStep {
            action: a.line.clone(),
            ok: outcome.is_ok(),
            error_type: outcome
                .as_ref()
                .err()
                .and_then(|f| f.code)
                .map(|c| c.name().to_string()),
            change: outcome.unwrap_or_default(),
        });
    }
    let nodes: Vec<GoalCheck<VhNodeGoal>> = inst
        .node_goals
        .iter()
        .map(|g| GoalCheck {
            goal: g.clone(),
            met: scene.class_name(g.id) == Some(g.class_name.as_str())
                && St::parse(&g.state)
                    .is_some_and(|s| s.name() == g.state && state.has_state(scene, g.id, s)),
        })
        .collect();
    let edges: Vec<GoalCheck<VhEdgeGoal>> = inst
        .edge_goals
        .iter()
        .map(|g| GoalCheck {
            goal: g.clone(),
            met: Rel::parse(&g.relation_type)
                .is_some_and(|r| r.name() == g.relation_type && state.has(g.from_id, r, g.to_id)),
        })
        .collect();
    // The official loop stops counting at the first unmet action goal.
    let mut counting = true;
    let goal_actions: Vec<GoalCheck<String>> = inst
        .action_goals
        .iter()
        .map(|goal| {
            counting = counting
                && goal
                    .split('|')
                    .any(|opt| actions.iter().any(|a| a.line.contains(opt)));
            GoalCheck {
                goal: goal.clone(),
                met: counting,
            }
        })
        .collect();
    fn met<G>(checks: &[GoalCheck<G>]) -> usize {
        checks.iter().filter(|c| c.met).count()
    }
    let (node_success, edge_success, action_success) =
        (met(&nodes), met(&edges), met(&goal_actions));
    let counts = SgGoalCounts {
        node_tot: inst.node_goals.len(),
        node_success,
        edge_tot: inst.edge_goals.len(),
        edge_success,
        action_tot: inst.action_goals.len(),
        action_success,
    };
    let checks = GoalChecks {
        nodes,
        edges,
        actions: goal_actions,
    };
    Ok((counts, checks, steps))
}

/// Scores one reply.
pub fn score(inst: &SgInstance, vocab: &SgVocab, llm_output: &str) -> SgResult {
    let mut r = SgResult::new(inst, SgCategory::NotParseable, String::new());
    if let Err(msg) = run(inst, vocab, llm_output, &mut r) {
        let keep = (r.subgoals.clone(), r.nondeterministic);
        r = SgResult::new(inst, SgCategory::NotParseable, msg);
        (r.subgoals, r.nondeterministic) = keep;
    }
    r
}

fn run(
    inst: &SgInstance,
    vocab: &SgVocab,
    llm_output: &str,
    r: &mut SgResult,
) -> Result<(), String> {
    let (plan, nondet) = read_plan(llm_output)?;
    r.subgoals = plan.clone();
    r.nondeterministic = nondet;
    if let Some(why) = super::limits::too_many_subgoals(plan.len()) {
        return Err(why);
    }
    let formula = plan.join(" then ");
    let tl = match parse_tl(&formula, &vocab.tl()) {
        Ok(t) => t,
        Err(TlError::UnknownPrimitive(name)) => {
            r.category = SgCategory::Hallucination;
            r.unknown_primitive = true;
            r.message = format!("Unknown primitive: {name}");
            return Ok(());
        }
        Err(e) => return Err(format!("{e:?}")),
    };
    // Semantic checks: argument counts (first mismatch), then objects.
    let (props, acts) = tl.primitives();
    if let Some(why) = super::limits::too_many_subgoals(props.len() + acts.len()) {
        return Err(why);
    }
    for p in props.iter().chain(acts.iter()) {
        let want = if p.is_action {
            vocab.action_arity.get(&p.name)
        } else {
            vocab.predicate_arity.get(&p.name)
        };
        if want.copied() != Some(p.args.len() as i64) {
            r.incorrect_param_length = true;
            r.message = format!("Primitive {p} has incorrect number of parameters\n");
            break;
        }
    }
    // `extract_args` collects the arguments in a `set`: the object reported
    // is the first outside the scene in that set's iteration order
    // (CPython's, under PYTHONHASHSEED=0).
    let mut args: PySet<&str> = PySet::new();
    for a in props.iter().chain(acts.iter()).flat_map(|p| &p.args) {
        args.add(str_hash(a), a.as_str());
    }
    args.discard(str_hash("<wildcard>"), &"<wildcard>");
    for (_, &a) in args.iter() {
        let ok = match a.split_once('.') {
            Some((name, id)) => id
                .parse::<u32>()
                .ok()
                .and_then(|id| inst.id_to_name.get(&id))
                .is_some_and(|n| !n.is_empty() && n == name),
            None => inst.id_to_name.values().any(|n| n == a),
        };
        if !ok {
            r.object_not_in_scene = true;
            r.message
                .push_str(&format!("Object {a} is not in the scene\n"));
            break;
        }
    }
    if r.incorrect_param_length || r.object_not_in_scene {
        r.category = SgCategory::Hallucination;
        return Ok(());
    }
    let goal_text = inst
        .tl_goal
        .as_deref()
        .filter(|g| !g.is_empty())
        .ok_or("AssertionError: Failed to get final goal formula")?;
    let goal = parse_tl(goal_text, &vocab.tl()).map_err(|e| match e {
        TlError::UnknownPrimitive(n) => format!("Unknown primitive: {n}"),
        e => format!("{e:?}"),
    })?;
    let mut nd = r.nondeterministic;
    let subgoals = sample(&tl, &mut nd)?;
    r.nondeterministic = nd;
    let found = search(inst, &subgoals, &goal)?;
    r.executable = found.executable;
    let chosen = if !found.feasible.is_empty() {
        r.category = SgCategory::Correct;
        let mut best = &found.feasible[0];
        for f in &found.feasible {
            if f.1.len() < best.1.len() {
                best = f;
            }
        }
        best
    } else {
        r.category = if found.executable {
            SgCategory::GoalUnreachable
        } else {
            SgCategory::Runtime
        };
        let goal_failed: Vec<&(Vec<Act>, Vec<SgError>)> = found
            .failed
            .iter()
            .filter(|f| f.1.iter().any(|e| e.error_type == "GOAL_FAILED"))
            .collect();
        let pool: Vec<&(Vec<Act>, Vec<SgError>)> = if goal_failed.is_empty() {
            found.failed.iter().collect()
        } else {
            goal_failed
        };
        let Some(mut best) = pool.first().copied() else {
            return Err(
                "AttributeError: 'SubgoalRuntimeChecker' object has no attribute 'goal_info'"
                    .into(),
            );
        };
        for f in pool {
            if f.1.len() < best.1.len() || (f.1.len() == best.1.len() && f.0.len() > best.0.len()) {
                best = f;
            }
        }
        best
    };
    r.actions = chosen.0.iter().map(|a| a.line.clone()).collect();
    r.errors = chosen.1.clone();
    (r.goals, r.goal_checks, r.steps) = goal_counts(inst, &chosen.0)?;
    Ok(())
}

/// The official summary, in `summary.json` order (fractions rounded to 4 digits).
pub fn summarize(results: &[SgResult]) -> Vec<(String, f64)> {
    // Results are keyed by identifier: a later duplicate replaces an earlier one.
    let mut by_id: HashMap<&str, &SgResult> = HashMap::new();
    for r in results {
        by_id.insert(r.id.as_str(), r);
    }
    let all: Vec<&SgResult> = by_id.into_values().collect();
    let n = all.len();
    let count = |f: &dyn Fn(&SgResult) -> usize| all.iter().map(|r| f(r)).sum::<usize>();
    let cat = |c: SgCategory| count(&|r| (r.category == c) as usize);
    let runtime = |t: &str| {
        count(&|r| {
            if matches!(r.category, SgCategory::Runtime | SgCategory::Correct) {
                r.errors.iter().filter(|e| e.error_type == t).count()
            } else {
                0
            }
        })
    };
    let with_additional = count(&|r| {
        (matches!(r.category, SgCategory::Runtime | SgCategory::Correct)
            && r.errors.iter().any(|e| e.error_type == "ADDITIONAL_STEP")) as usize
    });
    let param =
        count(&|r| (r.category == SgCategory::Hallucination && r.incorrect_param_length) as usize);
    let frac = |a: usize, b: usize| {
        if b == 0 {
            0.0
        } else {
            format!("{:.4}", a as f64 / b as f64).parse().unwrap_or(0.0)
        }
    };
    let g = |f: &dyn Fn(&SgGoalCounts) -> usize| all.iter().map(|r| f(&r.goals)).sum::<usize>();
    let (nt, ns) = (g(&|c| c.node_tot), g(&|c| c.node_success));
    let (et, es) = (g(&|c| c.edge_tot), g(&|c| c.edge_success));
    let (at, asu) = (g(&|c| c.action_tot), g(&|c| c.action_success));
    let executable = count(&|r| {
        (matches!(
            r.category,
            SgCategory::Correct | SgCategory::GoalUnreachable
        ) || (r.category == SgCategory::Runtime && r.executable)) as usize
    });
    vec![
        (
            "trajectory_evaluation.execution_success_rate".into(),
            frac(executable, n),
        ),
        (
            "trajectory_evaluation.grammar_error.parsing".into(),
            frac(cat(SgCategory::NotParseable), n),
        ),
        (
            "trajectory_evaluation.grammar_error.hallucination".into(),
            frac(cat(SgCategory::Hallucination) - param, n),
        ),
        (
            "trajectory_evaluation.grammar_error.predicate_argument_number".into(),
            frac(param, n),
        ),
        (
            "trajectory_evaluation.runtime_error.wrong_order".into(),
            frac(runtime("WRONG_TEMPORAL_ORDER"), n),
        ),
        (
            "trajectory_evaluation.runtime_error.missing_step".into(),
            frac(runtime("MISSING_STEP"), n),
        ),
        (
            "trajectory_evaluation.runtime_error.additional_step".into(),
            frac(with_additional, n),
        ),
        (
            "trajectory_evaluation.runtime_error.affordance".into(),
            frac(runtime("AFFORDANCE_ERROR"), n),
        ),
        (
            "goal_evaluation.task_success_rate".into(),
            frac(cat(SgCategory::Correct), n),
        ),
        ("goal_evaluation.state_goal".into(), frac(ns, nt)),
        ("goal_evaluation.relation_goal".into(), frac(es, et)),
        ("goal_evaluation.action_goal".into(), frac(asu, at)),
        (
            "goal_evaluation.overall_goal".into(),
            frac(ns + es + asu, nt + et + at),
        ),
    ]
}
