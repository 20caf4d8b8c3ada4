//! `checker.py:TemporalOrderChecker`: a MISSING_STEP whose recorded missing
//! precondition(s) held in an earlier state of the trajectory (the initial
//! state included) becomes WRONG_TEMPORAL_ORDER.
//!
//! The trajectory is kept as the initial state plus the net change of every
//! successful action, so no state is ever copied: a precondition is
//! evaluated on the initial state and then updated step by step.

use super::exec::{Connective, ErrorCode, Failure, Precond};
use super::state::{Scene, StepChange, VhState};
use super::types::Rel;

/// The states an action sequence went through: the initial state and the
/// change made by each successful action.
#[derive(Debug, Clone)]
pub struct History<'a> {
    initial: &'a VhState,
    steps: Vec<StepChange>,
}

impl<'a> History<'a> {
    pub fn new(initial: &'a VhState) -> History<'a> {
        History {
            initial,
            steps: Vec::new(),
        }
    }

    /// Records the change of a successful action.
    pub fn push(&mut self, change: StepChange) {
        self.steps.push(change);
    }

    pub fn steps(&self) -> &[StepChange] {
        &self.steps
    }
}

fn edge_matches(pre: (i64, &str, i64), from: u32, rel: Rel, to: u32) -> bool {
    let (f, r, t) = pre;
    (f == -1 || f == from as i64) && (t == -1 || t == to as i64) && rel.name().contains(r)
}

/// Number of edges of `s` matching the precondition's pattern.
fn edge_count(s: &VhState, (f, r, t): (i64, &str, i64)) -> usize {
    Rel::ALL
        .iter()
        .filter(|rel| rel.name().contains(r))
        .map(|&rel| match (u32::try_from(f), u32::try_from(t)) {
            (Ok(f), Ok(t)) => s.has(f, rel, t) as usize,
            (Ok(f), Err(_)) if t == -1 => s.targets(f, rel).count(),
            (Err(_), Ok(t)) if f == -1 => s.sources(t, rel).count(),
            (Err(_), Err(_)) if f == -1 && t == -1 => {
                s.edges().filter(|&(_, er, _)| er == rel).count()
            }
            _ => 0,
        })
        .sum()
}

/// Whether `(negate, pre)` is satisfied in some state of `history`.
fn found_in_history(scene: &Scene, history: &History, negate: bool, pre: &Precond) -> bool {
    match pre {
        Precond::Edge {
            from_id,
            relation,
            to_id,
        } => {
            let pat = (*from_id, *relation, *to_id);
            let mut count = edge_count(history.initial, pat) as i64;
            if (count > 0) != negate {
                return true;
            }
            for step in &history.steps {
                let m = |e: &&super::state::EdgeChange| {
                    edge_matches(pat, e.from_id, e.relation_type, e.to_id)
                };
                count += step.edges_added.iter().filter(m).count() as i64;
                count -= step.edges_removed.iter().filter(m).count() as i64;
                if (count > 0) != negate {
                    return true;
                }
            }
            false
        }
        Precond::Node { id, state } => {
            if !scene.contains(*id) {
                // No such node in any state: the official search finds nothing.
                return false;
            }
            let mut holds = history.initial.has_state(scene, *id, *state);
            if holds != negate {
                return true;
            }
            for step in &history.steps {
                for n in step.nodes.iter().filter(|n| n.id == *id) {
                    if n.added.contains(state) {
                        holds = true;
                    }
                    if n.removed.contains(state) {
                        holds = false;
                    }
                }
                if holds != negate {
                    return true;
                }
            }
            false
        }
    }
}

/// Whether `(negate, pre)` is satisfied in one of `states`.
fn found_in_states(scene: &Scene, states: &[&VhState], negate: bool, pre: &Precond) -> bool {
    states.iter().any(|s| {
        let holds = match pre {
            Precond::Edge {
                from_id,
                relation,
                to_id,
            } => edge_count(s, (*from_id, relation, *to_id)) > 0,
            Precond::Node { id, state } => s.has_state(scene, *id, *state),
        };
        holds != negate
    })
}

/// The subgoal-decomposition copy of the checker, over explicit states. It
/// lacks the empty-list guard: a MISSING_STEP without recorded precondition
/// and without connective raises `IndexError` there, returned as `Err`.
pub fn relabel_temporal_order_in(
    scene: &Scene,
    states: &[&VhState],
    failure: Failure,
) -> Result<Failure, &'static str> {
    if failure.code != Some(ErrorCode::MissingStep) {
        return Ok(failure);
    }
    if failure.connective.is_none() && failure.preconds.is_empty() {
        return Err("IndexError: list index out of range");
    }
    let found: Vec<bool> = failure
        .preconds
        .iter()
        .map(|(neg, pre)| found_in_states(scene, states, *neg, pre))
        .collect();
    Ok(combine(failure, &found))
}

fn combine(failure: Failure, found: &[bool]) -> Failure {
    let relabel = match failure.connective {
        Some(Connective::And) => found.iter().all(|&f| f),
        Some(Connective::Or) => found.iter().any(|&f| f),
        None => found.first().copied().unwrap_or(false),
    };
    if relabel {
        let mut messages = failure.messages.clone();
        messages.push("a missing precondition was satisfied in a previous state".into());
        Failure {
            code: Some(ErrorCode::WrongTemporalOrder),
            messages,
            ..failure
        }
    } else {
        failure
    }
}

/// Re-labels `failure` against the trajectory so far. Only MISSING_STEP is
/// re-examined; the connective combines the preconditions (`and`: all,
/// `or`: any, none: the first, `false` when none was recorded).
pub fn relabel_temporal_order(scene: &Scene, history: &History, failure: Failure) -> Failure {
    if failure.code != Some(ErrorCode::MissingStep) {
        return failure;
    }
    let found: Vec<bool> = failure
        .preconds
        .iter()
        .map(|(neg, pre)| found_in_history(scene, history, *neg, pre))
        .collect();
    combine(failure, &found)
}
