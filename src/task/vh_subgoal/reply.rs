//! Reading the reply: `SubgoalPlanHalfJson`, the subgoal lines of the
//! half-JSON `output` list (the first alternative of an `or`).

use regex::Regex;
use serde_json::Value;
use std::sync::OnceLock;

fn py_space(c: char) -> bool {
    c.is_whitespace() || ('\u{1c}'..='\u{1f}').contains(&c)
}

fn object_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"\{[^{}]*\}").expect("static regex"))
}

/// `re.search(r"\w+\(.*?\)", line)` with Python's `\w` (letters, numbers,
/// `_`; the regex crate's `\w` also takes marks and connector punctuation).
fn call_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"[\p{L}\p{N}_]+\(.*?\)").expect("static regex"))
}

/// `SubgoalPlanHalfJson`: the subgoal lines and whether an `or` was ambiguous.
pub(super) fn read_plan(reply: &str) -> Result<(Vec<String>, bool), String> {
    if let Some(why) = crate::task::limits::reply_too_large(reply) {
        return Err(why);
    }
    let s = reply.trim_matches(py_space).replace("}}", "}");
    let fail = || format!("Failed to extract json object from the plan string: {reply}");
    let m = object_re().find(&s).ok_or_else(fail)?;
    let v: Value = serde_json::from_str(m.as_str()).map_err(|_| fail())?;
    let lines = v.get("output").and_then(Value::as_array).ok_or_else(fail)?;
    let mut plan = Vec::new();
    let mut nondet = false;
    for l in lines {
        let l = l
            .as_str()
            .ok_or_else(|| "AttributeError: object has no attribute 'strip'".to_string())?
            .trim_matches(py_space);
        if l.is_empty() {
            continue;
        }
        if matches!(l, "SLEEP" | "WAKEUP" | "STANDUP") {
            plan.push(format!("{l}()"));
            continue;
        }
        if !call_re().is_match(l) {
            continue;
        }
        let alts: Vec<&str> = l.split(" or ").collect();
        nondet |= alts.iter().any(|a| *a != alts[0]);
        plan.push(alts[0].to_string());
    }
    Ok((plan, nondet))
}
