//! The actions that change an object's states: opening and closing,
//! switching on and off, plugging in and out, wiping and washing (rinsing,
//! scrubbing).

use super::super::state::VhState;
use super::super::types::{Prop, Rel, St};
use super::ctx::Ctx;
use super::effect::Effect;
use super::{Connective, Failure, edge};

/// The states a toggle goes between, `forward` from `states.0` to
/// `states.1`, else back; the object not in the first is an ADDITIONAL_STEP
/// (already done).
fn toggle(
    cx: &Ctx,
    s: &VhState,
    n: u32,
    forward: bool,
    states: (St, St),
) -> Result<(St, St), Failure> {
    let (need, to) = if forward {
        states
    } else {
        (states.1, states.0)
    };
    if s.has_state(cx.scene, n, need) {
        Ok((need, to))
    } else {
        Err(cx.satisfied(format!(
            "{} is not {}",
            cx.name(n),
            need.name().to_lowercase()
        )))
    }
}

/// OPEN / CLOSE.
pub(super) fn open_close(cx: &Ctx, s: &VhState, n: u32, close: bool) -> Result<Effect, Failure> {
    cx.need_prop(
        n,
        cx.prop(n, Prop::CanOpen) || cx.class_is(n, &["desk", "window"]),
        "openable",
    )?;
    cx.need_close(s, n)?;
    if !close {
        cx.need_free_hand(s)?;
    }
    let (need, to) = toggle(cx, s, n, close, (St::Open, St::Closed))?;
    if !close && s.has_state(cx.scene, n, St::On) {
        return Err(cx.satisfied(format!("{} is still on", cx.name(n))));
    }
    Ok(Effect::States(n, vec![need], vec![to]))
}

/// SWITCHON / SWITCHOFF.
pub(super) fn switch(cx: &Ctx, s: &VhState, n: u32, on: bool) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::HasSwitch), "switchable")?;
    cx.need_close(s, n)?;
    let (need, to) = toggle(cx, s, n, on, (St::Off, St::On))?;
    if on && s.has_state(cx.scene, n, St::PluggedOut) {
        return Err(cx.satisfied(format!("{} is unplugged", cx.name(n))));
    }
    Ok(Effect::States(n, vec![need], vec![to]))
}

/// PLUGIN / PLUGOUT.
pub(super) fn plug(cx: &Ctx, s: &VhState, n: u32, plug_in: bool) -> Result<Effect, Failure> {
    cx.need_prop(n, cx.prop(n, Prop::HasPlug), "pluggable")?;
    cx.need_close(s, n)?;
    cx.need_free_hand(s)?;
    let (need, to) = toggle(cx, s, n, plug_in, (St::PluggedOut, St::PluggedIn))?;
    // PLUGOUT of a device that is on records ADDITIONAL_STEP but succeeds.
    Ok(Effect::States(n, vec![need], vec![to]))
}

/// WIPE: close to it, something in a hand; it becomes clean.
pub(super) fn wipe(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_close(s, n)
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
        .map(|_| Effect::States(n, vec![St::Dirty], vec![St::Clean]))
}

/// WASH / RINSE / SCRUB: close to it; it becomes clean.
pub(super) fn wash(cx: &Ctx, s: &VhState, n: u32) -> Result<Effect, Failure> {
    cx.need_close(s, n)
        .map(|_| Effect::States(n, vec![St::Dirty], vec![St::Clean]))
}
