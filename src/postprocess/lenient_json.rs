//! The whole lenient JSON chain in one call: the post-processing steps
//! `strip_reasoning`, `extract_json` and `repair_json`, then a truncated
//! value closed. Two readers use it: `task::lenient`, whose note only says
//! what a reply would score if well-formed (never the official score), and
//! the scaffold's reply reader (`scaffold::reply`), whose result a scaffold
//! run does score. The size bound on replies is the callers'.

use super::Change;
use super::json::{Place, Strings, extract_json, repair_json};
use super::reasoning::strip_reasoning;
use serde_json::Value;

/// `reply` read as a JSON value after the repairs, with the list of repairs
/// made; `None` when even the repaired text is not JSON.
pub fn repair(reply: &str) -> Option<(Value, Vec<String>)> {
    let mut repairs = Vec::new();
    let mut text = reply.to_string();
    let steps: [fn(&str) -> Change; 3] = [strip_reasoning, extract_json, repair_json];
    for step in steps {
        let c = step(&text);
        repairs.extend(c.note);
        text = c.text;
    }
    if let Ok(v) = serde_json::from_str::<Value>(&text) {
        return Some((v, repairs));
    }
    let closed = repair_json(&close_truncated(&text));
    repairs.push("truncation closed".into());
    repairs.extend(closed.note);
    serde_json::from_str::<Value>(&closed.text)
        .ok()
        .map(|v| (v, repairs))
}

/// `s` with the strings, lists and objects a truncation left open closed
/// (and a trailing comma dropped).
fn close_truncated(s: &str) -> String {
    let mut stack = Vec::new();
    let mut strings = Strings::default();
    for c in s.chars() {
        if strings.feed(c) != Place::Outside {
            continue;
        }
        match c {
            '{' => stack.push('}'),
            '[' => stack.push(']'),
            '}' | ']' => {
                stack.pop();
            }
            _ => {}
        }
    }
    let mut out = s.trim_end().trim_end_matches(',').to_string();
    if strings.open() {
        out.push('"');
    }
    while let Some(c) = stack.pop() {
        out.push(c);
    }
    out
}
