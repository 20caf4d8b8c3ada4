//! VirtualHome action sequencing and subgoal decomposition as whole-file
//! reports: each reply goes through the simulator-based scorers
//! ([`vh_action_sequencing`], [`vh_subgoal`]) and comes back as the shared
//! [`InstanceRecord`] (goal checks as items, the step trace attached) and
//! [`Report`] with the official summary keys.

use super::error::ScoreError;
use super::record::{InstanceRecord, ItemDiff, MatchStatus, Report, Verdict};
use super::vh_scene_cache::{self as scene_cache, ScoringScene};
use super::{outputs::OutputEntry, vh_action_sequencing as vas, vh_subgoal as vsg};
use crate::data::{EaiData, Pair, Task};
use serde_json::{Value, json};

fn scene_err(id: &str, e: impl std::fmt::Display) -> ScoreError {
    ScoreError::Scene(id.to_string(), e.to_string())
}

/// The scoring scene of a script from the derived scene cache.
fn cached_scene(data: &EaiData, file_id: &str) -> Result<ScoringScene, ScoreError> {
    scene_cache::load(data, file_id).map_err(|e| match e {
        scene_cache::LoadError::Data(d) => ScoreError::Data(d),
        scene_cache::LoadError::Scene(id, err) => scene_err(&id, err),
    })
}

/// The script files an outputs file's VirtualHome entries need (for
/// [`scene_cache::prefetch`] before scoring).
pub fn scene_files(
    data: &EaiData,
    pair: Pair,
    entries: &[OutputEntry],
) -> Result<Vec<String>, ScoreError> {
    let set = data.pair(pair)?;
    Ok(entries
        .iter()
        .filter_map(|e| set.get(&e.identifier))
        .filter_map(|i| i.data.vh_script().map(|s| s.file_id.clone()))
        .collect())
}

/// A goal check as a diff item: met goals are true positives, unmet ones false negatives.
fn goal_item(kind: &str, item: String, met: bool) -> ItemDiff {
    if met {
        ItemDiff::new(kind, item, MatchStatus::TruePositive, None)
    } else {
        ItemDiff::new(kind, item, MatchStatus::FalseNegative, Some("goal_unmet"))
    }
}

/// Scores an action-sequencing outputs file (every entry, duplicates too, as officially).
pub fn action_sequencing(
    data: &EaiData,
    pair: Pair,
    entries: &[OutputEntry],
) -> Result<Report, ScoreError> {
    debug_assert_eq!(pair.task, Task::ActionSequencing);
    let set = data.pair(pair)?;
    // Each reply is scored (a scene loaded and simulated) on every core;
    // what is skipped and the first crash are decided in order.
    let scored = crate::par::map(entries, |e| {
        let (Some(inst), Some(reply)) = (set.get(&e.identifier), e.llm_output.as_deref()) else {
            return Ok(None);
        };
        let file_id = &inst.data.vh_script().expect("VirtualHome instance").file_id;
        let scene = cached_scene(data, file_id)?;
        let prepared = vas::AsInstance::from_scoring(inst, &scene)
            .map_err(|err| scene_err(&inst.id.to_string(), err))?;
        Ok::<_, ScoreError>(Some(vas::score(&prepared, reply)))
    });
    let (mut results, mut records, mut skipped) = (Vec::new(), Vec::new(), Vec::new());
    let mut crash = None;
    for (e, r) in entries.iter().zip(scored) {
        let Some(r) = r? else {
            let why = match set.get(&e.identifier) {
                None => (e.identifier.starts_with("scene_1_")
                    || !e.identifier.starts_with("scene_"))
                .then(|| {
                    format!(
                        "{}: unknown identifier; the official evaluator raises KeyError (id2task)",
                        e.identifier
                    )
                }),
                Some(_) => Some(format!("{}: llm_output is not a string", e.identifier)),
            };
            if let Some(why) = why {
                crash.get_or_insert(why);
            }
            skipped.push(e.identifier.clone());
            continue;
        };
        if let Some(c) = &r.official_crash {
            crash.get_or_insert(format!("{}: {c}", e.identifier));
        }
        records.push(as_record(&e.identifier, &r));
        results.push(r);
    }
    let metrics = vas::summarize(&results);
    Ok(Report {
        env: pair.env,
        task: pair.task,
        scored: results.iter().filter(|r| r.scored()).count(),
        skipped,
        metrics: metrics.to_official_json(),
        instances: records,
        official_crash: crash,
        diagnostics: json!({"zero_denominators": metrics.zero_denominators}),
    })
}

/// The goal checks of a simulated instance as diff items.
fn goal_items(checks: &vas::GoalChecks) -> Vec<ItemDiff> {
    let nodes = checks.nodes.iter().map(|g| {
        let item = format!("{}.{} is {}", g.goal.class_name, g.goal.id, g.goal.state);
        goal_item("node goal", item, g.met)
    });
    let edges = checks.edges.iter().map(|g| {
        let e = &g.goal;
        let item = format!("{} {} {}", e.from_id, e.relation_type, e.to_id);
        goal_item("edge goal", item, g.met)
    });
    let actions = checks
        .actions
        .iter()
        .map(|g| goal_item("action goal", g.goal.clone(), g.met));
    nodes.chain(edges).chain(actions).collect()
}

fn as_record(identifier: &str, r: &vas::InstanceResult) -> InstanceRecord {
    let verdict = match r.verdict {
        vas::Verdict::Excluded => Verdict::Excluded,
        vas::Verdict::ParsingError => Verdict::FormatError,
        _ => Verdict::Scored,
    };
    InstanceRecord {
        identifier: identifier.to_string(),
        success: r.goals.all_success,
        verdict,
        errors: r.error_type.iter().cloned().collect(),
        detail: r.error_action.clone().or_else(|| r.official_crash.clone()),
        items: goal_items(&r.goals.checks),
        counts: json!({
            "executable": r.executable,
            "node_matched": r.goals.node_matched,
            "edge_matched": r.goals.edge_matched,
            "action_matched": r.goals.action_matched,
            "first_failure": r.first_failure,
            "error_action": r.error_action,
            "actions": r.actions,
            "gold_copy": r.verdict == vas::Verdict::GoldCopy,
        }),
        lenient: None,
        trace: serde_json::to_value(&r.steps).ok(),
    }
}

/// Scores a subgoal-decomposition outputs file (a later duplicate replaces an
/// earlier one, as officially).
pub fn subgoal_decomposition(
    data: &EaiData,
    pair: Pair,
    entries: &[OutputEntry],
) -> Result<Report, ScoreError> {
    debug_assert_eq!(pair.task, Task::SubgoalDecomposition);
    let set = data.pair(pair)?;
    let vocab = vsg::SgVocab::load(data)?;
    let scored = crate::par::map(entries, |e| {
        let (Some(inst), Some(reply)) = (set.get(&e.identifier), e.llm_output.as_deref()) else {
            return Ok(None);
        };
        let file_id = &inst.data.vh_script().expect("VirtualHome instance").file_id;
        let scene = cached_scene(data, file_id)?;
        let sg = vsg::SgInstance::from_scoring(inst, &scene)
            .map_err(|err| scene_err(&e.identifier, err))?;
        Ok::<_, ScoreError>(Some(vsg::score(&sg, &vocab, reply)))
    });
    let (mut results, mut records, mut skipped) = (Vec::new(), Vec::new(), Vec::new());
    let mut crash = None;
    for (e, r) in entries.iter().zip(scored) {
        let Some(r) = r? else {
            if set.get(&e.identifier).is_some() {
                crash.get_or_insert(format!(
                    "{}: llm_output is not a string (the official code scores it NotParseable)",
                    e.identifier
                ));
            }
            skipped.push(e.identifier.clone());
            continue;
        };
        records.push(sg_record(&e.identifier, &r));
        results.push(r);
    }
    let metrics = nest(vsg::summarize(&results));
    let scored = results
        .iter()
        .map(|r| r.id.as_str())
        .collect::<std::collections::HashSet<_>>()
        .len();
    Ok(Report {
        env: pair.env,
        task: pair.task,
        scored,
        skipped,
        metrics,
        instances: records,
        official_crash: crash,
        diagnostics: json!({"nondeterministic": results.iter().filter(|r| r.nondeterministic).map(|r| r.id.clone()).collect::<Vec<_>>()}),
    })
}

fn sg_record(identifier: &str, r: &vsg::SgResult) -> InstanceRecord {
    let mut errors: Vec<String> = vec![format!("{:?}", r.category)];
    for e in &r.errors {
        if !errors.contains(&e.error_type) {
            errors.push(e.error_type.clone());
        }
    }
    InstanceRecord {
        identifier: identifier.to_string(),
        success: r.category == vsg::SgCategory::Correct,
        verdict: if r.category == vsg::SgCategory::NotParseable {
            Verdict::FormatError
        } else {
            Verdict::Scored
        },
        errors,
        detail: (!r.message.is_empty()).then(|| r.message.clone()),
        items: goal_items(&r.goal_checks),
        counts: json!(r.goals),
        lenient: None,
        trace: serde_json::to_value(&r.steps).ok(),
    }
}

/// `[("a.b", 1.0), ("a.c", 2.0)]` → `{"a": {"b": 1.0, "c": 2.0}}`: the dotted
/// keys of the subgoal summary back into the official summary's nesting.
fn nest(pairs: Vec<(String, f64)>) -> Value {
    let mut root = serde_json::Map::new();
    for (key, v) in pairs {
        let mut parts: Vec<&str> = key.split('.').collect();
        let leaf = parts.pop().unwrap_or_default();
        let mut node = &mut root;
        for p in parts {
            node = node
                .entry(p)
                .or_insert_with(|| Value::Object(serde_json::Map::new()))
                .as_object_mut()
                .expect("a dotted prefix is never also a leaf");
        }
        node.insert(leaf.to_string(), json!(v));
    }
    Value::Object(root)
}

#[cfg(test)]
mod tests {
    #[test]
    fn dotted_keys_nest_in_order() {
        let v = super::nest(vec![
            ("a.b".into(), 1.0),
            ("c".into(), 3.0),
            ("a.d.e".into(), 2.0),
        ]);
        assert_eq!(v.to_string(), r#"{"a":{"b":1.0,"d":{"e":2.0}},"c":3.0}"#);
    }
}
