//! Goal interpretation, both environments, against the official evaluator's
//! own outputs on every variant of the parity corpus (1e-9 on every metric;
//! BEHAVIOR also per demo against the detailed analysis).

mod common;
mod parity_common;

use common::require_shared;
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::outputs::read_outputs;
use eaiw::task::scorer::Scorer;
use parity_common::{compare, find_file, read_json, variants};

#[test]
fn virtualhome_goal_interpretation_matches_every_variant() {
    let Some(root) = require_shared("parity/virtualhome/goal_interpretation") else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, None);
    let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
    let (mut matched, mut total, mut failures) = (0, 0, Vec::new());
    for v in variants(&root) {
        let name = v.file_name().unwrap().to_string_lossy().to_string();
        let input = find_file(&v.join("input"), "_outputs.json").unwrap();
        let report = scorer.score(pair, &read_outputs(&input).unwrap()).unwrap();
        total += 1;
        let Some(summary) = find_file(&v.join("output"), "summary.json") else {
            // Crash reproducers: the official run has no summary; we must say so.
            assert!(
                report.official_crash.is_some(),
                "{name}: official crashed, we did not flag it"
            );
            matched += 1;
            continue;
        };
        if name == "gt_seed2" {
            // Produced with PYTHONHASHSEED=2; we reproduce seed 0 (see `gt`).
            total -= 1;
            continue;
        }
        let mut diffs = Vec::new();
        compare(&read_json(&summary), &report.metrics, &name, &mut diffs);
        if diffs.is_empty() {
            matched += 1;
        } else {
            failures.push(diffs.join("; "));
        }
    }
    println!("virtualhome goal_interpretation parity: {matched}/{total} variants");
    common::assert_compared(total, "goal-interpretation variants");
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn behavior_goal_interpretation_matches_every_variant_and_demo() {
    let Some(root) = require_shared("parity/behavior/goal_interpretation") else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, None);
    let pair = Pair::new(Env::Behavior, Task::GoalInterpretation);
    let (mut matched, mut total, mut failures) = (0, 0, Vec::new());
    let mut demos = 0;
    for v in variants(&root) {
        let name = v.file_name().unwrap().to_string_lossy().to_string();
        let input = find_file(&v.join("responses"), "_outputs.json").unwrap();
        let report = scorer.score(pair, &read_outputs(&input).unwrap()).unwrap();
        total += 1;
        let mut diffs = Vec::new();
        let summary = find_file(&v.join("official_output/summary"), ".json").unwrap();
        compare(&read_json(&summary), &report.metrics, &name, &mut diffs);
        let detailed = read_json(
            &find_file(&v.join("official_output/log/detailed_analyses"), ".json").unwrap(),
        );
        demos += report.instances.len();
        for rec in &report.instances {
            let want = &detailed[&rec.identifier]["overall"];
            for key in [
                "num_satisfied_conditions",
                "num_unsatisfied_conditions",
                "num_false_positive_conditions",
                "num_predicted_conditions",
            ] {
                if want[key] != rec.counts[key] {
                    diffs.push(format!(
                        "{name}/{}: {key} official {} ours {}",
                        rec.identifier, want[key], rec.counts[key]
                    ));
                }
            }
        }
        if diffs.is_empty() {
            matched += 1;
        } else {
            failures.push(diffs.join("; "));
        }
    }
    println!("behavior goal_interpretation parity: {matched}/{total} variants");
    common::assert_compared(total, "goal-interpretation variants");
    common::assert_compared(demos, "per-demo records");
    assert!(failures.is_empty(), "{failures:#?}");
}
