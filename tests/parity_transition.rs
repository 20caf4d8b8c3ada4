//! Transition modeling, both environments, against the official evaluator's
//! outputs: predicate P/R/F1 of every category on every corpus variant (full
//! sets, no planner needed), and planner verdicts per demo on a BEHAVIOR subset
//! with Fast Downward installed under `target/fd` (see `.ci/run`).

mod common;
mod parity_common;

use common::require_shared;
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::outputs::read_outputs;
use eaiw::task::scorer::Scorer;
use parity_common::{find_file, read_json};
use serde_json::Value;

fn predicate_diffs(want: &Value, got: &Value, name: &str) -> Vec<String> {
    let mut diffs = Vec::new();
    let (Some(w), Some(g)) = (want.as_object(), got.as_object()) else {
        return vec![format!("{name}: no metrics (ours {got})")];
    };
    let mut wk: Vec<_> = w.keys().collect();
    let mut gk: Vec<_> = g.keys().collect();
    wk.sort();
    gk.sort();
    if wk != gk {
        diffs.push(format!("{name}: categories official {wk:?} ours {gk:?}"));
    }
    for (cat, m) in w {
        for k in ["precision", "recall", "f1"] {
            let (x, y) = (m[k].as_f64(), g.get(cat).and_then(|c| c[k].as_f64()));
            if y.is_none_or(|y| (x.unwrap() - y).abs() > 1e-9) {
                diffs.push(format!("{name}.{cat}.{k}: official {x:?} ours {y:?}"));
            }
        }
    }
    diffs
}

fn run_variants(env: Env, root: &std::path::Path, input_dir: &str, output_dir: &str) {
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, None);
    let pair = Pair::new(env, Task::TransitionModeling);
    let dirs = parity_common::variants(root);
    let (mut matched, mut total, mut failures) = (0, 0, Vec::new());
    for v in dirs {
        let name = v.file_name().unwrap().to_string_lossy().to_string();
        let Some(input) = find_file(&v.join(input_dir), "_outputs.json") else {
            continue;
        };
        let report = scorer.score(pair, &read_outputs(&input).unwrap()).unwrap();
        total += 1;
        match find_file(&v.join(output_dir), "summary.json") {
            None => {
                if report.official_crash.is_some() || name == "offline_no_fd" {
                    matched += 1;
                } else {
                    failures.push(format!("{name}: official crashed, we did not flag it"));
                }
            }
            Some(s) => {
                let d = predicate_diffs(&read_json(&s), &report.metrics, &name);
                if d.is_empty() {
                    matched += 1;
                } else {
                    failures.extend(d);
                }
            }
        }
    }
    println!("{env} transition_modeling predicate parity: {matched}/{total} variants");
    common::assert_compared(total, "transition-modeling variants");
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn virtualhome_predicate_metrics_match_every_variant() {
    let Some(root) = require_shared("parity/virtualhome/transition_modeling") else {
        return;
    };
    run_variants(Env::VirtualHome, &root, "input", "output");
}

#[test]
fn behavior_predicate_metrics_match_every_variant() {
    let Some(root) = require_shared("parity/behavior/transition_modeling") else {
        return;
    };
    run_variants(Env::Behavior, &root, "responses", "official_output");
}

#[test]
fn behavior_planner_verdicts_match_per_demo_on_a_subset() {
    let Some(root) = require_shared("parity/behavior/transition_modeling") else {
        return;
    };
    let Some((new, old)) = common::require_tm_fd() else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, Some(parity_common::planner(new, old)));
    let pair = Pair::new(Env::Behavior, Task::TransitionModeling);
    let mut mismatches = Vec::new();
    let mut checked = 0;
    for variant in ["perfect", "missing_predicates", "hallucinated", "malformed"] {
        let v = root.join(variant);
        let entries =
            read_outputs(&find_file(&v.join("responses"), "_outputs.json").unwrap()).unwrap();
        let subset: Vec<_> = entries.into_iter().step_by(10).collect();
        let report = scorer.score(pair, &subset).unwrap();
        let per_demo = read_json(&v.join("official_output/per_demo_results.json"));
        let per_demo = per_demo.as_object().unwrap().values().next().unwrap();
        for rec in &report.instances {
            let official = &per_demo[&rec.identifier];
            let ok = official["success_by_task_type"]
                .as_object()
                .map(|m| m.values().any(|s| s[0].as_i64() == Some(1)))
                .unwrap_or(false);
            checked += 1;
            if official.is_object()
                && ok != rec.success
                && official.get("format_wrong_num").and_then(Value::as_i64) != Some(1)
            {
                mismatches.push(format!(
                    "{variant}/{}: official {ok} ours {}",
                    rec.identifier, rec.success
                ));
            }
        }
    }
    println!(
        "behavior planner verdicts checked: {checked}, mismatches {}",
        mismatches.len()
    );
    common::assert_compared(checked, "planner verdicts");
    assert!(mismatches.is_empty(), "{mismatches:#?}");
}

/// Every metric, planner success included, on the full sets of every variant.
/// Slow on a cold cache (about 1 400 planner calls); verdicts are cached in
/// `target/planner-cache`, so reruns take seconds. Run with `--ignored`.
#[test]
#[ignore]
fn full_summaries_match_with_the_planner() {
    let Some((new, old)) = common::require_tm_fd() else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, Some(parity_common::planner(new, old)));
    let mut failures = Vec::new();
    let mut counts = Vec::new();
    for (env, rel, input_dir, output_dir) in [
        (
            Env::Behavior,
            "parity/behavior/transition_modeling",
            "responses",
            "official_output",
        ),
        (
            Env::VirtualHome,
            "parity/virtualhome/transition_modeling",
            "input",
            "output",
        ),
    ] {
        let Some(root) = require_shared(rel) else {
            return;
        };
        let dirs = parity_common::variants(&root);
        let (mut matched, mut total) = (0, 0);
        for v in dirs {
            let name = v.file_name().unwrap().to_string_lossy().to_string();
            let Some(summary) = find_file(&v.join(output_dir), "summary.json") else {
                continue;
            };
            if name == "raw_pddl_no_json_racy" {
                // The official run without the race-free wrapper: its planner
                // failures are FileNotFoundError races, not verdicts.
                continue;
            }
            let input = find_file(&v.join(input_dir), "_outputs.json").unwrap();
            let report = scorer
                .score(
                    Pair::new(env, Task::TransitionModeling),
                    &read_outputs(&input).unwrap(),
                )
                .unwrap();
            total += 1;
            let mut diffs = Vec::new();
            parity_common::compare(&read_json(&summary), &report.metrics, &name, &mut diffs);
            if diffs.is_empty() {
                matched += 1;
            } else {
                failures.extend(diffs);
            }
        }
        common::assert_compared(total, "variants with an official summary");
        counts.push(format!("{env}: {matched}/{total}"));
    }
    println!(
        "transition_modeling full parity with planner: {}",
        counts.join(", ")
    );
    assert!(failures.is_empty(), "{failures:#?}");
}
