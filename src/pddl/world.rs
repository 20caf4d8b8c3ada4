//! A domain and a problem as a world to evaluate in: the objects with their
//! types, bindings of typed variables, formulas evaluated in a state
//! (exactly, or relaxed: every negative part taken as true) and effects
//! collected into add and delete sets, the applicable bindings of an
//! action enumerated, and a domain with its problem made ready for planning
//! once ([`Planning`]). Plan validation, plan repair and the relaxed
//! reachability analysis read formulas through this one evaluator, so they
//! cannot disagree on what a formula means.

use super::ast::{Action, Atom, Domain, Expr, Problem, TypeTree, Typed};
use std::collections::{BTreeSet, HashMap, HashSet};

/// A state: the ground atoms that hold (closed world).
pub type State = BTreeSet<Atom>;
/// Variables bound to objects.
pub type Bind = HashMap<String, String>;

/// A set of ground atoms a formula can be evaluated against.
pub trait Facts {
    fn has(&self, a: &Atom) -> bool;
}

impl Facts for State {
    fn has(&self, a: &Atom) -> bool {
        self.contains(a)
    }
}

impl Facts for HashSet<Atom> {
    fn has(&self, a: &Atom) -> bool {
        self.contains(a)
    }
}

/// How negation is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reading {
    /// Closed-world truth.
    Exact,
    /// Every `not` and the premise side of `imply` is true: an
    /// over-approximation that never makes a true formula false when the
    /// atoms given are a superset of those that hold.
    Relaxed,
}

pub struct World<'a> {
    pub d: &'a Domain,
    /// Object → type, the problem's objects then the domain's constants.
    pub objects: Vec<(String, String)>,
    pub types: TypeTree<'a>,
}

impl<'a> World<'a> {
    pub fn new(d: &'a Domain, p: &Problem) -> Self {
        World {
            d,
            objects: p
                .objects
                .iter()
                .chain(&d.constants)
                .map(|o| (o.name.clone(), o.ty.clone()))
                .collect(),
            types: TypeTree::new(d),
        }
    }

    pub fn of_type(&self, ty: &str) -> impl Iterator<Item = &str> {
        self.objects
            .iter()
            .filter(move |(_, t)| self.types.is_a(t, ty))
            .map(|(o, _)| o.as_str())
    }

    pub fn ground(a: &Atom, b: &Bind) -> Atom {
        Atom {
            pred: a.pred.clone(),
            args: a
                .args
                .iter()
                .map(|x| b.get(x).cloned().unwrap_or_else(|| x.clone()))
                .collect(),
        }
    }

    /// Every binding of `vars` to objects of their types, extending `b`.
    pub fn bindings(&self, vars: &[Typed], b: &Bind) -> Vec<Bind> {
        let mut out = vec![b.clone()];
        for v in vars {
            let objs: Vec<&str> = self.of_type(&v.ty).collect();
            out = out
                .into_iter()
                .flat_map(|b| {
                    objs.iter().map(move |o| {
                        let mut n = b.clone();
                        n.insert(v.name.clone(), o.to_string());
                        n
                    })
                })
                .collect();
        }
        out
    }

    /// Whether `e` holds under `b` in `s`, read as `how` says.
    pub fn holds(&self, e: &Expr, b: &Bind, s: &impl Facts, how: Reading) -> bool {
        match e {
            Expr::Empty => true,
            Expr::Atom(a, _) => s.has(&Self::ground(a, b)),
            Expr::Eq(x, y, _) => b.get(x).unwrap_or(x) == b.get(y).unwrap_or(y),
            Expr::And(v) => v.iter().all(|x| self.holds(x, b, s, how)),
            Expr::Or(v) => v.iter().any(|x| self.holds(x, b, s, how)),
            Expr::Not(_) | Expr::Imply(..) if how == Reading::Relaxed => true,
            Expr::Not(x) => !self.holds(x, b, s, how),
            Expr::Imply(x, y) => !self.holds(x, b, s, how) || self.holds(y, b, s, how),
            Expr::Forall(v, x) => self.bindings(v, b).iter().all(|b| self.holds(x, b, s, how)),
            Expr::Exists(v, x) => self.bindings(v, b).iter().any(|b| self.holds(x, b, s, how)),
            Expr::When(..) => false,
        }
    }

    /// The atoms `e` adds and deletes under `b`, conditions read in `s`.
    pub fn effects(
        &self,
        e: &Expr,
        b: &Bind,
        s: &impl Facts,
        how: Reading,
        add: &mut State,
        del: &mut State,
    ) {
        match e {
            Expr::Atom(a, _) => {
                add.insert(Self::ground(a, b));
            }
            Expr::Not(x) => {
                if let Expr::Atom(a, _) = &**x {
                    del.insert(Self::ground(a, b));
                }
            }
            Expr::And(v) => v.iter().for_each(|x| self.effects(x, b, s, how, add, del)),
            Expr::Forall(v, x) => {
                for nb in self.bindings(v, b) {
                    self.effects(x, &nb, s, how, add, del);
                }
            }
            Expr::When(c, x) if self.holds(c, b, s, how) => self.effects(x, b, s, how, add, del),
            _ => {}
        }
    }
}

/// A domain and a problem made ready once for the planning-side readers
/// (relaxation, repair, search): the world, every action's grounding, the
/// initial state and the goal.
pub struct Planning<'a> {
    pub w: World<'a>,
    pub groundings: Vec<Grounding<'a>>,
    pub init: State,
    pub goal: &'a Expr,
}

impl<'a> Planning<'a> {
    pub fn new(d: &'a Domain, p: &'a Problem) -> Self {
        let w = World::new(d, p);
        let groundings = d.actions.iter().map(|a| Grounding::new(&w, a)).collect();
        Planning {
            w,
            groundings,
            init: initial_state(p),
            goal: &p.goal,
        }
    }
}

/// The problem's initial state (its `:init` atoms; closed world).
pub fn initial_state(p: &Problem) -> State {
    p.init.iter().map(|f| f.atom.clone()).collect()
}

/// One action's parameters with the objects each may take, and the positive
/// atoms of its precondition's top-level conjunction used to cut bindings
/// early (each checked as soon as its last parameter is bound: an atom that
/// must hold and does not ends the branch, in either reading).
pub struct Grounding<'a> {
    pub action: &'a Action,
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
    pub fn new(w: &World, action: &'a Action) -> Self {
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

    /// Calls `f` with every binding under which the precondition holds in
    /// `facts`, read as `how` says.
    pub fn each_applicable(
        &self,
        w: &World,
        facts: &impl Facts,
        how: Reading,
        f: &mut impl FnMut(&Bind),
    ) {
        let mut b = Bind::new();
        self.extend(0, w, facts, how, &mut b, f);
    }

    fn extend(
        &self,
        i: usize,
        w: &World,
        facts: &impl Facts,
        how: Reading,
        b: &mut Bind,
        f: &mut impl FnMut(&Bind),
    ) {
        if i == self.candidates.len() {
            if w.holds(&self.action.precondition, b, facts, how) {
                f(b);
            }
            return;
        }
        let name = &self.action.params[i].name;
        for o in &self.candidates[i] {
            b.insert(name.clone(), o.clone());
            if self.cuts[i].iter().all(|a| facts.has(&World::ground(a, b))) {
                self.extend(i + 1, w, facts, how, b, f);
            }
        }
        b.remove(name);
    }
}
