//! Reachability in the delete relaxation: from the initial state, every
//! action whose precondition can hold (negative parts read as true) adds its
//! positive effects, until nothing new is added. The atoms reached are a
//! superset of the atoms of every state any plan can reach, so a goal that
//! does not hold over them proves the problem has no plan at all.

use super::ast::{Action, Atom, Domain, Expr, Problem};
use super::world::{Bind, Reading, State, World};
use std::collections::HashSet;

const RELAXED: Reading = Reading::Relaxed;

/// The atoms true in at least one state of the delete relaxation.
pub fn reachable(d: &Domain, p: &Problem) -> HashSet<Atom> {
    let w = World::new(d, p);
    let mut reach: HashSet<Atom> = p.init.iter().map(|f| f.atom.clone()).collect();
    let plans: Vec<Grounding> = d.actions.iter().map(|a| Grounding::new(&w, a)).collect();
    loop {
        let mut new = State::new();
        for g in &plans {
            g.each_applicable(&w, &reach, &mut |b| {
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
pub fn unreachable_goal(d: &Domain, p: &Problem) -> Option<String> {
    let reach = reachable(d, p);
    let w = World::new(d, p);
    let none = Bind::new();
    if w.holds(&p.goal, &none, &reach, RELAXED) {
        return None;
    }
    let parts = match &p.goal {
        Expr::And(v) => v.iter().collect(),
        g => vec![g],
    };
    let part = parts
        .into_iter()
        .find(|g| !w.holds(g, &none, &reach, RELAXED))
        .unwrap_or(&p.goal);
    Some(format!(
        "the goal part {part} cannot become true even with every delete effect and negative precondition ignored"
    ))
}

/// One action's parameters with the objects each may take, and the positive
/// atoms of its precondition's top-level conjunction used to cut bindings
/// early (each checked as soon as its last parameter is bound).
struct Grounding<'a> {
    action: &'a Action,
    candidates: Vec<Vec<String>>,
    /// For each parameter index, the atoms whose last parameter it is.
    cuts: Vec<Vec<&'a Atom>>,
}

fn top_atoms<'a>(e: &'a Expr, out: &mut Vec<&'a Atom>) {
    match e {
        Expr::Atom(a, _) => out.push(a),
        Expr::And(v) => v.iter().for_each(|x| top_atoms(x, out)),
        _ => {}
    }
}

impl<'a> Grounding<'a> {
    fn new(w: &World, action: &'a Action) -> Self {
        let index = |x: &str| action.params.iter().position(|p| p.name == x);
        let mut atoms = Vec::new();
        top_atoms(&action.precondition, &mut atoms);
        let mut cuts = vec![Vec::new(); action.params.len()];
        for a in atoms {
            // An atom naming a variable that is not a parameter is left to
            // the full check.
            if a.args
                .iter()
                .any(|x| x.starts_with('?') && index(x).is_none())
            {
                continue;
            }
            if let Some(last) = a.args.iter().filter_map(|x| index(x)).max() {
                cuts[last].push(a);
            }
        }
        Grounding {
            action,
            candidates: action
                .params
                .iter()
                .map(|p| w.of_type(&p.ty).map(str::to_string).collect())
                .collect(),
            cuts,
        }
    }

    /// Calls `f` with every binding under which the precondition holds relaxed.
    fn each_applicable(&self, w: &World, reach: &HashSet<Atom>, f: &mut impl FnMut(&Bind)) {
        let mut b = Bind::new();
        self.extend(0, w, reach, &mut b, f);
    }

    fn extend(
        &self,
        i: usize,
        w: &World,
        reach: &HashSet<Atom>,
        b: &mut Bind,
        f: &mut impl FnMut(&Bind),
    ) {
        if i == self.candidates.len() {
            if w.holds(&self.action.precondition, b, reach, RELAXED) {
                f(b);
            }
            return;
        }
        let name = &self.action.params[i].name;
        for o in &self.candidates[i] {
            b.insert(name.clone(), o.clone());
            if self.cuts[i]
                .iter()
                .all(|a| reach.contains(&World::ground(a, b)))
            {
                self.extend(i + 1, w, reach, b, f);
            }
        }
        b.remove(name);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let r = reachable(&d, &p);
        for a in ["(open fridge)", "(held cup)", "(in cup shelf)"] {
            let (pred, args) = super::super::validate::parse_step(a).unwrap();
            assert!(r.contains(&Atom { pred, args }), "{a}");
        }
        assert_eq!(unreachable_goal(&d, &p), None);
    }

    #[test]
    fn a_goal_no_action_can_add_is_proved_unreachable() {
        let d = Domain::parse(D).unwrap();
        let p = problem("(in cup fridge)", "(and (in cup fridge) (sealed shelf))");
        assert_eq!(
            unreachable_goal(&d, &p).as_deref(),
            Some(
                "the goal part (sealed shelf) cannot become true even with every delete effect and negative precondition ignored"
            )
        );
        // Nothing is in a box to grab from, so nothing is ever held or put.
        let p = problem("", "(in cup shelf)");
        assert!(unreachable_goal(&d, &p).is_some());
    }

    #[test]
    fn negative_goals_and_preconditions_are_never_the_proof() {
        let d = Domain::parse(D).unwrap();
        let p = problem(
            "(sealed fridge) (in cup fridge)",
            "(and (not (sealed fridge)) (held cup))",
        );
        assert_eq!(unreachable_goal(&d, &p), None);
    }
}
