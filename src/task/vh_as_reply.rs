//! Reading an action-sequencing reply the way the official evaluator does
//! (`eval_utils.py:load_json_preserving_order` and the checks after it): a
//! regex over `"ACTION": [args]` pairs, so duplicate keys and their order are
//! kept; no JSON object is ever built.

use regex::Regex;
use serde_json::Value;
use std::sync::OnceLock;

/// One `"ACTION": [args]` pair, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplyAction {
    pub name: String,
    pub args: Vec<Value>,
}

/// Outcome of the regex parse.
#[derive(Debug, Clone, PartialEq)]
pub enum Parsed {
    /// A captured array was not valid JSON (`json.loads` raised).
    Exception(String),
    Actions(Vec<ReplyAction>),
}

/// `str.isspace()` (Unicode whitespace plus the ASCII separators 0x1c–0x1f).
fn py_space(c: char) -> bool {
    c.is_whitespace() || ('\u{1c}'..='\u{1f}').contains(&c)
}

fn pair_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r#""(\w+)"\s*:\s*(\[[^\]]+\])"#).expect("static regex"))
}

/// The text the regex sees: a leading "```json" dropped, stripped, newlines
/// removed, `'` turned into `"`, whitespace runs collapsed to one space.
pub fn normalize(reply: &str) -> String {
    let s = reply.strip_prefix("```json").unwrap_or(reply);
    let s = s
        .trim_matches(py_space)
        .replace('\n', "")
        .replace('\'', "\"");
    let mut out = String::with_capacity(s.len());
    let mut in_space = false;
    for c in s.trim_matches(py_space).chars() {
        if py_space(c) {
            if !in_space {
                out.push(' ');
            }
            in_space = true;
        } else {
            out.push(c);
            in_space = false;
        }
    }
    out
}

/// `load_json_preserving_order` on the normalized reply.
pub fn parse_reply(reply: &str) -> Parsed {
    let s = normalize(reply);
    let mut actions = Vec::new();
    for cap in pair_re().captures_iter(&s) {
        match serde_json::from_str::<Vec<Value>>(&cap[2]) {
            Ok(args) => actions.push(ReplyAction {
                name: cap[1].to_string(),
                args,
            }),
            Err(e) => return Parsed::Exception(format!("{e} in `{}`", &cap[2])),
        }
    }
    Parsed::Actions(actions)
}

/// Python's `str(value)` for a JSON value, as used in `f"{name}_{id}"`.
pub fn py_str(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "None".into(),
        Value::Bool(b) => if *b { "True" } else { "False" }.into(),
        Value::Number(n) => match (n.as_i64(), n.as_u64(), n.as_f64()) {
            (Some(i), _, _) => i.to_string(),
            (_, Some(u), _) => u.to_string(),
            (_, _, Some(f)) => format!("{f:?}"),
            _ => n.to_string(),
        },
        Value::Array(_) | Value::Object(_) => py_repr(v),
    }
}

fn py_repr(v: &Value) -> String {
    match v {
        Value::String(s) => format!("'{s}'"),
        Value::Array(a) => format!("[{}]", a.iter().map(py_repr).collect::<Vec<_>>().join(", ")),
        Value::Object(o) => format!(
            "{{{}}}",
            o.iter()
                .map(|(k, v)| format!("'{k}': {}", py_repr(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        other => py_str(other),
    }
}

/// The parsed list as the official `error_info.json` stores it.
pub fn to_json(actions: &[ReplyAction]) -> Value {
    Value::Array(
        actions
            .iter()
            .map(|a| {
                let mut m = serde_json::Map::new();
                m.insert(a.name.clone(), Value::Array(a.args.clone()));
                Value::Object(m)
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn names(p: &Parsed) -> Vec<String> {
        match p {
            Parsed::Actions(a) => a.iter().map(|a| a.name.clone()).collect(),
            Parsed::Exception(_) => vec!["<exception>".into()],
        }
    }

    #[test]
    fn keeps_duplicate_keys_and_order() {
        let p = parse_reply("```json\n{'WALK': ['kitchen', 205], \"WALK\": [\"sink\", 1]}\n```");
        assert_eq!(names(&p), vec!["WALK", "WALK"]);
    }

    #[test]
    fn drops_empty_argument_lists_but_keeps_a_space() {
        assert_eq!(
            names(&parse_reply(r#"{"SLEEP": [], "STANDUP": [ ]}"#)),
            vec!["STANDUP"]
        );
    }

    #[test]
    fn nested_objects_are_a_parse_exception() {
        let p = parse_reply(r#"{"actions": [{"WALK": ["x", 1]}]}"#);
        assert!(matches!(p, Parsed::Exception(_)));
    }

    #[test]
    fn python_str_of_values() {
        assert_eq!(py_str(&json!(201)), "201");
        assert_eq!(py_str(&json!("201")), "201");
        assert_eq!(py_str(&json!(201.0)), "201.0");
        assert_eq!(py_str(&json!(null)), "None");
        assert_eq!(py_str(&json!(true)), "True");
    }
}
