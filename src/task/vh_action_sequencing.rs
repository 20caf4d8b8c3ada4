//! VirtualHome action sequencing, scored exactly like eai-eval 1.0.5
//! (`evaluation/action_sequencing/scripts/evaluate_results.py`): instance
//! selection by the gold test, reply parsing, the grammar checks, execution
//! in the symbolic simulator with the official error analysis, goal checks on
//! the state reached, and the official summary metrics.
//!
//! Where the official code crashes, the instance is scored as the evaluator
//! would have scored it with the crash removed, and the result says so
//! (`official_crash`):
//! * an action key that is not exactly upper case (`"walk"`: `KeyError` in the
//!   argument-count check) — the count is looked up under the upper-cased
//!   name and the plan runs as written (the simulator upper-cases actions,
//!   the action-goal check sees the original text);
//! * `LOOKAT_SHORT` / `LOOKAT_LONG` (`TypeError` in `UnknownExecutor`) — the
//!   executor's intended UNSEEN_OBJECT;
//! * a failure with error code UNSEEN_OBJECT or none at all (e.g. PUTOBJBACK of
//!   an object never grabbed, WALK to an object in no room: `AssertionError:
//!   Unknown error code`) — the plan stops there as not executable with
//!   `unseen_object` / `unknown_error`, counted in no runtime-error metric;
//! * a converted line the script parser rejects (`ScriptParseException`) —
//!   `unknown_error` likewise;
//! * a metric whose denominator is zero (`ZeroDivisionError`) — reported as
//!   0.0 and listed in [`Metrics::zero_denominators`].

use super::vh_as_reply::{Parsed, ReplyAction, parse_reply, py_str, to_json};
use super::vh_scene_cache::ScoringScene;
use crate::data::{Instance, VhEdgeGoal, VhNodeGoal, VhScene, VhScript};
use crate::py::hash::{PySet, str_hash};
use crate::sim::virtualhome::{
    ErrorCode, History, Scene, SceneError, St, StepChange, VhState, execute, parse_script_line,
    relabel_temporal_order,
};
use serde::Serialize;
use serde_json::Value;
use std::collections::HashMap;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ScoreError {
    #[error(
        "instance {0} is not a VirtualHome instance; score VirtualHome action-sequencing instances only"
    )]
    NotVirtualHome(String),
    #[error("instance {id}: {source}")]
    Scene { id: String, source: SceneError },
}

/// An instance's script and the initial scene of its scoring scene (`id`
/// names the instance in the error).
pub fn script_and_scene<'i>(
    instance: &'i Instance,
    vh: &ScoringScene,
    id: &str,
) -> Result<(&'i VhScript, Scene), ScoreError> {
    let script = instance
        .data
        .vh_script()
        .ok_or_else(|| ScoreError::NotVirtualHome(id.to_string()))?;
    let scene = Scene::from_compact(&vh.initial).map_err(|source| ScoreError::Scene {
        id: id.to_string(),
        source,
    })?;
    Ok((script, scene))
}

/// `eval_utils.valid_actions`: the action space the grammar check accepts
/// (no PLUGIN, PLUGOUT, RELEASE) with its argument counts.
pub fn valid_action_arity(name: &str) -> Option<usize> {
    Some(match name {
        "SLEEP" | "WAKEUP" | "STANDUP" => 0,
        "PUTBACK" | "PUTIN" | "POUR" => 2,
        "DRINK" | "EAT" | "CUT" | "TOUCH" | "LOOKAT" | "LOOKAT_SHORT" | "LOOKAT_MEDIUM"
        | "LOOKAT_LONG" | "WATCH" | "READ" | "TYPE" | "PUSH" | "PULL" | "MOVE" | "SQUEEZE"
        | "RINSE" | "SCRUB" | "WASH" | "GRAB" | "SWITCHOFF" | "SWITCHON" | "CLOSE" | "FIND"
        | "WALK" | "OPEN" | "POINTAT" | "PUTOBJBACK" | "RUN" | "SIT" | "TURNTO" | "WIPE"
        | "PUTON" | "PUTOFF" | "GREET" | "DROP" | "LIE" => 1,
        _ => return None,
    })
}

/// Everything about one instance that does not depend on the reply.
#[derive(Debug, Clone)]
pub struct AsInstance {
    pub id: String,
    scene: Scene,
    /// `f"{class_name}_{id}"` of the relevant objects → id.
    relevant: HashMap<String, u32>,
    gold_program: Vec<String>,
    node_goals: Vec<VhNodeGoal>,
    edge_goals: Vec<VhEdgeGoal>,
    /// In the official `list(set(...))` order.
    action_goals: Vec<String>,
    /// The instance's own final graph satisfies its goals (else it is not scored).
    pub gold_test_passed: bool,
}

fn dedup<T: PartialEq + Clone>(items: &[T]) -> Vec<T> {
    let mut out: Vec<T> = Vec::new();
    for i in items {
        if !out.contains(i) {
            out.push(i.clone());
        }
    }
    out
}

impl AsInstance {
    /// Prepares an instance from its parsed scene file.
    pub fn new(instance: &Instance, vh: &VhScene) -> Result<AsInstance, ScoreError> {
        let scene = ScoringScene::from_scene(vh).map_err(|source| ScoreError::Scene {
            id: instance
                .id
                .package_form(crate::data::Task::ActionSequencing),
            source,
        })?;
        AsInstance::from_scoring(instance, &scene)
    }

    /// Prepares an instance from what the scorer reads of its scene (the
    /// derived scene cache holds these).
    pub fn from_scoring(instance: &Instance, vh: &ScoringScene) -> Result<AsInstance, ScoreError> {
        let id = instance
            .id
            .package_form(crate::data::Task::ActionSequencing);
        let (script, scene) = script_and_scene(instance, vh, &id)?;
        let relevant = vh
            .relevant
            .iter()
            .filter_map(|&i| scene.class_name(i).map(|c| (format!("{c}_{i}"), i)))
            .collect();
        let node_goals = dedup(&script.goal.nodes);
        let edge_goals = dedup(&script.goal.edges);
        let action_goals = python_set_order(&script.goal.actions);
        let nodes_ok = node_goals.iter().all(|g| {
            vh.final_nodes
                .iter()
                .find(|n| n.id == g.id)
                .is_some_and(|n| n.states.contains(&g.state))
        });
        let edge_counted = edge_goals.iter().any(|g| {
            vh.final_edges()
                .any(|(from, rel, to)| from == g.from_id && to == g.to_id && rel == g.relation_type)
        }) as usize;
        Ok(AsInstance {
            id,
            scene,
            relevant,
            gold_program: script.program.iter().map(|s| s.to_string()).collect(),
            gold_test_passed: nodes_ok && edge_counted == edge_goals.len(),
            node_goals,
            edge_goals,
            action_goals,
        })
    }
}

/// `list(set(items))` under `PYTHONHASHSEED=0`: the order in which the
/// official code sees the de-duplicated action goals.
fn python_set_order(items: &[String]) -> Vec<String> {
    let mut set = PySet::new();
    for s in items {
        set.add(str_hash(s), s.clone());
    }
    set.iter().map(|(_, s)| s.clone()).collect()
}

/// How an instance ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Its own gold program fails the official goal check: not scored.
    Excluded,
    ParsingError,
    HallucinationError,
    ParameterError,
    /// Exactly the gold program: counted executable, never simulated or goal-scored.
    GoldCopy,
    /// Simulated to the end.
    Executable,
    /// Simulation stopped at a failing step.
    NotExecutable,
}

/// One simulated step.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    pub action: String,
    pub ok: bool,
    /// Official error name (`missing_step`, ...) when the step failed.
    pub error_type: Option<String>,
    pub messages: Vec<String>,
    pub change: StepChange,
}

#[derive(Debug, Clone, Serialize)]
pub struct GoalCheck<G> {
    pub goal: G,
    pub met: bool,
}

/// Each goal of an instance and whether the official check counts it as met.
/// Shared by action sequencing and subgoal decomposition.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GoalChecks {
    pub nodes: Vec<GoalCheck<VhNodeGoal>>,
    /// Action sequencing: `met` = counted by the official check, which stops
    /// at the first met edge goal.
    pub edges: Vec<GoalCheck<VhEdgeGoal>>,
    pub actions: Vec<GoalCheck<String>>,
}

/// Which goals were met on the state reached, with the official counts.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GoalReport {
    #[serde(flatten)]
    pub checks: GoalChecks,
    pub node_matched: usize,
    pub edge_matched: usize,
    pub action_matched: usize,
    pub all_success: bool,
}

/// The result of one instance; also what the TUI shows.
#[derive(Debug, Clone, Serialize)]
pub struct InstanceResult {
    pub id: String,
    pub verdict: Verdict,
    /// `error_info.json`'s `error_type`: `parsing error`, `hallucination error`,
    /// `parameter error`, `wrong_temporal_order`, `missing_step`, `affordance_error`
    /// (and `unseen_object` / `unknown_error` where the official code crashes).
    pub error_type: Option<String>,
    pub error_action: Option<String>,
    /// `error_info.json`'s `actions`.
    pub actions: Value,
    pub executable: bool,
    /// 2 for a parse exception (the official code counts it twice), else 0 or 1.
    pub parsing_count: u32,
    pub steps: Vec<Step>,
    pub first_failure: Option<usize>,
    pub goals: GoalReport,
    /// Counted runtime errors by official code (0, 1, 2, 4).
    pub runtime_errors: Vec<ErrorCode>,
    /// What the official evaluator raises on this instance, if it does.
    pub official_crash: Option<String>,
    pub goal_totals: (usize, usize, usize),
}

impl InstanceResult {
    fn new(inst: &AsInstance, verdict: Verdict) -> InstanceResult {
        InstanceResult {
            id: inst.id.clone(),
            verdict,
            error_type: None,
            error_action: None,
            actions: Value::Null,
            executable: false,
            parsing_count: 0,
            steps: Vec::new(),
            first_failure: None,
            goals: GoalReport::default(),
            runtime_errors: Vec::new(),
            official_crash: None,
            goal_totals: (
                inst.node_goals.len(),
                inst.edge_goals.len(),
                inst.action_goals.len(),
            ),
        }
    }

    /// Whether the instance enters the official denominators.
    pub fn scored(&self) -> bool {
        self.verdict != Verdict::Excluded
    }
}

/// Convenience: prepare and score in one call.
pub fn score_instance(
    instance: &Instance,
    vh: &VhScene,
    llm_output: &str,
) -> Result<InstanceResult, ScoreError> {
    Ok(score(&AsInstance::new(instance, vh)?, llm_output))
}

fn grammar(
    inst: &AsInstance,
    actions: &[ReplyAction],
    r: &mut InstanceResult,
) -> Option<Vec<String>> {
    r.actions = to_json(actions);
    if actions
        .iter()
        .any(|a| valid_action_arity(&a.name.to_uppercase()).is_none())
        || actions.iter().any(|a| {
            a.args.chunks(2).any(|p| {
                !inst
                    .relevant
                    .contains_key(&format!("{}_{}", py_str(&p[0]), py_str(&p[1])))
            })
        })
    {
        r.verdict = Verdict::HallucinationError;
        r.error_type = Some("hallucination error".into());
        return None;
    }
    for a in actions {
        let arity = match valid_action_arity(&a.name) {
            Some(n) => n,
            None => {
                r.official_crash.get_or_insert_with(|| {
                    format!("KeyError: '{}' in check_action_grammar", a.name)
                });
                valid_action_arity(&a.name.to_uppercase()).expect("checked above")
            }
        };
        if a.args.len() / 2 != arity {
            r.verdict = Verdict::ParameterError;
            r.error_type = Some("parameter error".into());
            return None;
        }
    }
    Some(
        actions
            .iter()
            .map(|a| {
                let mut line = format!("[{}]", a.name);
                for p in a.args.chunks(2) {
                    let key = format!("{}_{}", py_str(&p[0]), py_str(&p[1]));
                    line.push_str(&format!(" <{}> ({})", py_str(&p[0]), inst.relevant[&key]));
                }
                line
            })
            .collect(),
    )
}

/// Scores one reply against a prepared instance.
pub fn score(inst: &AsInstance, llm_output: &str) -> InstanceResult {
    if !inst.gold_test_passed {
        return InstanceResult::new(inst, Verdict::Excluded);
    }
    let mut r = InstanceResult::new(inst, Verdict::ParsingError);
    if let Some(why) = super::limits::reply_too_large(llm_output) {
        r.parsing_count = 2;
        r.error_type = Some("parsing error".into());
        r.error_action = Some(why);
        return r;
    }
    let actions = match parse_reply(llm_output) {
        Parsed::Exception(_) => {
            r.parsing_count = 2;
            r.error_type = Some("parsing error".into());
            return r;
        }
        Parsed::Actions(a) => a,
    };
    if actions.is_empty() || actions.iter().any(|a| a.args.len() % 2 != 0) {
        r.parsing_count = 1;
        r.actions = to_json(&actions);
        r.error_type = Some("parsing error".into());
        return r;
    }
    let Some(lines) = grammar(inst, &actions, &mut r) else {
        return r;
    };
    r.actions = Value::Array(lines.iter().cloned().map(Value::String).collect());
    if lines == inst.gold_program {
        r.verdict = Verdict::GoldCopy;
        r.executable = true;
        r.error_type = None;
        r.actions = Value::Null;
        return r;
    }
    simulate(inst, &lines, &mut r);
    r
}

fn simulate(inst: &AsInstance, lines: &[String], r: &mut InstanceResult) {
    let scene = &inst.scene;
    let mut state = scene.initial_state();
    let mut history = History::new(scene.initial());
    let mut done: Vec<&str> = Vec::new();
    let mut stop: Option<ErrorCode> = None;
    for line in lines {
        let outcome = parse_script_line(line)
            .map_err(|e| {
                r.official_crash
                    .get_or_insert_with(|| format!("ScriptParseException: {e}"));
                (ErrorCode::UnknownError, vec![e.to_string()])
            })
            .and_then(|sl| {
                execute(scene, &mut state, &sl).map_err(|f| {
                    let f = relabel_temporal_order(scene, &history, f);
                    if let Some(c) = &f.official_crash {
                        r.official_crash.get_or_insert_with(|| c.clone());
                    }
                    let code = match f.code {
                        None => {
                            r.official_crash.get_or_insert_with(|| {
                                "AssertionError: Unknown error code None".into()
                            });
                            ErrorCode::UnknownError
                        }
                        Some(c @ (ErrorCode::UnseenObject | ErrorCode::UnknownError)) => {
                            r.official_crash.get_or_insert_with(|| {
                                format!("AssertionError: Unknown error code {}", c as u8)
                            });
                            c
                        }
                        Some(c) => c,
                    };
                    (code, f.messages)
                })
            });
        match outcome {
            Ok(change) => {
                r.steps.push(Step {
                    action: line.clone(),
                    ok: true,
                    error_type: None,
                    messages: Vec::new(),
                    change: change.clone(),
                });
                done.push(line);
                history.push(change);
                // The official loop records `env_state.to_dict()` after each
                // executed step, which changes the sets' iteration order.
                state.refresh_py_order();
            }
            Err((code, messages)) => {
                r.steps.push(Step {
                    action: line.clone(),
                    ok: false,
                    error_type: Some(code.name().to_lowercase()),
                    messages,
                    change: StepChange::default(),
                });
                if matches!(
                    code,
                    ErrorCode::WrongTemporalOrder
                        | ErrorCode::MissingStep
                        | ErrorCode::AffordanceError
                        | ErrorCode::AdditionalStep
                ) {
                    r.runtime_errors.push(code);
                }
                if code != ErrorCode::AdditionalStep {
                    r.first_failure = Some(r.steps.len() - 1);
                    r.error_action = Some(line.clone());
                    stop = Some(code);
                    break;
                }
            }
        }
    }
    r.executable = stop.is_none();
    r.verdict = if r.executable {
        Verdict::Executable
    } else {
        Verdict::NotExecutable
    };
    r.error_type = stop.map(|c| c.name().to_lowercase());
    r.goals = check_goals(inst, &state, &done.join(" "));
}

fn check_goals(inst: &AsInstance, state: &VhState, done: &str) -> GoalReport {
    let scene = &inst.scene;
    let mut g = GoalReport::default();
    for goal in &inst.node_goals {
        let met = St::parse(&goal.state)
            .is_some_and(|s| s.name() == goal.state && state.has_state(scene, goal.id, s));
        g.node_matched += met as usize;
        g.checks.nodes.push(GoalCheck {
            goal: goal.clone(),
            met,
        });
    }
    let mut counted = false;
    for goal in &inst.edge_goals {
        let present = !counted
            && crate::sim::virtualhome::Rel::parse(&goal.relation_type).is_some_and(|r| {
                r.name() == goal.relation_type && state.has(goal.from_id, r, goal.to_id)
            });
        if present {
            counted = true;
            g.edge_matched = 1;
        }
        g.checks.edges.push(GoalCheck {
            goal: goal.clone(),
            met: present,
        });
    }
    let mut start = 0;
    let mut failed = false;
    for goal in &inst.action_goals {
        let mut met = false;
        if !failed {
            for option in goal.split('|') {
                let option = option.to_uppercase().replace(' ', "");
                if let Some(i) = done.get(start..).and_then(|rest| rest.find(&option)) {
                    start += i + option.len();
                    met = true;
                    break;
                }
            }
            failed = !met;
        }
        g.action_matched += met as usize;
        g.checks.actions.push(GoalCheck {
            goal: goal.clone(),
            met,
        });
    }
    g.all_success = g.node_matched == inst.node_goals.len()
        && g.edge_matched == inst.edge_goals.len()
        && g.action_matched == inst.action_goals.len();
    g
}

/// The official summary: dotted keys in `summary.json` order, values rounded
/// like the official code (percentages; execution success to 1 decimal).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    pub values: Vec<(String, f64)>,
    /// Keys whose denominator was zero (the official code raises ZeroDivisionError).
    pub zero_denominators: Vec<String>,
}

impl Metrics {
    pub fn get(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    /// The nested `summary.json` object.
    pub fn to_official_json(&self) -> Value {
        let mut root = serde_json::Map::new();
        for (key, v) in &self.values {
            let mut node = &mut root;
            let parts: Vec<&str> = key.split('.').collect();
            for p in &parts[..parts.len() - 1] {
                node = node
                    .entry(p.to_string())
                    .or_insert_with(|| Value::Object(Default::default()))
                    .as_object_mut()
                    .expect("object");
            }
            node.insert(parts[parts.len() - 1].to_string(), serde_json::json!(v));
        }
        Value::Object(root)
    }
}

/// Python's `round(x, digits)` (correctly rounded, via exact decimal formatting).
fn py_round(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().unwrap_or(x)
}

/// `summary.json` over the results of one response file.
pub fn summarize(results: &[InstanceResult]) -> Metrics {
    let scored: Vec<&InstanceResult> = results.iter().filter(|r| r.scored()).collect();
    let n = scored.len();
    let count = |f: &dyn Fn(&InstanceResult) -> usize| scored.iter().map(|r| f(r)).sum::<usize>();
    let (tn, te, ta) = (
        count(&|r| r.goal_totals.0),
        count(&|r| r.goal_totals.1),
        count(&|r| r.goal_totals.2),
    );
    let (mn, me, ma) = (
        count(&|r| r.goals.node_matched),
        count(&|r| r.goals.edge_matched),
        count(&|r| r.goals.action_matched),
    );
    let errors = |c: ErrorCode| count(&|r| r.runtime_errors.iter().filter(|&&e| e == c).count());
    let mut zero = Vec::new();
    let mut values = Vec::new();
    let mut put = |key: &str, num: usize, den: usize, digits: usize| {
        let v = if den == 0 {
            zero.push(key.to_string());
            0.0
        } else {
            py_round(100.0 * num as f64 / den as f64, digits)
        };
        values.push((key.to_string(), v));
    };
    put(
        "goal_evaluation.task_success_rate",
        count(&|r| r.goals.all_success as usize),
        n,
        4,
    );
    put("goal_evaluation.state_goal", mn, tn, 4);
    put("goal_evaluation.relation_goal", me, te, 4);
    put("goal_evaluation.action_goal", ma, ta, 4);
    put("goal_evaluation.total_goal", mn + me + ma, tn + te + ta, 4);
    put(
        "trajectory_evaluation.execution_success_rate",
        count(&|r| r.executable as usize),
        n,
        1,
    );
    put(
        "trajectory_evaluation.grammar_error.parsing",
        count(&|r| r.parsing_count as usize),
        n,
        4,
    );
    put(
        "trajectory_evaluation.grammar_error.hallucination",
        count(&|r| (r.verdict == Verdict::HallucinationError) as usize),
        n,
        4,
    );
    put(
        "trajectory_evaluation.grammar_error.predicate_argument_number",
        count(&|r| (r.verdict == Verdict::ParameterError) as usize),
        n,
        4,
    );
    put(
        "trajectory_evaluation.runtime_error.wrong_order",
        errors(ErrorCode::WrongTemporalOrder),
        n,
        4,
    );
    put(
        "trajectory_evaluation.runtime_error.missing_step",
        errors(ErrorCode::MissingStep),
        n,
        4,
    );
    put(
        "trajectory_evaluation.runtime_error.affordance_error",
        errors(ErrorCode::AffordanceError),
        n,
        4,
    );
    put(
        "trajectory_evaluation.runtime_error.additional_step",
        errors(ErrorCode::AdditionalStep),
        n,
        4,
    );
    Metrics {
        values,
        zero_denominators: zero,
    }
}

#[cfg(test)]
mod tests {
    use super::python_set_order;

    fn v(items: &[&str]) -> Vec<String> {
        items.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn action_goals_iterate_in_cpython_set_order() {
        // PYTHONHASHSEED=0: TOUCH lands in slot 3, LOOKAT|WATCH in slot 7,
        // whatever the insertion order; duplicates collapse.
        let want = v(&["TOUCH", "LOOKAT|WATCH"]);
        assert_eq!(python_set_order(&v(&["LOOKAT|WATCH", "TOUCH"])), want);
        assert_eq!(
            python_set_order(&v(&["TOUCH", "LOOKAT|WATCH", "TOUCH"])),
            want
        );
    }
}
