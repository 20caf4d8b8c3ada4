//! The actions that take, carry and put things: grabbing, putting back /
//! in / where it was grabbed from, putting clothes on and off, dropping,
//! pouring.

use super::super::state::VhState;
use super::super::types::{Prop, Rel, St};
use super::ctx::Ctx;
use super::effect::Effect;
use super::{Check, ErrorCode, Failure, edge};

/// GRAB.
pub(super) fn grab(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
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

/// PUTBACK (`rel` ON) / PUTIN (`rel` INSIDE).
pub(super) fn put(cx: &Ctx, s: &VhState, src: u32, dest: u32, rel: Rel) -> Result<Effect, Failure> {
    puttable(cx, s, src, dest, rel).map(|_| Effect::Put(src, dest, rel))
}

/// PUTOBJBACK: back where it was grabbed from (`obj` as written, `node` when
/// it is a node of the scene).
pub(super) fn put_obj_back(
    cx: &Ctx,
    s: &VhState,
    obj: Option<u32>,
    node: Option<u32>,
) -> Result<Effect, Failure> {
    match node {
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
            Some((dest, rel)) => Ok(match puttable(cx, s, src, dest, rel) {
                Ok(()) => Effect::Put(src, dest, rel),
                Err(_) => Effect::Nothing,
            }),
        },
    }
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

/// PUTON: clothes the character holds.
pub(super) fn put_on(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_holding(s, n)
        .and_then(|_| cx.need_prop(n, cx.prop(n, Prop::Clothes), "clothes"))
        .map(|_| Effect::PutOn(n))
}

/// PUTOFF: clothes on the character.
pub(super) fn put_off(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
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

/// DROP / RELEASE.
pub(super) fn drop(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_holding(s, n)
        .map(|_| Effect::Drop(n, cx.room(s, cx.c)))
}

/// POUR.
pub(super) fn pour(cx: &Ctx, s: &VhState, src: u32, dest: u32) -> Result<Effect, Failure> {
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
