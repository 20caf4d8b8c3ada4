//! `eaiw eval` on VirtualHome action sequencing and subgoal decomposition:
//! the binary's JSON metrics equal the official summary of each corpus
//! variant (1e-9), nested as the official file nests them.

use serde_json::Value;
use std::path::{Path, PathBuf};

mod common;
mod parity_common;

fn corpus(task: &str) -> Option<PathBuf> {
    common::require_shared(&format!("parity/virtualhome/{task}"))
}

fn only_file(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .find(|p| p.is_file() || p.is_dir())
}

/// `eaiw eval --json` of one VirtualHome outputs file.
fn eval_json(task: &str, input: &Path) -> Value {
    parity_common::eval_report("virtualhome", task, input)
}

/// Every numeric leaf of `official` equals ours; the key sets are equal.
fn assert_same(official: &Value, ours: &Value, at: &str) {
    match (official, ours) {
        (Value::Object(a), Value::Object(b)) => {
            let ka: Vec<&String> = a.keys().collect();
            let kb: Vec<&String> = b.keys().collect();
            assert_eq!(ka, kb, "{at}: keys");
            for (k, v) in a {
                assert_same(v, &b[k], &format!("{at}.{k}"));
            }
        }
        (a, b) => {
            let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap_or(f64::NAN));
            assert!((x - y).abs() <= 1e-9, "{at}: official {x}, ours {y}");
        }
    }
}

/// The variants checked; `None` without the corpus (a skip outside strict mode).
fn check(task: &str, variants: Option<&[&str]>) -> Option<usize> {
    let dir = corpus(task)?;
    eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let mut checked = 0;
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().into_string().unwrap())
        .collect();
    names.sort();
    for v in names {
        if variants.is_some_and(|list| !list.contains(&v.as_str())) {
            continue;
        }
        let base = dir.join(&v);
        let input = base.join(format!("input/virtualhome/{task}/{v}_outputs.json"));
        let Some(summary) =
            only_file(&base.join(format!("output/virtualhome/evaluate_results/{task}")))
                .map(|d| d.join("summary.json"))
                .filter(|p| p.exists())
        else {
            continue; // a variant that crashes the official evaluator has no summary
        };
        let ours = eval_json(task, &input);
        let official: Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        assert_same(&official, &ours["metrics"], &format!("{task}/{v}"));
        assert_eq!(ours["env"], "virtualhome");
        assert!(
            ours["instances"].as_array().is_some_and(|a| !a.is_empty()),
            "{v}"
        );
        checked += 1;
    }
    Some(checked)
}

#[test]
fn action_sequencing_matches_every_official_summary() {
    if let Some(n) = check("action_sequencing", None) {
        assert_eq!(n, 11, "every variant with an official summary");
    }
}

#[test]
fn subgoal_decomposition_matches_the_official_summaries() {
    // The small variants here; all 11 are in tests/vh_subgoal.rs (library level).
    let small = [
        "connectives",
        "extra_steps",
        "gt_goals",
        "missing_last",
        "wrong_order",
    ];
    if let Some(n) = check("subgoal_decomposition", Some(&small)) {
        assert_eq!(n, small.len());
    }
}

#[test]
fn the_action_sequencing_record_carries_goals_and_the_step_trace() {
    let Some(dir) = corpus("action_sequencing") else {
        return;
    };
    let input =
        dir.join("missing_step/input/virtualhome/action_sequencing/missing_step_outputs.json");
    let report = eval_json("action_sequencing", &input);
    let failed = report["instances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| {
            r["errors"]
                .as_array()
                .is_some_and(|e| e.iter().any(|x| x == "missing_step"))
                && r["items"].as_array().is_some_and(|i| !i.is_empty())
        })
        .expect("a missing-step instance with goals");
    assert!(
        failed["trace"].as_array().is_some_and(|t| !t.is_empty()),
        "{failed}"
    );
    assert!(
        failed["items"]
            .as_array()
            .unwrap()
            .iter()
            .any(|i| i["status"] == "false_negative" && i["category"] == "goal_unmet"),
        "{failed}"
    );
}

#[test]
fn subgoal_records_list_each_goal_consistently_with_the_official_counts() {
    let Some(dir) = corpus("subgoal_decomposition") else {
        return;
    };
    let input =
        dir.join("extra_steps/input/virtualhome/subgoal_decomposition/extra_steps_outputs.json");
    let report = eval_json("subgoal_decomposition", &input);
    let mut listed = 0;
    for r in report["instances"].as_array().unwrap() {
        let items = r["items"].as_array().unwrap();
        if items.is_empty() {
            continue; // never reached the goal check
        }
        listed += 1;
        for (kind, key) in [
            ("node goal", "node"),
            ("edge goal", "edge"),
            ("action goal", "action"),
        ] {
            let of_kind: Vec<&Value> = items.iter().filter(|i| i["kind"] == kind).collect();
            let met = of_kind
                .iter()
                .filter(|i| i["status"] == "true_positive")
                .count();
            assert_eq!(
                met as u64,
                r["counts"][format!("{key}_success")].as_u64().unwrap(),
                "{r}"
            );
            assert_eq!(
                of_kind.len() as u64,
                r["counts"][format!("{key}_tot")].as_u64().unwrap(),
                "{r}"
            );
        }
    }
    assert!(listed > 0);
}
