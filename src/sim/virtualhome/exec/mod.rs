//! The action executors of `execution.py:ScriptExecutor`: for each action the
//! official checks in their official order (the first failing check decides
//! the error code and the recorded missing precondition) and the official
//! effects. Only ids matter (`instance_selection=True`). [`execute`]
//! dispatches each action to its family's module; [`effect`] applies what a
//! successful one changes.

mod ctx;
mod effect;
mod hands;
mod inert;
mod posture;
mod states;

use super::script::{Action, ScriptLine};
use super::state::{Scene, StepChange, VhState};
use super::types::{Rel, St};
use ctx::Ctx;
use effect::Effect;
use serde::Serialize;

/// `ExecutionInfo.error_type` codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ErrorCode {
    WrongTemporalOrder = 0,
    MissingStep = 1,
    AffordanceError = 2,
    UnseenObject = 3,
    AdditionalStep = 4,
    UnknownError = 5,
}

impl ErrorCode {
    /// The official upper-case name (`error_code_to_type`).
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::WrongTemporalOrder => "WRONG_TEMPORAL_ORDER",
            ErrorCode::MissingStep => "MISSING_STEP",
            ErrorCode::AffordanceError => "AFFORDANCE_ERROR",
            ErrorCode::UnseenObject => "UNSEEN_OBJECT",
            ErrorCode::AdditionalStep => "ADDITIONAL_STEP",
            ErrorCode::UnknownError => "UNKNOWN_ERROR",
        }
    }
}

/// A precondition recorded by a failing check, for the temporal-order checker.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum Precond {
    /// `{"from_id", "relation", "to_id"}`; `-1` = any object; the relation is
    /// matched as a substring (`HOLDS` matches `HOLDS_RH`).
    Edge {
        from_id: i64,
        relation: &'static str,
        to_id: i64,
    },
    /// `{"id", "state"}`.
    Node { id: u32, state: St },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Connective {
    And,
    Or,
}

/// Why an action failed: the last assigned error code (`None` when the
/// official executor fails without assigning one), the recorded
/// preconditions `(negate, precondition)`, the messages, and, where the
/// official Python raises instead of returning, what it raises.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Failure {
    pub code: Option<ErrorCode>,
    pub preconds: Vec<(bool, Precond)>,
    pub connective: Option<Connective>,
    pub messages: Vec<String>,
    pub official_crash: Option<String>,
}

impl Failure {
    fn code(code: ErrorCode, msg: String) -> Failure {
        Failure {
            code: Some(code),
            messages: vec![msg],
            ..Failure::default()
        }
    }

    fn missing(msg: String, negate: bool, pre: Precond) -> Failure {
        Failure {
            code: Some(ErrorCode::MissingStep),
            preconds: vec![(negate, pre)],
            messages: vec![msg],
            ..Failure::default()
        }
    }

    fn crash(mut self, what: &str) -> Failure {
        self.official_crash = Some(what.to_string());
        self
    }

    fn no_free_hand(c: u32) -> Failure {
        Failure {
            connective: Some(Connective::Or),
            ..Failure::missing(
                format!("character {c} does not have a free hand"),
                true,
                edge(c, "HOLDS", -1),
            )
        }
    }
}

fn edge(from: u32, relation: &'static str, to: i64) -> Precond {
    Precond::Edge {
        from_id: from as i64,
        relation,
        to_id: to,
    }
}

type Check = Result<(), Failure>;

/// Executes one script line on `state` like
/// `MotionPlanner.my_execute_primitive_action_eval`: on success the state is
/// changed and the net change returned; on failure the state is unchanged.
pub fn execute(
    scene: &Scene,
    state: &mut VhState,
    line: &ScriptLine,
) -> Result<StepChange, Failure> {
    let cx = Ctx {
        scene,
        c: scene.character(),
    };
    let obj = line.args.first().copied();
    let subj = line.args.get(1).copied();
    // `state.get_state_node(obj)`: ids that are no node of the scene are `None`.
    let node = obj.filter(|&id| scene.contains(id));
    let dest = subj.filter(|&id| scene.contains(id));
    let unseen = |id: Option<u32>| {
        Failure::code(
            ErrorCode::UnseenObject,
            format!("<{}> cannot be found", id.map_or(-1, |i| i as i64)),
        )
    };
    let on_node = |f: &dyn Fn(u32) -> Result<Effect, Failure>| match node {
        Some(n) => f(n),
        None => Err(unseen(obj)),
    };
    let on_two = |f: &dyn Fn(u32, u32) -> Result<Effect, Failure>| match (node, dest) {
        (Some(src), Some(dest)) => f(src, dest),
        (None, _) => Err(unseen(obj)),
        (_, None) => Err(unseen(subj)),
    };
    state.begin();
    let s: &VhState = state;
    let a = line.action;
    use Action::*;
    let plan: Result<Effect, Failure> = match a {
        Walk | Run => {
            match node {
                Some(n) => posture::walk(&cx, s, n),
                None => Err(unseen(obj)
                    .crash("AttributeError: 'NoneType' object has no attribute 'category'")),
            }
        }
        Find => match node {
            Some(n) => posture::find(&cx, s, n),
            None => {
                Err(unseen(obj).crash("AttributeError: 'NoneType' object has no attribute 'id'"))
            }
        },
        Sit | Lie => on_node(&|n| posture::sit_or_lie(&cx, s, n, a == Sit)),
        Standup => posture::standup(&cx, s),
        Turnto => on_node(&|n| Ok(Effect::TurnTo(n))),
        Sleep | Wakeup => posture::sleep_or_wake(&cx, s),
        Grab => on_node(&|n| hands::grab(&cx, s, n)),
        Putback | Putin => {
            let rel = if a == Putin { Rel::Inside } else { Rel::On };
            on_two(&|src, dest| hands::put(&cx, s, src, dest, rel))
        }
        Putobjback => hands::put_obj_back(&cx, s, obj, node),
        Puton => on_node(&|n| hands::put_on(&cx, s, n)),
        Putoff => on_node(&|n| hands::put_off(&cx, s, n)),
        Drop | Release => on_node(&|n| hands::drop(&cx, s, n)),
        Pour => on_two(&|src, dest| hands::pour(&cx, s, src, dest)),
        Open | Close => match node {
            Some(n) => states::open_close(&cx, s, n, a == Close),
            None => Err(unseen(obj)
                .crash("AttributeError: 'NoneType' object has no attribute 'properties'")),
        },
        Switchon | Switchoff => on_node(&|n| states::switch(&cx, s, n, a == Switchon)),
        Plugin | Plugout => on_node(&|n| states::plug(&cx, s, n, a == Plugin)),
        Wipe => on_node(&|n| states::wipe(&cx, s, n)),
        Wash | Rinse | Scrub => on_node(&|n| states::wash(&cx, s, n)),
        Drink => on_node(&|n| inert::drink(&cx, s, n)),
        Lookat | Pointat => on_node(&|n| inert::look_at(&cx, s, n)),
        Greet => on_node(&|n| inert::greet(&cx, n)),
        Read => on_node(&|n| inert::read(&cx, s, n)),
        Touch => on_node(&|n| inert::touch(&cx, s, n)),
        Type => on_node(&|n| inert::type_on(&cx, s, n)),
        Watch => on_node(&|n| inert::watch(&cx, s, n)),
        Push | Pull | Move => on_node(&|n| inert::push_pull_move(&cx, s, n, a == Push)),
        Squeeze => on_node(&|n| inert::squeeze(&cx, s, n)),
        Cut => on_node(&|n| inert::cut(&cx, s, n)),
        Eat => on_node(&|n| inert::eat(&cx, s, n)),
        LookatShort | LookatLong => Err(Failure::code(
            ErrorCode::UnseenObject,
            format!("execution of {} is not supported", a.name()),
        )
        .crash(
            "TypeError: UnknownExecutor.execute() takes 5 positional arguments but 7 were given",
        )),
    };
    let effect = plan?;
    state.copy_for_change();
    effect::apply(&cx, state, effect);
    Ok(state.take_change(scene))
}
