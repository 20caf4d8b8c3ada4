//! What a successful action changes: the [`Effect`] an executor computes
//! from the pre-state, and [`apply`], which makes the official changes to
//! the state.

use super::super::state::VhState;
use super::super::types::{Prop, Rel, St};
use super::ctx::Ctx;

/// What a successful action changes, computed from the pre-state.
pub(super) enum Effect {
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

/// Makes `effect`'s changes to `s`.
pub(super) fn apply(cx: &Ctx, s: &mut VhState, effect: Effect) {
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
