//! The action executors of `execution.py:ScriptExecutor`: for each action the
//! official checks in their official order (the first failing check decides
//! the error code and the recorded missing precondition) and the official
//! effects. Only ids matter (`instance_selection=True`).

use super::script::{Action, ScriptLine};
use super::state::{Scene, StepChange, VhState};
use super::types::{Prop, Rel, St};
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

/// The helpers of `execution.py` over one scene and state.
struct Ctx<'a> {
    scene: &'a Scene,
    c: u32,
}

impl Ctx<'_> {
    fn name(&self, id: u32) -> String {
        format!("<{}> ({id})", self.scene.class_name(id).unwrap_or("?"))
    }

    fn prop(&self, id: u32, p: Prop) -> bool {
        self.scene.has_prop(id, p)
    }

    fn class_is(&self, id: u32, names: &[&str]) -> bool {
        self.scene
            .class_name(id)
            .is_some_and(|c| names.contains(&c))
    }

    /// `_is_character_close_to`, with the "loose rule".
    fn close(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::Close, n)
            || s.targets(self.c, Rel::Close)
                .any(|cl| s.has(cl, Rel::Close, n) || s.has(n, Rel::On, cl))
    }

    /// `_is_character_face_to`.
    fn facing(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::Facing, n)
            || s.targets(self.c, Rel::Facing)
                .any(|f| s.has(f, Rel::Facing, n))
    }

    /// `_get_room_node`, in the official iteration order (the first room of
    /// several, the first container of a chain). A cyclic INSIDE chain (an
    /// endless loop in Python) gives `None`.
    fn room(&self, s: &VhState, n: u32) -> Option<u32> {
        if self.scene.is_room(n) {
            return Some(n);
        }
        let inside = s.targets_py(n, Rel::Inside);
        if inside.len() > 1 {
            return inside.into_iter().find(|&i| self.scene.is_room(i));
        }
        let mut cur = inside.first().copied();
        let mut steps = 0;
        while let Some(i) = cur {
            if self.scene.is_room(i) {
                return Some(i);
            }
            steps += 1;
            if steps > self.scene.node_ids().len() {
                return None;
            }
            cur = s.targets_py(i, Rel::Inside).first().copied();
        }
        None
    }

    /// `_is_inside`: inside a closed object that is not a room.
    fn inside_closed(&self, s: &VhState, n: u32) -> bool {
        s.targets(n, Rel::Inside)
            .any(|t| s.has_state(self.scene, t, St::Closed) && !self.scene.is_room(t))
    }

    fn free_hand(&self, s: &VhState) -> Option<Rel> {
        if !s.any_target(self.c, Rel::HoldsRh) {
            Some(Rel::HoldsRh)
        } else if !s.any_target(self.c, Rel::HoldsLh) {
            Some(Rel::HoldsLh)
        } else {
            None
        }
    }

    fn holding(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::HoldsRh, n) || s.has(self.c, Rel::HoldsLh, n)
    }

    fn char_state(&self, s: &VhState, st: St) -> bool {
        s.has_state(self.scene, self.c, st)
    }

    fn need_close(&self, s: &VhState, n: u32) -> Check {
        if self.close(s, n) {
            Ok(())
        } else {
            Err(Failure::missing(
                format!("{} is not close to {}", self.name(self.c), self.name(n)),
                false,
                edge(self.c, "CLOSE", n as i64),
            ))
        }
    }

    fn need_holding(&self, s: &VhState, n: u32) -> Check {
        if self.holding(s, n) {
            Ok(())
        } else {
            Err(Failure::missing(
                format!("{} is not holding {}", self.name(self.c), self.name(n)),
                false,
                edge(self.c, "HOLDS", n as i64),
            ))
        }
    }

    fn need_facing(&self, s: &VhState, n: u32) -> Check {
        if self.facing(s, n) {
            Ok(())
        } else {
            Err(Failure::missing(
                format!("{} does not face {}", self.name(self.c), self.name(n)),
                false,
                edge(self.c, "FACING", n as i64),
            ))
        }
    }

    fn need_not_inside_closed(&self, s: &VhState, n: u32) -> Check {
        if self.inside_closed(s, n) {
            Err(Failure::missing(
                format!("{} is inside other closed thing", self.name(n)),
                false,
                Precond::Node {
                    id: n,
                    state: St::Open,
                },
            ))
        } else {
            Ok(())
        }
    }

    fn need_free_hand(&self, s: &VhState) -> Check {
        self.free_hand(s)
            .map(|_| ())
            .ok_or_else(|| Failure::no_free_hand(self.c))
    }

    fn need_prop(&self, n: u32, ok: bool, what: &str) -> Check {
        if ok {
            Ok(())
        } else {
            Err(Failure::code(
                ErrorCode::AffordanceError,
                format!("{} is not {what}", self.name(n)),
            ))
        }
    }

    fn satisfied(&self, msg: String) -> Failure {
        Failure::code(ErrorCode::AdditionalStep, msg)
    }
}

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
    let unseen = |id: Option<u32>| {
        Failure::code(
            ErrorCode::UnseenObject,
            format!("<{}> cannot be found", id.map_or(-1, |i| i as i64)),
        )
    };
    state.begin();
    let s: &VhState = state;
    use Action::*;
    let plan: Result<Effect, Failure> = match line.action {
        Walk | Run => {
            match node {
                Some(n) => walk(&cx, s, n),
                None => Err(unseen(obj)
                    .crash("AttributeError: 'NoneType' object has no attribute 'category'")),
            }
        }
        Find => match node {
            Some(n) => {
                if s.has(n, Rel::On, cx.c) || cx.prop(n, Prop::BodyPart) || cx.close(s, n) {
                    cx.need_close(s, n).map(|_| Effect::Find(n))
                } else {
                    walk(&cx, s, n)
                }
            }
            None => {
                Err(unseen(obj).crash("AttributeError: 'NoneType' object has no attribute 'id'"))
            }
        },
        Sit | Lie => match node {
            Some(n) => sit_or_lie(&cx, s, n, line.action == Sit),
            None => Err(unseen(obj)),
        },
        Standup => {
            if cx.char_state(s, St::Sitting) || cx.char_state(s, St::Lying) {
                Ok(Effect::States(cx.c, vec![St::Sitting, St::Lying], vec![]))
            } else {
                Err(cx.satisfied(format!("{} is not sitting", cx.name(cx.c))))
            }
        }
        Grab => match node {
            Some(n) => grab(&cx, s, n),
            None => Err(unseen(obj)),
        },
        Open | Close => match node {
            Some(n) => open_close(&cx, s, n, line.action == Close),
            None => Err(unseen(obj)
                .crash("AttributeError: 'NoneType' object has no attribute 'properties'")),
        },
        Putback | Putin => {
            let rel = if line.action == Putin {
                Rel::Inside
            } else {
                Rel::On
            };
            match (node, subj.filter(|&id| scene.contains(id))) {
                (Some(src), Some(dest)) => {
                    puttable(&cx, s, src, dest, rel).map(|_| Effect::Put(src, dest, rel))
                }
                (None, _) => Err(unseen(obj)),
                (_, None) => Err(unseen(subj)),
            }
        }
        Putobjback => match node {
            None => Err(Failure {
                messages: vec![format!(
                    "<{}> cannot be found",
                    obj.map_or(-1, |i| i as i64)
                )],
                ..Failure::default()
            }),
            Some(src) => match s.grabbed_from(src) {
                None => Err(Failure {
                    messages: vec![format!("{} not grabbed", cx.name(src))],
                    ..Failure::default()
                }),
                // A failing put check still "succeeds" with the unchanged state.
                Some((dest, rel)) => Ok(match puttable(&cx, s, src, dest, rel) {
                    Ok(()) => Effect::Put(src, dest, rel),
                    Err(_) => Effect::Nothing,
                }),
            },
        },
        Switchon | Switchoff => match node {
            Some(n) => switch(&cx, s, n, line.action == Switchon),
            None => Err(unseen(obj)),
        },
        Drink => match node {
            Some(n) => cx
                .need_prop(
                    n,
                    cx.prop(n, Prop::Drinkable) || cx.prop(n, Prop::Recipient),
                    "drinkable or not recipient",
                )
                .and_then(|_| cx.need_holding(s, n))
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Turnto => match node {
            Some(n) => Ok(Effect::TurnTo(n)),
            None => Err(unseen(obj)),
        },
        Lookat | Pointat => match node {
            Some(n) => cx.need_facing(s, n).map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Wipe => match node {
            Some(n) => cx
                .need_close(s, n)
                .and_then(|_| {
                    if s.any_target(cx.c, Rel::HoldsRh) || s.any_target(cx.c, Rel::HoldsLh) {
                        Ok(())
                    } else {
                        Err(Failure {
                            connective: Some(Connective::Or),
                            ..Failure::missing(
                                format!("{} does not hold anything in hands", cx.name(cx.c)),
                                false,
                                edge(cx.c, "HOLDS", -1),
                            )
                        })
                    }
                })
                .map(|_| Effect::States(n, vec![St::Dirty], vec![St::Clean])),
            None => Err(unseen(obj)),
        },
        Puton => match node {
            Some(n) => cx
                .need_holding(s, n)
                .and_then(|_| cx.need_prop(n, cx.prop(n, Prop::Clothes), "clothes"))
                .map(|_| Effect::PutOn(n)),
            None => Err(unseen(obj)),
        },
        Putoff => match node {
            Some(n) => {
                if !s.has(n, Rel::On, cx.c) {
                    Err(Failure::missing(
                        format!("{} is not on {}", cx.name(n), cx.name(cx.c)),
                        false,
                        edge(n, "ON", cx.c as i64),
                    ))
                } else {
                    cx.need_prop(n, cx.prop(n, Prop::Clothes), "clothes")
                        .map(|_| Effect::PutOff(n))
                }
            }
            None => Err(unseen(obj)),
        },
        Greet => match node {
            Some(n) => cx
                .need_prop(n, cx.prop(n, Prop::Person), "person")
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Drop | Release => match node {
            Some(n) => cx
                .need_holding(s, n)
                .map(|_| Effect::Drop(n, cx.room(s, cx.c))),
            None => Err(unseen(obj)),
        },
        Read => match node {
            Some(n) => cx
                .need_prop(n, cx.prop(n, Prop::Readable), "readable")
                .and_then(|_| cx.need_holding(s, n))
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Touch => match node {
            Some(n) => cx
                .need_close(s, n)
                .and_then(|_| cx.need_not_inside_closed(s, n))
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Pour => match (node, subj.filter(|&id| scene.contains(id))) {
            (Some(src), Some(dest)) => pour(&cx, s, src, dest),
            (None, _) => Err(unseen(obj)),
            (_, None) => Err(unseen(subj)),
        },
        Type => match node {
            Some(n) => cx
                .need_close(s, n)
                .and_then(|_| {
                    cx.need_prop(
                        n,
                        cx.class_is(n, &["keyboard"]) || cx.prop(n, Prop::HasSwitch),
                        "switchable",
                    )
                })
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Watch => match node {
            Some(n) => watch(&cx, s, n),
            None => Err(unseen(obj)),
        },
        Push | Pull | Move => match node {
            Some(n) => {
                let movable = cx.prop(n, Prop::Movable)
                    || line.action == Push
                    || cx.class_is(n, &["button", "chair", "curtain"]);
                cx.need_prop(n, movable, "movable")
                    .and_then(|_| cx.need_close(s, n))
                    .and_then(|_| cx.need_not_inside_closed(s, n))
                    .and_then(|_| cx.need_free_hand(s))
                    .map(|_| Effect::Nothing)
            }
            None => Err(unseen(obj)),
        },
        Wash | Rinse | Scrub => match node {
            Some(n) => cx
                .need_close(s, n)
                .map(|_| Effect::States(n, vec![St::Dirty], vec![St::Clean])),
            None => Err(unseen(obj)),
        },
        Squeeze => match node {
            Some(n) => cx
                .need_free_hand(s)
                .and_then(|_| cx.need_close(s, n))
                .and_then(|_| {
                    cx.need_prop(
                        n,
                        cx.prop(n, Prop::Clothes) || cx.class_is(n, SQUEEZABLE),
                        "clothes",
                    )
                })
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Plugin | Plugout => match node {
            Some(n) => plug(&cx, s, n, line.action == Plugin),
            None => Err(unseen(obj)),
        },
        Cut => match node {
            Some(n) => cut(&cx, s, n),
            None => Err(unseen(obj)),
        },
        Eat => match node {
            Some(n) => cx
                .need_close(s, n)
                .and_then(|_| {
                    let ok = cx.prop(n, Prop::Eatable)
                        || s.sources(n, Rel::On)
                            .any(|x| scene.contains(x) && cx.prop(x, Prop::Eatable));
                    cx.need_prop(n, ok, "eatable")
                })
                .map(|_| Effect::Nothing),
            None => Err(unseen(obj)),
        },
        Sleep | Wakeup => {
            if cx.char_state(s, St::Lying) || cx.char_state(s, St::Sitting) {
                Ok(Effect::Nothing)
            } else {
                Err(Failure {
                    code: Some(ErrorCode::MissingStep),
                    preconds: vec![
                        (
                            false,
                            Precond::Node {
                                id: cx.c,
                                state: St::Lying,
                            },
                        ),
                        (
                            false,
                            Precond::Node {
                                id: cx.c,
                                state: St::Sitting,
                            },
                        ),
                    ],
                    connective: None,
                    messages: vec![format!("{} is not lying or sitting", cx.name(cx.c))],
                    official_crash: None,
                })
            }
        }
        LookatShort | LookatLong => Err(Failure::code(
            ErrorCode::UnseenObject,
            format!("execution of {} is not supported", line.action.name()),
        )
        .crash(
            "TypeError: UnknownExecutor.execute() takes 5 positional arguments but 7 were given",
        )),
    };
    let effect = plan?;
    state.copy_for_change();
    apply(&cx, state, effect);
    Ok(state.take_change(scene))
}

const SQUEEZABLE: &[&str] = &[
    "cleaning_solution",
    "tooth_paste",
    "shampoo",
    "food_peanut_butter",
    "dish_soap",
    "soap",
    "towel",
    "rag",
    "paper",
    "sponge",
    "food_lemon",
    "check",
];

/// What a successful action changes, computed from the pre-state.
enum Effect {
    Nothing,
    Walk {
        node: u32,
        room: u32,
        held: Vec<u32>,
        old_room: u32,
    },
    Find(u32),
    Sit(u32),
    Lie(u32),
    States(u32, Vec<St>, Vec<St>),
    Grab {
        node: u32,
        hand: Rel,
        room: Option<u32>,
        from: Option<(u32, Rel)>,
    },
    Put(u32, u32, Rel),
    TurnTo(u32),
    PutOn(u32),
    PutOff(u32),
    Drop(u32, Option<u32>),
    Pour(u32, u32),
}

fn walk(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    if cx.char_state(s, St::Sitting) || cx.char_state(s, St::Lying) {
        return Err(Failure {
            code: Some(ErrorCode::MissingStep),
            preconds: vec![
                (
                    true,
                    Precond::Node {
                        id: cx.c,
                        state: St::Sitting,
                    },
                ),
                (
                    true,
                    Precond::Node {
                        id: cx.c,
                        state: St::Lying,
                    },
                ),
            ],
            connective: Some(Connective::And),
            messages: vec![format!("{} is sitting", cx.name(cx.c))],
            official_crash: None,
        });
    }
    let Some(old_room) = cx.room(s, cx.c) else {
        return Err(
            Failure::code(ErrorCode::AffordanceError, "Char_room is none!".into())
                .crash("AssertionError: Char_room is none!"),
        );
    };
    // Closed doors never block (`_check_closed_doors` returns `[]`).
    let Some(room) = cx.room(s, n) else {
        return Err(Failure {
            messages: vec![format!("{} is in no room", cx.name(n))],
            ..Failure::default()
        });
    };
    let mut held = s.targets_py(cx.c, Rel::HoldsLh);
    held.extend(s.targets_py(cx.c, Rel::HoldsRh));
    Ok(Effect::Walk {
        node: n,
        room,
        held,
        old_room,
    })
}

fn sit_or_lie(cx: &Ctx, s: &VhState, n: u32, sit: bool) -> Result<Effect, Failure> {
    cx.need_close(s, n)?;
    let (st, prop, what) = if sit {
        (St::Sitting, Prop::Sittable, "sittable")
    } else {
        (St::Lying, Prop::Lieable, "lieable")
    };
    if cx.char_state(s, st) {
        return Err(cx.satisfied(format!("{} is {}", cx.name(cx.c), st.name().to_lowercase())));
    }
    cx.need_prop(n, cx.prop(n, prop), what)?;
    let class = cx.scene.class_name(n).unwrap_or("");
    let max = if sit {
        match class {
            "couch" | "bed" | "sofa" => 4,
            "loveseat" | "pianobench" | "bench" => 2,
            _ => 1,
        }
    } else {
        match class {
            "couch" | "bathtub" | "loveseat" | "sofa" => 2,
            "bed" => 3,
            _ => 1,
        }
    };
    let on = s
        .sources(n, Rel::On)
        .filter(|&x| cx.scene.contains(x))
        .count();
    if on >= max {
        return Err(Failure::code(
            ErrorCode::MissingStep,
            format!("Too many things on {}", cx.name(n)),
        ));
    }
    Ok(if sit { Effect::Sit(n) } else { Effect::Lie(n) })
}

fn grab(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_prop(
        n,
        cx.prop(n, Prop::Grabbable) || cx.class_is(n, &["water", "child"]),
        "grabbable",
    )?;
    if s.grabbed_from(n).is_some() {
        return Err(cx.satisfied(format!("{} already grabbed", cx.name(n))));
    }
    cx.need_close(s, n)?;
    cx.need_not_inside_closed(s, n)?;
    let hand = cx.free_hand(s).ok_or_else(|| Failure::no_free_hand(cx.c))?;
    // `_find_first_node_from`: the first non-room target in CPython's set order.
    let from = [Rel::On, Rel::Inside, Rel::Close]
        .into_iter()
        .find_map(|r| {
            s.targets_py(n, r)
                .into_iter()
                .find(|&t| !cx.scene.is_room(t))
                .map(|t| (t, r))
        });
    Ok(Effect::Grab {
        node: n,
        hand,
        room: cx.room(s, cx.c),
        from,
    })
}

fn open_close(cx: &Ctx, s: &VhState, n: u32, close: bool) -> Result<Effect, Failure> {
    cx.need_prop(
        n,
        cx.prop(n, Prop::CanOpen) || cx.class_is(n, &["desk", "window"]),
        "openable",
    )?;
    cx.need_close(s, n)?;
    if !close {
        cx.need_free_hand(s)?;
    }
    let (need, to) = if close {
        (St::Open, St::Closed)
    } else {
        (St::Closed, St::Open)
    };
    if !s.has_state(cx.scene, n, need) {
        return Err(cx.satisfied(format!(
            "{} is not {}",
            cx.name(n),
            need.name().to_lowercase()
        )));
    }
    if !close && s.has_state(cx.scene, n, St::On) {
        return Err(cx.satisfied(format!("{} is still on", cx.name(n))));
    }
    Ok(Effect::States(n, vec![need], vec![to]))
}

/// `_check_puttable`.
fn puttable(cx: &Ctx, s: &VhState, src: u32, dest: u32, rel: Rel) -> Check {
    cx.need_holding(s, src)?;
    cx.need_close(s, dest)?;
    if rel == Rel::Inside && cx.prop(dest, Prop::CanOpen) && !s.has_state(cx.scene, dest, St::Open)
    {
        return Err(Failure::code(
            ErrorCode::AffordanceError,
            format!("{} is not open or is not openable", cx.name(dest)),
        ));
    }
    Ok(())
}

fn switch(cx: &Ctx, s: &VhState, n: u32, on: bool) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::HasSwitch), "switchable")?;
    cx.need_close(s, n)?;
    let (need, to) = if on {
        (St::Off, St::On)
    } else {
        (St::On, St::Off)
    };
    if !s.has_state(cx.scene, n, need) {
        return Err(cx.satisfied(format!(
            "{} is not {}",
            cx.name(n),
            need.name().to_lowercase()
        )));
    }
    if on && s.has_state(cx.scene, n, St::PluggedOut) {
        return Err(cx.satisfied(format!("{} is unplugged", cx.name(n))));
    }
    Ok(Effect::States(n, vec![need], vec![to]))
}

fn pour(cx: &Ctx, s: &VhState, src: u32, dest: u32) -> Result<Effect, Failure> {
    cx.need_prop(
        src,
        cx.prop(src, Prop::Pourable) || cx.prop(src, Prop::Drinkable),
        "pourable or drinkable",
    )?;
    cx.need_prop(
        dest,
        cx.prop(dest, Prop::Recipient) || cx.class_is(dest, &["hands_both", "sponge", "face"]),
        "recipient",
    )?;
    cx.need_holding(s, src)?;
    cx.need_close(s, dest)?;
    Ok(Effect::Pour(src, dest))
}

fn watch(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    let char_room = cx.room(s, cx.c);
    let node_room = cx.room(s, n);
    cx.need_prop(n, cx.prop(n, Prop::Lookable), "lookable")?;
    match (char_room, node_room) {
        (Some(a), Some(b)) if a != b => {
            return Err(Failure::code(
                ErrorCode::AffordanceError,
                format!("char room {} is not node room {}", cx.name(a), cx.name(b)),
            ));
        }
        (Some(_), Some(_)) => {}
        _ => {
            return Err(Failure {
                messages: vec![format!("{} or the character is in no room", cx.name(n))],
                ..Failure::default()
            }
            .crash("AttributeError: 'NoneType' object has no attribute 'id'"));
        }
    }
    cx.need_facing(s, n)?;
    if !cx.class_is(n, &["computer"])
        && (cx.char_state(s, St::Sitting) || cx.char_state(s, St::Lying))
        && !s.has(cx.c, Rel::Facing, n)
    {
        return Err(Failure::missing(
            format!(
                "{} is not facing {} while sitting",
                cx.name(cx.c),
                cx.name(n)
            ),
            false,
            edge(cx.c, "FACING", n as i64),
        ));
    }
    cx.need_not_inside_closed(s, n)?;
    Ok(Effect::Nothing)
}

fn plug(cx: &Ctx, s: &VhState, n: u32, plug_in: bool) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::HasPlug), "pluggable")?;
    cx.need_close(s, n)?;
    cx.need_free_hand(s)?;
    let (need, to) = if plug_in {
        (St::PluggedOut, St::PluggedIn)
    } else {
        (St::PluggedIn, St::PluggedOut)
    };
    if !s.has_state(cx.scene, n, need) {
        return Err(cx.satisfied(format!(
            "{} is not {}",
            cx.name(n),
            need.name().to_lowercase()
        )));
    }
    // PLUGOUT of a device that is on records ADDITIONAL_STEP but succeeds.
    Ok(Effect::States(n, vec![need], vec![to]))
}

fn cut(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_free_hand(s)?;
    cx.need_close(s, n)?;
    cx.need_prop(n, cx.prop(n, Prop::Eatable), "eatable")?;
    cx.need_prop(n, cx.prop(n, Prop::Cuttable), "cuttable")?;
    let knife = s
        .targets(cx.c, Rel::HoldsLh)
        .chain(s.targets(cx.c, Rel::HoldsRh))
        .any(|h| cx.scene.class_name(h).is_some_and(|c| c.contains("knife")));
    if !knife {
        return Err(Failure::code(
            ErrorCode::MissingStep,
            format!("{} is not holding a knife", cx.name(cx.c)),
        ));
    }
    Ok(Effect::Nothing)
}

fn apply(cx: &Ctx, s: &mut VhState, effect: Effect) {
    let scene = cx.scene;
    let c = cx.c;
    const HANDS: [Rel; 2] = [Rel::HoldsLh, Rel::HoldsRh];
    match effect {
        Effect::Nothing => {}
        Effect::Walk {
            node,
            room,
            held,
            old_room,
        } => {
            s.delete_with_any(scene, c, &[Rel::Inside, Rel::Close, Rel::Facing], true);
            s.add(c, Rel::Inside, room);
            if room != node {
                // BoxObjectNode(node)
                for b in s.nodes_from_py(node, Rel::Inside) {
                    if !scene.is_room(b) {
                        s.add_both(c, Rel::Close, b);
                    }
                }
                // BodyNode()
                for b in s.node_order_py(scene) {
                    if scene.has_prop(b, Prop::BodyPart) {
                        s.add_both(c, Rel::Close, b);
                    }
                }
                s.add_both(c, Rel::Close, node);
            }
            for &h in &held {
                s.delete_with_any(scene, h, &[Rel::Inside, Rel::Close, Rel::Facing], true);
            }
            for &h in &held {
                s.add_both(c, Rel::Close, h);
                s.add(h, Rel::Inside, old_room);
            }
            if scene.has_prop(node, Prop::CanOpen) {
                // ObjectInsideNode(node): `get_nodes_from(n, INSIDE)` for every node.
                for x in s.node_order_py(scene) {
                    if s.nodes_from_py(x, Rel::Inside).contains(&node) {
                        s.add_both(c, Rel::Close, x);
                    }
                }
            }
            // SurfaceObjectNode(node)
            for x in s.nodes_from_py(node, Rel::On) {
                s.add_both(c, Rel::Close, x);
            }
        }
        Effect::Find(n) => {
            s.delete_with_any(scene, c, &[Rel::Facing], false);
            s.add_both(c, Rel::Close, n);
        }
        Effect::Sit(n) => {
            s.add(c, Rel::On, n);
            // RelationFrom(node, FACING)
            for f in s.nodes_from_py(n, Rel::Facing) {
                s.add(c, Rel::Facing, f);
            }
            s.change_states(scene, c, &[St::Lying], &[St::Sitting]);
        }
        Effect::Lie(n) => {
            s.add(c, Rel::On, n);
            s.change_states(scene, c, &[St::Sitting], &[St::Lying]);
        }
        Effect::States(n, remove, add) => s.change_states(scene, n, &remove, &add),
        Effect::Grab {
            node,
            hand,
            room,
            from,
        } => {
            s.delete_with_any(
                scene,
                node,
                &[Rel::On, Rel::Inside, Rel::Close, Rel::HoldsLh, Rel::HoldsRh],
                true,
            );
            s.add_both(c, Rel::Close, node);
            s.add(c, hand, node);
            if let Some(r) = room {
                s.add(node, Rel::Inside, r);
            }
            if let Some((t, rel)) = from {
                s.add_both(c, Rel::Close, t);
                s.set_grabbed_from(node, Some((t, rel)));
            }
        }
        Effect::Put(src, dest, rel) => {
            for h in HANDS {
                s.delete(c, h, src);
            }
            s.add_both(c, Rel::Close, dest);
            s.add_both(src, Rel::Close, dest);
            s.add(src, rel, dest);
            s.set_grabbed_from(src, None);
        }
        Effect::TurnTo(n) => {
            s.delete_with_any(scene, c, &[Rel::Facing], false);
            s.add(c, Rel::Facing, n);
        }
        Effect::PutOn(n) => {
            s.add(n, Rel::On, c);
            for h in HANDS {
                s.delete(c, h, n);
            }
        }
        Effect::PutOff(n) => s.delete(n, Rel::On, c),
        Effect::Drop(n, room) => {
            for h in HANDS {
                s.delete(c, h, n);
            }
            if let Some(r) = room {
                s.add(n, Rel::Inside, r);
            }
            s.set_grabbed_from(n, None);
        }
        Effect::Pour(src, dest) => {
            s.add(src, Rel::Inside, dest);
            if scene.class_name(src) == Some("water") {
                for h in HANDS {
                    s.delete(c, h, src);
                }
            }
        }
    }
}
