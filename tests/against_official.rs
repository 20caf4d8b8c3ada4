//! `eaiw eval --against-official DIR`, the real binary on one corpus variant
//! of each of the 8 pairs against the official evaluator's own output folder
//! in `../shared/parity`: exit 0 and the compared counts; and a doctored copy
//! of an official folder (one metric, one instance changed): exit 1 naming both.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// `../shared/parity/<rel>` (missing: a failure in strict mode).
fn parity(rel: &str) -> Option<PathBuf> {
    common::require_shared(&format!("parity/{rel}"))
}

/// Runs `eaiw eval --against-official` (JSON), without a planner.
fn against(env: &str, task: &str, outputs: &Path, dir: &Path) -> (i32, Value, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_eaiw"));
    cmd.args(["eval", "--env", env, "--task", task, "--json", "--outputs"])
        .arg(outputs)
        .arg("--against-official")
        .arg(dir);
    if task == "transition_modeling" {
        // A planner may be installed in the cache; these tests compare without one.
        cmd.arg("--no-planner");
    }
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (out.status.code().unwrap_or(-1), json, stderr)
}

fn assert_agrees(
    env: &str,
    task: &str,
    outputs: &Path,
    dir: &Path,
    metrics: u64,
    instances: u64,
) -> Value {
    let (code, c, stderr) = against(env, task, outputs, dir);
    assert_eq!(code, 0, "{env}/{task}: {stderr}\n{c:#}");
    assert_eq!(c["disagreements"], serde_json::json!([]));
    assert_eq!(c["metrics_compared"], metrics, "{c:#}");
    assert_eq!(c["instances_compared"], instances, "{c:#}");
    c
}

fn vh(task: &str, variant: &str) -> Option<(PathBuf, PathBuf)> {
    let v = parity(&format!("virtualhome/{task}/{variant}"))?;
    Some((
        v.join(format!("input/virtualhome/{task}/{variant}_outputs.json")),
        v.join("output"),
    ))
}

#[test]
fn virtualhome_action_sequencing_agrees_per_instance() {
    let Some((outputs, dir)) = vh("action_sequencing", "missing_step") else {
        return;
    };
    // 43 replies, 5 of them on instances whose gold program fails its own check.
    assert_agrees("virtualhome", "action_sequencing", &outputs, &dir, 13, 38);
}

#[test]
fn virtualhome_subgoal_decomposition_agrees_per_instance() {
    let Some((outputs, dir)) = vh("subgoal_decomposition", "gt_goals") else {
        return;
    };
    assert_agrees(
        "virtualhome",
        "subgoal_decomposition",
        &outputs,
        &dir,
        13,
        25,
    );
}

#[test]
fn virtualhome_goal_interpretation_agrees_on_the_summary() {
    let Some((outputs, dir)) = vh("goal_interpretation", "missing_half") else {
        return;
    };
    let c = assert_agrees("virtualhome", "goal_interpretation", &outputs, &dir, 12, 0);
    assert!(
        c["notes"][0]
            .as_str()
            .unwrap()
            .contains("per-instance results not compared")
    );
}

/// Without a planner: every metric but `planner_success_rate`, and a note saying so.
#[test]
fn virtualhome_transition_modeling_agrees_without_the_planner() {
    let Some((outputs, dir)) = vh("transition_modeling", "missing_predicates") else {
        return;
    };
    // 24 numbers in the official summary, 6 of them planner success rates.
    let c = assert_agrees("virtualhome", "transition_modeling", &outputs, &dir, 18, 0);
    let notes = c["notes"].to_string();
    assert!(
        notes.contains("planner_success_rate not compared"),
        "{notes}"
    );
}

/// `../shared/parity/behavior/<task>/<variant>`: (outputs file, official folder).
fn bh(task: &str, variant: &str, outputs: &str, official: &str) -> Option<(PathBuf, PathBuf)> {
    let v = parity(&format!("behavior/{task}/{variant}"))?;
    Some((v.join(outputs), v.join(official)))
}

#[test]
fn behavior_goal_interpretation_agrees_per_demo() {
    let Some((outputs, dir)) = bh(
        "goal_interpretation",
        "missing_predicates",
        "responses/behavior/goal_interpretation/missing_predicates_outputs.json",
        "official_output",
    ) else {
        return;
    };
    assert_agrees("behavior", "goal_interpretation", &outputs, &dir, 32, 100);
}

#[test]
fn behavior_action_sequencing_agrees_per_demo() {
    let Some((outputs, dir)) = bh(
        "action_sequencing",
        "missing_step",
        "responses/missing_step.json",
        "official_code_symbolic_output",
    ) else {
        return;
    };
    assert_agrees("behavior", "action_sequencing", &outputs, &dir, 13, 100);
}

#[test]
fn behavior_subgoal_decomposition_agrees_per_demo() {
    let Some((outputs, dir)) = bh(
        "subgoal_decomposition",
        "missing_subgoal",
        "responses/missing_subgoal_outputs.json",
        "official_code_symbolic_output",
    ) else {
        return;
    };
    assert_agrees("behavior", "subgoal_decomposition", &outputs, &dir, 13, 100);
}

#[test]
fn behavior_transition_modeling_agrees_without_the_planner() {
    let Some((outputs, dir)) = bh(
        "transition_modeling",
        "missing_predicates",
        "responses/behavior/transition_modeling/missing_predicates_outputs.json",
        "official_output",
    ) else {
        return;
    };
    // 16 numbers in the official summary, 4 of them planner success rates.
    let c = assert_agrees("behavior", "transition_modeling", &outputs, &dir, 12, 0);
    assert!(
        c["notes"]
            .to_string()
            .contains("planner_success_rate not compared")
    );
}

/// Copies `from` (a tree of small files) to `to`.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

fn edit_json(file: &Path, edit: impl FnOnce(&mut Value)) {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(file, serde_json::to_string(&v).unwrap()).unwrap();
}

#[test]
fn a_changed_metric_and_instance_exit_1_naming_both() {
    let Some((outputs, dir)) = vh("action_sequencing", "missing_step") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    copy_tree(&dir, tmp.path());
    let results = tmp
        .path()
        .join("virtualhome/evaluate_results/action_sequencing/missing_step");
    edit_json(&results.join("summary.json"), |s| {
        s["goal_evaluation"]["task_success_rate"] = serde_json::json!(99.5);
    });
    edit_json(&results.join("error_info.json"), |e| {
        e["339_1"]["error_type"] = serde_json::json!("wrong_temporal_order");
    });
    // The model's own folder is enough: files are found by name below DIR.
    let (code, c, stderr) = against("virtualhome", "action_sequencing", &outputs, &results);
    assert_eq!(code, 1, "{stderr}\n{c:#}");
    let d = c["disagreements"].as_array().unwrap();
    assert_eq!(d.len(), 2, "{c:#}");
    assert_eq!(d[0]["scope"], "metric");
    assert_eq!(d[0]["at"], "goal_evaluation.task_success_rate");
    assert_eq!(d[0]["official"], 99.5);
    assert_eq!(d[0]["eaiw"], 52.6316);
    assert_eq!(d[1]["scope"], "instance");
    assert_eq!(d[1]["at"], "339_1 error_type");
    assert_eq!(d[1]["official"], "wrong_temporal_order");
    assert_eq!(d[1]["eaiw"], "missing_step");
    // The text form names both too.
    let out = Command::new(env!("CARGO_BIN_EXE_eaiw"))
        .args([
            "eval",
            "--env",
            "virtualhome",
            "--task",
            "action_sequencing",
            "--outputs",
        ])
        .arg(&outputs)
        .arg("--against-official")
        .arg(tmp.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("disagree metric goal_evaluation.task_success_rate: official 99.5, eaiw 52.6316")
            && text.contains("disagree instance 339_1 error_type: official \"wrong_temporal_order\", eaiw \"missing_step\""),
        "{text}"
    );
    // A missing official file is named.
    std::fs::remove_file(results.join("error_info.json")).unwrap();
    let (code, _, stderr) = against("virtualhome", "action_sequencing", &outputs, tmp.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("action_sequencing/missing_step/error_info.json"),
        "{stderr}"
    );
}
