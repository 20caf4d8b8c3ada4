//! Names instead of raw identifiers in the diff tab, and the executed steps
//! of both simulators in one format: each step with its verdict, then what
//! it changed (relations added `+` / removed `-`, states gained and lost),
//! objects named `class.id` (VirtualHome) or by their BEHAVIOR name.

use crate::data::VhScene;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use serde_json::Value;
use std::collections::HashMap;

/// VirtualHome object identifiers → `class_name.id`, from the instance's
/// scene (empty for BEHAVIOR, whose objects are named already).
#[derive(Debug, Clone, Default)]
pub struct Names(HashMap<u64, String>);

impl Names {
    pub fn of(scene: Option<&VhScene>) -> Names {
        Names(
            scene
                .map(|s| {
                    s.initial
                        .nodes
                        .iter()
                        .map(|n| (u64::from(n.id), format!("{}.{}", n.class_name, n.id)))
                        .collect()
                })
                .unwrap_or_default(),
        )
    }

    /// `class.id` for a known object, else the identifier as it was.
    fn label(&self, id: &Value) -> String {
        id.as_u64()
            .and_then(|n| self.0.get(&n).cloned())
            .unwrap_or_else(|| plain(id))
    }
}

fn plain(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A diff item as people read it: `soap.1003 ON washing_machine.1001`,
/// `washing_machine.1001 is CLOSED`; anything else as it was.
pub fn readable(item: &str, names: &Names) -> String {
    if let Ok(Value::Object(o)) = serde_json::from_str::<Value>(item) {
        let get = |k: &str| o.get(k);
        let text = match (get("from_id"), get("relation_type"), get("to_id")) {
            (Some(f), Some(r), Some(t)) => Some(format!(
                "{} {} {}",
                names.label(f),
                plain(r),
                names.label(t)
            )),
            _ => match (get("from_name"), get("relation"), get("to_name")) {
                (Some(f), Some(r), Some(t)) => {
                    Some(format!("{} {} {}", plain(f), plain(r), plain(t)))
                }
                _ => match (get("id"), get("class_name"), get("name"), get("state")) {
                    (Some(id), _, _, Some(s)) => {
                        Some(format!("{} is {}", names.label(id), plain(s)))
                    }
                    (None, Some(n), _, Some(s)) | (None, None, Some(n), Some(s)) => {
                        Some(format!("{} is {}", plain(n), plain(s)))
                    }
                    _ => None,
                },
            },
        };
        return text.unwrap_or_else(|| item.to_string());
    }
    // VirtualHome's simulated edge goals: `1003 ON 1001`.
    let parts: Vec<&str> = item.split(' ').collect();
    if let [from, rel, to] = parts[..]
        && let (Ok(f), Ok(t)) = (from.parse::<u64>(), to.parse::<u64>())
    {
        return format!(
            "{} {rel} {}",
            names.label(&Value::from(f)),
            names.label(&Value::from(t))
        );
    }
    item.to_string()
}

/// The lines of the executed steps, `failing` marked.
pub fn step_lines(steps: &[Value], failing: Option<usize>, names: &Names) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    for (n, step) in steps.iter().enumerate() {
        let (head, change) = describe(step, names);
        out.push(if Some(n) == failing {
            Line::styled(
                format!("▶ {n:>3} {head}"),
                Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
            )
        } else {
            Line::raw(format!("  {n:>3} {head}"))
        });
        for c in change {
            out.push(Line::styled(
                format!("        {c}"),
                Style::new().fg(Color::Cyan),
            ));
        }
    }
    out
}

/// One step's line and its change lines: VirtualHome's
/// `{action, ok, error_type, messages, change}`, BEHAVIOR's
/// `{action, object, execution_success, errors, change}`; other shapes as JSON.
fn describe(step: &Value, names: &Names) -> (String, Vec<String>) {
    let Value::Object(o) = step else {
        return (serde_json::to_string(step).unwrap_or_default(), Vec::new());
    };
    let Some(action) = o.get("action").and_then(Value::as_str) else {
        return (serde_json::to_string(step).unwrap_or_default(), Vec::new());
    };
    let action = match o.get("object").and_then(Value::as_str) {
        Some(obj) => format!("{action} {obj}"),
        None => action.to_string(),
    };
    let ok = o
        .get("ok")
        .or_else(|| o.get("execution_success"))
        .and_then(Value::as_bool);
    let mut why: Vec<String> = Vec::new();
    if let Some(e) = o.get("error_type").and_then(Value::as_str) {
        why.push(e.to_string());
    }
    for m in o
        .get("messages")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        why.push(plain(m));
    }
    for e in o
        .get("errors")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        match e.as_array().map(Vec::as_slice) {
            Some([kind, reason]) => why.push(format!("{}: {}", plain(kind), plain(reason))),
            _ => why.push(plain(e)),
        }
    }
    let verdict = match ok {
        Some(true) => "✓".to_string(),
        Some(false) => "✗".to_string(),
        None => "✗ raised".to_string(),
    };
    let head = if why.is_empty() {
        format!("{action}  {verdict}")
    } else {
        format!("{action}  {verdict} {}", why.join("; "))
    };
    (
        head,
        o.get("change")
            .map_or(Vec::new(), |c| change_lines(c, names)),
    )
}

fn change_lines(change: &Value, names: &Names) -> Vec<String> {
    let mut out = Vec::new();
    let edge = |e: &Value| match e {
        Value::Array(a) if a.len() == 3 => {
            format!("{} {} {}", plain(&a[0]), plain(&a[1]), plain(&a[2]))
        }
        Value::Object(o) => format!(
            "{} {} {}",
            o.get("from_id").map_or("?".into(), |v| names.label(v)),
            o.get("relation_type").map_or("?".into(), plain),
            o.get("to_id").map_or("?".into(), |v| names.label(v)),
        ),
        other => plain(other),
    };
    for (key, sign) in [("edges_added", '+'), ("edges_removed", '-')] {
        for e in change
            .get(key)
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            out.push(format!("{sign} {}", edge(e)));
        }
    }
    for node in change
        .get("nodes")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
    {
        let name = match (node.get("id"), node.get("name")) {
            (Some(id), _) => names.label(id),
            (None, Some(n)) => plain(n),
            _ => "?".into(),
        };
        let states = |k: &str, sign: char| -> Vec<String> {
            node.get(k)
                .and_then(Value::as_array)
                .into_iter()
                .flatten()
                .map(|s| format!("{sign}{}", plain(s)))
                .collect()
        };
        let mut all = states("added", '+');
        all.extend(states("removed", '-'));
        out.push(format!("{name}: {}", all.join(" ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    use crate::tui::plain::plain as text;

    fn names() -> Names {
        Names(HashMap::from([
            (1003, "soap.1003".to_string()),
            (1001, "washing_machine.1001".to_string()),
        ]))
    }

    #[test]
    fn identifiers_read_as_names_in_every_item_shape() {
        let n = names();
        assert_eq!(
            readable(r#"{"from_id":1003,"to_id":1001,"relation_type":"ON"}"#, &n),
            "soap.1003 ON washing_machine.1001"
        );
        assert_eq!(
            readable(
                r#"{"id":1001,"class_name":"washing_machine","state":"CLOSED"}"#,
                &n
            ),
            "washing_machine.1001 is CLOSED"
        );
        assert_eq!(readable(r#"{"name":"tv","state":"ON"}"#, &n), "tv is ON");
        assert_eq!(
            readable("1003 ON 1001", &n),
            "soap.1003 ON washing_machine.1001"
        );
        assert_eq!(readable("7 ON 8", &n), "7 ON 8", "unknown ids stay");
        assert_eq!(readable("ontop apple table", &n), "ontop apple table");
    }

    #[test]
    fn both_simulators_steps_show_the_verdict_and_the_changes() {
        let vh = json!({"action": "[SWITCHON] <washing_machine> (1001)", "ok": true, "error_type": null, "messages": [],
            "change": {"edges_added": [{"from_id": 1003, "relation_type": "ON", "to_id": 1001}], "edges_removed": [],
                       "nodes": [{"id": 1001, "class_name": "washing_machine", "added": ["ON"], "removed": ["OFF"]}]}});
        let bh = json!({"step": 0, "action": "RIGHT_GRASP", "object": "apple.n.01_1", "execution_success": false,
            "errors": [["ErrorType.AFFORDANCE_ERROR", "not reachable"]],
            "change": {"edges_added": [], "edges_removed": [["apple.n.01_1", "ontop", "table.n.02_1"]], "nodes": [{"name": "apple.n.01_1", "added": ["cooked"], "removed": []}]}});
        let t = text(&step_lines(&[vh, bh], Some(1), &names()));
        assert!(
            t.contains("    0 [SWITCHON] <washing_machine> (1001)  ✓"),
            "{t}"
        );
        assert!(
            t.contains("        + soap.1003 ON washing_machine.1001"),
            "{t}"
        );
        assert!(t.contains("        washing_machine.1001: +ON -OFF"), "{t}");
        assert!(
            t.contains(
                "▶   1 RIGHT_GRASP apple.n.01_1  ✗ ErrorType.AFFORDANCE_ERROR: not reachable"
            ),
            "{t}"
        );
        assert!(
            t.contains("        - apple.n.01_1 ontop table.n.02_1"),
            "{t}"
        );
        assert!(t.contains("        apple.n.01_1: +cooked"), "{t}");
    }
}
