//! BEHAVIOR goal interpretation: the official parse and scorer
//! (`behavior_eval/evaluation/goal_interpretation/scripts/evaluate_results.py`).
//!
//! Parse: lower-case everything, `'`→`"`, `toggledon`→`toggled_on`, take the
//! first brace-free `{...}` and `json.loads` it; on failure the prediction is
//! empty. All values of the object are concatenated (key names are ignored).
//! Per top-level goal the option with the most predicted literals is chosen
//! (first maximum); P/R/F1 are micro over demos, overall and split into state
//! (node) and relation (edge) goals, with grammar-error rates.

use super::record::{InstanceRecord, ItemDiff, MatchStatus, Verdict};
use crate::data::bddl::UNARY_STATES;
use crate::data::{BhGoals, Literal};
use crate::py::PyNum;
use crate::py::dynamic::{self, Raise};
use crate::py::py_eq;
use serde_json::{Value, json};

/// The node states: bddl's unary states but `burnt`, in their order.
const NODE_STATES: &[&str] = UNARY_STATES.split_at(8).0;
/// The edge states (goal interpretation's own list: sorted, with `touching`).
const EDGE_STATES: [&str; 6] = ["inside", "nextto", "onfloor", "ontop", "touching", "under"];

/// The official parse: the prediction and, on failure, the official message.
pub fn official_parse(reply: &str) -> (Value, Option<String>) {
    let empty = json!({"node goals": [], "edge goals": []});
    if let Some(why) = super::limits::reply_too_large(reply) {
        return (empty, Some(why));
    }
    let s = reply
        .to_lowercase()
        .replace('\'', "\"")
        .replace("toggledon", "toggled_on");
    match first_brace_free_object(&s) {
        None => (
            empty,
            Some("did not produce valid JSON-like content. This example will have score 0.".into()),
        ),
        Some(obj) => match serde_json::from_str(obj) {
            Ok(v) => (v, None),
            Err(_) => (
                empty,
                Some("produced valid JSON-like content but did not follow the designated format. This example will have score 0.".into()),
            ),
        },
    }
}

/// `re.search(r"{[^{}]*}", s)`.
pub fn first_brace_free_object(s: &str) -> Option<&str> {
    let mut open = None;
    for (i, c) in s.char_indices() {
        match c {
            '{' => open = Some(i),
            '}' => {
                if let Some(o) = open {
                    return Some(&s[o..=i]);
                }
            }
            _ => {}
        }
    }
    None
}

fn literal_value(l: &Literal) -> Value {
    let mut inner = vec![Value::String(l.predicate.clone())];
    inner.extend(l.args.iter().cloned().map(Value::String));
    if l.negated {
        json!(["not", inner])
    } else {
        Value::Array(inner)
    }
}

/// The per-demo lists the official scorer builds.
#[derive(Debug, Clone, Default)]
pub struct DemoResult {
    pub satisfied: Vec<Value>,
    pub unsatisfied: Vec<Value>,
    pub false_positive: Vec<Value>,
    pub predicted: Vec<Value>,
    pub object_hallucinations: usize,
}

fn first(c: &Value) -> Result<Value, Raise> {
    dynamic::index(c, 0)
}

fn is_not(c: &Value) -> Result<bool, Raise> {
    Ok(first(c)? == "not")
}

fn is_state_condition(state: &str, c: &Value) -> Result<bool, Raise> {
    if is_not(c)? {
        Ok(dynamic::index(&dynamic::index(c, 1)?, 0)? == state)
    } else {
        Ok(first(c)? == state)
    }
}

fn kind_condition(states: &[&str], arity: usize, c: &Value) -> Result<bool, Raise> {
    let tried: Result<bool, Raise> = (|| {
        for s in states {
            if is_state_condition(s, c)? {
                return Ok(true);
            }
        }
        Ok(false)
    })();
    match tried {
        Ok(b) => Ok(b),
        Err(_) => {
            if is_not(c)? {
                Ok(dynamic::len(&dynamic::index(c, 1)?)? == arity)
            } else {
                Ok(dynamic::len(c)? == arity)
            }
        }
    }
}

fn is_node(c: &Value) -> Result<bool, Raise> {
    kind_condition(NODE_STATES, 2, c)
}

fn is_edge(c: &Value) -> Result<bool, Raise> {
    kind_condition(&EDGE_STATES, 3, c)
}

fn correct_length(c: &Value) -> Result<bool, Raise> {
    let n = if is_not(c)? {
        dynamic::len(&dynamic::index(c, 1)?)?
    } else {
        dynamic::len(c)?
    };
    Ok(n == 2 || n == 3)
}

fn valid_state(c: &Value) -> Result<bool, Raise> {
    for s in NODE_STATES.iter().chain(EDGE_STATES.iter()) {
        if is_state_condition(s, c)? {
            return Ok(true);
        }
    }
    Ok(false)
}

fn valid_objects(c: &Value, legal: &[Value]) -> Result<bool, Raise> {
    let body = if is_not(c)? {
        dynamic::index(c, 1)?
    } else {
        c.clone()
    };
    let n = dynamic::len(&body)?;
    let used: Vec<Value> = match n {
        2 => vec![dynamic::index(&body, 1)?],
        3 => vec![dynamic::index(&body, 1)?, dynamic::index(&body, 2)?],
        _ => Vec::new(),
    };
    Ok(used.iter().all(|o| legal.iter().any(|l| py_eq(l, o))))
}

/// Scores one demo's parsed prediction (`evaluate_goals` + `per_demo_error_analysis`).
pub fn evaluate(gold: &BhGoals, prediction: &Value) -> Result<(DemoResult, Vec<ItemDiff>), Raise> {
    let Value::Object(map) = prediction else {
        return Err("AttributeError: the parsed reply is not a dict ('.values')".into());
    };
    let mut predicted = Vec::new();
    for v in map.values() {
        predicted.extend(dynamic::iterate(v)?);
    }
    let contains = |c: &Value| predicted.iter().any(|p| py_eq(p, c));
    let mut r = DemoResult::default();
    for options in &gold.goal_options {
        let options: Vec<Vec<Value>> = options
            .iter()
            .map(|o| o.iter().map(literal_value).collect())
            .collect();
        let chosen = if options.len() == 1 {
            &options[0]
        } else {
            let counts: Vec<usize> = options
                .iter()
                .map(|o| o.iter().filter(|c| contains(c)).count())
                .collect();
            let max = counts.iter().copied().max().unwrap_or(0);
            &options[counts.iter().position(|&n| n == max).unwrap_or(0)]
        };
        for c in chosen {
            if contains(c) {
                r.satisfied.push(c.clone());
            } else {
                r.unsatisfied.push(c.clone());
            }
        }
    }
    r.false_positive = predicted
        .iter()
        .filter(|p| !r.satisfied.iter().any(|s| py_eq(s, p)))
        .cloned()
        .collect();
    let legal: Vec<Value> = gold
        .objects
        .iter()
        .map(|o| Value::String(o.name.clone()))
        .collect();
    let mut items = Vec::new();
    for c in &predicted {
        let length = correct_length(c)?;
        let state = valid_state(c)?;
        let objects = valid_objects(c, &legal)?;
        if !objects {
            r.object_hallucinations += 1;
        }
        let status = if r.satisfied.iter().any(|s| py_eq(s, c)) {
            MatchStatus::TruePositive
        } else {
            MatchStatus::FalsePositive
        };
        let category = if !length {
            Some("format_error")
        } else if !state {
            Some("state_hallucination")
        } else if !objects {
            Some("object_hallucination")
        } else if status == MatchStatus::FalsePositive {
            Some("false_positive")
        } else {
            None
        };
        items.push(ItemDiff::new(kind_of(c)?, c.to_string(), status, category));
    }
    for c in &r.unsatisfied {
        items.push(ItemDiff::new(
            kind_of(c)?,
            c.to_string(),
            MatchStatus::FalseNegative,
            Some("missing"),
        ));
    }
    r.predicted = predicted;
    Ok((r, items))
}

fn kind_of(c: &Value) -> Result<&'static str, Raise> {
    Ok(if is_node(c)? {
        "state"
    } else if is_edge(c)? {
        "relation"
    } else {
        "other"
    })
}

/// Scores one reply into a record (and the demo lists for aggregation).
pub fn score(
    identifier: &str,
    gold: &BhGoals,
    reply: &str,
) -> (InstanceRecord, Option<DemoResult>) {
    let (parsed, error) = official_parse(reply);
    let verdict = if error.is_some() {
        Verdict::FormatError
    } else {
        Verdict::Scored
    };
    match evaluate(gold, &parsed) {
        Ok((r, items)) => {
            let mut errors = InstanceRecord::collect_errors(&items);
            if verdict == Verdict::FormatError {
                errors.insert(0, "format_error".into());
            }
            let rec = InstanceRecord {
                identifier: identifier.to_string(),
                success: verdict == Verdict::Scored
                    && r.unsatisfied.is_empty()
                    && r.false_positive.is_empty(),
                verdict,
                errors,
                detail: error,
                items,
                counts: json!({
                    "num_satisfied_conditions": r.satisfied.len(),
                    "num_unsatisfied_conditions": r.unsatisfied.len(),
                    "num_false_positive_conditions": r.false_positive.len(),
                    "num_predicted_conditions": r.predicted.len(),
                    "object_hallucination_num": r.object_hallucinations,
                }),
                lenient: None,
                trace: None,
            };
            (rec, Some(r))
        }
        Err(raise) => (
            InstanceRecord {
                identifier: identifier.to_string(),
                success: false,
                verdict: Verdict::Crash,
                errors: vec!["crash".into()],
                detail: Some(raise),
                items: Vec::new(),
                counts: Value::Null,
                lenient: None,
                trace: None,
            },
            None,
        ),
    }
}

fn confusion(tp: usize, fp: usize, fn_: usize) -> Value {
    let (p, r, f) = super::metrics::prf_int_zero(tp as i64, fp as i64, fn_ as i64);
    json!({"precision": p, "recall": r, "f1_score": f})
}

fn rate(n: usize, d: usize) -> PyNum {
    PyNum::ratio_or_int_zero(n as f64, d as f64)
}

/// `dataset_error_analysis` over the demos' lists: the official summary file.
pub fn summary(demos: &[&DemoResult]) -> Result<Value, Raise> {
    let cat = |f: fn(&DemoResult) -> &Vec<Value>| -> Vec<Value> {
        demos.iter().flat_map(|d| f(d).iter().cloned()).collect()
    };
    let (sat, unsat, fp, pred) = (
        cat(|d| &d.satisfied),
        cat(|d| &d.unsatisfied),
        cat(|d| &d.false_positive),
        cat(|d| &d.predicted),
    );
    let object_hall: usize = demos.iter().map(|d| d.object_hallucinations).sum();
    let (mut valid, mut format, mut state_hall) = (0, 0, 0);
    for c in &pred {
        let state = valid_state(c)?;
        let length = correct_length(c)?;
        valid += (state && length) as usize;
        format += (!length) as usize;
        state_hall += (!state) as usize;
    }
    let filter = |v: &[Value], f: fn(&Value) -> Result<bool, Raise>| -> Result<usize, Raise> {
        let mut n = 0;
        for c in v {
            n += f(c)? as usize;
        }
        Ok(n)
    };
    let part = |f: fn(&Value) -> Result<bool, Raise>, name: &str| -> Result<Value, Raise> {
        let (p, s, u, x) = (
            filter(&pred, f)?,
            filter(&sat, f)?,
            filter(&unsat, f)?,
            filter(&fp, f)?,
        );
        let mut m = serde_json::Map::new();
        m.insert("num_predicted_conditions".into(), json!(p));
        m.insert("num_GT_conditions".into(), json!(s + u));
        m.insert("num_satisfied_conditions".into(), json!(s));
        m.insert("num_unsatisfied_conditions".into(), json!(u));
        m.insert("num_false_positive_conditions".into(), json!(x));
        m.insert(format!("{name}_confusion_metrics"), confusion(s, x, u));
        Ok(Value::Object(m))
    };
    let n = pred.len();
    Ok(json!({
        "overall": {
            "num_predicted_conditions": n,
            "num_GT_conditions": sat.len() + unsat.len(),
            "num_satisfied_conditions": sat.len(),
            "num_unsatisfied_conditions": unsat.len(),
            "num_false_positive_conditions": fp.len(),
            "overall_confusion_metrics": confusion(sat.len(), fp.len(), unsat.len()),
        },
        "state_goal": part(is_node, "state_goal")?,
        "relation_goal": part(is_edge, "relation_goal")?,
        "grammatical_errors": {
            "grammatically_valid_num": valid,
            "grammatically_valid_rate": rate(valid, n),
            "format_error_num": format,
            "format_error_rate": rate(format, n),
            "state_hallucination_num": state_hall,
            "state_hallucination_rate": rate(state_hall, n),
            "object_hallucination_num": object_hall,
            "object_hallucination_rate": rate(object_hall, n),
        },
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_brace_free_object_takes_the_innermost() {
        assert_eq!(
            first_brace_free_object(r#"x {"a": {"b": 1}} y"#),
            Some(r#"{"b": 1}"#)
        );
        assert_eq!(first_brace_free_object("no braces"), None);
        assert_eq!(first_brace_free_object("} {a} {b}"), Some("{a}"));
    }

    #[test]
    fn parse_lowercases_and_maps_toggledon() {
        let (v, err) = official_parse("{'Node goals': [['ToggledOn', 'stove.n.01_1']]}");
        assert!(err.is_none());
        assert_eq!(v, json!({"node goals": [["toggled_on", "stove.n.01_1"]]}));
    }
}
