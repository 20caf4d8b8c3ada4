//! `canonical_actions`, `drop_plugin` and `drop_navigation`: action-sequencing
//! replies read in the shapes models write, and written in the format the
//! official parser reads best. Other tasks pass through unchanged.
//!
//! VirtualHome (official: the `"(\w+)"\s*:\s*(\[[^\]]+\])` pairs of the text):
//! read from an object of actions (duplicate keys kept), a list of one-key
//! objects, `{"action": …, "args": […]}` entries, a wrapper such as
//! `{"actions": […]}`, or script lines `[WALK] <kitchen> (205)`; arguments flat
//! or as `[name, id]` pairs, ids numbers or digit strings. Written
//! `{"WALK": ["kitchen", 205], "STANDUP": [ ]}`: one object, upper-case
//! names, numeric ids, `[ ]` for no arguments (the official pattern drops `[]`).
//!
//! BEHAVIOR (official: `eval` of the text from the first `[` to the first
//! `]`): read from a list of `{"action", "object"}` entries (an object list
//! joined with commas) or a wrapper object; written as that list, upper-case
//! action names, with `[ ] ' { }` inside names escaped (an unescaped `]` would
//! cut the official slice).
//!
//! A reply that cannot be read whole is left as it is.

use super::Change;
use super::json::{read_value, write_str};
use crate::data::{Env, Pair, Task};
use crate::py::PyVal;

/// One action in either environment's terms.
#[derive(Debug, Clone, PartialEq)]
enum Action {
    VirtualHome {
        name: String,
        args: Vec<(String, i64)>,
    },
    Behavior {
        action: String,
        object: String,
    },
}

impl Action {
    fn name(&self) -> &str {
        match self {
            Action::VirtualHome { name, .. } => name,
            Action::Behavior { action, .. } => action,
        }
    }
}

fn str_of(v: &PyVal) -> Option<&str> {
    match v {
        PyVal::Str(s) => Some(s),
        _ => None,
    }
}

/// An action name: brackets and spaces around dropped, upper case, word characters only.
fn action_name(s: &str) -> Result<String, String> {
    let n = s
        .trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .trim();
    if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!("`{s}` is not an action name"));
    }
    Ok(n.to_ascii_uppercase())
}

fn vh_id(v: &PyVal) -> Option<i64> {
    match v {
        PyVal::Int(i) => i64::try_from(*i).ok(),
        PyVal::Str(s) => s.trim().parse().ok(),
        _ => None,
    }
}

/// VirtualHome arguments: `[name, id, …]` or `[[name, id], …]`.
fn vh_args(name: &str, v: &PyVal) -> Result<Vec<(String, i64)>, String> {
    let (PyVal::List(items) | PyVal::Tuple(items)) = v else {
        return Err(format!("{name}: the arguments are not a list"));
    };
    let flat: Vec<&PyVal> = items
        .iter()
        .flat_map(|x| match x {
            PyVal::List(inner) | PyVal::Tuple(inner) => inner.iter().collect(),
            other => vec![other],
        })
        .collect();
    if !flat.len().is_multiple_of(2) {
        return Err(format!(
            "{name}: {} arguments, not name/id pairs",
            flat.len()
        ));
    }
    flat.chunks(2)
        .map(|p| match (str_of(p[0]), vh_id(p[1])) {
            (Some(n), Some(id)) => Ok((n.to_string(), id)),
            _ => Err(format!(
                "{name}: `{}`, `{}` is not a name and an id",
                p[0].repr(),
                p[1].repr()
            )),
        })
        .collect()
}

fn vh_action(name: &str, args: &PyVal) -> Result<Action, String> {
    let name = action_name(name)?;
    let args = vh_args(&name, args)?;
    Ok(Action::VirtualHome { name, args })
}

/// `[WALK] <kitchen> (205) <cup> (3)`, perhaps numbered (`1. `).
fn vh_script_line(line: &str) -> Result<Action, String> {
    let rest = line.trim().trim_start_matches(|c: char| c.is_ascii_digit());
    let rest = rest.trim_start_matches(['.', ')']).trim_start();
    let body = rest
        .strip_prefix('[')
        .and_then(|r| r.split_once(']'))
        .ok_or_else(|| format!("`{line}` is not a script line"))?;
    let name = action_name(body.0)?;
    let mut args = Vec::new();
    let mut tail = body.1.trim();
    while !tail.is_empty() {
        let parsed = tail
            .strip_prefix('<')
            .and_then(|t| t.split_once('>'))
            .and_then(|(obj, t)| {
                let t = t.trim_start().strip_prefix('(')?;
                let (id, t) = t.split_once(')')?;
                Some((
                    obj.trim().to_string(),
                    id.trim().parse::<i64>().ok()?,
                    t.trim(),
                ))
            })
            .ok_or_else(|| format!("`{line}`: arguments are `<name> (id)`"))?;
        args.push((parsed.0, parsed.1));
        tail = parsed.2;
    }
    Ok(Action::VirtualHome { name, args })
}

/// A single-entry object around a list or object of actions (`{"actions": […]}`).
fn unwrap(v: &PyVal) -> &PyVal {
    match v {
        PyVal::Dict(items) if items.len() == 1 => match &items[0].1 {
            inner @ PyVal::Dict(_) => inner,
            inner @ PyVal::List(list) if matches!(list.first(), Some(PyVal::Dict(_))) => inner,
            _ => v,
        },
        _ => v,
    }
}

fn vh_entry(i: usize, v: &PyVal) -> Result<Action, String> {
    match v {
        PyVal::Dict(items) if items.len() == 1 => match str_of(&items[0].0) {
            Some(name) => vh_action(name, &items[0].1),
            None => Err(format!("entry {i}: the key is not an action name")),
        },
        PyVal::Dict(_) => {
            let name = v.get("action").and_then(str_of);
            let args = ["args", "arguments", "objects", "params"]
                .iter()
                .find_map(|k| v.get(k));
            match (name, args) {
                (Some(n), Some(a)) => vh_action(n, a),
                (Some(n), None) => vh_action(n, &PyVal::List(Vec::new())),
                _ => Err(format!("entry {i} has no action")),
            }
        }
        PyVal::Str(s) => vh_script_line(s),
        _ => Err(format!("entry {i} is not an action")),
    }
}

fn read_virtualhome(text: &str) -> Result<Vec<Action>, String> {
    let Some(value) = read_value(text) else {
        let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        if lines.is_empty() {
            return Err("no actions".into());
        }
        return lines.iter().map(|l| vh_script_line(l)).collect();
    };
    match unwrap(&value) {
        PyVal::Dict(items) => items
            .iter()
            .map(|(k, args)| match str_of(k) {
                Some(name) => vh_action(name, args),
                None => Err(format!("`{}` is not an action name", k.repr())),
            })
            .collect(),
        PyVal::List(items) => items
            .iter()
            .enumerate()
            .map(|(i, x)| vh_entry(i + 1, x))
            .collect(),
        other => Err(format!("`{}` is not a list of actions", other.repr())),
    }
}

fn read_behavior(text: &str) -> Result<Vec<Action>, String> {
    let value = read_value(text).ok_or("not a JSON or Python list")?;
    let PyVal::List(items) = unwrap(&value) else {
        return Err("not a list of actions".into());
    };
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let action = x.get("action").and_then(str_of);
            let object = match x.get("object") {
                Some(PyVal::Str(s)) => Some(s.clone()),
                Some(PyVal::List(l) | PyVal::Tuple(l)) => l
                    .iter()
                    .map(|o| str_of(o).map(|s| s.trim().to_string()))
                    .collect::<Option<Vec<_>>>()
                    .map(|v| v.join(",")),
                _ => None,
            };
            match (action, object) {
                (Some(a), Some(object)) => Ok(Action::Behavior {
                    action: action_name(a)?,
                    object,
                }),
                _ => Err(format!("entry {} has no action and object", i + 1)),
            }
        })
        .collect()
}

fn read(env: Env, text: &str) -> Result<Vec<Action>, String> {
    match env {
        Env::VirtualHome => read_virtualhome(text),
        Env::Behavior => read_behavior(text),
    }
}

/// The official format of `actions` (one environment's).
fn write(actions: &[Action]) -> String {
    let mut out = String::new();
    let behavior = matches!(actions.first(), Some(Action::Behavior { .. }));
    out.push(if behavior { '[' } else { '{' });
    for (i, a) in actions.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        match a {
            Action::VirtualHome { name, args } => {
                write_str(name, &mut out);
                out.push_str(": [");
                if args.is_empty() {
                    out.push(' ');
                }
                for (j, (n, id)) in args.iter().enumerate() {
                    if j > 0 {
                        out.push_str(", ");
                    }
                    write_str(n, &mut out);
                    out.push_str(&format!(", {id}"));
                }
                out.push(']');
            }
            Action::Behavior { action, object } => {
                out.push_str("{\"action\": ");
                write_str(action, &mut out);
                out.push_str(", \"object\": ");
                write_str(object, &mut out);
                out.push('}');
            }
        }
    }
    out.push(if behavior { ']' } else { '}' });
    out
}

pub fn canonical_actions(pair: Pair, text: &str) -> Change {
    if pair.task != Task::ActionSequencing {
        return Change::none(text);
    }
    let Ok(actions) = read(pair.env, text) else {
        return Change::none(text);
    };
    if actions.is_empty() {
        return Change::none(text);
    }
    let out = write(&actions);
    if out == text.trim() {
        return Change::none(text);
    }
    let note = format!("{} action(s) written in the official format", actions.len());
    Change::to(out, note)
}

/// Removes every action named `name` (upper case); the rest is written in the official format.
pub fn drop_action(pair: Pair, text: &str, name: &str) -> Change {
    if pair.task != Task::ActionSequencing {
        return Change::none(text);
    }
    let Ok(mut actions) = read(pair.env, text) else {
        return Change::none(text);
    };
    let before = actions.len();
    actions.retain(|a| a.name() != name);
    let removed = before - actions.len();
    if removed == 0 {
        return Change::none(text);
    }
    let out = match pair.env {
        Env::VirtualHome if actions.is_empty() => "{}".to_string(),
        Env::Behavior if actions.is_empty() => "[]".to_string(),
        _ => write(&actions),
    };
    Change::to(
        out,
        format!("removed {removed} {name} action(s); the rest written in the official format"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const VH: Pair = Pair {
        env: Env::VirtualHome,
        task: Task::ActionSequencing,
    };
    const BH: Pair = Pair {
        env: Env::Behavior,
        task: Task::ActionSequencing,
    };

    #[test]
    fn virtualhome_shapes_models_write() {
        // The peer outputs' shape: a list of one-key objects with ids as strings.
        let c = canonical_actions(
            VH,
            "[\n  {\"WALK\": [\"washing_machine\", \"1001\"]},\n  {\"OPEN\": [\"washing_machine\", \"1001\"]},\n  {\"standup\": []}\n]",
        );
        assert_eq!(
            c.text,
            "{\"WALK\": [\"washing_machine\", 1001], \"OPEN\": [\"washing_machine\", 1001], \"STANDUP\": [ ]}"
        );
        assert!(c.note.unwrap().contains("3 action(s)"));
        // The nested object the official regex turns into a parse exception.
        let c = canonical_actions(
            VH,
            "{\"actions\": [{\"WALK\": [\"kitchen\", 205]}, {\"PUTBACK\": [[\"cup\", 3], [\"sink\", 4]]}]}",
        );
        assert_eq!(
            c.text,
            "{\"WALK\": [\"kitchen\", 205], \"PUTBACK\": [\"cup\", 3, \"sink\", 4]}"
        );
        let c = canonical_actions(
            VH,
            "1. [WALK] <kitchen> (205)\n2. [GRAB] <cup> (3)\n[SLEEP]",
        );
        assert_eq!(
            c.text,
            "{\"WALK\": [\"kitchen\", 205], \"GRAB\": [\"cup\", 3], \"SLEEP\": [ ]}"
        );
        // Duplicate keys of the official format survive; canonical text is unchanged.
        let ok = "{\"WALK\": [\"kitchen\", 205], \"WALK\": [\"bathroom\", 11]}";
        assert_eq!(canonical_actions(VH, ok), Change::none(ok));
    }

    #[test]
    fn unreadable_replies_and_other_tasks_are_left_alone() {
        let odd = "{\"PUTBACK\": [\"cup\", 3, \"sink\"]}";
        assert_eq!(canonical_actions(VH, odd), Change::none(odd));
        let gi = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let t = "[{\"WALK\": [\"kitchen\", 205]}]";
        assert_eq!(canonical_actions(gi, t), Change::none(t));
    }

    #[test]
    fn behavior_lists_objects_and_brackets() {
        // The parity corpus' edge cases: a JSON `false` (Python eval fails) and `]` in an object.
        let c = canonical_actions(
            BH,
            "{\"plan\": [{\"action\": \"right_grasp\", \"object\": \"printer_0\", \"done\": false}, {\"action\": \"RIGHT_PLACE_ONTOP\", \"object\": [\"printer_0\", \"table]_3\"]}]}",
        );
        assert_eq!(
            c.text,
            "[{\"action\": \"RIGHT_GRASP\", \"object\": \"printer_0\"}, {\"action\": \"RIGHT_PLACE_ONTOP\", \"object\": \"printer_0,table\\u005d_3\"}]"
        );
    }

    #[test]
    fn dropping_plugin_and_navigation() {
        let c = drop_action(
            VH,
            "{\"WALK\": [\"tv\", 1], \"PLUGIN\": [\"tv\", 1], \"SWITCHON\": [\"tv\", 1]}",
            "PLUGIN",
        );
        assert_eq!(c.text, "{\"WALK\": [\"tv\", 1], \"SWITCHON\": [\"tv\", 1]}");
        assert!(c.note.unwrap().contains("removed 1 PLUGIN"));
        let c = drop_action(
            BH,
            "[{\"action\": \"NAVIGATE_TO\", \"object\": \"sink_1\"}, {\"action\": \"TOGGLE_ON\", \"object\": \"sink_1\"}]",
            "NAVIGATE_TO",
        );
        assert_eq!(
            c.text,
            "[{\"action\": \"TOGGLE_ON\", \"object\": \"sink_1\"}]"
        );
        let none = "{\"WALK\": [\"tv\", 1]}";
        assert_eq!(drop_action(VH, none, "PLUGIN"), Change::none(none));
    }
}
