//! The helpers of `execution.py` the executors share: what holds in a state
//! (closeness, facing, rooms, hands) and the official checks that fail with
//! its error code and recorded precondition.

use super::super::state::{Scene, VhState};
use super::super::types::{Prop, Rel, St};
use super::{Check, ErrorCode, Failure, Precond, edge};

/// The helpers of `execution.py` over one scene and state.
pub(super) struct Ctx<'a> {
    pub scene: &'a Scene,
    /// The character's id.
    pub c: u32,
}

impl Ctx<'_> {
    pub(super) fn name(&self, id: u32) -> String {
        format!("<{}> ({id})", self.scene.class_name(id).unwrap_or("?"))
    }

    pub(super) fn prop(&self, id: u32, p: Prop) -> bool {
        self.scene.has_prop(id, p)
    }

    pub(super) fn class_is(&self, id: u32, names: &[&str]) -> bool {
        self.scene
            .class_name(id)
            .is_some_and(|c| names.contains(&c))
    }

    /// `_is_character_close_to`, with the "loose rule".
    pub(super) fn close(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::Close, n)
            || s.targets(self.c, Rel::Close)
                .any(|cl| s.has(cl, Rel::Close, n) || s.has(n, Rel::On, cl))
    }

    /// `_is_character_face_to`.
    pub(super) fn facing(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::Facing, n)
            || s.targets(self.c, Rel::Facing)
                .any(|f| s.has(f, Rel::Facing, n))
    }

    /// `_get_room_node`, in the official iteration order (the first room of
    /// several, the first container of a chain). A cyclic INSIDE chain (an
    /// endless loop in Python) gives `None`.
    pub(super) fn room(&self, s: &VhState, n: u32) -> Option<u32> {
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
    pub(super) fn inside_closed(&self, s: &VhState, n: u32) -> bool {
        s.targets(n, Rel::Inside)
            .any(|t| s.has_state(self.scene, t, St::Closed) && !self.scene.is_room(t))
    }

    pub(super) fn free_hand(&self, s: &VhState) -> Option<Rel> {
        if !s.any_target(self.c, Rel::HoldsRh) {
            Some(Rel::HoldsRh)
        } else if !s.any_target(self.c, Rel::HoldsLh) {
            Some(Rel::HoldsLh)
        } else {
            None
        }
    }

    pub(super) fn holding(&self, s: &VhState, n: u32) -> bool {
        s.has(self.c, Rel::HoldsRh, n) || s.has(self.c, Rel::HoldsLh, n)
    }

    pub(super) fn char_state(&self, s: &VhState, st: St) -> bool {
        s.has_state(self.scene, self.c, st)
    }

    /// A relation of the character to `n` that must hold: else MISSING_STEP
    /// with "<character> `verb` <n>" and the edge as the missing precondition.
    fn need_relation(&self, ok: bool, verb: &str, relation: &'static str, n: u32) -> Check {
        if ok {
            Ok(())
        } else {
            Err(Failure::missing(
                format!("{} {verb} {}", self.name(self.c), self.name(n)),
                false,
                edge(self.c, relation, n as i64),
            ))
        }
    }

    pub(super) fn need_close(&self, s: &VhState, n: u32) -> Check {
        self.need_relation(self.close(s, n), "is not close to", "CLOSE", n)
    }

    pub(super) fn need_holding(&self, s: &VhState, n: u32) -> Check {
        self.need_relation(self.holding(s, n), "is not holding", "HOLDS", n)
    }

    pub(super) fn need_facing(&self, s: &VhState, n: u32) -> Check {
        self.need_relation(self.facing(s, n), "does not face", "FACING", n)
    }

    pub(super) fn need_not_inside_closed(&self, s: &VhState, n: u32) -> Check {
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

    pub(super) fn need_free_hand(&self, s: &VhState) -> Check {
        self.free_hand(s)
            .map(|_| ())
            .ok_or_else(|| Failure::no_free_hand(self.c))
    }

    pub(super) fn need_prop(&self, n: u32, ok: bool, what: &str) -> Check {
        if ok {
            Ok(())
        } else {
            Err(Failure::code(
                ErrorCode::AffordanceError,
                format!("{} is not {what}", self.name(n)),
            ))
        }
    }

    pub(super) fn satisfied(&self, msg: String) -> Failure {
        Failure::code(ErrorCode::AdditionalStep, msg)
    }
}
