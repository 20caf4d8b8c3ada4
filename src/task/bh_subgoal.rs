//! BEHAVIOR subgoal decomposition as `subgoal_sim_utils.evaluate_task` scores
//! it: the half-JSON plan (`SubgoalPlanHalfJson`), the syntactic check (the
//! simple-TL grammar of [`super::vh_tl`], vocabulary `base_vocabulary.json`
//! plus the scene's categories), the semantic check (arity, objects in
//! scope; the object named is the first outside the scene in the iteration
//! order of the official `set` of arguments, CPython's under
//! `PYTHONHASHSEED=0`), and the runtime check: the TL path linearised, each literal
//! translated to actions (`StateActionTranslator`), executed on the symbolic
//! evolving graph with the SD error precedence (ADDITIONAL > WRONG_ORDER >
//! MISSING > AFFORDANCE; additional-step failures are tolerated), then the
//! graph goal check. Summary: `traj_eval_stats` and `goal_eval_stats`.
//!
//! Deviation: `or` (in a plan line or in a formula) is resolved to its first
//! alternative where the official code calls an unseeded `random.choice`;
//! such results are flagged `nondeterministic`.

use super::vh_tl::{Prim, Tl, TlError, TlVocab, parse_tl};
use crate::py::dynamic::type_name;
use crate::py::hash::{PySet, str_hash};
use crate::py::round;
use crate::sim::behavior::graph::GoalCheck;
use crate::sim::behavior::{Action, Scene, World};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::HashMap;

/// `resources/base_vocabulary.json`.
#[derive(Debug, Clone, Deserialize)]
pub struct SdVocab {
    pub states: Vec<String>,
    pub actions: Vec<String>,
    pub state_param: HashMap<String, usize>,
    pub action_param: HashMap<String, usize>,
}

/// The official report category of a demo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    NotParseable,
    Hallucination,
    Runtime,
    GoalUnreachable,
    Correct,
}

/// What the hallucination report says.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hallucination {
    pub unknown_primitive: bool,
    /// `IncorrectParamLength` is False in the official dict.
    pub param_length: bool,
    /// `ObjectNotInScene` is False in the official dict.
    pub not_in_scene: bool,
    pub message: String,
}

/// One entry of the runtime report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuntimeError {
    pub subgoal: Option<String>,
    pub action: Option<(String, String)>,
    pub error_type: Vec<String>,
    pub error_info: Vec<String>,
}

/// The scored plan of one demo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SdResult {
    pub identifier: String,
    pub kind: Kind,
    pub detail: String,
    pub hallucination: Option<Hallucination>,
    pub executable: bool,
    /// The reported action sequence (`{action, object}` pairs).
    pub actions: Vec<(String, String)>,
    pub runtime_report: Vec<RuntimeError>,
    /// `check_success` after replaying the reported actions.
    pub goal_info: Option<GoalCheck>,
    pub nondeterministic: bool,
}

impl SdResult {
    pub fn success(&self) -> bool {
        self.kind == Kind::Correct
    }

    fn new(identifier: &str, kind: Kind, detail: String) -> SdResult {
        SdResult {
            identifier: identifier.to_string(),
            kind,
            detail,
            hallucination: None,
            executable: false,
            actions: Vec::new(),
            runtime_report: Vec::new(),
            goal_info: None,
            nondeterministic: false,
        }
    }
}

/// `translate_addressable_obj_into_tl_obj`.
pub fn tl_name(name: &str) -> String {
    if name.contains("toggled") {
        return "toggledon".into();
    }
    if !name.contains('_') {
        return name.to_string();
    }
    let n = name.replace('.', "_");
    let (head, last) = n.rsplit_once('_').expect("has _");
    format!("{head}.{last}")
}

/// `SubgoalPlanHalfJson`: the plan's lines after the official preprocessing.
fn plan_lines(reply: &str, nondet: &mut bool) -> Result<Vec<String>, String> {
    if let Some(why) = super::limits::reply_too_large(reply) {
        return Err(why);
    }
    let text = crate::py::strip(reply)
        .replace("}}", "}")
        .replace("toggled.on", "toggledon")
        .replace("t-shirt", "shirt");
    let re = regex::Regex::new(r"\{[^{}]*\}").expect("regex");
    let obj = re
        .find(&text)
        .and_then(|m| serde_json::from_str::<Value>(m.as_str()).ok())
        .filter(|v| v.get("output").is_some_and(Value::is_array))
        .ok_or_else(|| format!("Failed to extract json object from the plan string: {reply}"))?;
    let mut out = Vec::new();
    for v in obj["output"].as_array().expect("checked") {
        let s = v
            .as_str()
            .ok_or_else(|| format!("'{}' object has no attribute 'strip'", type_name(v)))?;
        let s = crate::py::strip(s);
        if s.is_empty() || s.contains("agent") {
            continue;
        }
        if ["forall", "exists", "forpairs", "forn", "fornpairs"]
            .iter()
            .any(|q| s.contains(q))
        {
            continue;
        }
        let alts: Vec<&str> = s.split(" or ").collect();
        if alts.iter().any(|a| *a != alts[0]) {
            *nondet = true;
        }
        if !alts[0].is_empty() {
            out.push(alts[0].to_string());
        }
    }
    Ok(out)
}

/// `sample_a_determined_path_from_tl_expr`: literals in order (first `or` branch).
fn path(t: &Tl, nondet: &mut bool, out: &mut Vec<Tl>) -> Result<(), String> {
    match t {
        Tl::Prim(_) => out.push(t.clone()),
        Tl::Then(items) | Tl::And(items) => {
            for i in items {
                path(i, nondet, out)?;
            }
        }
        Tl::Or(items) => {
            if items.iter().any(|i| i != &items[0]) {
                *nondet = true;
            }
            path(&items[0], nondet, out)?;
        }
        // `demorgan_expassion`, then `expr.arg` of what it returns: only a
        // `Not` has one, so `not (a and b)` (an `Or`), `not (a or b)` (an
        // `And`) and `not not a` (the primitive) raise AttributeError.
        Tl::Not(inner) => match inner.as_ref() {
            Tl::Prim(_) => out.push(t.clone()),
            Tl::And(_) => return Err(no_arg("SimpleTLOr")),
            Tl::Or(_) => return Err(no_arg("SimpleTLAnd")),
            Tl::Not(x) => match x.as_ref() {
                Tl::Not(y) if matches!(y.as_ref(), Tl::Prim(_)) => out.push(x.as_ref().clone()),
                Tl::Not(_) => path(x, nondet, out)?,
                Tl::Prim(_) => return Err(no_arg("SimpleTLPrimitive")),
                Tl::And(_) => return Err(no_arg("SimpleTLAnd")),
                Tl::Or(_) => return Err(no_arg("SimpleTLOr")),
                Tl::Then(_) => return Err(no_arg("SimpleTLThen")),
                _ => return Err("Unknown expression type.".into()),
            },
            Tl::Then(_) => {
                return Err("De Morgan's law is not applicable to temporal order.".into());
            }
            _ => return Err("Unknown expression type.".into()),
        },
        _ => return Err("Unknown expression type.".into()),
    }
    Ok(())
}

/// The AttributeError of `expr.arg` on an expression without one.
fn no_arg(class: &str) -> String {
    format!("'{class}' object has no attribute 'arg'")
}

/// An action of the translator: name and `, `-joined addressable objects.
type Act = (String, String);

fn addr(tl: &str) -> String {
    tl.replace('.', "_")
}

/// `StateActionTranslator` over the current inventory.
struct Translator<'a> {
    right: Option<&'a str>,
    left: Option<&'a str>,
}

impl Translator<'_> {
    fn hand_of(&self, obj: &str) -> Option<&'static str> {
        let o = addr(obj);
        if self.left.is_some_and(|l| l.contains(&o)) {
            Some("left")
        } else if self.right.is_some_and(|r| r.contains(&o)) {
            Some("right")
        } else {
            None
        }
    }

    fn act(action: &str, args: &[&str], hand: Option<&str>) -> Act {
        let name = match hand {
            Some(h) => action.replace("<hand>", &h.to_uppercase()),
            None => action.to_string(),
        };
        (
            name,
            args.iter().map(|a| addr(a)).collect::<Vec<_>>().join(", "),
        )
    }

    fn spare_right(&self) -> (&'static str, Vec<Act>) {
        Self::spare("right", self.right)
    }

    fn spare_left(&self) -> (&'static str, Vec<Act>) {
        Self::spare("left", self.left)
    }

    /// `hand` freed: its release when it holds something.
    fn spare(hand: &'static str, held: Option<&str>) -> (&'static str, Vec<Act>) {
        let release = held.map(|o| Self::act("<hand>_RELEASE", &[o], Some(hand)));
        (hand, release.into_iter().collect())
    }

    /// `spare_hand_not_important`: its "important items" are objects compared
    /// with names, so a full right hand is always released.
    fn spare_any(&self) -> (&'static str, Vec<Act>) {
        if self.right.is_none() {
            ("right", Vec::new())
        } else if self.left.is_none() {
            ("left", Vec::new())
        } else {
            self.spare_right()
        }
    }

    /// The hand holding `obj`, or a grasp with a free (else the right) hand.
    fn holding(&self, obj: &str) -> (&'static str, Vec<Act>) {
        if let Some(h) = self.hand_of(obj) {
            return (h, Vec::new());
        }
        let (hand, mut list) = if self.right.is_none() {
            ("right", Vec::new())
        } else if self.left.is_none() {
            ("left", Vec::new())
        } else {
            self.spare_right()
        };
        list.push(Self::act("<hand>_GRASP", &[obj], Some(hand)));
        (hand, list)
    }

    fn positive(&self, p: &Prim) -> Vec<Vec<Act>> {
        let a = |i: usize| p.args.get(i).map(String::as_str).unwrap_or("");
        let place = |action: &str| {
            let (hand, mut list) = self.holding(a(0));
            list.push(Self::act(action, &[a(1)], Some(hand)));
            vec![list]
        };
        let simple = |action: &str| {
            let (_, mut list) = self.spare_any();
            list.push(Self::act(action, &[a(0)], None));
            vec![list]
        };
        match p.name.as_str() {
            "inside" => place("<hand>_PLACE_INSIDE"),
            "ontop" | "onfloor" => place("<hand>_PLACE_ONTOP"),
            "nextto" | "touching" => place("<hand>_PLACE_NEXTTO"),
            "under" => place("<hand>_PLACE_UNDER"),
            "cooked" | "burnt" => simple("COOK"),
            "frozen" => simple("FREEZE"),
            "open" => simple("OPEN"),
            "sliced" => simple("SLICE"),
            "soaked" => simple("SOAK"),
            "toggledon" => simple("TOGGLE_ON"),
            "holds_rh" => {
                let (_, mut list) = self.spare_right();
                list.push(Self::act("RIGHT_GRASP", &[a(0)], None));
                vec![list]
            }
            "holds_lh" => {
                let (_, mut list) = self.spare_left();
                list.push(Self::act("LEFT_GRASP", &[a(0)], None));
                vec![list]
            }
            _ => Vec::new(),
        }
    }

    fn negative(&self, p: &Prim) -> Vec<Vec<Act>> {
        let a = |i: usize| p.args.get(i).map(String::as_str).unwrap_or("");
        let simple = |action: &str| {
            let (hand, mut list) = self.spare_any();
            list.push(Self::act(action, &[a(0)], Some(hand)));
            vec![list]
        };
        match p.name.as_str() {
            "inside" => {
                let (_, mut list) = self.holding(a(0));
                list.push(Self::act("RIGHT_RELEASE", &[a(0)], None));
                vec![list]
            }
            "dusty" | "stained" => simple("CLEAN"),
            "frozen" => simple("UNFREEZE"),
            "open" => simple("CLOSE"),
            "toggledon" => simple("TOGGLE_OFF"),
            "holds_rh" => vec![if self.hand_of(a(0)) == Some("right") {
                self.spare_right().1
            } else {
                Vec::new()
            }],
            "holds_lh" => vec![if self.hand_of(a(0)) == Some("left") {
                self.spare_left().1
            } else {
                Vec::new()
            }],
            _ => Vec::new(),
        }
    }

    /// `check_nextto_ontop_to_action` + `map_nextto_ontop_to_action`.
    fn combined(&self, cur: &Tl, next: Option<&Tl>) -> Option<Vec<Vec<Act>>> {
        let (Tl::Prim(p1), Some(Tl::Prim(p2))) = (cur, next) else {
            return None;
        };
        let ontop = |p: &Prim| p.name == "ontop" || p.name == "onfloor";
        let nextto = |p: &Prim| p.name == "nextto" || p.name == "touching";
        let arg = |p: &Prim, i: usize| p.args.get(i).cloned().unwrap_or_default();
        let (top, near) = if ontop(p1)
            && nextto(p2)
            && (arg(p1, 0) == arg(p2, 0) || arg(p1, 0) == arg(p2, 1))
        {
            (p1, p2)
        } else if nextto(p1) && ontop(p2) && (arg(p1, 0) == arg(p2, 0) || arg(p1, 1) == arg(p2, 0))
        {
            (p2, p1)
        } else {
            return None;
        };
        let (receivee, receiver) = (arg(top, 0), arg(top, 1));
        let (hand, mut list) = self.holding(&receivee);
        let other = if receivee == arg(near, 1) {
            arg(near, 0)
        } else {
            arg(near, 1)
        };
        list.push(Self::act(
            "<hand>_PLACE_NEXTTO_ONTOP",
            &[&other, &receiver],
            Some(hand),
        ));
        Some(vec![list])
    }
}

/// SD keeps one error of a compound failure: ADDITIONAL > WRONG_ORDER > MISSING > AFFORDANCE.
fn compound(types: Vec<String>, infos: Vec<String>) -> (Vec<String>, Vec<String>) {
    if types.len() <= 1 {
        return (types, infos);
    }
    for t in [
        "ErrorType.ADDITIONAL_STEP",
        "ErrorType.WRONG_TEMPORAL_ORDER",
        "ErrorType.MISSING_STEP",
        "ErrorType.AFFORDANCE_ERROR",
    ] {
        if let Some(i) = types.iter().position(|x| x == t) {
            return (vec![t.to_string()], vec![infos[i].clone()]);
        }
    }
    (types, infos)
}

/// `eval_subgoal_apply_action`: `Err` when the official code raises.
fn apply(
    world: &mut World,
    scene: &Scene,
    act: &Act,
) -> Result<(bool, Vec<String>, Vec<String>), String> {
    let action = Action::parse(&act.0).ok_or_else(|| format!("KeyError: '{}'", act.0))?;
    let objs = act
        .1
        .split(',')
        .map(|o| {
            let o = crate::py::strip(o);
            scene
                .initial
                .idx(o)
                .ok_or_else(|| format!("KeyError: '{o}'"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let out = world.apply(action, &objs).map_err(|e| e.0)?;
    let types = out
        .errors
        .iter()
        .map(|e| e.kind.official().to_string())
        .collect();
    let infos = out.errors.iter().map(|e| e.info.clone()).collect();
    Ok((out.success, types, infos))
}

fn prim_text(t: &Tl) -> String {
    match t {
        Tl::Prim(p) => p.to_string(),
        Tl::Not(x) => format!("Not({})", prim_text(x)),
        _ => String::new(),
    }
}

/// Scores one reply (the plan the official lookup finds, or `None`).
pub fn score(scene: &Scene, vocab: &SdVocab, identifier: &str, reply: Option<&str>) -> SdResult {
    let not_parseable = |msg: String| SdResult::new(identifier, Kind::NotParseable, msg);
    let Some(reply) = reply else {
        return not_parseable("Failed to get the plan string for the task".into());
    };
    let mut nondet = false;
    let lines = match plan_lines(reply, &mut nondet) {
        Ok(l) => l,
        Err(e) => return not_parseable(e),
    };
    if let Some(why) = super::limits::too_many_subgoals(lines.len()) {
        return not_parseable(why);
    }
    let formula = lines.join(" then ");
    let mut predicates = vocab.states.clone();
    let mut relevant = Vec::new();
    for o in scene.objects.iter().filter(|o| !o.ig_name.is_empty()) {
        let cat = o.synset.replace('.', "_");
        if !predicates.contains(&cat) {
            predicates.push(cat);
        }
        relevant.push(tl_name(&o.ig_name));
    }
    let tl_vocab = TlVocab {
        predicates: &predicates,
        actions: &vocab.actions,
    };
    let tl = match parse_tl(&formula, &tl_vocab) {
        Ok(t) => t,
        Err(TlError::UnknownPrimitive(name)) => {
            let mut r = SdResult::new(
                identifier,
                Kind::Hallucination,
                format!("Unknown primitive: {name}"),
            );
            r.hallucination = Some(Hallucination {
                unknown_primitive: true,
                param_length: false,
                not_in_scene: false,
                message: format!("Unknown primitive: {name}"),
            });
            r.nondeterministic = nondet;
            return r;
        }
        Err(e) => return not_parseable(format!("{e:?}")),
    };
    // Semantic check: arity (a KeyError for names without an arity), then objects.
    let (props, acts) = tl.primitives();
    if let Some(why) = super::limits::too_many_subgoals(props.len() + acts.len()) {
        return not_parseable(why);
    }
    let mut param_ok = true;
    let mut message = String::new();
    for (p, table) in props
        .iter()
        .map(|p| (p, &vocab.state_param))
        .chain(acts.iter().map(|p| (p, &vocab.action_param)))
    {
        if p.args.is_empty() {
            return not_parseable("object of type 'NoneType' has no len()".into());
        }
        let Some(&n) = table.get(&p.name) else {
            return not_parseable(format!("KeyError: '{}'", p.name));
        };
        if n != p.args.len() {
            param_ok = false;
            message.push_str(&format!(
                "Primitive {p} has incorrect number of parameters\n"
            ));
            break;
        }
    }
    // `extract_args` collects the arguments in a `set`: the object reported
    // is the first outside the scene in that set's iteration order.
    let mut args: PySet<&str> = PySet::new();
    for a in props.iter().chain(&acts).flat_map(|p| &p.args) {
        args.add(str_hash(a), a.as_str());
    }
    args.discard(str_hash("<wildcard>"), &"<wildcard>");
    let outside = args
        .iter()
        .map(|(_, a)| *a)
        .find(|a| !relevant.iter().any(|r| r == a));
    let scene_ok = outside.is_none();
    if let Some(o) = outside {
        message.push_str(&format!("Object {o} is not in the scene\n"));
    }
    if !param_ok || !scene_ok {
        let mut r = SdResult::new(identifier, Kind::Hallucination, message.clone());
        r.hallucination = Some(Hallucination {
            unknown_primitive: false,
            param_length: !param_ok,
            not_in_scene: !scene_ok,
            message,
        });
        r.nondeterministic = nondet;
        return r;
    }
    let mut literals = Vec::new();
    if let Err(e) = path(&tl, &mut nondet, &mut literals) {
        return not_parseable(e);
    }

    let mut r = match runtime(scene, identifier, &literals) {
        Ok(r) => r,
        Err(e) => not_parseable(e),
    };
    r.nondeterministic = nondet;
    r
}

/// The runtime check (the BFS has one candidate per literal, so it is a walk).
fn runtime(scene: &Scene, identifier: &str, literals: &[Tl]) -> Result<SdResult, String> {
    let ig = |b: &str| scene.ig(b).map(str::to_string);
    let mut world = World::new(&scene.nodes, scene.initial.clone());
    let mut executed: Vec<Act> = Vec::new();
    let mut errors: Vec<RuntimeError> = Vec::new();
    let mut failed: Option<Vec<Act>> = None;
    let mut i = 0;
    while i < literals.len() {
        let cur = &literals[i];
        let name = |h: Option<usize>| h.map(|x| scene.nodes[x].name.as_str());
        let tr = Translator {
            right: name(world.cur.right),
            left: name(world.cur.left),
        };
        let combined = tr.combined(cur, literals.get(i + 1));
        let is_combined = combined.is_some();
        let candidates = match (combined, cur) {
            (Some(c), _) => c,
            (None, Tl::Prim(p)) => tr.positive(p),
            (None, Tl::Not(p)) => match p.as_ref() {
                Tl::Prim(p) => tr.negative(p),
                _ => Vec::new(),
            },
            _ => Vec::new(),
        };
        let Some(set) = candidates.into_iter().next() else {
            i += 1;
            continue;
        };
        let mut done_ok: Vec<Act> = Vec::new();
        for act in &set {
            let (success, types, infos) = apply(&mut world, scene, act)?;
            if success {
                done_ok.push(act.clone());
                continue;
            }
            let (types, infos) = compound(types, infos);
            let additional = types.iter().any(|t| t == "ErrorType.ADDITIONAL_STEP");
            errors.push(RuntimeError {
                subgoal: Some(prim_text(cur)),
                action: Some(act.clone()),
                error_type: types,
                error_info: infos,
            });
            if !additional {
                let mut seq = executed.clone();
                seq.extend(done_ok.iter().cloned());
                failed = Some(seq);
                break;
            }
        }
        if failed.is_some() {
            break;
        }
        executed.extend(set);
        i += if is_combined { 2 } else { 1 };
    }
    let mut r = SdResult::new(identifier, Kind::Runtime, String::new());
    r.executable = failed.is_none();
    if r.executable {
        let check = world
            .cur
            .state_dict()
            .check(&scene.goals, &ig)
            .map_err(|e| e.to_string())?;
        if check.success {
            r.kind = Kind::Correct;
        } else {
            r.kind = Kind::GoalUnreachable;
            errors.push(RuntimeError {
                subgoal: None,
                action: None,
                error_type: vec!["ErrorType.GOAL_FAILED".into()],
                error_info: vec!["Final goal not satisfied".into()],
            });
        }
    }
    let reported = failed.unwrap_or(executed);
    // `get_action_seq_rst`: replay the reported sequence from the initial state.
    let mut replay = World::new(&scene.nodes, scene.initial.clone());
    for act in &reported {
        apply(&mut replay, scene, act)?;
    }
    r.goal_info = Some(
        replay
            .cur
            .state_dict()
            .check(&scene.goals, &ig)
            .map_err(|e| e.to_string())?,
    );
    r.actions = reported;
    r.runtime_report = errors;
    r.detail = format!("{:?}", r.kind);
    Ok(r)
}

/// `goal_eval_stats` weights of one goal check: (node, edge, satisfied node, satisfied edge).
fn goal_weights(
    vocab: &SdVocab,
    subgoals: &[Vec<String>],
    success: &[bool],
) -> (f64, f64, f64, f64) {
    let (mut n, mut e, mut sn, mut se) = (0.0, 0.0, 0.0, 0.0);
    for (terms, &ok) in subgoals.iter().zip(success) {
        let (mut node, mut edge) = (false, false);
        for t in terms {
            let t = if t == "toggled_on" {
                "toggledon"
            } else {
                t.as_str()
            };
            match vocab.state_param.get(t) {
                Some(1) => node = true,
                Some(2) => edge = true,
                _ => {}
            }
        }
        let (wn, we) = match (node, edge) {
            (true, true) => (0.5, 0.5),
            (false, true) => (0.0, 1.0),
            (true, false) => (1.0, 0.0),
            _ => (0.0, 0.0),
        };
        n += wn;
        e += we;
        if ok {
            sn += wn;
            se += we;
        }
    }
    (n, e, sn, se)
}

/// One demo of the official log: its result and the goal check the summary reads
/// (`goal_info`, else the package's initial check).
pub struct Scored<'a> {
    pub result: &'a SdResult,
    pub scene: &'a Scene,
    pub initial_subgoals: &'a [Vec<String>],
    pub initial_success: &'a [bool],
}

/// `traj_eval_stats` + `goal_eval_stats` over every demo of the log.
pub fn summarize(vocab: &SdVocab, demos: &[Scored]) -> Value {
    let n = demos.len() as f64;
    let rate = |x: f64, d: f64| {
        if d > 0.0 {
            json!(round(x / d, 4))
        } else {
            json!(0)
        }
    };
    let count = |k: Kind| demos.iter().filter(|d| d.result.kind == k).count() as f64;
    let halluc = demos.iter().filter_map(|d| d.result.hallucination.as_ref());
    let param = halluc.clone().filter(|h| h.param_length).count() as f64;
    let executable = demos
        .iter()
        .filter(|d| match d.result.kind {
            Kind::GoalUnreachable | Kind::Correct => true,
            Kind::Runtime => d.result.executable,
            _ => false,
        })
        .count() as f64;
    let (mut missing, mut additional, mut affordance, mut order) = (0.0, 0.0, 0.0, 0.0);
    for d in demos
        .iter()
        .filter(|d| matches!(d.result.kind, Kind::Runtime | Kind::Correct))
    {
        let mut one_additional = false;
        for e in &d.result.runtime_report {
            for t in &e.error_type {
                let t = t.to_lowercase();
                if t.contains("missing_step") {
                    missing += 1.0;
                } else if t.contains("additional_step") {
                    if !one_additional {
                        additional += 1.0;
                        one_additional = true;
                    }
                } else if t.contains("affordance") {
                    affordance += 1.0;
                } else if t.contains("wrong_temporal_order") {
                    order += 1.0;
                }
            }
        }
    }
    let (mut tn, mut te, mut sn, mut se) = (0.0, 0.0, 0.0, 0.0);
    for d in demos {
        let (a, b, c, e) = match &d.result.goal_info {
            Some(g) => {
                let terms: Vec<Vec<String>> =
                    d.scene.goals.iter().map(|g| g.terms.clone()).collect();
                goal_weights(vocab, &terms, &g.subgoal_success)
            }
            None => goal_weights(vocab, d.initial_subgoals, d.initial_success),
        };
        tn += a;
        te += b;
        sn += c;
        se += e;
    }
    json!({
        "goal_evaluation": {
            "task_success_rate": rate(count(Kind::Correct), n),
            "state_goal": rate(sn, tn),
            "relation_goal": rate(se, te),
            "action_goal": 0,
            "total_goal": rate(sn + se, tn + te),
        },
        "trajectory_evaluation": {
            "execution_success_rate": rate(executable, n),
            "grammar_error": {
                "parsing": rate(count(Kind::NotParseable), n),
                "hallucination": rate(count(Kind::Hallucination) - param, n),
                "predicate_argument_number": rate(param, n),
            },
            "runtime_error": {
                "wrong_order": rate(order, n),
                "missing_step": rate(missing, n),
                "affordance": rate(affordance, n),
                "additional_step": rate(additional, n),
            }
        }
    })
}
