//! PDDL domains and problems as data, read from [`Sexp`] trees: typed
//! parameter lists, the ADL formulas the EAI domains use (`and or not
//! imply = forall exists when`), and a position on every name so checks can
//! point at it. Unknown sections are kept by name and otherwise ignored.

use crate::sexp::{Pos, Sexp, SyntaxError, parse_define};
use serde::Serialize;
use std::collections::HashMap;

/// A name with its type (`?o - object`, `jar_n_01_1 - jar_n_01`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Typed {
    pub name: String,
    pub ty: String,
    #[serde(skip)]
    pub pos: Pos,
}

/// An atom `(pred a b)`; arguments are objects, constants or `?variables`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Atom {
    pub pred: String,
    pub args: Vec<String>,
}

/// A formula (precondition, goal) or an effect.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expr {
    /// `()` or `(and)`: true / no effect.
    Empty,
    Atom(Atom, #[serde(skip)] Pos),
    Eq(String, String, #[serde(skip)] Pos),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    Not(Box<Expr>),
    Imply(Box<Expr>, Box<Expr>),
    Forall(Vec<Typed>, Box<Expr>),
    Exists(Vec<Typed>, Box<Expr>),
    When(Box<Expr>, Box<Expr>),
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Predicate {
    pub name: String,
    pub params: Vec<Typed>,
    #[serde(skip)]
    pub pos: Pos,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Action {
    pub name: String,
    pub params: Vec<Typed>,
    pub precondition: Expr,
    pub effect: Expr,
    #[serde(skip)]
    pub pos: Pos,
}

#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct Domain {
    pub name: String,
    pub requirements: Vec<String>,
    /// Each declared type with its parent (`object` when none is written).
    pub types: Vec<Typed>,
    pub constants: Vec<Typed>,
    pub predicates: Vec<Predicate>,
    pub actions: Vec<Action>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Problem {
    pub name: String,
    pub domain: String,
    pub objects: Vec<Typed>,
    pub init: Vec<Fact>,
    /// `(not atom)` facts of `:init`: false anyway (closed world), written
    /// down by some files; Fast Downward accepts them, and so does the reader.
    pub false_init: Vec<Fact>,
    pub goal: Expr,
}

/// A fact of `:init` with its place.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Fact {
    #[serde(flatten)]
    pub atom: Atom,
    #[serde(skip)]
    pub pos: Pos,
}

/// Why a text is not a PDDL domain or problem.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize)]
pub enum ParseError {
    #[error(transparent)]
    Syntax(#[from] SyntaxError),
    #[error("{pos}: {message}")]
    Shape { pos: Pos, message: String },
}

fn shape<T>(pos: Pos, message: impl Into<String>) -> Result<T, ParseError> {
    Err(ParseError::Shape {
        pos,
        message: message.into(),
    })
}

fn atom_at<'a>(s: &'a Sexp, what: &str) -> Result<&'a str, ParseError> {
    s.atom().ok_or(()).or_else(|_| {
        shape(
            s.pos(),
            format!("expected {what}, found a parenthesised list"),
        )
    })
}

/// `a b - t c` → typed names; untyped names get `object`.
pub fn typed_list(items: &[Sexp]) -> Result<Vec<Typed>, ParseError> {
    let mut out = Vec::new();
    let mut pending: Vec<(String, Pos)> = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        if it.atom() == Some("-") {
            let Some(ty) = items.get(i + 1) else {
                return shape(it.pos(), "`-` without a type after it");
            };
            let ty = match ty {
                Sexp::Atom(t, _) => t.clone(),
                // `(either a b)`: the first alternative stands for the union.
                Sexp::List(l, p) => match l.get(1).and_then(Sexp::atom) {
                    Some(t) if l[0].atom() == Some("either") => t.to_string(),
                    _ => return shape(*p, "a type must be a name or `(either …)`"),
                },
            };
            if pending.is_empty() {
                return shape(it.pos(), format!("`- {ty}` with no names before it"));
            }
            for (name, pos) in pending.drain(..) {
                out.push(Typed {
                    name,
                    ty: ty.clone(),
                    pos,
                });
            }
            i += 2;
        } else {
            pending.push((atom_at(it, "a name")?.to_string(), it.pos()));
            i += 1;
        }
    }
    out.extend(pending.into_iter().map(|(name, pos)| Typed {
        name,
        ty: "object".into(),
        pos,
    }));
    Ok(out)
}

fn vars(s: &Sexp) -> Result<Vec<Typed>, ParseError> {
    match s.list() {
        Some(l) => typed_list(l),
        None => shape(
            s.pos(),
            "expected a parenthesised variable list `(?x - type)`",
        ),
    }
}

/// A formula or effect.
pub fn expr(s: &Sexp) -> Result<Expr, ParseError> {
    let Some(l) = s.list() else {
        return shape(
            s.pos(),
            format!(
                "expected a formula in parentheses, found `{}`",
                s.atom().unwrap_or("")
            ),
        );
    };
    let pos = s.pos();
    let Some(head) = l.first() else {
        return Ok(Expr::Empty);
    };
    let Some(h) = head.atom() else {
        return shape(head.pos(), "a formula must start with a name, found `((`");
    };
    let rest = &l[1..];
    let arity = |n: usize| -> Result<(), ParseError> {
        if rest.len() == n {
            Ok(())
        } else {
            shape(
                pos,
                format!("`({h} …)` takes {n} part(s), found {}", rest.len()),
            )
        }
    };
    Ok(match h {
        "and" if rest.is_empty() => Expr::Empty,
        "and" => Expr::And(rest.iter().map(expr).collect::<Result<_, _>>()?),
        "or" => Expr::Or(rest.iter().map(expr).collect::<Result<_, _>>()?),
        "not" => {
            arity(1)?;
            Expr::Not(Box::new(expr(&rest[0])?))
        }
        "imply" => {
            arity(2)?;
            Expr::Imply(Box::new(expr(&rest[0])?), Box::new(expr(&rest[1])?))
        }
        "when" => {
            arity(2)?;
            Expr::When(Box::new(expr(&rest[0])?), Box::new(expr(&rest[1])?))
        }
        "forall" | "exists" => {
            arity(2)?;
            let (v, body) = (vars(&rest[0])?, Box::new(expr(&rest[1])?));
            if h == "forall" {
                Expr::Forall(v, body)
            } else {
                Expr::Exists(v, body)
            }
        }
        "=" => {
            arity(2)?;
            Expr::Eq(
                atom_at(&rest[0], "a term")?.into(),
                atom_at(&rest[1], "a term")?.into(),
                pos,
            )
        }
        _ => Expr::Atom(
            Atom {
                pred: h.to_string(),
                args: rest
                    .iter()
                    .map(|a| atom_at(a, "an argument").map(str::to_string))
                    .collect::<Result<_, _>>()?,
            },
            pos,
        ),
    })
}

/// The name and sections of a `(define (KIND NAME) …)` of the `kind` wanted.
fn sections<'s>(define: &'s Sexp, kind: &str) -> Result<(&'s str, &'s [Sexp]), ParseError> {
    if define.list().and_then(|l| l.get(1)).and_then(Sexp::head) != Some(kind) {
        return shape(
            define.pos(),
            format!("this is not a {kind}: expected `(define ({kind} NAME) …)`"),
        );
    }
    let l = define.list().unwrap_or(&[]);
    let Some(kind) = l.get(1) else {
        return shape(
            define.pos(),
            "`(define` without `(domain NAME)` or `(problem NAME)`",
        );
    };
    let Some([k, name]) = kind.list() else {
        return shape(kind.pos(), "expected `(domain NAME)` or `(problem NAME)`");
    };
    let _ = atom_at(k, "domain or problem")?;
    Ok((atom_at(name, "a name")?, &l[2..]))
}

fn section_items(s: &Sexp) -> Option<(&str, &[Sexp])> {
    let l = s.list()?;
    Some((l.first()?.atom()?, &l[1..]))
}

impl Domain {
    pub fn parse(text: &str) -> Result<Domain, ParseError> {
        let define = parse_define(text)?;
        let (name, secs) = sections(&define, "domain")?;
        let mut d = Domain {
            name: name.into(),
            ..Domain::default()
        };
        for s in secs {
            let Some((key, items)) = section_items(s) else {
                return shape(s.pos(), "expected a `(:section …)`");
            };
            match key {
                ":requirements" => {
                    d.requirements = items
                        .iter()
                        .filter_map(Sexp::atom)
                        .map(str::to_string)
                        .collect()
                }
                ":types" => d.types = typed_list(items)?,
                ":constants" => d.constants = typed_list(items)?,
                ":predicates" => {
                    for p in items {
                        let Some((pn, params)) = section_items(p) else {
                            return shape(p.pos(), "a predicate is written `(name ?x - type …)`");
                        };
                        d.predicates.push(Predicate {
                            name: pn.into(),
                            params: typed_list(params)?,
                            pos: p.pos(),
                        });
                    }
                }
                ":action" => d.actions.push(action(s, items)?),
                _ => {}
            }
        }
        Ok(d)
    }

    pub fn predicate(&self, name: &str) -> Option<&Predicate> {
        self.predicates.iter().find(|p| p.name == name)
    }

    pub fn action(&self, name: &str) -> Option<&Action> {
        self.actions.iter().find(|a| a.name == name)
    }
}

fn action(s: &Sexp, items: &[Sexp]) -> Result<Action, ParseError> {
    let Some(name) = items.first() else {
        return shape(s.pos(), "`(:action` without a name");
    };
    let mut a = Action {
        name: atom_at(name, "an action name")?.into(),
        params: Vec::new(),
        precondition: Expr::Empty,
        effect: Expr::Empty,
        pos: s.pos(),
    };
    let mut i = 1;
    while i < items.len() {
        let key = atom_at(&items[i], "`:parameters`, `:precondition` or `:effect`")?;
        let Some(value) = items.get(i + 1) else {
            return shape(items[i].pos(), format!("`{key}` without a value"));
        };
        match key {
            ":parameters" => a.params = vars(value)?,
            ":precondition" => a.precondition = expr(value)?,
            ":effect" => a.effect = expr(value)?,
            other => return shape(items[i].pos(), format!("unknown action part `{other}`")),
        }
        i += 2;
    }
    Ok(a)
}

impl Problem {
    pub fn parse(text: &str) -> Result<Problem, ParseError> {
        let define = parse_define(text)?;
        let (name, secs) = sections(&define, "problem")?;
        let mut p = Problem {
            name: name.into(),
            domain: String::new(),
            objects: Vec::new(),
            init: Vec::new(),
            false_init: Vec::new(),
            goal: Expr::Empty,
        };
        for s in secs {
            let Some((key, items)) = section_items(s) else {
                return shape(s.pos(), "expected a `(:section …)`");
            };
            match key {
                ":domain" => p.domain = items.first().and_then(Sexp::atom).unwrap_or("").into(),
                ":objects" => p.objects = typed_list(items)?,
                ":init" => {
                    for f in items {
                        match expr(f)? {
                            Expr::Atom(atom, pos) => p.init.push(Fact { atom, pos }),
                            Expr::Not(x) if matches!(*x, Expr::Atom(..)) => {
                                if let Expr::Atom(atom, pos) = *x {
                                    p.false_init.push(Fact { atom, pos });
                                }
                            }
                            _ => {
                                return shape(
                                    f.pos(),
                                    "`:init` holds only ground atoms and negated ground atoms",
                                );
                            }
                        }
                    }
                }
                ":goal" => match items {
                    [g] => p.goal = expr(g)?,
                    _ => return shape(s.pos(), "`(:goal …)` takes exactly one formula"),
                },
                _ => {}
            }
        }
        Ok(p)
    }
}

/// The type hierarchy of a domain (`:types`, each type with its parent),
/// read by the checks and by plan validation.
pub struct TypeTree<'a> {
    parent: HashMap<&'a str, &'a str>,
}

impl<'a> TypeTree<'a> {
    pub fn new(d: &'a Domain) -> Self {
        TypeTree {
            parent: d
                .types
                .iter()
                .map(|t| (t.name.as_str(), t.ty.as_str()))
                .collect(),
        }
    }

    /// Whether `t` is `object` or a declared type.
    pub fn known(&self, t: &str) -> bool {
        t == "object" || self.parent.contains_key(t)
    }

    /// Whether `t` is `of` or below it.
    pub fn is_a(&self, t: &str, of: &str) -> bool {
        let mut cur = t;
        for _ in 0..=self.parent.len() {
            if cur == of || of == "object" {
                return true;
            }
            match self.parent.get(cur) {
                Some(p) if *p != cur => cur = p,
                _ => return false,
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOMAIN: &str = "(define (domain d) (:requirements :adl :typing)
      (:types box item - object)
      (:predicates (in ?i - item ?b - box) (open ?b - box) (held ?i))
      (:action put :parameters (?i - item ?b - box)
        :precondition (and (held ?i) (or (open ?b) (not (open ?b))))
        :effect (and (in ?i ?b) (not (held ?i))
                     (forall (?j - item) (when (in ?j ?b) (held ?j))))))";

    #[test]
    fn reads_a_typed_adl_domain() {
        let d = Domain::parse(DOMAIN).unwrap();
        assert_eq!(d.types.len(), 2);
        assert_eq!(d.types[0].ty, "object");
        assert_eq!(d.predicate("held").unwrap().params[0].ty, "object");
        let put = d.action("put").unwrap();
        assert_eq!(put.params[1].ty, "box");
        assert!(matches!(&put.effect, Expr::And(v) if v.len() == 3));
    }

    #[test]
    fn reads_a_problem_with_false_facts_and_rejects_other_init_forms() {
        let p = Problem::parse(
            "(define (problem p) (:domain d) (:objects a - item b - box)
             (:init (held a) (not (in a b))) (:goal (in a b)))",
        )
        .unwrap();
        assert_eq!(p.objects[1].ty, "box");
        assert_eq!(p.init[0].atom.pred, "held");
        assert_eq!(p.false_init[0].atom.args, ["a", "b"]);
        let e = Problem::parse("(define (problem p) (:init (or (held a))))").unwrap_err();
        assert!(e.to_string().contains("ground atoms and negated"), "{e}");
        assert!(e.to_string().starts_with("1:28"), "{e}");
    }

    // The deepest text the reader accepts goes through the recursive
    // conversion, printing and checks; one level more is refused.
    #[test]
    fn nesting_at_the_reader_limit_is_handled() {
        let body = |n: usize| format!("{}(held ?i){}", "(not ".repeat(n), ")".repeat(n));
        let domain = |n: usize| DOMAIN.replace("(held ?i) (or", &format!("{} (or", body(n)));
        let deep = crate::sexp::MAX_DEPTH - 5;
        let d = Domain::parse(&domain(deep)).unwrap();
        assert!(d.to_string().contains("(not (not"));
        let _ = super::super::check::check_domain(&d);
        assert!(Domain::parse(&domain(50_000)).is_err());
    }
}
