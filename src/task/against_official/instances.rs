//! Per-instance comparison with the official per-instance file, field by
//! field, for the pairs where the official evaluator writes one:
//! VirtualHome `error_info.json` (action sequencing: `executable`, `actions`,
//! `error_type`, `error_action`; subgoal decomposition: `success` and the
//! report kind), BEHAVIOR goal interpretation's detailed analysis (the
//! condition counts), and the BEHAVIOR action-sequencing / subgoal logs (error
//! types, execution and goal results; subgoal kind, success, per-subgoal
//! results and runtime error types).

use super::{Disagreement, Scope};
use crate::data::{Env, Pair, Task};
use crate::task::record::{InstanceRecord, MatchStatus, Report, Verdict};
use serde_json::{Value, json};
use std::collections::HashMap;

/// Compares `official` (the parsed per-instance file) with the report's
/// records; returns how many instances were compared. `Err` says why the
/// file does not have the official shape.
pub fn compare(
    pair: Pair,
    official: &Value,
    report: &Report,
    out: &mut Vec<Disagreement>,
) -> Result<usize, String> {
    // The official files keep the last reply per identifier.
    let mut ours: HashMap<&str, &InstanceRecord> = HashMap::new();
    for r in &report.instances {
        ours.insert(r.identifier.as_str(), r);
    }
    let entries: Vec<(String, &Value)> = match official {
        Value::Object(m) => m.iter().map(|(k, v)| (k.clone(), v)).collect(),
        Value::Array(a) => a
            .iter()
            .map(|e| match e["identifier"].as_str() {
                Some(id) => Ok((id.to_string(), e)),
                None => Err("an entry without \"identifier\"".to_string()),
            })
            .collect::<Result<_, _>>()?,
        _ => return Err("neither an object nor a list of entries".into()),
    };
    type Official = fn(&Value) -> Result<Value, String>;
    type Ours = fn(&InstanceRecord) -> Value;
    let (fields, mine): (Official, Ours) = match (pair.env, pair.task) {
        (Env::VirtualHome, Task::ActionSequencing) => (vh_as_official, vh_as_ours),
        (Env::VirtualHome, Task::SubgoalDecomposition) => (sd_official, vh_sd_ours),
        (Env::Behavior, Task::GoalInterpretation) => (bh_gi_official, bh_gi_ours),
        (Env::Behavior, Task::ActionSequencing) => (bh_as_official, bh_as_ours),
        (Env::Behavior, Task::SubgoalDecomposition) => (sd_official, bh_sd_ours),
        _ => return Ok(0),
    };
    let mut seen = std::collections::HashSet::new();
    for (id, entry) in &entries {
        seen.insert(id.as_str());
        let want = fields(entry).map_err(|e| format!("{id}: {e}"))?;
        let Some(rec) = ours.get(id.as_str()) else {
            out.push(Disagreement {
                scope: Scope::Instance,
                at: id.clone(),
                official: want,
                eaiw: Value::Null,
            });
            continue;
        };
        let got = mine(rec);
        for (k, w) in want.as_object().into_iter().flatten() {
            let g = got.get(k).cloned().unwrap_or(Value::Null);
            if normalized(k, &g) != normalized(k, w) {
                out.push(Disagreement {
                    scope: Scope::Instance,
                    at: format!("{id} {k}"),
                    official: w.clone(),
                    eaiw: g,
                });
            }
        }
    }
    // Instances eaiw scored that the official file does not list. VirtualHome
    // action sequencing leaves out the instances whose gold program fails
    // its own goal check, and replies that copy the gold program.
    let mut extra: Vec<&&InstanceRecord> = ours
        .iter()
        .filter(|(id, r)| {
            !seen.contains(*id)
                && r.verdict != Verdict::Excluded
                && r.verdict != Verdict::Crash
                && r.counts["gold_copy"] != Value::Bool(true)
        })
        .map(|(_, r)| r)
        .collect();
    extra.sort_by(|a, b| a.identifier.cmp(&b.identifier));
    for r in extra {
        out.push(Disagreement {
            scope: Scope::Instance,
            at: r.identifier.clone(),
            official: Value::Null,
            eaiw: mine(r),
        });
    }
    Ok(entries.len())
}

/// The official BEHAVIOR subgoal log has `null` instead of the per-subgoal
/// results where none holds: a list without a `true` reads as `null`.
fn normalized<'a>(key: &str, v: &'a Value) -> &'a Value {
    match v.as_array() {
        Some(a) if key == "subgoal_success" && !a.iter().any(|b| b == &Value::Bool(true)) => {
            &Value::Null
        }
        _ => v,
    }
}

fn vh_as_official(e: &Value) -> Result<Value, String> {
    Ok(json!({
        "executable": e.get("executable").ok_or("no \"executable\"")?,
        "actions": e.get("actions").ok_or("no \"actions\"")?,
        "error_type": e.get("error_type").ok_or("no \"error_type\"")?,
        "error_action": e.get("error_action").ok_or("no \"error_action\"")?,
    }))
}

fn vh_as_ours(r: &InstanceRecord) -> Value {
    json!({
        "executable": r.counts["executable"],
        "actions": r.counts["actions"],
        "error_type": r.errors.first(),
        "error_action": r.counts["error_action"],
    })
}

/// The report kind (`Runtime`, `Correct`, …) and runtime error types of an
/// official subgoal `info` string (a Python tuple repr).
fn sd_info(info: &str) -> (String, Vec<String>) {
    let kind = info
        .trim_start_matches("('")
        .split('\'')
        .next()
        .unwrap_or("")
        .to_string();
    let re = regex::Regex::new(r"'error_type': \['([A-Za-z_.]+)'\]").expect("valid regex");
    let types = re.captures_iter(info).map(|c| c[1].to_string()).collect();
    (kind, types)
}

fn sd_official(e: &Value) -> Result<Value, String> {
    let info = e["info"].as_str().ok_or("no \"info\" string")?;
    let (kind, types) = sd_info(info);
    let mut v = json!({"success": e.get("success").ok_or("no \"success\"")?, "kind": kind});
    if let Some(goal) = e.get("goal_info") {
        // BEHAVIOR logs also give the per-subgoal results and the error types.
        v["subgoal_success"] = goal["subgoal_success"].clone();
        v["runtime_error_types"] = json!(types);
    }
    Ok(v)
}

fn vh_sd_ours(r: &InstanceRecord) -> Value {
    json!({"success": r.success, "kind": r.errors.first()})
}

fn bh_sd_ours(r: &InstanceRecord) -> Value {
    let types: Vec<Value> = r
        .trace
        .as_ref()
        .and_then(|t| t["runtime_report"].as_array())
        .into_iter()
        .flatten()
        .flat_map(|e| e["error_type"].as_array().cloned().unwrap_or_default())
        .collect();
    let goals: Vec<bool> = r
        .items
        .iter()
        .map(|i| i.status == MatchStatus::TruePositive)
        .collect();
    json!({
        "success": r.success,
        "kind": r.errors.first(),
        "subgoal_success": goals,
        "runtime_error_types": types,
    })
}

const GI_COUNTS: [&str; 4] = [
    "num_predicted_conditions",
    "num_satisfied_conditions",
    "num_unsatisfied_conditions",
    "num_false_positive_conditions",
];

fn bh_gi_official(e: &Value) -> Result<Value, String> {
    let overall = e.get("overall").ok_or("no \"overall\"")?;
    let mut v = serde_json::Map::new();
    for k in GI_COUNTS {
        v.insert(
            k.into(),
            overall
                .get(k)
                .cloned()
                .ok_or(format!("no \"overall.{k}\""))?,
        );
    }
    Ok(Value::Object(v))
}

fn bh_gi_ours(r: &InstanceRecord) -> Value {
    Value::Object(
        GI_COUNTS
            .iter()
            .map(|k| (k.to_string(), r.counts[*k].clone()))
            .collect(),
    )
}

fn bh_as_official(e: &Value) -> Result<Value, String> {
    let r = e.get("llm_rst").ok_or("no \"llm_rst\"")?;
    let types = r["error_type"]
        .as_object()
        .ok_or("no \"llm_rst.error_type\" object")?;
    let mut errors: Vec<&String> = types
        .iter()
        .filter(|(k, v)| k.as_str() != "execution_success" && !v.is_null())
        .map(|(k, _)| k)
        .collect();
    errors.sort();
    let g = &r["goal_rst"];
    Ok(json!({
        "error_types": errors,
        "execution_success": types.get("execution_success"),
        "all_goal_satisfied_graph": g["all_goal_satisfied_graph"],
        "all_goal_satisfied_ig": g["all_goal_satisfied_ig"],
    }))
}

fn bh_as_ours(r: &InstanceRecord) -> Value {
    let mut errors = r.errors.clone();
    errors.sort();
    json!({
        "error_types": errors,
        "execution_success": r.counts["execution_success"],
        "all_goal_satisfied_graph": r.counts["all_goal_satisfied_graph"],
        "all_goal_satisfied_ig": r.counts["all_goal_satisfied_ig"],
    })
}
