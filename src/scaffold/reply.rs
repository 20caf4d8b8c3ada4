//! The model's scaffold reply: a JSON object with `corrected_domain`,
//! `corrected_problem` (PDDL texts) and `action_plan` (a list of steps such
//! as `"(navigate_to sink_n_01_1)"`, also accepted as lists of words or one
//! string with a step per line). Read strictly first, then with the lenient
//! JSON chain of post-processing (`postprocess::lenient_json`: reasoning
//! stripped, fences, Python literals, trailing commas, a truncation closed),
//! whose repairs the result lists. Unlike `task::lenient`'s diagnostic note,
//! this reading is scored: it is what a scaffold run finishes from.

use serde::Serialize;
use serde_json::Value;

#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Reply {
    pub corrected_domain: Option<String>,
    pub corrected_problem: Option<String>,
    pub action_plan: Vec<String>,
    /// What the lenient reader had to fix, and fields that were missing.
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize)]
pub enum ReplyError {
    #[error(
        "the reply holds no JSON object, even after repairs (expected {{\"corrected_domain\": …, \"corrected_problem\": …, \"action_plan\": […]}})"
    )]
    NotJson,
    #[error(
        "the reply's JSON is a {0}, not an object with corrected_domain, corrected_problem and action_plan"
    )]
    NotObject(&'static str),
    #[error("{0}")]
    TooLarge(String),
}

fn strict(text: &str) -> Option<Value> {
    let (a, b) = (text.find('{')?, text.rfind('}')?);
    serde_json::from_str(text.get(a..=b)?).ok()
}

fn step_text(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.trim().to_string()),
        Value::Array(words) => {
            let w: Vec<String> = words
                .iter()
                .map(|x| {
                    x.as_str()
                        .map(str::to_string)
                        .unwrap_or_else(|| x.to_string())
                })
                .collect();
            Some(format!("({})", w.join(" ")))
        }
        _ => None,
    }
}

pub fn parse_reply(text: &str) -> Result<Reply, ReplyError> {
    if let Some(why) = crate::task::limits::reply_too_large(text) {
        return Err(ReplyError::TooLarge(why));
    }
    let mut notes = Vec::new();
    let value = match strict(text) {
        Some(v) => v,
        None => {
            let (v, repairs) =
                crate::postprocess::lenient_json::repair(text).ok_or(ReplyError::NotJson)?;
            notes.extend(repairs);
            v
        }
    };
    let Value::Object(obj) = value else {
        return Err(ReplyError::NotObject(match value {
            Value::Array(_) => "list",
            Value::String(_) => "string",
            _ => "scalar",
        }));
    };
    let text_field = |k: &str, notes: &mut Vec<String>| match obj.get(k) {
        Some(Value::String(s)) if !s.trim().is_empty() => Some(s.clone()),
        Some(_) => {
            notes.push(format!(
                "`{k}` is not a non-empty string; the draft is used"
            ));
            None
        }
        None => {
            notes.push(format!("no `{k}`; the draft is used"));
            None
        }
    };
    let corrected_domain = text_field("corrected_domain", &mut notes);
    let corrected_problem = text_field("corrected_problem", &mut notes);
    let action_plan = match obj.get("action_plan") {
        Some(Value::Array(steps)) => steps
            .iter()
            .filter_map(step_text)
            .filter(|s| !s.is_empty())
            .collect(),
        Some(Value::String(s)) => s
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(str::to_string)
            .collect(),
        _ => {
            notes.push("no `action_plan` list".into());
            Vec::new()
        }
    };
    Ok(Reply {
        corrected_domain,
        corrected_problem,
        action_plan,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_lenient_and_missing_parts() {
        let r = parse_reply(
            "Here:\n```json\n{\"corrected_domain\": \"(define (domain d))\", \"corrected_problem\": \"\", \"action_plan\": [\"(walk tv_1)\", [\"grab\", \"cup_2\"]]}\n```",
        )
        .unwrap();
        assert_eq!(r.corrected_domain.as_deref(), Some("(define (domain d))"));
        assert_eq!(r.corrected_problem, None);
        assert_eq!(r.action_plan, vec!["(walk tv_1)", "(grab cup_2)"]);
        assert_eq!(
            r.notes,
            vec!["`corrected_problem` is not a non-empty string; the draft is used"]
        );
        let r = parse_reply("{'action_plan': '(walk tv_1)\\n(sit sofa_3)',}").unwrap();
        assert_eq!(r.action_plan, vec!["(walk tv_1)", "(sit sofa_3)"]);
        assert!(!r.notes.is_empty());
        assert_eq!(parse_reply("no json here"), Err(ReplyError::NotJson));
    }
}
