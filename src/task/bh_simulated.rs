//! BEHAVIOR action sequencing (and, later, subgoal decomposition) as
//! whole-file reports over the symbolic simulator: each reply is scored by
//! [`bh_action_sequencing`] on its demo's scene and comes back as the shared
//! [`InstanceRecord`] (goal checks as items, the step trace attached) and
//! [`Report`] with the official summary keys.

use super::bh_action_sequencing as bas;
use super::record::{InstanceRecord, ItemDiff, MatchStatus, Report, Verdict};
use super::scorer::ScoreError;
use super::{bh_scene, outputs::OutputEntry};
use crate::data::{EaiData, Pair, Task};
use crate::sim::behavior::{InitRules, Scene};
use serde_json::json;
use std::collections::HashMap;

/// Scores an action-sequencing outputs file: every entry, duplicates too, as
/// the official evaluator does.
pub fn action_sequencing(
    data: &EaiData,
    pair: Pair,
    entries: &[OutputEntry],
    rules: InitRules,
) -> Result<Report, ScoreError> {
    debug_assert_eq!(pair.task, Task::ActionSequencing);
    let set = data.pair(pair)?;
    let mut scenes: HashMap<String, Scene> = HashMap::new();
    let (mut results, mut records, mut skipped) = (Vec::new(), Vec::new(), Vec::new());
    let mut crash = None;
    for e in entries {
        let Some(inst) = set.get(&e.identifier) else {
            crash.get_or_insert(format!(
                "{}: unknown demo; the official worker raises building its environment and the entries after it are not scored",
                e.identifier
            ));
            skipped.push(e.identifier.clone());
            continue;
        };
        let key = inst.id.to_string();
        if !scenes.contains_key(&key) {
            scenes.insert(key.clone(), bh_scene::scene(data, &key, rules)?);
        }
        let r = bas::score(&scenes[&key], &e.identifier, e.llm_output.as_deref());
        if let Some(c) = &r.crash {
            crash.get_or_insert(format!("{}: {c}", e.identifier));
        }
        records.push(record(&scenes[&key], &r));
        results.push(r);
    }
    let kept: Vec<&bas::AsResult> = results.iter().filter(|r| r.crash.is_none()).collect();
    Ok(Report {
        env: pair.env,
        task: pair.task,
        scored: kept.len(),
        skipped,
        metrics: bas::summarize(&kept),
        instances: records,
        official_crash: crash,
        diagnostics: json!({
            "simulator": "symbolic (no iGibson): state_goal, relation_goal and total_goal evaluate the BDDL goal on the final symbolic state",
            "init_rules": rules,
        }),
    })
}

/// A goal as the prompt's target line (iGibson names).
fn goal_text(scene: &Scene, i: usize) -> String {
    scene.goals[i]
        .terms
        .iter()
        .map(|t| scene.ig(t).unwrap_or(t))
        .collect::<Vec<_>>()
        .join(" ")
}

fn record(scene: &Scene, r: &bas::AsResult) -> InstanceRecord {
    let format = r.format_error();
    let verdict = if r.crash.is_some() {
        Verdict::Crash
    } else if format.is_some() {
        Verdict::FormatError
    } else {
        Verdict::Scored
    };
    let items = (0..scene.goals.len())
        .map(|i| {
            let met = r.goal.graph_subgoals.get(i).copied().unwrap_or(false);
            if met {
                ItemDiff::new("goal", goal_text(scene, i), MatchStatus::TruePositive, None)
            } else {
                ItemDiff::new(
                    "goal",
                    goal_text(scene, i),
                    MatchStatus::FalseNegative,
                    Some("goal_unmet"),
                )
            }
        })
        .collect();
    let errors = r
        .error_type
        .iter()
        .filter(|(k, v)| k.as_str() != "execution_success" && !v.is_null())
        .map(|(k, _)| k.clone())
        .collect();
    InstanceRecord {
        identifier: r.identifier.clone(),
        success: r.goal.all_goal_satisfied_graph == Some(true),
        verdict,
        errors,
        detail: format.or_else(|| r.crash.clone()),
        items,
        counts: json!({
            "execution_success": r.error_type.get("execution_success"),
            "executed_steps": r.steps.len(),
            "parsed_actions": r.parsed_actions,
            "all_goal_satisfied_ig": r.goal.all_goal_satisfied_ig,
            "symbolic_physical_check": r.goal.satisfied,
        }),
        lenient: None,
        trace: serde_json::to_value(&r.steps).ok(),
    }
}
