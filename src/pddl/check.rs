//! Checks of a domain and a problem against each other, with messages meant
//! for a person in the TUI and for a model asked to repair its files: which
//! file, line:column, the offending form, what is wrong and what exists.
//! Syntax (parenthesis balance) is checked by the reader; this module checks
//! names: undefined predicates, objects, variables and types, arity, argument
//! types, duplicates.

use super::ast::{Domain, Expr, Problem, TypeTree, Typed};
use crate::sexp::Pos;
use serde::Serialize;
use std::collections::{HashMap, HashSet};

/// Which file a diagnostic is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum File {
    Domain,
    Problem,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    pub file: File,
    pub pos: Pos,
    pub message: String,
    /// Only an argument of the wrong type: Fast Downward's translator does not
    /// check these (an atom is its name and its objects).
    #[serde(skip)]
    pub argument_type: bool,
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let file = match self.file {
            File::Domain => "domain",
            File::Problem => "problem",
        };
        write!(f, "{file} {}: {}", self.pos, self.message)
    }
}

fn some_names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let mut v: Vec<&str> = names.collect();
    v.sort_unstable();
    v.dedup();
    let more = v.len().saturating_sub(12);
    v.truncate(12);
    let mut s = v.join(", ");
    if more > 0 {
        s.push_str(&format!(", … ({more} more)"));
    }
    s
}

struct Checker<'a> {
    d: &'a Domain,
    types: TypeTree<'a>,
    out: Vec<Diagnostic>,
    file: File,
}

impl<'a> Checker<'a> {
    fn new(d: &'a Domain, file: File) -> Self {
        Checker {
            d,
            types: TypeTree::new(d),
            out: Vec::new(),
            file,
        }
    }

    fn say(&mut self, pos: Pos, message: String) {
        self.out.push(Diagnostic {
            file: self.file,
            pos,
            message,
            argument_type: false,
        });
    }

    fn check_types(&mut self, items: &[Typed], what: &str) {
        for t in items {
            if !self.types.known(&t.ty) {
                let known = some_names(self.d.types.iter().map(|t| t.name.as_str()));
                self.say(
                    t.pos,
                    format!(
                        "{what} `{} - {}`: type `{}` is not declared in `(:types …)` (declared: object{}{known})",
                        t.name,
                        t.ty,
                        t.ty,
                        if known.is_empty() { "" } else { ", " }
                    ),
                );
            }
        }
    }

    /// Checks a formula; `scope` maps names (variables, objects, constants) to types.
    fn formula(&mut self, e: &Expr, scope: &HashMap<String, String>) {
        match e {
            Expr::Empty => {}
            Expr::Atom(a, pos) => {
                let Some(p) = self.d.predicate(&a.pred) else {
                    let near = some_names(self.d.predicates.iter().map(|p| p.name.as_str()));
                    self.say(
                        *pos,
                        format!(
                            "`{a}`: predicate `{}` is not declared in the domain's `(:predicates …)` (declared: {near})",
                            a.pred
                        ),
                    );
                    return;
                };
                if p.params.len() != a.args.len() {
                    self.say(
                        *pos,
                        format!(
                            "`{a}`: `{}` takes {} argument(s) `({} {})`, found {}",
                            p.name,
                            p.params.len(),
                            p.name,
                            super::print::typed(&p.params),
                            a.args.len()
                        ),
                    );
                    return;
                }
                for (arg, param) in a.args.iter().zip(&p.params) {
                    self.term(arg, Some(&param.ty), &a.to_string(), *pos, scope);
                }
            }
            Expr::Eq(x, y, pos) => {
                let form = format!("(= {x} {y})");
                self.term(x, None, &form, *pos, scope);
                self.term(y, None, &form, *pos, scope);
            }
            Expr::And(v) | Expr::Or(v) => v.iter().for_each(|x| self.formula(x, scope)),
            Expr::Not(x) => self.formula(x, scope),
            Expr::Imply(a, b) | Expr::When(a, b) => {
                self.formula(a, scope);
                self.formula(b, scope);
            }
            Expr::Forall(vars, body) | Expr::Exists(vars, body) => {
                self.check_types(vars, "quantified variable");
                let mut inner = scope.clone();
                for v in vars {
                    if !v.name.starts_with('?') {
                        self.say(
                            v.pos,
                            format!("quantified variable `{}` must start with `?`", v.name),
                        );
                    }
                    inner.insert(v.name.clone(), v.ty.clone());
                }
                self.formula(body, &inner);
            }
        }
    }

    fn term(
        &mut self,
        arg: &str,
        want: Option<&str>,
        form: &str,
        pos: Pos,
        scope: &HashMap<String, String>,
    ) {
        match scope.get(arg) {
            None if arg.starts_with('?') => self.say(
                pos,
                format!(
                    "`{form}`: variable `{arg}` is not a parameter of the action nor bound by `forall`/`exists`"
                ),
            ),
            None => {
                let what = match self.file {
                    File::Domain => "a constant of the domain",
                    File::Problem => "an object of the problem or a constant of the domain",
                };
                self.say(
                    pos,
                    format!("`{form}`: `{arg}` is not {what}; declare it in `(:objects …)`"),
                );
            }
            Some(ty) => {
                if let Some(want) = want
                    && self.types.known(ty)
                    && self.types.known(want)
                    && !self.types.is_a(ty, want)
                {
                    self.say(
                        pos,
                        format!(
                            "`{form}`: `{arg}` has type `{ty}`, but this argument needs `{want}`"
                        ),
                    );
                    if let Some(d) = self.out.last_mut() {
                        d.argument_type = true;
                    }
                }
            }
        }
    }

    fn duplicates<'b>(&mut self, items: impl Iterator<Item = (&'b str, Pos)>, what: &str) {
        let mut seen = HashSet::new();
        for (name, pos) in items {
            if !seen.insert(name) {
                self.say(pos, format!("{what} `{name}` is declared twice"));
            }
        }
    }
}

fn constants(d: &Domain) -> HashMap<String, String> {
    d.constants
        .iter()
        .map(|c| (c.name.clone(), c.ty.clone()))
        .collect()
}

/// Checks a domain on its own.
pub fn check_domain(d: &Domain) -> Vec<Diagnostic> {
    let mut c = Checker::new(d, File::Domain);
    c.check_types(&d.types, "type");
    c.check_types(&d.constants, "constant");
    c.duplicates(
        d.predicates.iter().map(|p| (p.name.as_str(), p.pos)),
        "predicate",
    );
    c.duplicates(d.actions.iter().map(|a| (a.name.as_str(), a.pos)), "action");
    for p in &d.predicates {
        c.check_types(&p.params, &format!("parameter of predicate `{}`", p.name));
    }
    let consts = constants(d);
    for a in &d.actions {
        c.check_types(&a.params, &format!("parameter of action `{}`", a.name));
        c.duplicates(
            a.params.iter().map(|p| (p.name.as_str(), p.pos)),
            &format!("parameter of action `{}`", a.name),
        );
        let mut scope = consts.clone();
        scope.extend(a.params.iter().map(|p| (p.name.clone(), p.ty.clone())));
        c.formula(&a.precondition, &scope);
        c.formula(&a.effect, &scope);
    }
    c.out
}

/// Checks a problem against a domain (the domain itself is not re-checked).
pub fn check_problem(d: &Domain, p: &Problem) -> Vec<Diagnostic> {
    let mut c = Checker::new(d, File::Problem);
    if !p.domain.is_empty() && p.domain != d.name {
        c.say(
            Pos::default(),
            format!(
                "`(:domain {})` does not name the domain `{}`",
                p.domain, d.name
            ),
        );
    }
    c.check_types(&p.objects, "object");
    c.duplicates(
        p.objects
            .iter()
            .chain(&d.constants)
            .map(|o| (o.name.as_str(), o.pos)),
        "object",
    );
    let mut scope = constants(d);
    scope.extend(p.objects.iter().map(|o| (o.name.clone(), o.ty.clone())));
    for f in p.init.iter().chain(&p.false_init) {
        c.formula(&Expr::Atom(f.atom.clone(), f.pos), &scope);
    }
    for f in &p.false_init {
        if p.init.iter().any(|t| t.atom == f.atom) {
            c.say(
                f.pos,
                format!("`{}` is both true and false in `:init`", f.atom),
            );
        }
    }
    c.formula(&p.goal, &scope);
    c.out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(domain: &str, problem: &str) -> Vec<String> {
        let d = Domain::parse(domain).unwrap();
        let p = Problem::parse(problem).unwrap();
        check_domain(&d)
            .into_iter()
            .chain(check_problem(&d, &p))
            .map(|x| x.to_string())
            .collect()
    }

    const D: &str = "(define (domain d) (:types box item)
        (:predicates (in ?i - item ?b - box) (held ?i - item))
        (:action put :parameters (?i - item ?b - box)
          :precondition (and (held ?i) (hold ?i) (in ?i))
          :effect (and (in ?i ?c) (forall (?j - thing) (not (held ?j))))))";

    #[test]
    fn each_kind_of_mistake_is_named_with_its_place() {
        let msgs = run(
            D,
            "(define (problem p) (:domain d) (:objects a - item b - box a - box)
             (:init (held b) (in a b) (held z)) (:goal (in a)))",
        );
        let want = [
            "domain 4:40: `(hold ?i)`: predicate `hold` is not declared",
            "domain 4:50: `(in ?i)`: `in` takes 2 argument(s) `(in ?i - item ?b - box)`, found 1",
            "domain 5:24: `(in ?i ?c)`: variable `?c` is not a parameter",
            "domain 5:44: quantified variable `?j - thing`: type `thing` is not declared",
            "problem 1:60: object `a` is declared twice",
            "problem 2:21: `(held b)`: `b` has type `box`, but this argument needs `item`",
            // the repeated `a - box` wins, as in Fast Downward's translator
            "problem 2:30: `(in a b)`: `a` has type `box`, but this argument needs `item`",
            "problem 2:39: `(held z)`: `z` is not an object of the problem",
            "problem 2:56: `(in a)`: `in` takes 2 argument(s)",
        ];
        for w in want {
            assert!(
                msgs.iter().any(|m| m.starts_with(w)),
                "missing {w:?} in {msgs:#?}"
            );
        }
        assert_eq!(msgs.len(), want.len(), "{msgs:#?}");
    }

    #[test]
    fn a_correct_pair_has_no_diagnostics() {
        let d = D
            .replace("(hold ?i) (in ?i)", "")
            .replace("?c", "?b")
            .replace("thing", "item");
        assert_eq!(
            run(
                &d,
                "(define (problem p) (:domain d) (:objects a - item b - box) (:init (held a)) (:goal (in a b)))"
            ),
            Vec::<String>::new()
        );
    }
}
