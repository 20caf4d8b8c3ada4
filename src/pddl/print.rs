//! PDDL text from [`Domain`], [`Problem`] and [`Expr`] values: one section or
//! formula part per line, two-space indents, so two versions diff line by line.

use super::ast::{Action, Atom, Domain, Expr, Problem, Typed};
use std::fmt::{self, Display, Write};

impl Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.pred)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        f.write_char(')')
    }
}

/// `a b - t c - u`, grouping consecutive names of one type.
pub fn typed(items: &[Typed]) -> String {
    let mut out = String::new();
    for (i, t) in items.iter().enumerate() {
        if i > 0 {
            out.push(' ');
        }
        out.push_str(&t.name);
        if items.get(i + 1).is_none_or(|n| n.ty != t.ty) {
            let _ = write!(out, " - {}", t.ty);
        }
    }
    out
}

fn flat(e: &Expr) -> String {
    match e {
        Expr::Empty => "(and)".into(),
        Expr::Atom(a, _) => a.to_string(),
        Expr::Eq(a, b, _) => format!("(= {a} {b})"),
        Expr::Not(x) => format!("(not {})", flat(x)),
        _ => {
            let mut s = String::new();
            let _ = write_expr(&mut s, e, 0);
            s.split_whitespace().collect::<Vec<_>>().join(" ")
        }
    }
}

fn write_expr(out: &mut String, e: &Expr, indent: usize) -> fmt::Result {
    let pad = "  ".repeat(indent);
    let simple = |e: &Expr| {
        matches!(
            e,
            Expr::Empty | Expr::Atom(..) | Expr::Eq(..) | Expr::Not(_)
        )
    };
    match e {
        e if simple(e) => write!(out, "{}", flat(e)),
        Expr::And(v) | Expr::Or(v) => {
            let name = if matches!(e, Expr::And(_)) {
                "and"
            } else {
                "or"
            };
            if v.iter().all(simple) && v.len() <= 2 {
                let parts: Vec<String> = v.iter().map(flat).collect();
                return write!(out, "({name} {})", parts.join(" "));
            }
            write!(out, "({name}")?;
            for x in v {
                write!(out, "\n{pad}  ")?;
                write_expr(out, x, indent + 1)?;
            }
            write!(out, ")")
        }
        Expr::Imply(a, b) | Expr::When(a, b) => {
            let name = if matches!(e, Expr::Imply(..)) {
                "imply"
            } else {
                "when"
            };
            write!(out, "({name} {} ", flat(a))?;
            write_expr(out, b, indent + 1)?;
            write!(out, ")")
        }
        Expr::Forall(v, b) | Expr::Exists(v, b) => {
            let name = if matches!(e, Expr::Forall(..)) {
                "forall"
            } else {
                "exists"
            };
            write!(out, "({name} ({}) ", typed(v))?;
            write_expr(out, b, indent + 1)?;
            write!(out, ")")
        }
        _ => unreachable!("simple forms are printed flat"),
    }
}

impl Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        write_expr(&mut s, self, 0)?;
        f.write_str(&s)
    }
}

fn action(out: &mut String, a: &Action) -> fmt::Result {
    writeln!(out, "  (:action {}", a.name)?;
    writeln!(out, "    :parameters ({})", typed(&a.params))?;
    let mut pre = String::new();
    write_expr(&mut pre, &a.precondition, 2)?;
    writeln!(out, "    :precondition {pre}")?;
    let mut eff = String::new();
    write_expr(&mut eff, &a.effect, 2)?;
    writeln!(out, "    :effect {eff})")
}

impl Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = format!("(define (domain {})\n", self.name);
        if !self.requirements.is_empty() {
            writeln!(out, "  (:requirements {})", self.requirements.join(" "))?;
        }
        if !self.types.is_empty() {
            writeln!(out, "  (:types {})", typed(&self.types))?;
        }
        if !self.constants.is_empty() {
            writeln!(out, "  (:constants {})", typed(&self.constants))?;
        }
        out.push_str("  (:predicates");
        for p in &self.predicates {
            write!(out, "\n    ({}", p.name)?;
            if !p.params.is_empty() {
                write!(out, " {}", typed(&p.params))?;
            }
            out.push(')');
        }
        out.push_str(")\n");
        for a in &self.actions {
            action(&mut out, a)?;
        }
        out.push_str(")\n");
        f.write_str(&out)
    }
}

impl Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = format!("(define (problem {})\n", self.name);
        writeln!(out, "  (:domain {})", self.domain)?;
        writeln!(out, "  (:objects {})", typed(&self.objects))?;
        out.push_str("  (:init");
        for f in &self.init {
            write!(out, "\n    {}", f.atom)?;
        }
        for f in &self.false_init {
            write!(out, "\n    (not {})", f.atom)?;
        }
        out.push_str(")\n");
        let mut goal = String::new();
        write_expr(&mut goal, &self.goal, 2)?;
        writeln!(out, "  (:goal {goal}))")?;
        f.write_str(&out)
    }
}

#[cfg(test)]
mod tests {
    use crate::pddl::ast::{Domain, Problem};

    #[test]
    fn printing_then_reading_gives_the_same_value() {
        let d = Domain::parse(
            "(define (domain d) (:requirements :adl) (:types box - object)
             (:predicates (in ?a ?b - box) (p))
             (:action a :parameters (?x - box)
               :precondition (and (p) (not (in ?x ?x)) (exists (?y - box) (in ?y ?x)))
               :effect (forall (?z) (when (in ?z ?x) (not (p))))))",
        )
        .unwrap();
        let again = Domain::parse(&d.to_string()).unwrap();
        assert_eq!(again.to_string(), d.to_string());
        assert_eq!(again.predicates.len(), 2);
        assert_eq!(super::typed(&again.actions[0].params), "?x - box");
        let p = Problem::parse(
            "(define (problem q) (:domain d) (:objects a b - box c) (:init (in a b) (not (in b a))) (:goal (or (p) (in b a))))",
        )
        .unwrap();
        let text = p.to_string();
        assert!(text.contains("(:objects a b - box c - object)"), "{text}");
        assert_eq!(Problem::parse(&text).unwrap().to_string(), text);
    }
}
