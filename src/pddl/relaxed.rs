//! Reachability in the delete relaxation: from the initial state, every
//! action whose precondition can hold (negative parts read as true) adds its
//! positive effects, until nothing new is added. The atoms reached are a
//! superset of the atoms of every state any plan can reach, so a goal that
//! does not hold over them proves the problem has no plan at all.

use super::ast::{Atom, Expr};
use super::world::{Bind, Planning, Reading, State};
use std::collections::HashSet;

const RELAXED: Reading = Reading::Relaxed;

/// The atoms true in at least one state of the delete relaxation.
pub fn reachable(t: &Planning) -> HashSet<Atom> {
    let w = &t.w;
    let mut reach: HashSet<Atom> = t.init.iter().cloned().collect();
    loop {
        let mut new = State::new();
        for g in &t.groundings {
            g.each_applicable(w, &reach, RELAXED, &mut |b| {
                let (mut add, mut del) = (State::new(), State::new());
                w.effects(&g.action.effect, b, &reach, RELAXED, &mut add, &mut del);
                new.extend(add.into_iter().filter(|x| !reach.contains(x)));
            });
        }
        if new.is_empty() {
            return reach;
        }
        reach.extend(new);
    }
}

/// Why the goal cannot be reached by any plan, when the relaxation proves it:
/// the first part of the goal that does not hold over the relaxed atoms.
pub fn unreachable_goal(t: &Planning) -> Option<String> {
    let reach = reachable(t);
    let none = Bind::new();
    if t.w.holds(t.goal, &none, &reach, RELAXED) {
        return None;
    }
    let parts = match t.goal {
        Expr::And(v) => v.iter().collect(),
        g => vec![g],
    };
    let part = parts
        .into_iter()
        .find(|g| !t.w.holds(g, &none, &reach, RELAXED))
        .unwrap_or(t.goal);
    Some(format!(
        "the goal part {part} cannot become true even with every delete effect and negative precondition ignored"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::ast::{Domain, Problem};

    const D: &str = "(define (domain d) (:types box item)
        (:predicates (in ?i - item ?b - box) (held ?i - item) (open ?b - box) (sealed ?b - box))
        (:action open :parameters (?b - box) :precondition (not (sealed ?b)) :effect (open ?b))
        (:action grab :parameters (?i - item ?b - box)
          :precondition (and (in ?i ?b) (open ?b)) :effect (and (held ?i) (not (in ?i ?b))))
        (:action put :parameters (?i - item ?b - box)
          :precondition (held ?i)
          :effect (and (in ?i ?b) (when (sealed ?b) (open ?b)))))";

    fn problem(init: &str, goal: &str) -> Problem {
        Problem::parse(&format!(
            "(define (problem p) (:domain d) (:objects cup - item fridge shelf - box)
             (:init {init}) (:goal {goal}))"
        ))
        .unwrap()
    }

    #[test]
    fn positive_effects_chain_through_actions() {
        let d = Domain::parse(D).unwrap();
        let p = problem("(in cup fridge)", "(in cup shelf)");
        let r = reachable(&Planning::new(&d, &p));
        for a in ["(open fridge)", "(held cup)", "(in cup shelf)"] {
            let (pred, args) = super::super::validate::parse_step(a).unwrap();
            assert!(r.contains(&Atom { pred, args }), "{a}");
        }
        assert_eq!(unreachable_goal(&Planning::new(&d, &p)), None);
    }

    #[test]
    fn a_goal_no_action_can_add_is_proved_unreachable() {
        let d = Domain::parse(D).unwrap();
        let p = problem("(in cup fridge)", "(and (in cup fridge) (sealed shelf))");
        assert_eq!(
            unreachable_goal(&Planning::new(&d, &p)).as_deref(),
            Some(
                "the goal part (sealed shelf) cannot become true even with every delete effect and negative precondition ignored"
            )
        );
        // Nothing is in a box to grab from, so nothing is ever held or put.
        let p = problem("", "(in cup shelf)");
        assert!(unreachable_goal(&Planning::new(&d, &p)).is_some());
    }

    #[test]
    fn negative_goals_and_preconditions_are_never_the_proof() {
        let d = Domain::parse(D).unwrap();
        let p = problem(
            "(sealed fridge) (in cup fridge)",
            "(and (not (sealed fridge)) (held cup))",
        );
        assert_eq!(unreachable_goal(&Planning::new(&d, &p)), None);
    }
}
