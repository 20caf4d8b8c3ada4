//! Planner verdicts proved without Fast Downward, where the proof is exact.
//!
//! Fast Downward answers one question per (domain, problem): is there a plan?
//! Two cheap proofs answer it for many problems:
//! - **no plan**: the goal does not hold even in the delete relaxation
//!   ([`relaxed`](super::relaxed)); no plan exists, so Fast Downward finds
//!   none either, whatever its time limit;
//! - **a plan**: a candidate plan (the dataset's gold plan) as it is, or
//!   mended by [`repair`](super::repair) and completed by a bounded
//!   [`search`](super::search), or a plan that search finds on its own,
//!   passes [`validate`](super::validate) under this domain; a plan exists, and
//!   Fast Downward's `lama-first` (complete) finds one given time. Only a
//!   planner that runs out of its time limit could still say no.
//!
//! Both proofs read the files as eaiw's parser does, so they are only used
//! when Fast Downward's translator surely reads them the same way and accepts
//! them: the texts lowercased (as its tokenizer does), every check of
//! [`check`](super::check) clean (declared predicates, types, objects,
//! variables; arities; no duplicates: stricter than the translator; an
//! argument of the wrong type is allowed, as the translator allows it), action
//! parameters and quantified names all `?variables`, no `either` types, no
//! `when` in a condition, effects made only of atoms, negated atoms, `and`,
//! `forall` and `when` (no nested `when`). Anything else is left to Fast
//! Downward.

use super::ast::{Domain, Expr, Problem, Typed};
use super::world::Planning;
use super::{check, relaxed, repair, search, validate};

/// What was proved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Proof {
    /// No plan exists (why).
    NoPlan(String),
    /// This plan is valid.
    Plan(Vec<String>),
}

/// Why the shortcut stays out of a (domain, problem): where eaiw's reading
/// might differ from the translator's.
pub fn outside_fragment(domain: &str, problem: &str) -> Result<(Domain, Problem), String> {
    let (domain, problem) = (domain.to_lowercase(), problem.to_lowercase());
    if domain.contains("either") || problem.contains("either") {
        return Err("an `either` type".into());
    }
    let d = Domain::parse(&domain).map_err(|e| format!("domain: {e}"))?;
    let p = Problem::parse(&problem).map_err(|e| format!("problem: {e}"))?;
    if let Some(first) = check::check_domain(&d)
        .into_iter()
        .chain(check::check_problem(&d, &p))
        .find(|x| !x.argument_type)
    {
        return Err(first.to_string());
    }
    for a in &d.actions {
        variables(&a.params).map_err(|v| format!("action `{}`: `{v}`", a.name))?;
        condition(&a.precondition).map_err(|e| format!("action `{}`: {e}", a.name))?;
        effect(&a.effect, false).map_err(|e| format!("action `{}`: {e}", a.name))?;
    }
    condition(&p.goal).map_err(|e| format!("goal: {e}"))?;
    Ok((d, p))
}

fn variables(v: &[Typed]) -> Result<(), String> {
    match v.iter().find(|t| !t.name.starts_with('?')) {
        Some(t) => Err(t.name.clone()),
        None => Ok(()),
    }
}

fn condition(e: &Expr) -> Result<(), String> {
    match e {
        Expr::Empty | Expr::Atom(..) | Expr::Eq(..) => Ok(()),
        Expr::And(v) | Expr::Or(v) => v.iter().try_for_each(condition),
        Expr::Not(x) => condition(x),
        Expr::Imply(x, y) => condition(x).and_then(|_| condition(y)),
        Expr::Forall(v, x) | Expr::Exists(v, x) => {
            variables(v).map_err(|n| format!("quantified `{n}`"))?;
            condition(x)
        }
        Expr::When(..) => Err("`when` in a condition".into()),
    }
}

fn effect(e: &Expr, in_when: bool) -> Result<(), String> {
    match e {
        Expr::Empty | Expr::Atom(..) => Ok(()),
        Expr::Not(x) if matches!(**x, Expr::Atom(..)) => Ok(()),
        Expr::And(v) => v.iter().try_for_each(|x| effect(x, in_when)),
        Expr::Forall(v, x) => {
            variables(v).map_err(|n| format!("quantified `{n}`"))?;
            effect(x, in_when)
        }
        Expr::When(c, x) if !in_when => condition(c).and_then(|_| effect(x, true)),
        other => Err(format!("the effect {other}")),
    }
}

/// How many states the bounded search may expand per start.
const SEARCH_BUDGET: usize = 800;

/// Proves the verdict for (domain, problem) when one of the proofs applies:
/// a candidate valid as it is; no plan by the relaxation; a candidate
/// mended; a bounded search from where the mended candidate ends, then from
/// the initial state. `None` leaves it to Fast Downward.
pub fn prove(domain: &str, problem: &str, candidates: &[&[String]]) -> Option<Proof> {
    let (d, p) = outside_fragment(domain, problem).ok()?;
    let valid = |plan: &[String]| validate::validate(&d, &p, plan).valid();
    if let Some(plan) = candidates.iter().find(|c| valid(c)) {
        return Some(Proof::Plan(plan.to_vec()));
    }
    let t = Planning::new(&d, &p);
    if let Some(why) = relaxed::unreachable_goal(&t) {
        return Some(Proof::NoPlan(why));
    }
    for plan in candidates {
        let (mut mended, end) = repair::repair(&t, plan);
        if valid(&mended) {
            return Some(Proof::Plan(mended));
        }
        if let Some(rest) = search::search(&t, &end, SEARCH_BUDGET) {
            mended.extend(rest);
            if valid(&mended) {
                return Some(Proof::Plan(mended));
            }
        }
    }
    search::search(&t, &t.init, SEARCH_BUDGET)
        .filter(|plan| valid(plan))
        .map(Proof::Plan)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "(define (domain d) (:types box item)
        (:predicates (in ?i - item ?b - box) (held ?i - item) (open ?b - box))";
    const OPEN: &str = "(:action open :parameters (?b - box) :precondition () :effect (open ?b))";
    const GRAB: &str = "(:action grab :parameters (?i - item ?b - box)
          :precondition (and (in ?i ?b) (open ?b)) :effect (and (held ?i) (not (in ?i ?b))))";
    const P: &str = "(define (problem p) (:domain d) (:objects cup - item fridge - box)
        (:init (in cup fridge)) (:goal (held cup)))";

    fn plan() -> Vec<String> {
        vec!["open fridge".into(), "grab cup fridge".into()]
    }

    fn domain(actions: &[&str]) -> String {
        format!("{HEADER} {})", actions.join(" "))
    }

    #[test]
    fn a_valid_candidate_proves_a_plan_and_a_missing_effect_proves_none() {
        let plan = plan();
        assert_eq!(
            prove(&domain(&[OPEN, GRAB]), P, &[&plan]),
            Some(Proof::Plan(plan.clone()))
        );
        let no_held = GRAB.replace("(held ?i)", "(open ?b)");
        assert!(matches!(
            prove(&domain(&[OPEN, &no_held]), P, &[&plan]),
            Some(Proof::NoPlan(_))
        ));
        // One missing step is mended; two missing, the search finds them.
        let one_short = vec!["grab cup fridge".to_string()];
        assert_eq!(
            prove(&domain(&[OPEN, GRAB]), P, &[&one_short]),
            Some(Proof::Plan(plan.clone()))
        );
        let none: &[String] = &[];
        assert_eq!(
            prove(&domain(&[OPEN, GRAB]), P, &[none]),
            Some(Proof::Plan(plan.clone())),
            "the search finds it"
        );
        // Unsolvable, but not in the relaxation: the search runs out of
        // states and Fast Downward decides.
        let never = GRAB.replace("(open ?b))", "(open ?b) (not (open ?b)))");
        assert_eq!(prove(&domain(&[OPEN, &never]), P, &[&plan]), None);
    }

    #[test]
    fn case_is_read_as_the_translator_reads_it() {
        let upper = domain(&[OPEN, GRAB]).replace("(held ?i)", "(HELD ?i)");
        assert!(matches!(prove(&upper, P, &[&plan()]), Some(Proof::Plan(_))));
    }

    #[test]
    fn what_the_translator_might_read_otherwise_is_left_to_it() {
        let cases = [
            GRAB.replace("(held ?i)", "(holding ?i)"),
            GRAB.replace("(held ?i)", "(held ?i ?b)"),
            GRAB.replace("(not (in ?i ?b))", "(not (and (in ?i ?b)))"),
            GRAB.replace("(not (in ?i ?b))", "(or (in ?i ?b))"),
            GRAB.replace("(held ?i)", "(when (open ?b) (when (open ?b) (held ?i)))"),
            GRAB.replace("(open ?b))", "(when (open ?b) (open ?b)))"),
            GRAB.replace("?i - item ?b - box", "?i - item ?b - (either box item)"),
            GRAB.replace("(held ?i)", "(held ?x)"),
            GRAB.replace("(held ?i)", "(held cup)"),
            GRAB.replace("?b - box", "?b - crate"),
        ];
        // An atom's arguments are not type-checked by the translator.
        let p = P.replace("(in cup fridge)", "(in cup fridge) (held fridge)");
        assert!(outside_fragment(&domain(&[OPEN, GRAB]), &p).is_ok());
        for c in &cases {
            let d = domain(&[OPEN, c]);
            assert!(outside_fragment(&d, P).is_err(), "{c}");
            assert_eq!(prove(&d, P, &[&plan()]), None, "{c}");
        }
        assert!(outside_fragment(&domain(&[OPEN, GRAB, GRAB]), P).is_err());
    }
}
