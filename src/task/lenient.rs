//! The lenient diagnostic parse: what the model probably meant. Reasoning
//! blocks are dropped first (their braces fool every repairer), then a code
//! fence or the outermost `{…}` is taken, Python literals and trailing commas
//! are fixed and a truncated object is closed. The result is only shown
//! ("would score X if well-formed"); it never changes the official score.
//! Every step is linear in the reply, and replies over the size limit get no note.

use super::bh_goal::DemoResult;
use super::record::{InstanceRecord, LenientNote, Verdict};
use super::vh_goal::Counts;
use serde_json::Value;

/// Removes each `open … close` block (an unclosed one to the end), one pass per tag.
fn drop_reasoning(s: &str, repairs: &mut Vec<String>) -> String {
    let mut out = s.to_string();
    for (open, close) in [("<think>", "</think>"), ("<reasoning>", "</reasoning>")] {
        let mut kept = String::with_capacity(out.len());
        let mut rest = out.as_str();
        while let Some(a) = rest.find(open) {
            kept.push_str(&rest[..a]);
            repairs.push("reasoning block removed".into());
            rest = match rest[a..].find(close) {
                Some(b) => &rest[a + b + close.len()..],
                None => "",
            };
        }
        kept.push_str(rest);
        out = kept;
    }
    out
}

fn fenced(s: &str) -> Option<&str> {
    let a = s.find("```")?;
    let body = &s[a + 3..];
    let body = body
        .split_once('\n')
        .map(|(first, rest)| {
            if first.trim().chars().all(|c| c.is_alphanumeric()) {
                rest
            } else {
                body
            }
        })
        .unwrap_or(body);
    Some(body.split("```").next().unwrap_or(body))
}

fn close_truncated(s: &str) -> String {
    let mut stack = Vec::new();
    let (mut in_str, mut esc) = (false, false);
    for c in s.chars() {
        if in_str {
            match (esc, c) {
                (true, _) => esc = false,
                (false, '\\') => esc = true,
                (false, '"') => in_str = false,
                _ => {}
            }
            continue;
        }
        match c {
            '"' => in_str = true,
            '{' => stack.push('}'),
            '[' => stack.push(']'),
            '}' | ']' => {
                stack.pop();
            }
            _ => {}
        }
    }
    let mut out = s.trim_end().trim_end_matches(',').to_string();
    if in_str {
        out.push('"');
    }
    while let Some(c) = stack.pop() {
        out.push(c);
    }
    out
}

/// Drops each comma whose next non-whitespace character closes a list or object.
fn strip_trailing_commas(s: &str) -> String {
    let mut kept: Vec<char> = Vec::with_capacity(s.len());
    let mut next_non_space = None;
    for c in s.chars().rev() {
        let drop = c == ',' && matches!(next_non_space, Some('}' | ']'));
        if !c.is_whitespace() {
            next_non_space = Some(c);
        }
        if !drop {
            kept.push(c);
        }
    }
    kept.into_iter().rev().collect()
}

/// Repairs a reply into a JSON value, with the list of repairs made.
pub fn repair_json(reply: &str) -> Option<(Value, Vec<String>)> {
    if super::limits::reply_too_large(reply).is_some() {
        return None;
    }
    let mut repairs = Vec::new();
    let text = drop_reasoning(reply, &mut repairs);
    let mut body = match fenced(&text) {
        Some(b) => {
            repairs.push("code fence".into());
            b.to_string()
        }
        None => text.clone(),
    };
    if let Some(a) = body.find('{') {
        let end = body
            .rfind('}')
            .filter(|&e| e > a)
            .map(|e| e + 1)
            .unwrap_or(body.len());
        if a > 0 || end < body.len() {
            repairs.push("prose around the object".into());
        }
        body = body[a..end].to_string();
    }
    if let Ok(v) = serde_json::from_str::<Value>(&body) {
        return Some((v, repairs));
    }
    let mut fixed = body.replace('\'', "\"");
    for (py, js) in [("True", "true"), ("False", "false"), ("None", "null")] {
        fixed = fixed.replace(py, js);
    }
    fixed = strip_trailing_commas(&fixed);
    repairs.push("Python literals / trailing commas".into());
    if let Ok(v) = serde_json::from_str::<Value>(&fixed) {
        return Some((v, repairs));
    }
    let closed = close_truncated(&fixed);
    repairs.push("truncation closed".into());
    serde_json::from_str::<Value>(&closed)
        .ok()
        .map(|v| (v, repairs))
}

/// The note for a VirtualHome goal-interpretation record.
pub fn note_vh_goal(
    reply: &str,
    rec: &InstanceRecord,
    score: impl FnOnce(&Value) -> Option<Counts>,
) -> Option<LenientNote> {
    if rec.verdict == Verdict::Scored {
        return None;
    }
    let (v, repairs) = repair_json(reply)?;
    let c = score(&v)?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would score TP/FP/FN node {}/{}/{}, edge {}/{}/{}, action {}/{}/{} if well-formed",
            c.tp_node,
            c.fp_node,
            c.fn_node,
            c.tp_edge,
            c.fp_edge,
            c.fn_edge,
            c.tp_action,
            c.fp_action,
            c.fn_action
        ),
    })
}

/// The note for a transition-modeling record that was a format error.
pub fn note_transition(reply: &str, rec: &InstanceRecord) -> Option<LenientNote> {
    if rec.verdict != Verdict::FormatError {
        return None;
    }
    let (v, repairs) = repair_json(reply)?;
    let text = v.get("output")?.as_str()?;
    let actions = crate::pddl::actions::extract_actions(text).ok()?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would be scored with {} action definition(s) ({}) if well-formed",
            actions.len(),
            actions
                .iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// The note for a BEHAVIOR goal-interpretation record.
pub fn note_bh_goal(
    reply: &str,
    rec: &InstanceRecord,
    score: impl FnOnce(&Value) -> Option<DemoResult>,
) -> Option<LenientNote> {
    if rec.verdict == Verdict::Scored {
        return None;
    }
    let (v, repairs) = repair_json(&reply.to_lowercase().replace("toggledon", "toggled_on"))?;
    let d = score(&v)?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would score {} of {} goal literals with {} false positives if well-formed",
            d.satisfied.len(),
            d.satisfied.len() + d.unsatisfied.len(),
            d.false_positive.len()
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn repairs_the_usual_damage() {
        let (v, r) =
            repair_json("<think>{not this}</think>Here:\n```json\n{'a': [1, 2,], 'b': True}\n```")
                .unwrap();
        assert_eq!(v, json!({"a": [1, 2], "b": true}));
        assert!(r.iter().any(|x| x.contains("reasoning")));
        let (v, _) = repair_json(r#"{"a": [1, 2"#).unwrap();
        assert_eq!(v, json!({"a": [1, 2]}));
        assert_eq!(strip_trailing_commas("[1,, ]{2 ,\n}"), "[1, ]{2 \n}");
        let mut repairs = Vec::new();
        assert_eq!(
            drop_reasoning("a<think>b</think>c<think>d", &mut repairs),
            "ac"
        );
        assert_eq!(repairs.len(), 2);
    }
}
