//! A small bounded planner: greedy best-first search over the exact
//! semantics of [`world`](super::world), guided by the number of the goal's
//! top-level parts still false. It looks for *a* plan within a budget of
//! expanded states, nothing more: not optimal, not complete within the
//! budget. What it finds is only a candidate for
//! [`validate`](super::validate) to judge.

use super::ast::Expr;
use super::world::{Bind, Grounding, Planning, Reading, State, World};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

const EXACT: Reading = Reading::Exact;

/// Every action applicable in `s`, written as plan steps, in a fixed order.
pub fn applicable(w: &World, groundings: &[Grounding], s: &State) -> Vec<String> {
    let mut out = Vec::new();
    for g in groundings {
        g.each_applicable(w, s, EXACT, &mut |b: &Bind| {
            let mut step = g.action.name.clone();
            for p in &g.action.params {
                step.push(' ');
                step.push_str(&b[&p.name]);
            }
            out.push(step);
        });
    }
    out
}

/// The state after `step` in `s`, when it can be applied there.
pub fn applied(w: &World, s: &State, step: &str) -> Option<State> {
    let mut next = s.clone();
    w.apply(&mut next, step).ok().map(|_| next)
}

fn unmet(w: &World, goal: &Expr, s: &State) -> usize {
    let none = Bind::new();
    match goal {
        Expr::And(parts) => parts
            .iter()
            .filter(|g| !w.holds(g, &none, s, EXACT))
            .count(),
        g => usize::from(!w.holds(g, &none, s, EXACT)),
    }
}

/// A plan from `start` to the task's goal, expanding at most `budget` states.
pub fn search(t: &Planning, start: &State, budget: usize) -> Option<Vec<String>> {
    let (w, groundings, goal) = (&t.w, t.groundings.as_slice(), t.goal);
    // Nodes: state, parent, step from the parent.
    let mut nodes: Vec<(State, usize, String)> = vec![(start.clone(), usize::MAX, String::new())];
    let mut seen: HashSet<State> = HashSet::from([start.clone()]);
    let mut open = BinaryHeap::from([Reverse((unmet(w, goal, start), 0usize, 0usize))]);
    let none = Bind::new();
    let mut expanded = 0;
    while let Some(Reverse((_, depth, at))) = open.pop() {
        if w.holds(goal, &none, &nodes[at].0, EXACT) {
            let mut plan = Vec::new();
            let mut i = at;
            while nodes[i].1 != usize::MAX {
                plan.push(nodes[i].2.clone());
                i = nodes[i].1;
            }
            plan.reverse();
            return Some(plan);
        }
        expanded += 1;
        if expanded > budget {
            return None;
        }
        let here = nodes[at].0.clone();
        for step in applicable(w, groundings, &here) {
            let Some(next) = applied(w, &here, &step) else {
                continue;
            };
            if !seen.insert(next.clone()) {
                continue;
            }
            let h = unmet(w, goal, &next);
            nodes.push((next, at, step));
            open.push(Reverse((h, depth + 1, nodes.len() - 1)));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::ast::{Domain, Problem};
    use crate::pddl::validate::validate;

    const D: &str = "(define (domain d) (:types spot item)
        (:predicates (at ?s - spot) (on ?i - item ?s - spot) (held ?i - item) (full))
        (:action go :parameters (?from ?to - spot) :precondition (at ?from)
          :effect (and (at ?to) (not (at ?from))))
        (:action pick :parameters (?i - item ?s - spot)
          :precondition (and (at ?s) (on ?i ?s) (not (full)))
          :effect (and (held ?i) (full) (not (on ?i ?s))))
        (:action drop :parameters (?i - item ?s - spot) :precondition (and (at ?s) (held ?i))
          :effect (and (on ?i ?s) (not (held ?i)) (not (full)))))";

    #[test]
    fn finds_a_plan_that_validates_and_gives_up_past_its_budget() {
        let d = Domain::parse(D).unwrap();
        let p = Problem::parse(
            "(define (problem p) (:domain d) (:objects a b c - spot x y - item)
             (:init (at a) (on x b) (on y c)) (:goal (and (on x a) (on y a))))",
        )
        .unwrap();
        let t = Planning::new(&d, &p);
        let plan = search(&t, &t.init, 1000).expect("a plan");
        assert!(validate(&d, &p, &plan).valid(), "{plan:?}");
        assert_eq!(search(&t, &t.init, 2), None);
    }
}
