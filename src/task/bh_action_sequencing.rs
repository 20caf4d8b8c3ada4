//! BEHAVIOR action sequencing as `ActionSequenceEvaluator` scores it: the
//! reply's first `[...]` evaluated as a Python literal, the format checks
//! (parsing / hallucination / arguments), execution on the symbolic
//! evolving graph with the official error precedence (ADDITIONAL_STEP, which
//! lets execution go on, > AFFORDANCE > WRONG_TEMPORAL_ORDER > MISSING), the
//! graph goal check over the truncated options (`task_success_rate`), and the
//! goal rates. iGibson's physical goal check after a teleport replay is not
//! available: `all_goal_satisfied_ig` and the state / relation / total goal
//! rates are the full BDDL goal evaluated on the final symbolic state.

use crate::data::bddl::{BINARY_STATES, UNARY_STATES};
use crate::py::PyVal;
use crate::py::literal::{LiteralError, eval_literal};
use crate::py::{round, strip};
use crate::sim::behavior::graph::StateDict;
use crate::sim::behavior::{Action, Scene, World};
use serde::Serialize;
use serde_json::{Map, Value, json};

/// One executed step (`execution_info`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    pub step: usize,
    pub action: String,
    pub object: String,
    /// `None` when the handler raised.
    pub execution_success: Option<bool>,
    /// `(error_type, error_reason)` as printed, or `unknown_execution_error`.
    pub errors: Vec<(String, String)>,
    /// What the step changed in the state dict (empty when it failed).
    pub change: StepChange,
}

/// The net effect of one step on the state dict, as VirtualHome's steps
/// report theirs: relations that appeared or went, states gained and lost.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepChange {
    /// `(from, relation, to)`, sorted.
    pub edges_added: Vec<(String, String, String)>,
    pub edges_removed: Vec<(String, String, String)>,
    pub nodes: Vec<NodeChange>,
}

/// The states one object gained and lost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeChange {
    pub name: String,
    pub added: Vec<String>,
    pub removed: Vec<String>,
}

impl StepChange {
    fn between(before: &StateDict, after: &StateDict) -> StepChange {
        let sorted = |a: &StateDict, b: &StateDict| {
            let mut v: Vec<(String, String, String)> =
                a.edges.difference(&b.edges).cloned().collect();
            v.sort();
            v
        };
        let mut nodes: Vec<NodeChange> = after
            .nodes
            .iter()
            .filter_map(|(name, now)| {
                let was = before.nodes.get(name)?;
                let mut added: Vec<String> = now.states.difference(&was.states).cloned().collect();
                let mut removed: Vec<String> =
                    was.states.difference(&now.states).cloned().collect();
                added.sort();
                removed.sort();
                (!added.is_empty() || !removed.is_empty()).then(|| NodeChange {
                    name: name.clone(),
                    added,
                    removed,
                })
            })
            .collect();
        nodes.sort_by(|a, b| a.name.cmp(&b.name));
        StepChange {
            edges_added: sorted(after, before),
            edges_removed: sorted(before, after),
            nodes,
        }
    }
}

/// `goal_rst` of the official log (weights from `get_goal_state`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GoalRst {
    pub all_goal_satisfied_ig: bool,
    /// The graph check; `None` after a format error (not executed).
    pub all_goal_satisfied_graph: Option<bool>,
    pub tot_edge_predicates: f64,
    pub tot_node_predicates: f64,
    pub satisfied_edge_predicates: f64,
    pub satisfied_node_predicates: f64,
    /// Per top-level goal: the symbolic stand-in of the physical check.
    pub satisfied: Vec<bool>,
    /// Per top-level goal: the official graph check (empty when not executed).
    pub graph_subgoals: Vec<bool>,
}

/// The scored reply of one demo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AsResult {
    pub identifier: String,
    /// `error_type` in the official key order (`parsing`, `hullucination`,
    /// `arguments`, `execution_success`, then runtime `ErrorType.X` keys).
    pub error_type: Map<String, Value>,
    pub goal: GoalRst,
    pub steps: Vec<Step>,
    pub parsed_actions: usize,
    /// Why the reply gave no actions when a limit did it: the list nests past
    /// CPython's limits (the official `parse_response` catches the error), or
    /// the reply is over eaiw's size limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parse_note: Option<String>,
    /// The official evaluator raises outside its guards: the worker dies and
    /// the demo is missing from the official log and summary.
    pub crash: Option<String>,
}

impl AsResult {
    pub fn format_error(&self) -> Option<String> {
        let found = ["parsing", "hullucination", "arguments"]
            .iter()
            .find_map(|k| {
                self.error_type
                    .get(*k)
                    .and_then(Value::as_str)
                    .map(|s| format!("{k}: {s}"))
            })?;
        Some(match &self.parse_note {
            Some(why) => format!("{found} ({why})"),
            None => found,
        })
    }
}

/// `parse_response`: dict items of the first `[...]` with `action` and
/// `object`, and why `eval` gave up when the list nests too deeply.
fn parse(reply: Option<&str>) -> (Vec<PyVal>, Option<String>) {
    let Some(r) = reply else {
        return (Vec::new(), None);
    };
    if let Some(why) = super::limits::reply_too_large(r) {
        return (Vec::new(), Some(why));
    }
    let (Some(start), Some(end)) = (r.find('['), r.find(']')) else {
        return (Vec::new(), None);
    };
    if end < start {
        return (Vec::new(), None);
    }
    match eval_literal(&r[start..=end]) {
        Ok(PyVal::List(items)) => (
            items
                .into_iter()
                .filter(|i| i.get("action").is_some() && i.get("object").is_some())
                .collect(),
            None,
        ),
        Err(LiteralError::TooDeep(why)) => (
            Vec::new(),
            Some(format!("eval of the reply's list raised {why}")),
        ),
        _ => (Vec::new(), None),
    }
}

enum Format {
    Ok(Vec<(String, String)>),
    Error(&'static str, String),
    Crash(String),
}

/// `evaluate_format`.
fn check_format(scene: &Scene, actions: &[PyVal]) -> Format {
    if actions.is_empty() {
        return Format::Error("parsing", "No actions found".into());
    }
    let mut out = Vec::new();
    for a in actions {
        let name = a.get("action").expect("parsed");
        if !name.hashable() {
            return Format::Crash(format!("TypeError: unhashable action name {}", name.repr()));
        }
        let known = matches!(name, PyVal::Str(s) if Action::parse(s).is_some());
        if !known {
            return Format::Error(
                "hullucination",
                format!("action {} not found", name.to_py_str()),
            );
        }
        let PyVal::Str(objects) = a.get("object").expect("parsed") else {
            return Format::Crash("AttributeError: the object is not a string (.strip())".into());
        };
        for o in strip(objects).split(',') {
            let o = strip(o);
            if scene.initial.idx(o).is_none() {
                return Format::Error("hullucination", format!("object {o} not found"));
            }
        }
        let PyVal::Str(name) = name else {
            unreachable!("checked")
        };
        out.push((name.clone(), objects.clone()));
    }
    for (name, objects) in &out {
        let n = strip(objects).split(',').count();
        let two = Action::parse(name).expect("checked").arity() == 2;
        if n != 1 && n != 2 {
            return Format::Error("arguments", format!("wrong arguments: {objects}"));
        }
        if (n == 2) != two {
            return Format::Error(
                "arguments",
                format!("wrong arguments: {objects} for action {name}"),
            );
        }
    }
    Format::Ok(out)
}

/// `get_goal_state` on a state: the goal weights and the full-semantics check.
fn goal_rst(scene: &Scene, state: &crate::sim::behavior::GraphState) -> GoalRst {
    let sd = state.state_dict();
    let ig = |b: &str| scene.ig(b).map(str::to_string);
    let satisfied = sd.full_check(&scene.goals, &ig);
    let mut g = GoalRst {
        all_goal_satisfied_ig: satisfied.iter().all(|&b| b),
        ..GoalRst::default()
    };
    for (goal, &ok) in scene.goals.iter().zip(&satisfied) {
        let edge = BINARY_STATES
            .iter()
            .any(|r| goal.terms.iter().any(|t| t == r));
        let node = UNARY_STATES
            .iter()
            .any(|r| goal.terms.iter().any(|t| t == r));
        let n = (edge as u8 + node as u8) as f64;
        if n == 0.0 {
            continue;
        }
        let (we, wn) = (edge as u8 as f64 / n, node as u8 as f64 / n);
        g.tot_edge_predicates += we;
        g.tot_node_predicates += wn;
        if ok {
            g.satisfied_edge_predicates += we;
            g.satisfied_node_predicates += wn;
        }
    }
    g.satisfied = satisfied;
    g
}

/// Scores one reply on `scene`.
pub fn score(scene: &Scene, identifier: &str, reply: Option<&str>) -> AsResult {
    let (parsed, parse_note) = parse(reply);
    let mut error_type = Map::new();
    for k in ["parsing", "hullucination", "arguments"] {
        error_type.insert(k.into(), Value::Null);
    }
    error_type.insert("execution_success".into(), json!(true));
    let mut r = AsResult {
        identifier: identifier.to_string(),
        error_type,
        goal: GoalRst::default(),
        steps: Vec::new(),
        parsed_actions: parsed.len(),
        parse_note,
        crash: None,
    };
    let actions = match check_format(scene, &parsed) {
        Format::Ok(a) => a,
        Format::Error(key, msg) => {
            r.error_type.insert(key.into(), json!(msg));
            r.error_type
                .insert("execution_success".into(), json!(false));
            r.goal = goal_rst(scene, &scene.initial);
            return r;
        }
        Format::Crash(msg) => {
            r.crash = Some(msg);
            return r;
        }
    };
    let mut world = World::new(&scene.nodes, scene.initial.clone());
    for (step, (name, objects)) in actions.iter().enumerate() {
        let action = Action::parse(name).expect("checked");
        let idx: Vec<usize> = strip(objects)
            .split(',')
            .map(|o| scene.initial.idx(strip(o)).expect("checked"))
            .collect();
        let mut s = Step {
            step,
            action: name.clone(),
            object: objects.clone(),
            execution_success: None,
            errors: Vec::new(),
            change: StepChange::default(),
        };
        let mut ok = true;
        let before = world.cur.state_dict();
        match world.apply(action, &idx) {
            Ok(out) => {
                s.execution_success = Some(out.success);
                s.change = StepChange::between(&before, &world.cur.state_dict());
                if !out.success {
                    ok = false;
                    s.errors = out
                        .errors
                        .iter()
                        .map(|e| (e.kind.official().to_string(), e.reason.clone()))
                        .collect();
                    // A dict of the printed errors: the last of a type wins.
                    let reason = |t: &str| {
                        s.errors
                            .iter()
                            .rev()
                            .find(|(k, _)| k == t)
                            .map(|(_, r)| r.clone())
                    };
                    for t in [
                        "ErrorType.ADDITIONAL_STEP",
                        "ErrorType.AFFORDANCE_ERROR",
                        "ErrorType.WRONG_TEMPORAL_ORDER",
                        "ErrorType.MISSING_STEP",
                    ] {
                        if let Some(why) = reason(t) {
                            r.error_type.insert(t.into(), json!(why));
                            ok = t == "ErrorType.ADDITIONAL_STEP";
                            break;
                        }
                    }
                }
            }
            Err(raised) => {
                s.errors = vec![("unknown_execution_error".into(), raised.0)];
                ok = false;
            }
        }
        r.steps.push(s);
        if !ok {
            r.error_type
                .insert("execution_success".into(), json!(false));
            break;
        }
    }
    let sd = world.cur.state_dict();
    match sd.check(&scene.goals, &|b| scene.ig(b).map(str::to_string)) {
        Ok(check) => {
            r.goal = goal_rst(scene, &world.cur);
            r.goal.all_goal_satisfied_graph = Some(check.success);
            r.goal.graph_subgoals = check.subgoal_success;
        }
        Err(e) => r.crash = Some(e.to_string()),
    }
    r
}

/// Official summary (`evaluate_one_llm`) over the results the official run keeps.
pub fn summarize(results: &[&AsResult]) -> Value {
    let n = results.len() as f64;
    let count = |k: &str| {
        results
            .iter()
            .filter(|r| {
                r.error_type
                    .get(k)
                    .is_some_and(|v| !v.is_null() && v != &json!(false))
            })
            .count() as f64
    };
    let sum = |f: &dyn Fn(&GoalRst) -> f64| results.iter().map(|r| f(&r.goal)).sum::<f64>();
    let rate = |x: f64, d: f64| {
        if d != 0.0 {
            json!(round(x / d, 4))
        } else {
            json!(0)
        }
    };
    let graph = results
        .iter()
        .filter(|r| r.goal.all_goal_satisfied_graph == Some(true))
        .count() as f64;
    let (sn, tn) = (
        sum(&|g| g.satisfied_node_predicates),
        sum(&|g| g.tot_node_predicates),
    );
    let (se, te) = (
        sum(&|g| g.satisfied_edge_predicates),
        sum(&|g| g.tot_edge_predicates),
    );
    json!({
        "goal_evaluation": {
            "task_success_rate": rate(graph, n),
            "state_goal": rate(sn, tn),
            "relation_goal": rate(se, te),
            "action_goal": 0,
            "total_goal": rate(sn + se, tn + te),
        },
        "trajectory_evaluation": {
            "execution_success_rate": rate(count("execution_success"), n),
            "grammar_error": {
                "parsing": rate(count("parsing"), n),
                "hallucination": rate(count("hullucination"), n),
                "predicate_argument_number": rate(count("arguments"), n),
            },
            "runtime_error": {
                "wrong_order": rate(count("ErrorType.WRONG_TEMPORAL_ORDER"), n),
                "missing_step": rate(count("ErrorType.MISSING_STEP"), n),
                "affordance": rate(count("ErrorType.AFFORDANCE_ERROR"), n),
                "additional_step": rate(count("ErrorType.ADDITIONAL_STEP"), n),
            }
        }
    })
}
