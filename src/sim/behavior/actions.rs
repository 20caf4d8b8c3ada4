//! The action handlers of behavior_eval's `EvolvingGraph`, with the official
//! precondition lists in their checking order, error types, printed reasons
//! and `ErrorInfo` messages, the temporal-order check against the history of
//! states, and the official quirks: `NAVIGATE_TO` / `BURN` have no handler,
//! transfers move one child and then raise, placing inside a floor raises,
//! `CLEAN` succeeds when either of its halves does.

use super::graph::{GraphState, Hand, Link};
use super::vocab::Rel;
use super::vocab::{NodeInfo, Prop};
use serde::Serialize;

/// `ErrorType` of the evolving graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub enum ErrorType {
    AffordanceError,
    MissingStep,
    AdditionalStep,
    WrongTemporalOrder,
}

impl ErrorType {
    /// `str(ErrorType.X)`.
    pub fn official(self) -> &'static str {
        match self {
            ErrorType::AffordanceError => "ErrorType.AFFORDANCE_ERROR",
            ErrorType::MissingStep => "ErrorType.MISSING_STEP",
            ErrorType::AdditionalStep => "ErrorType.ADDITIONAL_STEP",
            ErrorType::WrongTemporalOrder => "ErrorType.WRONG_TEMPORAL_ORDER",
        }
    }
}

/// One reported error: the printed `<Reason>` and the `ErrorInfo` message.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActionError {
    pub kind: ErrorType,
    pub reason: String,
    pub info: String,
}

/// What applying one action did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The handler's return value.
    pub success: bool,
    pub errors: Vec<ActionError>,
}

/// The official code raises (the AS evaluator records `unknown_execution_error`).
#[derive(Debug, Clone, PartialEq, Serialize, thiserror::Error)]
#[error("{0}")]
pub struct Raised(pub String);

/// The actions of `EvalActions`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Action {
    NavigateTo,
    Grasp(Hand),
    PlaceOnTop(Hand),
    PlaceInside(Hand),
    Release(Hand),
    Open,
    Close,
    Burn,
    Cook,
    Clean,
    Freeze,
    Unfreeze,
    Slice,
    Soak,
    Dry,
    ToggleOn,
    ToggleOff,
    PlaceNextTo(Hand),
    TransferInside(Hand),
    TransferOnTop(Hand),
    PlaceNextToOnTop(Hand),
    PlaceUnder(Hand),
}

impl Action {
    /// The `EvalActions` member named `s`.
    pub fn parse(s: &str) -> Option<Action> {
        use Action::*;
        let (hand, rest) = if let Some(r) = s.strip_prefix("LEFT_") {
            (Some(Hand::Left), r)
        } else if let Some(r) = s.strip_prefix("RIGHT_") {
            (Some(Hand::Right), r)
        } else {
            (None, s)
        };
        Some(match (hand, rest) {
            (None, "NAVIGATE_TO") => NavigateTo,
            (None, "OPEN") => Open,
            (None, "CLOSE") => Close,
            (None, "BURN") => Burn,
            (None, "COOK") => Cook,
            (None, "CLEAN") => Clean,
            (None, "FREEZE") => Freeze,
            (None, "UNFREEZE") => Unfreeze,
            (None, "SLICE") => Slice,
            (None, "SOAK") => Soak,
            (None, "DRY") => Dry,
            (None, "TOGGLE_ON") => ToggleOn,
            (None, "TOGGLE_OFF") => ToggleOff,
            (Some(h), "GRASP") => Grasp(h),
            (Some(h), "PLACE_ONTOP") => PlaceOnTop(h),
            (Some(h), "PLACE_INSIDE") => PlaceInside(h),
            (Some(h), "RELEASE") => Release(h),
            (Some(h), "PLACE_NEXTTO") => PlaceNextTo(h),
            (Some(h), "TRANSFER_CONTENTS_INSIDE") => TransferInside(h),
            (Some(h), "TRANSFER_CONTENTS_ONTOP") => TransferOnTop(h),
            (Some(h), "PLACE_NEXTTO_ONTOP") => PlaceNextToOnTop(h),
            (Some(h), "PLACE_UNDER") => PlaceUnder(h),
            _ => return None,
        })
    }

    /// Number of objects the handler takes.
    pub fn arity(self) -> usize {
        if matches!(self, Action::PlaceNextToOnTop(_)) {
            2
        } else {
            1
        }
    }
}

/// Collects errors; hidden while the history is searched (`set_hidden_add`).
struct Errs {
    list: Vec<ActionError>,
    hidden: bool,
}

impl Errs {
    fn add(&mut self, kind: ErrorType, reason: &str, info: String) {
        if !self.hidden {
            self.list.push(ActionError {
                kind,
                reason: reason.to_string(),
                info,
            });
        }
    }
}

type Check<'a> = Box<dyn Fn(&GraphState, &mut Errs) -> bool + 'a>;

/// What refuses setting a property true (OPEN while toggled on, TOGGLE_ON
/// while open): the property, and the official message's two forms (the
/// reason, and what follows the object's name).
#[derive(Clone, Copy)]
struct Blocked {
    by: Prop,
    reason: &'static str,
    detail: &'static str,
}

/// The fixed object facts the preconditions read (copied into each check).
#[derive(Clone, Copy)]
struct Facts<'s>(&'s [NodeInfo]);

impl<'s> Facts<'s> {
    fn name(self, i: usize) -> &'s str {
        &self.0[i].name
    }

    fn vol(self, i: usize) -> f64 {
        self.0[i].volume
    }

    fn floor(self, i: usize) -> bool {
        self.0[i].is_floor
    }
}

/// Whether an ancestor of `o` satisfies `f` (the cleaner / soaker / cooker walks).
fn ancestor_where(s: &GraphState, o: usize, f: impl Fn(&GraphState, usize) -> bool) -> bool {
    s.ancestors(o).into_iter().any(|(p, _)| f(s, p))
}

/// The simulator: fixed object facts, the current state and its history.
#[derive(Debug, Clone)]
pub struct World<'s> {
    pub nodes: &'s [NodeInfo],
    pub cur: GraphState,
    pub history: Vec<GraphState>,
}

use ErrorType::*;

impl<'s> World<'s> {
    pub fn new(nodes: &'s [NodeInfo], initial: GraphState) -> World<'s> {
        World {
            nodes,
            cur: initial,
            history: Vec::new(),
        }
    }

    fn facts(&self) -> Facts<'s> {
        Facts(self.nodes)
    }

    /// `EvalGraphEnv.apply_action` with already-resolved objects.
    pub fn apply(&mut self, action: Action, objs: &[usize]) -> Result<Outcome, Raised> {
        let f = self.facts();
        let before = self.cur.clone();
        let mut errs = Errs {
            list: Vec::new(),
            hidden: false,
        };
        if objs.len() != action.arity() {
            return Err(Raised(format!(
                "TypeError: wrong number of objects ({}) for {action:?}",
                objs.len()
            )));
        }
        let o = objs[0];
        let ok = match action {
            Action::NavigateTo | Action::Burn => {
                return Err(Raised(format!("KeyError: no handler for {action:?}")));
            }
            Action::Grasp(h) => self.grasp(&mut errs, o, h),
            Action::Release(h) => self.release(&mut errs, o, h),
            Action::PlaceOnTop(h) if f.floor(o) => self.place_ontop_floor(&mut errs, o, h),
            Action::PlaceOnTop(h) => self.place_ontop(&mut errs, o, h),
            Action::PlaceInside(h) => self.place_inside(&mut errs, o, h)?,
            Action::PlaceNextTo(h) => self.place_beside(&mut errs, o, h, Rel::NextTo),
            Action::PlaceUnder(h) => self.place_beside(&mut errs, o, h, Rel::Under),
            Action::PlaceNextToOnTop(h) => self.place_nextto_ontop(&mut errs, o, objs[1], h),
            Action::TransferInside(h) => self.pour(&mut errs, o, h, Link::Inside)?,
            Action::TransferOnTop(h) => self.pour(&mut errs, o, h, Link::OnTop)?,
            Action::Open => self.open_close(&mut errs, o, true),
            Action::Close => self.open_close(&mut errs, o, false),
            Action::ToggleOn => self.toggle(&mut errs, o, true),
            Action::ToggleOff => self.toggle(&mut errs, o, false),
            Action::Slice => self.slice(&mut errs, o),
            Action::Clean => self.clean(&mut errs, o),
            Action::Soak => self.soak_dry(&mut errs, o, true),
            Action::Dry => self.soak_dry(&mut errs, o, false),
            Action::Freeze => self.freeze(&mut errs, o, true),
            Action::Unfreeze => self.freeze(&mut errs, o, false),
            Action::Cook => self.cook(&mut errs, o),
        };
        if ok {
            self.history.push(before);
        }
        Ok(Outcome {
            success: ok,
            errors: errs.list,
        })
    }

    /// `check_precond`: the list in order, the first failure reports.
    fn run(checks: &[Check], s: &GraphState, errs: &mut Errs) -> bool {
        checks.iter().all(|c| c(s, errs))
    }

    /// `check_precondition`: also WRONG_TEMPORAL_ORDER if an earlier state passes.
    fn checked(&self, checks: &[Check<'s>], errs: &mut Errs) -> bool {
        if Self::run(checks, &self.cur, errs) {
            return true;
        }
        let was_hidden = errs.hidden;
        errs.hidden = true;
        let earlier = self.history.iter().any(|h| Self::run(checks, h, errs));
        errs.hidden = was_hidden;
        if earlier {
            errs.add(
                WrongTemporalOrder,
                "Temporal order is wrong",
                "Temporal order is wrong".into(),
            );
        }
        false
    }

    fn interactivity(&self, o: usize) -> Check<'s> {
        let f = self.facts();
        Box::new(move |s, e| {
            if f.floor(o) {
                return true;
            }
            for (p, link) in s.ancestors(o) {
                if s.attr(p, Prop::Open) == Some(false) && link == Some(Link::Inside) {
                    e.add(
                        MissingStep,
                        "Object is inside a closed object",
                        format!("{} is closed, open first", f.name(p)),
                    );
                    return false;
                }
            }
            if s.attr(o, Prop::Sliced) == Some(true) && !f.name(o).contains("part") {
                e.add(
                    AffordanceError,
                    "Object is sliced, you need to interact with parts of it",
                    format!(
                        "{} is sliced, you need to interact with parts of it",
                        f.name(o)
                    ),
                );
                return false;
            }
            true
        })
    }

    fn place_check(&self, t: usize, h: Hand) -> Check<'s> {
        let f = self.facts();
        Box::new(move |s, e| {
            let Some(held) = s.hand(h) else {
                e.add(
                    MissingStep,
                    "Robot is not holding anything (PLACE)",
                    "Robot is not holding anything (PLACE)".into(),
                );
                return false;
            };
            if held == t {
                e.add(
                    MissingStep,
                    "Release target obj first before place (PLACE)",
                    "Release target obj first before place (PLACE)".into(),
                );
                return false;
            }
            if s.inhand_objects(h).contains(&t) {
                e.add(
                    MissingStep,
                    "Release target obj first before place (PLACE)",
                    format!(
                        "Release target obj {} first before place (PLACE)",
                        f.name(t)
                    ),
                );
                return false;
            }
            true
        })
    }

    /// `HighLevelActionPrecond` (`hands`: with the both-hands-full check).
    fn high_level(&self, o: usize, prop: Prop, value: bool, hands: bool) -> Check<'s> {
        let f = self.facts();
        Box::new(move |s, e| {
            if hands && s.right.is_some() && s.left.is_some() {
                e.add(
                    MissingStep,
                    "Robot's both hands are full (HIGH_LEVEL_ACTION)",
                    "Robot's both hands are full (HIGH_LEVEL_ACTION)".into(),
                );
                return false;
            }
            match s.attr(o, prop) {
                None => {
                    e.add(
                        AffordanceError,
                        "Object does not have target state (HIGH_LEVEL_ACTION)",
                        format!(
                            "Object {} does not have target state (HIGH_LEVEL_ACTION)",
                            f.name(o)
                        ),
                    );
                    false
                }
                Some(v) if v == value => {
                    e.add(
                        AdditionalStep,
                        "Object's state is already satisfied (HIGH_LEVEL_ACTION)",
                        "Object's state is already satisfied (HIGH_LEVEL_ACTION)".into(),
                    );
                    false
                }
                Some(_) => true,
            }
        })
    }

    fn grasp(&mut self, errs: &mut Errs, o: usize, h: Hand) -> bool {
        let f = self.facts();
        let grasp: Check = Box::new(move |s, e| {
            let name = f.name(o);
            if f.floor(o) {
                e.add(
                    AffordanceError,
                    "Cannot grasp floor (GRASP)",
                    format!("Cannot grasp floor {name}"),
                );
                return false;
            }
            if f.vol(o) > 1.5 {
                e.add(
                    AffordanceError,
                    "Object too big to grasp (GRASP)",
                    format!("Object {name} too big to grasp"),
                );
                return false;
            }
            if s.hand(h) == Some(o) {
                e.add(
                    AdditionalStep,
                    "Object already in hand (GRASP)",
                    format!("Object {name} already in hand"),
                );
                return false;
            }
            if s.hand(h.other()) == Some(o) {
                e.add(
                    AdditionalStep,
                    "Object already in other hand (GRASP)",
                    format!("Object {name} already in other hand"),
                );
                return false;
            }
            if s.hand(h).is_some() {
                e.add(
                    MissingStep,
                    "Release first before grasp (GRASP)",
                    format!("{} hand full, release first before grasp", h.key()),
                );
                return false;
            }
            true
        });
        if !self.checked(&[grasp, self.interactivity(o)], errs) {
            return false;
        }
        let s = &mut self.cur;
        s.remove_edges_of(o);
        s.set_hand(h, Some(o));
        s.to_root(o);
        let big: Vec<usize> = s
            .node(o)
            .children
            .iter()
            .copied()
            .filter(|&c| self.nodes[c].volume > 5.0 * self.nodes[o].volume)
            .collect();
        for c in big {
            s.to_root(c);
        }
        true
    }

    fn release(&mut self, errs: &mut Errs, o: usize, h: Hand) -> bool {
        let f = self.facts();
        let release: Check = Box::new(move |s, e| match s.hand(h) {
            None if s.has_edges(o) => {
                e.add(
                    MissingStep,
                    "Robot is not holding anything (RELEASE)",
                    format!("Object {} not in hand", f.name(o)),
                );
                false
            }
            None => {
                e.add(
                    AdditionalStep,
                    "Robot is not holding anything (RELEASE)",
                    "Robot is not holding anything".into(),
                );
                false
            }
            Some(held) if held != o => {
                e.add(
                    MissingStep,
                    "Robot is not holding target object (RELEASE)",
                    "Robot is not holding target object".into(),
                );
                false
            }
            Some(_) => true,
        });
        if !self.checked(&[release, self.interactivity(o)], errs) {
            return false;
        }
        self.cur.set_hand(h, None);
        true
    }

    /// The preconditions of placing the object in hand `h` onto or into `t`:
    /// the action's own check (if any), then `place_check` and `t`'s
    /// interactivity, against the current state.
    fn can_place(&self, errs: &mut Errs, own: Option<Check<'s>>, t: usize, h: Hand) -> bool {
        let mut checks: Vec<Check<'s>> = own.into_iter().collect();
        checks.push(self.place_check(t, h));
        checks.push(self.interactivity(t));
        Self::run(&checks, &self.cur, errs)
    }

    /// A failed MissingStep when `t` is closed (`Target object is closed (<ACTION>)`).
    fn target_open(s: &GraphState, e: &mut Errs, f: Facts<'s>, t: usize, action: &str) -> bool {
        if s.attr(t, Prop::Open) == Some(false) {
            e.add(
                MissingStep,
                &format!("Target object is closed ({action})"),
                format!("Target object {} is closed", f.name(t)),
            );
            return false;
        }
        true
    }

    fn place_inside(&mut self, errs: &mut Errs, t: usize, h: Hand) -> Result<bool, Raised> {
        let f = self.facts();
        let inside: Check = Box::new(move |s, e| {
            let Some(held) = s.hand(h) else { return true };
            if f.vol(held) > f.vol(t) {
                e.add(
                    AffordanceError,
                    "Object too big to place inside target object (PLACE_INSIDE)",
                    format!(
                        "Object {} too big to place inside {}",
                        f.name(held),
                        f.name(t)
                    ),
                );
                return false;
            }
            Self::target_open(s, e, f, t, "PLACE_INSIDE")
        });
        if !self.can_place(errs, Some(inside), t, h) {
            return Ok(false);
        }
        if !self.cur.in_tree(t) {
            return Err(Raised(
                "AttributeError: 'NoneType' object has no attribute 'add_node' (placing inside a floor)".into(),
            ));
        }
        let held = self.cur.hand(h).expect("checked");
        self.cur.reparent(held, t, Some(Link::Inside));
        self.cur.set_hand(h, None);
        Ok(true)
    }

    fn place_ontop(&mut self, errs: &mut Errs, t: usize, h: Hand) -> bool {
        if !self.can_place(errs, None, t, h) {
            return false;
        }
        let held = self.cur.hand(h).expect("checked");
        self.cur.reparent(held, t, Some(Link::OnTop));
        self.cur.set_hand(h, None);
        true
    }

    fn place_ontop_floor(&mut self, errs: &mut Errs, t: usize, h: Hand) -> bool {
        if !self.can_place(errs, None, t, h) {
            return false;
        }
        let held = self.cur.hand(h).expect("checked");
        self.cur.add_edge(held, t, Rel::OnFloor);
        self.cur.set_hand(h, None);
        true
    }

    /// `place_under` / `place_next_to`: the relation, then support inheritance.
    fn place_beside(&mut self, errs: &mut Errs, t: usize, h: Hand, rel: Rel) -> bool {
        if !self.can_place(errs, None, t, h) {
            return false;
        }
        let held = self.cur.hand(h).expect("checked");
        let s = &mut self.cur;
        if rel == Rel::NextTo {
            s.add_edge(t, held, Rel::NextTo);
        }
        s.add_edge(held, t, rel);
        s.set_hand(h, None);
        if !s.in_tree(t) {
            s.add_edge(held, t, Rel::OnFloor);
        } else if let Some(p) = s.node(t).parent {
            let link = s.node(t).link;
            s.reparent(held, p, link);
        } else if let Some((f, _)) = s
            .successors(t)
            .into_iter()
            .find(|(_, r)| *r == Rel::OnFloor)
        {
            s.add_edge(held, f, Rel::OnFloor);
        }
        true
    }

    fn place_nextto_ontop(&mut self, errs: &mut Errs, a: usize, b: usize, h: Hand) -> bool {
        if !(self.can_place(errs, None, a, h) && self.can_place(errs, None, b, h)) {
            return false;
        }
        let held = self.cur.hand(h).expect("checked");
        let s = &mut self.cur;
        s.add_edge(held, a, Rel::NextTo);
        s.add_edge(a, held, Rel::NextTo);
        if !self.nodes[b].is_floor {
            s.reparent(held, b, Some(Link::OnTop));
        } else {
            s.add_edge(held, b, Rel::OnFloor);
        }
        s.set_hand(h, None);
        true
    }

    /// `pour_inside` / `pour_onto`.
    fn pour(&mut self, errs: &mut Errs, t: usize, h: Hand, link: Link) -> Result<bool, Raised> {
        let f = self.facts();
        let first: Check = match link {
            Link::Inside => Box::new(move |s, e| {
                let Some(held) = s.hand(h) else { return true };
                for &c in &s.node(held).children {
                    if f.vol(c) > f.vol(t) {
                        e.add(
                            AffordanceError,
                            "Object too big to pour inside target object (POUR_INSIDE)",
                            format!("Object {} too big to pour inside {}", f.name(c), f.name(t)),
                        );
                        return false;
                    }
                }
                Self::target_open(s, e, f, t, "POUR_INSIDE")
            }),
            Link::OnTop => Box::new(move |s, e| {
                if s.inhand_objects(h).len() == 1 {
                    let msg = format!("Only holding one obj in {}, nothing to pour", h.key());
                    e.add(AffordanceError, &msg, msg.clone());
                    return false;
                }
                true
            }),
        };
        if !self.can_place(errs, Some(first), t, h) {
            return Ok(false);
        }
        let held = self.cur.hand(h).expect("checked");
        let Some(&child) = self.cur.node(held).children.first() else {
            return Ok(true);
        };
        if !self.cur.in_tree(t) {
            return Err(Raised(
                "AttributeError: 'NoneType' object has no attribute 'add_node' (pouring onto a floor)".into(),
            ));
        }
        self.cur.reparent(child, t, Some(link));
        Err(Raised(
            "RuntimeError: dictionary changed size during iteration (official transfer loop)"
                .into(),
        ))
    }

    fn open_close(&mut self, errs: &mut Errs, o: usize, open: bool) -> bool {
        let blocked = Blocked {
            by: Prop::ToggledOn,
            reason: "Object is toggled on, cannot open (OPEN)",
            detail: "is toggled on, cannot open",
        };
        self.set_guarded(errs, o, Prop::Open, open, blocked)
    }

    /// Sets `prop` of `o` to `value` after the high-level and interactivity
    /// checks; setting it true is refused while `blocked.by` holds.
    fn set_guarded(
        &mut self,
        errs: &mut Errs,
        o: usize,
        prop: Prop,
        value: bool,
        blocked: Blocked,
    ) -> bool {
        let f = self.facts();
        let extra: Check = Box::new(move |s, e| {
            if value && s.attr(o, blocked.by) == Some(true) {
                e.add(
                    MissingStep,
                    blocked.reason,
                    format!("Object {} {}", f.name(o), blocked.detail),
                );
                return false;
            }
            true
        });
        self.set_checked(errs, o, prop, value, true, Some(extra))
    }

    /// Sets `prop` of `o` to `value` once the high-level check (`hands`: a
    /// full pair of hands refuses it), the interactivity check and `extra`
    /// pass.
    fn set_checked(
        &mut self,
        errs: &mut Errs,
        o: usize,
        prop: Prop,
        value: bool,
        hands: bool,
        extra: Option<Check<'s>>,
    ) -> bool {
        let mut checks = vec![
            self.high_level(o, prop, value, hands),
            self.interactivity(o),
        ];
        checks.extend(extra);
        if !self.checked(&checks, errs) {
            return false;
        }
        self.cur.set_attr(o, prop, value);
        true
    }

    fn toggle(&mut self, errs: &mut Errs, o: usize, on: bool) -> bool {
        let blocked = Blocked {
            by: Prop::Open,
            reason: "Object is open, close first to toggle on (TOGGLE_ON)",
            detail: "is open, close first to toggle on",
        };
        if !self.set_guarded(errs, o, Prop::ToggledOn, on, blocked) {
            return false;
        }
        let f = self.facts();
        if on && f.name(o).contains("dishwasher") && self.cur.in_tree(o) {
            for c in self.cur.node(o).children.clone() {
                for p in [Prop::Dusty, Prop::Stained] {
                    if self.cur.attr(c, p).is_some() {
                        self.cur.set_attr(c, p, false);
                    }
                }
            }
        }
        true
    }

    fn slice(&mut self, errs: &mut Errs, o: usize) -> bool {
        let f = self.facts();
        let slicer: Check = Box::new(move |s, e| {
            let has = [s.right, s.left]
                .into_iter()
                .flatten()
                .any(|i| s.attr(i, Prop::Slicer).is_some());
            if !has {
                e.add(
                    MissingStep,
                    "No slicer in inventory (SLICE)",
                    "No slicer in inventory (SLICE)".into(),
                );
            }
            has
        });
        let checks = [
            slicer,
            self.high_level(o, Prop::Sliced, true, true),
            self.interactivity(o),
        ];
        if !self.checked(&checks, errs) {
            return false;
        }
        let name = f.name(o).to_string();
        let parts: Vec<usize> = (0..self.nodes.len())
            .filter(|&i| {
                self.nodes[i].name.contains("_part_") && self.nodes[i].name.contains(&name)
            })
            .collect();
        let s = &mut self.cur;
        s.set_attr(o, Prop::Sliced, true);
        let whole = s.attrs[o].clone();
        for &p in &parts {
            for &(prop, v) in &whole {
                s.set_attr(p, prop, v);
            }
        }
        let out: Vec<(usize, Rel)> = s.successors(o);
        for (succ, rel) in out {
            s.edges.retain(|&(a, b, _)| !(a == o && b == succ));
            for &p in &parts {
                s.add_edge(p, succ, rel);
            }
        }
        let into: Vec<(usize, Rel)> = s
            .edges
            .iter()
            .filter(|(_, b, _)| *b == o)
            .map(|&(a, _, r)| (a, r))
            .collect();
        for (pred, rel) in into {
            s.edges.retain(|&(a, b, _)| !(a == pred && b == o));
            for &p in &parts {
                s.add_edge(pred, p, rel);
            }
        }
        if let Some(parent) = s.node(o).parent {
            let link = s.node(o).link;
            for &p in &parts {
                s.reparent(p, parent, link);
            }
            s.to_root(o);
        }
        true
    }

    fn clean(&mut self, errs: &mut Errs, o: usize) -> bool {
        let f = self.facts();
        let dusty = self.cur.attr(o, Prop::Dusty);
        let stained = self.cur.attr(o, Prop::Stained);
        if dusty.is_none() && stained.is_none() {
            errs.add(
                AffordanceError,
                "Object does not have target state (CLEAN)",
                format!("Object {} does not have target state (CLEAN)", f.name(o)),
            );
            return false;
        }
        let (mut f1, mut f2) = (false, false);
        if dusty == Some(true) {
            f1 = self.clean_one(errs, o, Prop::Dusty);
        }
        if stained == Some(true) {
            f2 = self.clean_one(errs, o, Prop::Stained);
        }
        if dusty != Some(true) && stained != Some(true) {
            errs.add(
                AdditionalStep,
                "Object is not dusty or stained (CLEAN)",
                format!("Object {} is not dusty or stained (CLEAN)", f.name(o)),
            );
            return false;
        }
        f1 || f2
    }

    /// `clean_dust` / `clean_stain`.
    fn clean_one(&mut self, errs: &mut Errs, o: usize, prop: Prop) -> bool {
        let f = self.facts();
        let extra: Check = Box::new(move |s, e| {
            let cleaners: &[&str] = if prop == Prop::Dusty {
                &["dishwasher", "sink"]
            } else {
                &["sink"]
            };
            let in_cleaner = !f.floor(o)
                && ancestor_where(s, o, |s, p| {
                    s.attr(p, Prop::ToggledOn) == Some(true)
                        && cleaners.iter().any(|c| f.name(p).contains(c))
                });
            let held = [s.right, s.left].into_iter().flatten();
            let tool = if prop == Prop::Dusty {
                held.into_iter()
                    .any(|i| s.attr(i, Prop::CleaningTool).is_some())
            } else {
                held.into_iter().any(|i| {
                    (s.attr(i, Prop::CleaningTool).is_some()
                        && s.attr(i, Prop::Soaked) == Some(true))
                        || f.name(i).contains("detergent")
                })
            };
            if !in_cleaner && !tool {
                let msg = if prop == Prop::Dusty {
                    "No cleaner in inventory or object not in toggled on cleaner (CLEAN_DUST)"
                } else {
                    "No soaked cleaner in inventory or object not in toggled on cleaner (CLEAN_STAIN)"
                };
                e.add(MissingStep, msg, msg.into());
                return false;
            }
            true
        });
        self.set_checked(errs, o, prop, false, false, Some(extra))
    }

    fn soak_dry(&mut self, errs: &mut Errs, o: usize, soak: bool) -> bool {
        let f = self.facts();
        let extra: Check = Box::new(move |s, e| {
            if !soak {
                return true;
            }
            let in_sink = ancestor_where(s, o, |s, p| {
                ["sink", "teapot"].iter().any(|c| f.name(p).contains(c))
                    && s.attr(p, Prop::ToggledOn) != Some(false)
            });
            if !in_sink {
                e.add(
                    MissingStep,
                    "Object not in toggled on sink or in a teapot(SOAK)",
                    format!(
                        "Object {} not in toggled on sink or in a teapot(SOAK)",
                        f.name(o)
                    ),
                );
            }
            in_sink
        });
        self.set_checked(errs, o, Prop::Soaked, soak, true, Some(extra))
    }

    fn freeze(&mut self, errs: &mut Errs, o: usize, freeze: bool) -> bool {
        self.set_checked(errs, o, Prop::Frozen, freeze, true, None)
    }

    fn cook(&mut self, errs: &mut Errs, o: usize) -> bool {
        let f = self.facts();
        let extra: Check = Box::new(move |s, e| {
            let ok = ancestor_where(s, o, |_, p| f.name(p).contains("saucepan"));
            if !ok {
                e.add(
                    MissingStep,
                    "Object not in a cooker (COOK)",
                    format!("Object {} not in a cooker (COOK)", f.name(o)),
                );
            }
            ok
        });
        self.set_checked(errs, o, Prop::Cooked, true, true, Some(extra))
    }
}
