//! BEHAVIOR action sequencing and subgoal decomposition as whole-file
//! reports over the symbolic simulator: each reply is scored by
//! [`bh_action_sequencing`] / [`bh_subgoal`] on its demo's scene and comes back as the shared
//! [`InstanceRecord`] (goal checks as items, the step trace attached) and
//! [`Report`] with the official summary keys.

use super::bh_action_sequencing as bas;
use super::bh_subgoal as bsd;
use super::error::ScoreError;
use super::record::{InstanceRecord, ItemDiff, MatchStatus, Report, Verdict};
use super::{bh_scene, outputs::OutputEntry};
use crate::data::{EaiData, InstanceData, Pair, Task};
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

/// One item per goal of `scene`: met (`met(i)` true) or unmet (`goal_unmet`).
fn goal_items(scene: &Scene, met: impl Fn(usize) -> Option<bool>) -> Vec<ItemDiff> {
    (0..scene.goals.len())
        .map(|i| {
            if met(i).unwrap_or(false) {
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
        .collect()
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
    let items = goal_items(scene, |i| r.goal.graph_subgoals.get(i).copied());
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
            "all_goal_satisfied_graph": r.goal.all_goal_satisfied_graph,
            "symbolic_physical_check": r.goal.satisfied,
        }),
        lenient: None,
        trace: serde_json::to_value(&r.steps).ok(),
    }
}

/// The SD vocabulary of the package.
pub fn sd_vocab(data: &EaiData) -> Result<bsd::SdVocab, ScoreError> {
    Ok(data.package().read_json(
        "behavior_eval/evaluation/subgoal_decomposition/resources/base_vocabulary.json",
    )?)
}

/// Scores a subgoal-decomposition outputs file the official way: every one of
/// the 100 demos, each with the first entry whose identifier contains its
/// activity name (demos without one are `NotParseable`).
pub fn subgoal_decomposition(
    data: &EaiData,
    pair: Pair,
    entries: &[OutputEntry],
    rules: InitRules,
) -> Result<Report, ScoreError> {
    debug_assert_eq!(pair.task, Task::SubgoalDecomposition);
    let set = data.pair(pair)?;
    let vocab = sd_vocab(data)?;
    let mut rows = Vec::new();
    for inst in set.iter() {
        let InstanceData::BehaviorSubgoalDecomposition(sd) = &inst.data else {
            continue;
        };
        let id = inst.id.to_string();
        let scene = bh_scene::scene(data, &id, rules)?;
        let reply = entries
            .iter()
            .find(|e| e.identifier.contains(&inst.task_name))
            .map(|e| e.llm_output.as_deref());
        let r = match reply {
            Some(r) => bsd::score(&scene, &vocab, &id, r),
            None => bsd::score(&scene, &vocab, &id, None),
        };
        rows.push((scene, r, sd));
    }
    let scored: Vec<bsd::Scored> = rows
        .iter()
        .map(|(scene, r, sd)| bsd::Scored {
            result: r,
            scene,
            initial_subgoals: &sd.initial_check.subgoals,
            initial_success: &sd.initial_check.subgoal_success,
        })
        .collect();
    let metrics = bsd::summarize(&vocab, &scored);
    let skipped = entries
        .iter()
        .filter(|e| !set.iter().any(|i| e.identifier.contains(&i.task_name)))
        .map(|e| e.identifier.clone())
        .collect();
    Ok(Report {
        env: pair.env,
        task: pair.task,
        scored: rows.len(),
        skipped,
        metrics,
        instances: rows
            .iter()
            .map(|(scene, r, _)| sd_record(scene, r))
            .collect(),
        official_crash: None,
        diagnostics: json!({
            "simulator": "symbolic (no iGibson)",
            "init_rules": rules,
            "nondeterministic": rows.iter().filter(|(_, r, _)| r.nondeterministic).map(|(_, r, _)| r.identifier.clone()).collect::<Vec<_>>(),
        }),
    })
}

fn sd_record(scene: &Scene, r: &bsd::SdResult) -> InstanceRecord {
    let verdict = match r.kind {
        bsd::Kind::NotParseable => Verdict::FormatError,
        _ => Verdict::Scored,
    };
    let items = goal_items(scene, |i| {
        r.goal_info
            .as_ref()
            .and_then(|g| g.subgoal_success.get(i))
            .copied()
    });
    let mut errors: Vec<String> = vec![format!("{:?}", r.kind)];
    for e in &r.runtime_report {
        for t in &e.error_type {
            if !errors.contains(t) {
                errors.push(t.clone());
            }
        }
    }
    InstanceRecord {
        identifier: r.identifier.clone(),
        success: r.success(),
        verdict,
        errors,
        detail: Some(r.detail.clone()),
        items,
        counts: json!({"executable": r.executable, "nondeterministic": r.nondeterministic}),
        lenient: None,
        trace: serde_json::to_value(
            json!({"actions": r.actions, "runtime_report": r.runtime_report}),
        )
        .ok(),
    }
}
