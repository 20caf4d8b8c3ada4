//! The actions that move the character or change its posture: walking and
//! running, finding, sitting and lying, standing up, sleeping and waking up.

use super::super::state::VhState;
use super::super::types::{Prop, Rel, St};
use super::ctx::Ctx;
use super::effect::Effect;
use super::{Connective, ErrorCode, Failure, Precond};

/// WALK / RUN.
pub(super) fn walk(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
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

/// FIND: next to the node already (or it is on the character, or a body
/// part), else a walk to it.
pub(super) fn find(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    if s.has(n, Rel::On, cx.c) || cx.prop(n, Prop::BodyPart) || cx.close(s, n) {
        cx.need_close(s, n).map(|_| Effect::Find(n))
    } else {
        walk(cx, s, n)
    }
}

/// SIT / LIE.
pub(super) fn sit_or_lie(cx: &Ctx, s: &VhState, n: u32, sit: bool) -> Result<Effect, Failure> {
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

/// STANDUP.
pub(super) fn standup(cx: &Ctx, s: &VhState) -> Result<Effect, Failure> {
    if cx.char_state(s, St::Sitting) || cx.char_state(s, St::Lying) {
        Ok(Effect::States(cx.c, vec![St::Sitting, St::Lying], vec![]))
    } else {
        Err(cx.satisfied(format!("{} is not sitting", cx.name(cx.c))))
    }
}

/// SLEEP / WAKEUP: the character lies or sits; nothing changes.
pub(super) fn sleep_or_wake(cx: &Ctx, s: &VhState) -> Result<Effect, Failure> {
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
