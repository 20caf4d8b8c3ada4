//! The actions whose success changes nothing (only their checks matter):
//! drinking, looking and pointing at, greeting, reading, touching, typing,
//! watching, pushing / pulling / moving, squeezing, cutting, eating.

use super::super::state::VhState;
use super::super::types::{Prop, Rel, St};
use super::ctx::Ctx;
use super::effect::Effect;
use super::{ErrorCode, Failure, edge};

/// DRINK.
pub(super) fn drink(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_prop(
        n,
        cx.prop(n, Prop::Drinkable) || cx.prop(n, Prop::Recipient),
        "drinkable or not recipient",
    )
    .and_then(|_| cx.need_holding(s, n))
    .map(|_| Effect::Nothing)
}

/// LOOKAT / POINTAT.
pub(super) fn look_at(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_facing(s, n).map(|_| Effect::Nothing)
}

/// GREET.
pub(super) fn greet(cx: &Ctx, n: u32) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::Person), "person")
        .map(|_| Effect::Nothing)
}

/// READ.
pub(super) fn read(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::Readable), "readable")
        .and_then(|_| cx.need_holding(s, n))
        .map(|_| Effect::Nothing)
}

/// TOUCH.
pub(super) fn touch(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_close(s, n)
        .and_then(|_| cx.need_not_inside_closed(s, n))
        .map(|_| Effect::Nothing)
}

/// TYPE.
pub(super) fn type_on(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_close(s, n)
        .and_then(|_| {
            cx.need_prop(
                n,
                cx.class_is(n, &["keyboard"]) || cx.prop(n, Prop::HasSwitch),
                "switchable",
            )
        })
        .map(|_| Effect::Nothing)
}

/// WATCH.
pub(super) fn watch(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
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

/// PUSH / PULL / MOVE (`push`: PUSH, which needs no movable object).
pub(super) fn push_pull_move(cx: &Ctx, s: &VhState, n: u32, push: bool) -> Result<Effect, Failure> {
    let movable =
        cx.prop(n, Prop::Movable) || push || cx.class_is(n, &["button", "chair", "curtain"]);
    cx.need_prop(n, movable, "movable")
        .and_then(|_| cx.need_close(s, n))
        .and_then(|_| cx.need_not_inside_closed(s, n))
        .and_then(|_| cx.need_free_hand(s))
        .map(|_| Effect::Nothing)
}

/// SQUEEZE.
pub(super) fn squeeze(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_free_hand(s)
        .and_then(|_| cx.need_close(s, n))
        .and_then(|_| {
            cx.need_prop(
                n,
                cx.prop(n, Prop::Clothes) || cx.class_is(n, SQUEEZABLE),
                "clothes",
            )
        })
        .map(|_| Effect::Nothing)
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

/// CUT.
pub(super) fn cut(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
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

/// EAT: an eatable thing, or one on something eatable.
pub(super) fn eat(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_close(s, n)
        .and_then(|_| {
            let ok = cx.prop(n, Prop::Eatable)
                || s.sources(n, Rel::On)
                    .any(|x| cx.scene.contains(x) && cx.prop(x, Prop::Eatable));
            cx.need_prop(n, ok, "eatable")
        })
        .map(|_| Effect::Nothing)
}
