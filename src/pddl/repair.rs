//! Plan repair: a candidate plan written for one domain (the dataset's gold
//! plan) mended for another, step by step. A step that cannot be applied is
//! dropped when it would change nothing, else preceded by one applicable
//! action after which it can be applied, else dropped;
//! a goal still unmet at the end gets one last action that meets it. The
//! result is only a candidate: [`validate`](super::validate) judges it, so
//! nothing here needs to be right, only often useful.

use super::search::{applicable, applied};
use super::validate::parse_step;
use super::world::{Bind, Planning, Reading, State};

const EXACT: Reading = Reading::Exact;

/// `plan` mended for the task's domain (see the module doc), and the state
/// it ends in (every step of it applies).
pub fn repair(t: &Planning, plan: &[String]) -> (Vec<String>, State) {
    let (w, groundings) = (&t.w, t.groundings.as_slice());
    let mut s = t.init.clone();
    let mut out = Vec::new();
    for step in plan {
        let step = match parse_step(step) {
            Some((name, args)) => std::iter::once(name)
                .chain(args)
                .collect::<Vec<_>>()
                .join(" "),
            None => continue,
        };
        if let Some(next) = applied(w, &s, &step) {
            s = next;
            out.push(step);
            continue;
        }
        // A step that would change nothing here is needless.
        if w.changes(&s, &step)
            .is_ok_and(|(add, del)| add.is_subset(&s) && del.is_disjoint(&s))
        {
            continue;
        }
        let bridge = applicable(w, groundings, &s).into_iter().find_map(|first| {
            let mid = applied(w, &s, &first)?;
            applied(w, &mid, &step).map(|end| (first, end))
        });
        if let Some((first, end)) = bridge {
            s = end;
            out.push(first);
            out.push(step);
        }
    }
    let none = Bind::new();
    if !w.holds(t.goal, &none, &s, EXACT)
        && let Some((last, end)) = applicable(w, groundings, &s).into_iter().find_map(|a| {
            applied(w, &s, &a)
                .filter(|end| w.holds(t.goal, &none, end, EXACT))
                .map(|end| (a, end))
        })
    {
        out.push(last);
        s = end;
    }
    (out, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::ast::{Domain, Problem};
    use crate::pddl::validate::validate;

    const D: &str = "(define (domain d) (:types spot item)
        (:predicates (at ?s - spot) (near ?i - item) (held ?i - item) (on ?i - item ?s - spot))
        (:action go :parameters (?s - spot) :precondition (not (at ?s))
          :effect (and (at ?s) (forall (?o - spot) (when (not (= ?o ?s)) (not (at ?o))))))
        (:action reach :parameters (?i - item ?s - spot) :precondition (and (at ?s) (on ?i ?s))
          :effect (near ?i))
        (:action grab :parameters (?i - item) :precondition (near ?i) :effect (held ?i)))";
    const P: &str = "(define (problem p) (:domain d) (:objects home shelf - spot cup - item)
        (:init (at home) (on cup shelf)) (:goal (held cup)))";

    fn steps(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_missing_step_is_bridged_and_a_needless_one_dropped() {
        let (d, p) = (Domain::parse(D).unwrap(), Problem::parse(P).unwrap());
        // `go home` cannot be applied (already there): dropped; `grab cup`
        // needs `reach cup shelf` first: bridged.
        let plan = steps(&["go home", "go shelf", "grab cup"]);
        assert!(!validate(&d, &p, &plan).valid());
        let mended = repair(&Planning::new(&d, &p), &plan).0;
        assert_eq!(mended, steps(&["go shelf", "reach cup shelf", "grab cup"]));
        assert!(validate(&d, &p, &mended).valid());
    }

    #[test]
    fn an_unmet_goal_gets_one_last_step_and_no_more() {
        let (d, p) = (Domain::parse(D).unwrap(), Problem::parse(P).unwrap());
        assert_eq!(
            repair(
                &Planning::new(&d, &p),
                &steps(&["go shelf", "reach cup shelf"])
            )
            .0,
            steps(&["go shelf", "reach cup shelf", "grab cup"])
        );
        // Two steps short: the repair gives up and validation says so.
        let short = repair(&Planning::new(&d, &p), &steps(&["go shelf"])).0;
        assert!(!validate(&d, &p, &short).valid());
    }
}
