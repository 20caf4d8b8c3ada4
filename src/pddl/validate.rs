//! Plan validation by simulation: a plan's ground actions are applied to the
//! problem's initial state under the domain's semantics (closed world,
//! ADL formulas, conditional effects read in the state before the action,
//! deletes before adds). The first inapplicable step is reported with the
//! part of its precondition that is false; at the end, the unmet goal parts.

use super::ast::{Action, Domain, Expr, Problem};
use super::world::{Bind, Reading, State, World, initial_state};
use serde::{Deserialize, Serialize};

const EXACT: Reading = Reading::Exact;

/// One plan step as text: `(grab cup_1)` or `grab cup_1`.
pub fn parse_step(text: &str) -> Option<(String, Vec<String>)> {
    let t = text.trim().trim_start_matches('(').trim_end_matches(')');
    let mut words = t.split_whitespace().map(str::to_lowercase);
    let name = words.next()?;
    Some((name, words.collect()))
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StepCheck {
    pub step: String,
    pub ok: bool,
    /// Why the step cannot be applied.
    pub message: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Validation {
    pub steps: Vec<StepCheck>,
    /// Index of the first step that cannot be applied (the plan stops there).
    pub failed_at: Option<usize>,
    pub goal_reached: bool,
    /// Why the goal does not hold in the last state reached, when it does not.
    pub goal_message: Option<String>,
}

impl Validation {
    pub fn valid(&self) -> bool {
        self.failed_at.is_none() && self.goal_reached
    }
}

impl World<'_> {
    /// A short account of why `e` is false under `b` in `s`.
    fn why(&self, e: &Expr, b: &Bind, s: &State) -> String {
        match e {
            Expr::Atom(a, _) => format!("{} is false", Self::ground(a, b)),
            Expr::Not(x) => match &**x {
                Expr::Atom(a, _) => format!("{} is true", Self::ground(a, b)),
                other => format!("(not {other}) is false"),
            },
            Expr::And(v) => v
                .iter()
                .find(|x| !self.holds(x, b, s, EXACT))
                .map(|x| self.why(x, b, s))
                .unwrap_or_default(),
            Expr::Or(v) => format!(
                "none of: {}",
                v.iter()
                    .map(|x| self.why(x, b, s))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
            Expr::Forall(v, x) => self
                .bindings(v, b)
                .into_iter()
                .find(|nb| !self.holds(x, nb, s, EXACT))
                .map(|nb| {
                    let at: Vec<String> = v
                        .iter()
                        .map(|t| format!("{} = {}", t.name, nb[&t.name]))
                        .collect();
                    format!("for {}: {}", at.join(", "), self.why(x, &nb, s))
                })
                .unwrap_or_default(),
            Expr::Exists(v, x) => format!(
                "no {} makes {x} true",
                v.iter()
                    .map(|t| format!("{} - {}", t.name, t.ty))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            other => format!("{other} is false"),
        }
    }

    /// The action a step names and its parameters bound to the step's objects.
    fn bind(&self, step: &str) -> Result<(&Action, Bind), String> {
        let (name, args) = parse_step(step).ok_or("an empty step")?;
        let a = self.d.action(&name).ok_or_else(|| {
            format!(
                "`{name}` is not an action of the domain (actions: {})",
                self.d
                    .actions
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        if a.params.len() != args.len() {
            return Err(format!(
                "`{name}` takes {} argument(s) ({}), found {}",
                a.params.len(),
                super::print::typed(&a.params),
                args.len()
            ));
        }
        let mut b = Bind::new();
        for (p, arg) in a.params.iter().zip(&args) {
            let Some((_, ty)) = self.objects.iter().find(|(o, _)| o == arg) else {
                return Err(format!("`{arg}` is not an object of the problem"));
            };
            if !self.types.is_a(ty, &p.ty) {
                return Err(format!(
                    "`{arg}` has type `{ty}`, but parameter `{}` needs `{}`",
                    p.name, p.ty
                ));
            }
            b.insert(p.name.clone(), arg.clone());
        }
        Ok((a, b))
    }

    /// What a step would add and delete in `s`, its precondition aside.
    pub(super) fn changes(&self, s: &State, step: &str) -> Result<(State, State), String> {
        let (a, b) = self.bind(step)?;
        let (mut add, mut del) = (State::new(), State::new());
        self.effects(&a.effect, &b, s, EXACT, &mut add, &mut del);
        Ok((add, del))
    }

    pub(super) fn apply(&self, s: &mut State, step: &str) -> Result<(), String> {
        let (a, b) = self.bind(step)?;
        if !self.holds(&a.precondition, &b, s, EXACT) {
            return Err(format!(
                "precondition not met: {}",
                self.why(&a.precondition, &b, s)
            ));
        }
        let (mut add, mut del) = (State::new(), State::new());
        self.effects(&a.effect, &b, s, EXACT, &mut add, &mut del);
        for x in &del {
            s.remove(x);
        }
        s.extend(add);
        Ok(())
    }
}

/// Simulates `plan` (one step per entry) from the problem's initial state.
pub fn validate(d: &Domain, p: &Problem, plan: &[String]) -> Validation {
    let w = World::new(d, p);
    let mut s = initial_state(p);
    let mut steps = Vec::new();
    let mut failed_at = None;
    for (i, step) in plan.iter().enumerate() {
        match w.apply(&mut s, step) {
            Ok(()) => steps.push(StepCheck {
                step: step.clone(),
                ok: true,
                message: None,
            }),
            Err(m) => {
                steps.push(StepCheck {
                    step: step.clone(),
                    ok: false,
                    message: Some(m),
                });
                failed_at = Some(i);
                break;
            }
        }
    }
    let goal_reached = w.holds(&p.goal, &Bind::new(), &s, EXACT);
    Validation {
        steps,
        failed_at,
        goal_reached,
        goal_message: (!goal_reached).then(|| w.why(&p.goal, &Bind::new(), &s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: &str = "(define (domain d) (:types box item)
        (:predicates (in ?i - item ?b - box) (held ?i - item) (open ?b - box) (handfull))
        (:action grab :parameters (?i - item)
          :precondition (and (not (handfull)) (not (exists (?b - box) (and (in ?i ?b) (not (open ?b))))))
          :effect (and (held ?i) (handfull) (forall (?b - box) (not (in ?i ?b)))))
        (:action open :parameters (?b - box) :precondition (not (open ?b)) :effect (open ?b))
        (:action put :parameters (?i - item ?b - box)
          :precondition (and (held ?i) (open ?b))
          :effect (and (in ?i ?b) (not (held ?i)) (not (handfull)))))";
    const P: &str = "(define (problem p) (:domain d) (:objects cup - item fridge shelf - box)
        (:init (in cup fridge)) (:goal (and (in cup shelf) (not (handfull)))))";

    fn check(plan: &[&str]) -> Validation {
        let plan: Vec<String> = plan.iter().map(|s| s.to_string()).collect();
        validate(
            &Domain::parse(D).unwrap(),
            &Problem::parse(P).unwrap(),
            &plan,
        )
    }

    #[test]
    fn a_good_plan_reaches_the_goal() {
        let v = check(&[
            "(open fridge)",
            "(grab cup)",
            "(open shelf)",
            "(put cup shelf)",
        ]);
        assert!(v.valid(), "{v:#?}");
    }

    #[test]
    fn the_first_bad_step_says_which_part_is_false() {
        let v = check(&["(grab cup)"]);
        assert_eq!(v.failed_at, Some(0));
        assert_eq!(
            v.steps[0].message.as_deref(),
            Some(
                "precondition not met: (not (exists (?b - box) (and (in ?i ?b) (not (open ?b))))) is false"
            )
        );
        let v = check(&["(open fridge)", "(grab cup)", "(put cup shelf)"]);
        assert_eq!(
            v.steps[2].message.as_deref(),
            Some("precondition not met: (open shelf) is false")
        );
        assert!(!v.goal_reached);
        assert_eq!(v.goal_message.as_deref(), Some("(in cup shelf) is false"));
        let v = check(&["(open cup)", "(fly)", "(grab mug)"]);
        assert_eq!(
            v.steps[0].message.as_deref(),
            Some("`cup` has type `item`, but parameter `?b` needs `box`")
        );
    }

    #[test]
    fn unknown_actions_and_objects_are_named() {
        let v = check(&["(fly cup)"]);
        assert!(
            v.steps[0]
                .message
                .as_ref()
                .unwrap()
                .starts_with("`fly` is not an action")
        );
        let v = check(&["grab mug"]);
        assert_eq!(
            v.steps[0].message.as_deref(),
            Some("`mug` is not an object of the problem")
        );
    }
}
