//! VirtualHome subgoal decomposition, scored like eai-eval 1.0.5
//! (`evaluation/subgoal_decomposition/`): the half-JSON reply, the TL syntax
//! and semantic checks, the translation of each subgoal into candidate
//! action lists, the breadth-first search over them in the simulator with
//! the official error analysis, the TL goal check on the trajectory, the goal
//! counts, and the summary (fractions, not percentages).
//!
//! The official code catches every exception of an instance and reports it
//! as `NotParseable`; so does this port (the message names the exception),
//! so no input makes it fail. Differences, each flagged on the result: the official code picks one
//! alternative of an `or` with `random.choice` (unseeded); this port takes
//! the first and sets `nondeterministic` when the alternatives differ.
//! Every Python exception the official code catches is `NotParseable` here too.
//!
//! One submodule per stage: `vocab` (the checker's vocabulary), `instance`
//! (what does not depend on the reply), `reply` (the half-JSON reply),
//! `translate` (subgoals to candidate actions), `search` (the search in the
//! simulator), `goals` (the goal counts), `result` (what an instance gives),
//! `summary` (the file's summary); [`score`] runs them with the TL syntax
//! and semantic checks between.

mod goals;
mod instance;
mod reply;
mod result;
mod search;
mod summary;
mod translate;
mod vocab;

pub use super::vh_action_sequencing::ScoreError;
pub use instance::SgInstance;
pub use result::{SgCategory, SgError, SgGoalCounts, SgResult, SgStep};
pub use summary::summarize;
pub use vocab::{SgVocab, VOCABULARY};

use crate::py::hash::{PySet, str_hash};
use crate::task::vh_tl::{TlError, parse_tl};
use goals::goal_counts;
use reply::read_plan;
use search::search;
use translate::{Act, sample};

/// Scores one reply.
pub fn score(inst: &SgInstance, vocab: &SgVocab, llm_output: &str) -> SgResult {
    let mut r = SgResult::new(inst, SgCategory::NotParseable, String::new());
    if let Err(msg) = run(inst, vocab, llm_output, &mut r) {
        let keep = (r.subgoals.clone(), r.nondeterministic);
        r = SgResult::new(inst, SgCategory::NotParseable, msg);
        (r.subgoals, r.nondeterministic) = keep;
    }
    r
}

fn run(
    inst: &SgInstance,
    vocab: &SgVocab,
    llm_output: &str,
    r: &mut SgResult,
) -> Result<(), String> {
    let (plan, nondet) = read_plan(llm_output)?;
    r.subgoals = plan.clone();
    r.nondeterministic = nondet;
    if let Some(why) = crate::task::limits::too_many_subgoals(plan.len()) {
        return Err(why);
    }
    let formula = plan.join(" then ");
    let tl = match parse_tl(&formula, &vocab.tl()) {
        Ok(t) => t,
        Err(TlError::UnknownPrimitive(name)) => {
            r.category = SgCategory::Hallucination;
            r.unknown_primitive = true;
            r.message = format!("Unknown primitive: {name}");
            return Ok(());
        }
        Err(e) => return Err(format!("{e:?}")),
    };
    // Semantic checks: argument counts (first mismatch), then objects.
    let (props, acts) = tl.primitives();
    if let Some(why) = crate::task::limits::too_many_subgoals(props.len() + acts.len()) {
        return Err(why);
    }
    for p in props.iter().chain(acts.iter()) {
        let want = if p.is_action {
            vocab.action_arity.get(&p.name)
        } else {
            vocab.predicate_arity.get(&p.name)
        };
        if want.copied() != Some(p.args.len() as i64) {
            r.incorrect_param_length = true;
            r.message = format!("Primitive {p} has incorrect number of parameters\n");
            break;
        }
    }
    // `extract_args` collects the arguments in a `set`: the object reported
    // is the first outside the scene in that set's iteration order
    // (CPython's, under PYTHONHASHSEED=0).
    let mut args: PySet<&str> = PySet::new();
    for a in props.iter().chain(acts.iter()).flat_map(|p| &p.args) {
        args.add(str_hash(a), a.as_str());
    }
    args.discard(str_hash("<wildcard>"), &"<wildcard>");
    for (_, &a) in args.iter() {
        let ok = match a.split_once('.') {
            Some((name, id)) => id
                .parse::<u32>()
                .ok()
                .and_then(|id| inst.id_to_name.get(&id))
                .is_some_and(|n| !n.is_empty() && n == name),
            None => inst.id_to_name.values().any(|n| n == a),
        };
        if !ok {
            r.object_not_in_scene = true;
            r.message
                .push_str(&format!("Object {a} is not in the scene\n"));
            break;
        }
    }
    if r.incorrect_param_length || r.object_not_in_scene {
        r.category = SgCategory::Hallucination;
        return Ok(());
    }
    let goal_text = inst
        .tl_goal
        .as_deref()
        .filter(|g| !g.is_empty())
        .ok_or("AssertionError: Failed to get final goal formula")?;
    let goal = parse_tl(goal_text, &vocab.tl()).map_err(|e| match e {
        TlError::UnknownPrimitive(n) => format!("Unknown primitive: {n}"),
        e => format!("{e:?}"),
    })?;
    let mut nd = r.nondeterministic;
    let subgoals = sample(&tl, &mut nd)?;
    r.nondeterministic = nd;
    let found = search(inst, &subgoals, &goal)?;
    r.executable = found.executable;
    let chosen = if !found.feasible.is_empty() {
        r.category = SgCategory::Correct;
        let mut best = &found.feasible[0];
        for f in &found.feasible {
            if f.1.len() < best.1.len() {
                best = f;
            }
        }
        best
    } else {
        r.category = if found.executable {
            SgCategory::GoalUnreachable
        } else {
            SgCategory::Runtime
        };
        let goal_failed: Vec<&(Vec<Act>, Vec<SgError>)> = found
            .failed
            .iter()
            .filter(|f| f.1.iter().any(|e| e.error_type == "GOAL_FAILED"))
            .collect();
        let pool: Vec<&(Vec<Act>, Vec<SgError>)> = if goal_failed.is_empty() {
            found.failed.iter().collect()
        } else {
            goal_failed
        };
        let Some(mut best) = pool.first().copied() else {
            return Err(
                "AttributeError: 'SubgoalRuntimeChecker' object has no attribute 'goal_info'"
                    .into(),
            );
        };
        for f in pool {
            if f.1.len() < best.1.len() || (f.1.len() == best.1.len() && f.0.len() > best.0.len()) {
                best = f;
            }
        }
        best
    };
    r.actions = chosen.0.iter().map(|a| a.line.clone()).collect();
    r.errors = chosen.1.clone();
    (r.goals, r.goal_checks, r.steps) = goal_counts(inst, &chosen.0)?;
    Ok(())
}
