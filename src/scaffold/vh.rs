//! The VirtualHome draft problem of an instance: the relevant objects (the
//! official "relevant" set: what changes between the initial and final
//! graph) named `<class>_<id>`, their properties, states and the initial
//! edges among them, the character's own relations, and the goal: node and
//! edge goals as facts, action goals as `did_*` facts (`LOOKAT|WATCH` →
//! `(or (did_lookat) (did_watch))`).

use super::{Draft, EaiNames, ScaffoldError};
use crate::data::{Instance, VhScene};
use crate::pddl::ast::{Atom, Domain, Expr, Fact, Problem, Typed};
use crate::sexp::Pos;
use std::collections::BTreeMap;

/// The draft domain text (ours).
pub const DOMAIN: &str = include_str!("../../assets/pddl/virtualhome.pddl");

/// A PDDL-safe name: lower case, `[a-z0-9_]`.
pub(super) fn sanitize(s: &str) -> String {
    s.to_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

fn pddl_name(class: &str, id: u32) -> String {
    format!("{}_{id}", sanitize(class))
}

fn atom(pred: &str, args: &[&str]) -> Atom {
    Atom {
        pred: pred.into(),
        args: args.iter().map(|s| s.to_string()).collect(),
    }
}

fn fact(a: Atom) -> Expr {
    Expr::Atom(a, Pos::default())
}

pub(super) fn draft(inst: &Instance, scene: &VhScene) -> Result<Draft, ScaffoldError> {
    let domain = Domain::parse(DOMAIN).map_err(|e| ScaffoldError::Asset {
        file: "assets/pddl/virtualhome.pddl",
        message: e.to_string(),
    })?;
    let script = inst
        .data
        .vh_script()
        .ok_or_else(|| ScaffoldError::WrongPair(inst.id.to_string()))?;
    let g = &scene.initial;
    let character = g
        .nodes
        .iter()
        .find(|n| n.class_name == "character")
        .map(|n| n.id)
        .ok_or_else(|| {
            ScaffoldError::Data(format!("{}: the initial graph has no character", inst.id))
        })?;
    let unary = |p: &str| domain.predicate(p).is_some_and(|p| p.params.len() == 1);
    let nullary = |p: &str| domain.predicate(p).is_some_and(|p| p.params.is_empty());
    let mut names: BTreeMap<u32, String> = BTreeMap::new();
    let mut eai = BTreeMap::new();
    let mut init: Vec<Atom> = Vec::new();
    for id in scene.relevant_ids() {
        if id == character {
            continue;
        }
        let Some(n) = g.node(id) else { continue };
        let name = pddl_name(&n.class_name, id);
        if n.category.as_deref() == Some("Rooms") {
            init.push(atom("is_room", &[&name]));
        }
        for p in n.properties.iter().chain(&n.states) {
            let p = p.to_lowercase();
            if unary(&p) {
                init.push(atom(&p, &[&name]));
            }
        }
        eai.insert(name.clone(), (n.class_name.clone(), id));
        names.insert(id, name);
    }
    if let Some(c) = g.node(character) {
        for s in &c.states {
            let s = s.to_lowercase();
            if nullary(&s) {
                init.push(atom(&s, &[]));
            }
        }
    }
    for e in &g.edges {
        let (from, to) = (names.get(&e.from_id), names.get(&e.to_id));
        let a = match (e.from_id == character, e.to_id == character, from, to) {
            (true, _, _, Some(t)) => match e.relation_type.as_str() {
                "CLOSE" => atom("close", &[t]),
                "FACING" => atom("facing", &[t]),
                "INSIDE" => atom("in_room", &[t]),
                "ON" => atom("char_on", &[t]),
                "HOLDS_RH" => atom("holds_rh", &[t]),
                "HOLDS_LH" => atom("holds_lh", &[t]),
                _ => continue,
            },
            (false, true, Some(f), _) if e.relation_type == "ON" => atom("worn", &[f]),
            (false, false, Some(f), Some(t)) => match e.relation_type.as_str() {
                "ON" => atom("ontop", &[f, t]),
                "INSIDE" => atom("inside", &[f, t]),
                "CLOSE" => atom("near", &[f, t]),
                _ => continue,
            },
            _ => continue,
        };
        init.push(a);
    }
    init.sort();
    init.dedup();

    let mut notes = Vec::new();
    let mut goal = Vec::new();
    let name_of = |id: u32, notes: &mut Vec<String>| {
        let n = names.get(&id).cloned();
        if n.is_none() {
            notes.push(format!(
                "goal object {id} is not among the relevant objects; its goal is left out"
            ));
        }
        n
    };
    for n in &script.goal.nodes {
        let state = n.state.to_lowercase();
        if n.id == character {
            if nullary(&state) {
                goal.push(fact(atom(&state, &[])));
            } else {
                notes.push(format!(
                    "character state {} has no predicate in the draft domain",
                    n.state
                ));
            }
        } else if let Some(name) = name_of(n.id, &mut notes) {
            if unary(&state) {
                goal.push(fact(atom(&state, &[&name])));
            } else {
                notes.push(format!(
                    "state {} of {name} has no predicate in the draft domain",
                    n.state
                ));
            }
        }
    }
    for e in &script.goal.edges {
        let pred = if e.from_id == character {
            match e.relation_type.as_str() {
                "CLOSE" => Some("close"),
                "FACING" => Some("facing"),
                "INSIDE" => Some("in_room"),
                "ON" => Some("char_on"),
                "HOLDS_RH" => Some("holds_rh"),
                "HOLDS_LH" => Some("holds_lh"),
                _ => None,
            }
            .map(|p| (p, None))
        } else {
            match e.relation_type.as_str() {
                "ON" => Some("ontop"),
                "INSIDE" => Some("inside"),
                "CLOSE" => Some("near"),
                _ => None,
            }
            .map(|p| (p, Some(e.from_id)))
        };
        let Some((pred, from)) = pred else {
            notes.push(format!(
                "edge goal {} {} {} has no predicate in the draft domain",
                e.from_id, e.relation_type, e.to_id
            ));
            continue;
        };
        let Some(to) = name_of(e.to_id, &mut notes) else {
            continue;
        };
        match from {
            None => goal.push(fact(atom(pred, &[&to]))),
            Some(f) => {
                if let Some(f) = name_of(f, &mut notes) {
                    goal.push(fact(atom(pred, &[&f, &to])));
                }
            }
        }
    }
    for a in &script.goal.actions {
        let options: Vec<Expr> = a
            .split('|')
            .map(|x| format!("did_{}", x.trim().to_lowercase()))
            .filter(|p| nullary(p))
            .map(|p| fact(atom(&p, &[])))
            .collect();
        match options.len() {
            0 => notes.push(format!(
                "action goal {a} has no did_* predicate in the draft domain"
            )),
            1 => goal.extend(options),
            _ => goal.push(Expr::Or(options)),
        }
    }
    let problem = Problem {
        name: format!(
            "{}_{}",
            sanitize(&inst.task_name),
            sanitize(&script.file_id)
        ),
        domain: domain.name.clone(),
        objects: names
            .values()
            .map(|n| Typed {
                name: n.clone(),
                ty: "object".into(),
                pos: Pos::default(),
            })
            .collect(),
        init: init
            .into_iter()
            .map(|atom| Fact {
                atom,
                pos: Pos::default(),
            })
            .collect(),
        false_init: Vec::new(),
        goal: match goal.len() {
            0 => Expr::Empty,
            _ => Expr::And(goal),
        },
    };
    Ok(Draft {
        domain: DOMAIN.to_string(),
        problem: problem.to_string(),
        names: EaiNames::VirtualHome(eai),
        notes,
    })
}
