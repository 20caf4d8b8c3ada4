//! The BEHAVIOR draft problem of an instance, from its BDDL activity: the
//! objects typed by category (dots as underscores: `jar.n.01_1 - jar.n.01`
//! becomes `jar_n_01_1 - jar_n_01`), the positive `:init` literals plus
//! helper facts derived from categories (floor, openable, slicer,
//! cleaning_tool, sink, cooker), and the `:goal` with BDDL's quantifiers
//! turned into PDDL: `forall` / `exists` as they are, `(forn (N) …)` as N
//! distinct witnesses, `forpairs` / `fornpairs` approximated by
//! `forall … exists …` (a note says so).

use super::{Draft, EaiNames, ScaffoldError};
use crate::data::{Bddl, Instance, InstanceData};
use crate::pddl::ast::{Domain, Expr, Fact, Problem, Typed, expr};
use crate::sexp::{Pos, Sexp, parse_define};
use std::collections::BTreeMap;

/// The draft domain text (ours); `; @instance-types` is replaced by the
/// instance's categories.
pub const DOMAIN: &str = include_str!("../../assets/pddl/behavior.pddl");
const TYPES_MARK: &str = "; @instance-types";

fn under(s: &str) -> String {
    s.replace('.', "_")
}

/// Categories whose objects open and close (besides any object an `open`
/// literal mentions).
const OPENABLE: &[&str] = &[
    "cabinet",
    "electric_refrigerator",
    "dishwasher",
    "oven",
    "microwave",
    "washer",
    "dryer",
    "car",
    "door",
    "window",
    "drawer",
    "box_n",
    "carton",
    "jar",
    "bottle",
    "backpack",
    "briefcase",
    "folder",
    "package",
    "bin_n",
    "ashcan",
];
const SLICER: &[&str] = &["knife", "saw_n"];
const CLEANING_TOOL: &[&str] = &[
    "rag",
    "dishtowel",
    "towel",
    "scrub_brush",
    "brush",
    "piece_of_cloth",
    "sponge",
    "broom",
    "vacuum",
    "scraper",
    "cleansing_agent",
    "detergent",
];
const SINK: &[&str] = &["sink", "teapot"];
const COOKER: &[&str] = &["saucepan", "pan_n", "pot_n", "stove", "oven", "microwave"];

fn has_any(category: &str, list: &[&str]) -> bool {
    list.iter().any(|k| category.contains(k))
}

fn bddl(inst: &Instance) -> Result<&Bddl, ScaffoldError> {
    match &inst.data {
        InstanceData::BehaviorActionSequencing(a) => Ok(&a.bddl),
        InstanceData::BehaviorSubgoalDecomposition(s) => Ok(&s.bddl),
        _ => Err(ScaffoldError::WrongPair(inst.id.to_string())),
    }
}

/// The BDDL goal as PDDL text (names underscored, quantifiers translated).
struct Goal {
    notes: Vec<String>,
    fresh: usize,
    /// Object names (underscored): BDDL writes `?jar.n.01_1` for the object in goals.
    objects: std::collections::HashSet<String>,
}

impl Goal {
    fn rename(s: &Sexp, from: &str, to: &str) -> Sexp {
        match s {
            Sexp::Atom(a, p) if a == from => Sexp::Atom(to.into(), *p),
            Sexp::Atom(..) => s.clone(),
            Sexp::List(l, p) => {
                Sexp::List(l.iter().map(|x| Self::rename(x, from, to)).collect(), *p)
            }
        }
    }

    fn text(&mut self, s: &Sexp) -> String {
        let Some(l) = s.list() else {
            let a = under(s.atom().unwrap_or(""));
            return match a.strip_prefix('?') {
                Some(o) if self.objects.contains(o) => o.to_string(),
                _ => a,
            };
        };
        let parts =
            |g: &mut Goal, xs: &[Sexp]| xs.iter().map(|x| g.text(x)).collect::<Vec<_>>().join(" ");
        match s.head() {
            Some("forn") if l.len() == 4 => {
                let n: usize = l[1]
                    .list()
                    .and_then(|v| v.first())
                    .and_then(Sexp::atom)
                    .and_then(|a| a.parse().ok())
                    .unwrap_or(1);
                let decl = l[2].list().unwrap_or(&[]);
                let (var, ty) = (
                    decl.first().and_then(Sexp::atom).unwrap_or("?x"),
                    decl.get(2).and_then(Sexp::atom).unwrap_or("object"),
                );
                self.fresh += 1;
                let vars: Vec<String> = (1..=n)
                    .map(|i| format!("{}_{}_{i}", under(var), self.fresh))
                    .collect();
                let bodies: Vec<String> = vars
                    .iter()
                    .map(|v| self.text(&Self::rename(&l[3], var, v)))
                    .collect();
                let mut distinct = Vec::new();
                for i in 0..vars.len() {
                    for j in i + 1..vars.len() {
                        distinct.push(format!("(not (= {} {}))", vars[i], vars[j]));
                    }
                }
                let decls: Vec<String> = vars
                    .iter()
                    .map(|v| format!("{v} - {}", under(ty)))
                    .collect();
                format!(
                    "(exists ({}) (and {} {}))",
                    decls.join(" "),
                    distinct.join(" "),
                    bodies.join(" ")
                )
            }
            Some(q @ ("forpairs" | "fornpairs")) => {
                let off = if q == "fornpairs" { 2 } else { 1 };
                self.notes.push(format!(
                    "`{q}` is approximated as `forall … exists …` (PDDL has no pairing quantifier): every first object needs a partner, partners may repeat"
                ));
                match (l.get(off), l.get(off + 1), l.get(off + 2)) {
                    (Some(a), Some(b), Some(body)) => format!(
                        "(forall {} (exists {} {}))",
                        self.text(a),
                        self.text(b),
                        self.text(body)
                    ),
                    _ => {
                        self.notes.push(format!("{}: malformed `{q}`", s.pos()));
                        "(and)".into()
                    }
                }
            }
            _ => format!("({})", parts(self, l)),
        }
    }
}

pub(super) fn draft(inst: &Instance) -> Result<Draft, ScaffoldError> {
    let b = bddl(inst)?;
    let objects: Vec<Typed> = b
        .name_category
        .iter()
        .map(|(n, c)| Typed {
            name: under(n),
            ty: if c.starts_with("agent.") {
                "agent".into()
            } else {
                under(c)
            },
            pos: Pos::default(),
        })
        .collect();
    let mut types: Vec<&str> = objects
        .iter()
        .map(|o| o.ty.as_str())
        .filter(|t| *t != "agent")
        .collect();
    types.sort_unstable();
    types.dedup();
    let domain_text = DOMAIN.replace(TYPES_MARK, &types.join(" "));
    let domain = Domain::parse(&domain_text).map_err(|e| ScaffoldError::Asset {
        file: "assets/pddl/behavior.pddl",
        message: e.to_string(),
    })?;
    let mut init: Vec<String> = Vec::new();
    let mut opened: Vec<String> = Vec::new();
    for t in &b.initial_condition {
        let t: Vec<String> = t.iter().map(|x| under(x)).collect();
        if t.first().map(String::as_str) == Some("not") {
            if t.get(1).map(String::as_str) == Some("open")
                && let Some(o) = t.get(2)
            {
                opened.push(o.clone());
            }
            continue;
        }
        if t.first().map(String::as_str) == Some("open")
            && let Some(o) = t.get(1)
        {
            opened.push(o.clone());
        }
        init.push(format!("({})", t.join(" ")));
    }
    let define = parse_define(&b.problem)
        .map_err(|e| ScaffoldError::Data(format!("{}: BDDL problem: {e}", inst.id)))?;
    let goal_sexp = define
        .list()
        .unwrap_or(&[])
        .iter()
        .find(|s| s.head() == Some(":goal"))
        .and_then(|s| s.list())
        .and_then(|l| l.get(1))
        .cloned()
        .ok_or_else(|| {
            ScaffoldError::Data(format!("{}: the BDDL problem has no (:goal …)", inst.id))
        })?;
    let mut g = Goal {
        notes: Vec::new(),
        fresh: 0,
        objects: objects.iter().map(|o| o.name.clone()).collect(),
    };
    let goal_text = g.text(&goal_sexp);
    let goal = crate::sexp::parse_all(&goal_text)
        .map_err(|e| ScaffoldError::Data(format!("{}: translated goal: {e}", inst.id)))
        .and_then(|v| {
            v.first()
                .map(expr)
                .transpose()
                .map_err(|e| ScaffoldError::Data(format!("{}: translated goal: {e}", inst.id)))
        })?
        .unwrap_or(Expr::Empty);
    for o in &objects {
        let c = o.ty.as_str();
        let helper: [(&str, bool); 6] = [
            ("floor", c.starts_with("floor_n")),
            (
                "openable",
                has_any(c, OPENABLE)
                    || opened.contains(&o.name)
                    || goal_text.contains(&format!("(open {})", o.name)),
            ),
            ("slicer", has_any(c, SLICER)),
            ("cleaning_tool", has_any(c, CLEANING_TOOL)),
            ("sink", has_any(c, SINK)),
            ("cooker", has_any(c, COOKER)),
        ];
        for (pred, yes) in helper {
            if yes {
                init.push(format!("({pred} {})", o.name));
            }
        }
    }
    let init: Vec<Fact> = init
        .iter()
        .filter_map(|t| crate::sexp::parse_all(t).ok())
        .filter_map(|v| v.into_iter().next())
        .filter_map(|s| match expr(&s) {
            Ok(Expr::Atom(atom, pos)) => Some(Fact { atom, pos }),
            _ => None,
        })
        .collect();
    let problem = Problem {
        name: under(&inst.task_name),
        domain: domain.name.clone(),
        objects,
        init,
        false_init: Vec::new(),
        goal,
    };
    let mut notes = g.notes;
    notes.dedup();
    Ok(Draft {
        domain: domain_text,
        problem: problem.to_string(),
        names: EaiNames::Behavior(BTreeMap::new()),
        notes,
    })
}

/// PDDL name → iGibson name, from the names of the interactable-object lines
/// of the package's prompt (`{'name': 'fridge_97', 'category': …}`), which
/// list the BDDL objects in `:objects` order without the agent.
pub(super) fn igibson_names(
    inst: &Instance,
    igibson: Vec<String>,
) -> Result<BTreeMap<String, String>, ScaffoldError> {
    let b = bddl(inst)?;
    let bddl: Vec<&String> = b
        .name_category
        .iter()
        .filter(|(_, c)| !c.starts_with("agent."))
        .map(|(n, _)| n)
        .collect();
    if bddl.len() != igibson.len() {
        return Err(ScaffoldError::Data(format!(
            "{}: {} BDDL objects but {} interactable objects in the package's prompt; cannot map names",
            inst.id,
            bddl.len(),
            igibson.len()
        )));
    }
    Ok(bddl.into_iter().map(|n| under(n)).zip(igibson).collect())
}
