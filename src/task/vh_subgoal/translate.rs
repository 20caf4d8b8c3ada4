//! From subgoals to actions: the TL formula sampled into a sequence of
//! subgoals, and each subgoal translated into its candidate action lists
//! (`StateActionTranslator`).

use crate::sim::virtualhome::{Rel, VhState};
use crate::task::vh_tl::{Tl, TlAction};

/// `sample_a_determined_path_from_tl_expr` (first alternative of an `or`).
pub(super) fn sample(t: &Tl, nondet: &mut bool) -> Result<Vec<Tl>, String> {
    Ok(match t {
        Tl::Prim(_) => vec![t.clone()],
        Tl::Then(items) | Tl::And(items) => {
            let mut out = Vec::new();
            for i in items {
                out.extend(sample(i, nondet)?);
            }
            out
        }
        Tl::Not(x) => match x.as_ref() {
            Tl::Prim(_) => vec![t.clone()],
            Tl::Not(y) => match y.as_ref() {
                Tl::Not(z) if matches!(z.as_ref(), Tl::Prim(_)) => vec![y.as_ref().clone()],
                Tl::Not(_) => sample(y, nondet)?,
                _ => return Err("AttributeError: object has no attribute 'arg'".into()),
            },
            Tl::Then(_) => {
                return Err(
                    "ValueError: De Morgan's law is not applicable to temporal order.".into(),
                );
            }
            Tl::ForN(..) => {
                return Err(
                    "NotImplementedError: De Morgan's law is not implemented for ForN.".into(),
                );
            }
            _ => return Err("AttributeError: object has no attribute 'arg'".into()),
        },
        Tl::Or(items) => {
            *nondet |= items.iter().any(|i| i != &items[0]);
            sample(&items[0], nondet)?
        }
        _ => return Err("ValueError: Unknown expression type.".into()),
    })
}

/// One candidate action: the script line and its TL form.
#[derive(Clone)]
pub(super) struct Act {
    pub(super) line: String,
    pub(super) tl: TlAction,
}

fn split_obj(arg: &str) -> Result<(String, u32), String> {
    let parts: Vec<&str> = arg.split('.').collect();
    match parts.as_slice() {
        [name, id] => id
            .parse()
            .map(|id| (name.to_string(), id))
            .map_err(|_| format!("ValueError: invalid literal for int(): '{id}'")),
        _ => Err(format!("ValueError: cannot split `{arg}` into name and id")),
    }
}

fn act(name: &str, objs: &[(String, u32)]) -> Act {
    let mut line = format!("[{name}]");
    for (n, i) in objs {
        line.push_str(&format!(" <{n}> ({i})"));
    }
    Act {
        line,
        tl: TlAction {
            name: name.to_string(),
            args: objs
                .iter()
                .map(|(n, i)| format!("{}.{i}", n.to_lowercase().replace(' ', "_")))
                .collect(),
        },
    }
}

/// `StateActionTranslator.map_primitive_to_action_set`.
pub(super) fn candidates(sub: &Tl, state: &VhState, c: u32) -> Result<Vec<Vec<Act>>, String> {
    let Tl::Prim(p) = sub else {
        return Err(
            "AttributeError: 'SimpleTLNot' object has no attribute 'prop_or_action'".into(),
        );
    };
    let holding = |id: u32| state.has(c, Rel::HoldsRh, id) || state.has(c, Rel::HoldsLh, id);
    let name = p.name.as_str();
    if p.is_action {
        let objs = p
            .args
            .iter()
            .map(|a| split_obj(a))
            .collect::<Result<Vec<_>, _>>()?;
        let mut set = Vec::new();
        if matches!(name, "DRINK" | "EAT" | "READ") && !holding(split_obj(&p.args[0])?.1) {
            let o = &objs[0..1];
            set.extend([act("FIND", o), act("GRAB", o), act(name, &objs)]);
        } else if matches!(name, "LOOKAT" | "WATCH") {
            let o = &objs[0..1];
            set.extend([act("FIND", o), act("TURNTO", o), act(name, &objs)]);
        } else {
            match objs.len() {
                0 => set.push(act(name, &[])),
                1 => set.extend([act("FIND", &objs), act(name, &objs)]),
                2 => set.extend([
                    act("FIND", &objs[0..1]),
                    act("FIND", &objs[1..2]),
                    act(name, &objs),
                ]),
                _ => return Err("UnboundLocalError: core_action".into()),
            }
        }
        return Ok(vec![set]);
    }
    let objs = match p.args.len() {
        1 | 2 => p
            .args
            .iter()
            .map(|a| split_obj(a))
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Ok(Vec::new()),
    };
    let find = |o: &(String, u32)| act("FIND", std::slice::from_ref(o));
    let one = |a: &str, o: &(String, u32)| act(a, std::slice::from_ref(o));
    if let [o] = objs.as_slice() {
        let simple = match name {
            "CLOSED" => Some("CLOSE"),
            "OPEN" => Some("OPEN"),
            "ON" => Some("SWITCHON"),
            "OFF" => Some("SWITCHOFF"),
            "PLUGGED_IN" => Some("PLUGIN"),
            "PLUGGED_OUT" => Some("PLUGOUT"),
            _ => None,
        };
        return Ok(match (simple, name) {
            (Some(a), _) => vec![vec![find(o), one(a, o)]],
            (None, "CLEAN") => vec![vec![find(o), one("WIPE", o)], vec![find(o), one("WASH", o)]],
            _ => Vec::new(),
        });
    }
    let (a, b) = (&objs[0], &objs[1]);
    let grab_first = |set: &mut Vec<Act>| {
        if !holding(a.1) {
            set.extend([find(a), one("GRAB", a)]);
        }
    };
    Ok(match name {
        "ONTOP" if a.1 == c => vec![vec![find(b), one("SIT", b)], vec![find(b), one("LIE", b)]],
        "ONTOP" if b.1 == c => vec![vec![one("PUTON", a)]],
        "ONTOP" => {
            let mut set = Vec::new();
            grab_first(&mut set);
            set.extend([find(b), act("PUTBACK", &objs)]);
            vec![set]
        }
        "INSIDE" if a.1 == c => vec![vec![one("WALK", b)]],
        "INSIDE" => {
            let mut set = Vec::new();
            grab_first(&mut set);
            set.push(find(b));
            let mut s1 = set.clone();
            s1.push(act("PUTIN", &objs));
            set.push(act("POUR", &objs));
            vec![s1, set]
        }
        "NEXT_TO" if a.1 == c => vec![vec![find(b)]],
        "FACING" => vec![vec![find(b), one("TURNTO", b)]],
        "HOLDS_RH" | "HOLDS_LH" => vec![vec![find(b), one("GRAB", b)]],
        _ => Vec::new(),
    })
}
