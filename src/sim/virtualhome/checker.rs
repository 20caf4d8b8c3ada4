//! `checker.py:TemporalOrderChecker`: a MISSING_STEP whose recorded missing
//! precondition(s) held in an earlier state of the trajectory (the initial
//! state included) becomes WRONG_TEMPORAL_ORDER.

use super::exec::{Connective, ErrorCode, Failure, Precond};
use super::state::{Scene, VhState};
use super::types::{Rel, St};

fn edge_holds(s: &VhState, from: i64, relation: &str, to: i64) -> bool {
    Rel::ALL
        .iter()
        .filter(|r| r.name().contains(relation))
        .any(|&r| match (u32::try_from(from), u32::try_from(to)) {
            (Ok(f), Ok(t)) => s.has(f, r, t),
            (Ok(f), Err(_)) if to == -1 => s.any_target(f, r),
            (Err(_), Ok(t)) if from == -1 => s.sources(t, r).next().is_some(),
            (Err(_), Err(_)) if from == -1 && to == -1 => s.edges().any(|(_, er, _)| er == r),
            _ => false,
        })
}

fn node_holds(scene: &Scene, s: &VhState, id: u32, state: St) -> bool {
    s.has_state(scene, id, state)
}

/// Whether `(negate, pre)` is satisfied in some state of `history`.
fn found_in_history(scene: &Scene, history: &[VhState], negate: bool, pre: &Precond) -> bool {
    history.iter().any(|s| {
        let holds = match pre {
            Precond::Edge {
                from_id,
                relation,
                to_id,
            } => edge_holds(s, *from_id, relation, *to_id),
            Precond::Node { id, state } => node_holds(scene, s, *id, *state),
        };
        holds != negate
    })
}

/// Re-labels `failure` against the trajectory so far (`history` = the initial
/// state and the state after every successful action). Only MISSING_STEP is
/// re-examined; the connective combines the preconditions (`and`: all,
/// `or`: any, none: the first, `false` when none was recorded).
pub fn relabel_temporal_order(scene: &Scene, history: &[VhState], failure: Failure) -> Failure {
    if failure.code != Some(ErrorCode::MissingStep) {
        return failure;
    }
    let found: Vec<bool> = failure
        .preconds
        .iter()
        .map(|(neg, pre)| found_in_history(scene, history, *neg, pre))
        .collect();
    let relabel = match failure.connective {
        Some(Connective::And) => found.iter().all(|&f| f),
        Some(Connective::Or) => found.iter().any(|&f| f),
        None => found.first().copied().unwrap_or(false),
    };
    if relabel {
        Failure {
            code: Some(ErrorCode::WrongTemporalOrder),
            messages: {
                let mut m = failure.messages.clone();
                m.push("a missing precondition was satisfied in a previous state".into());
                m
            },
            ..failure
        }
    } else {
        failure
    }
}
