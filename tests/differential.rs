//! Differential tests against the official evaluator.
//!
//! `tests/fixtures/differential/<pair>.jsonl.gz` holds replies made by the
//! seeded generators of `tools/differential/` (mutations of gold plans and of
//! real replies, random walks, format slips) together with what the official
//! evaluator (eai-eval 1.0.5) decided for each, recorded by the harness there.
//! Every reply is scored natively and must agree field by field; each test
//! also asserts how many replies it compared, so a missing or truncated
//! fixture fails instead of passing.

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::outputs::OutputEntry;
use eaiw::task::record;
use eaiw::task::scorer::Scorer;
use eaiw::task::vh_action_sequencing::{AsInstance, InstanceResult, Verdict, score};
use flate2::read::GzDecoder;
use serde_json::{Value, json};
use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;

/// One generated reply with the official decision.
struct Case {
    identifier: String,
    llm_output: String,
    official: Value,
}

fn fixture(name: &str) -> Vec<Case> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/differential")
        .join(format!("{name}.jsonl.gz"));
    let file = std::fs::File::open(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (made by tools/differential/run.sh)",
            path.display()
        )
    });
    BufReader::new(GzDecoder::new(file))
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let line = line.unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), i + 1));
            let mut v: Value = serde_json::from_str(&line)
                .unwrap_or_else(|e| panic!("{}:{}: {e}", path.display(), i + 1));
            Case {
                identifier: v["identifier"].as_str().expect("identifier").to_string(),
                llm_output: v["llm_output"].as_str().expect("llm_output").to_string(),
                official: v["official"].take(),
            }
        })
        .collect()
}

/// What the harness records, computed from a native result.
fn vh_as_decision(r: &InstanceResult) -> Value {
    let simulated = matches!(r.verdict, Verdict::Executable | Verdict::NotExecutable);
    let counted = |t: &str| {
        matches!(
            t,
            "wrong_temporal_order" | "missing_step" | "affordance_error" | "additional_step"
        )
    };
    json!({
        "gold_test": r.verdict != Verdict::Excluded,
        "parsing": r.parsing_count,
        "hallucination": r.verdict == Verdict::HallucinationError,
        "arity": r.verdict == Verdict::ParameterError,
        "gold_equal": r.verdict == Verdict::GoldCopy,
        "steps": r.steps.iter().map(|s| json!([s.action, s.ok])).collect::<Vec<_>>(),
        "errors": r.steps.iter()
            .filter_map(|s| s.error_type.as_deref().filter(|t| !s.ok && counted(t))
                .map(|t| json!([t.to_uppercase(), s.action])))
            .collect::<Vec<_>>(),
        "executable": r.executable,
        "matched": if simulated {
            json!([r.goals.node_matched, r.goals.edge_matched, r.goals.action_matched])
        } else {
            Value::Null
        },
        "success": simulated && r.goals.all_success,
    })
}

/// Fields of the official decision that differ from the native one.
fn differences(official: &Value, native: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for (k, want) in official.as_object().expect("official decision") {
        if k == "crash" {
            continue;
        }
        let got = native.get(k).unwrap_or(&Value::Null);
        if want != got {
            out.push(format!("{k}: official {want}, eaiw {got}"));
        }
    }
    out
}

/// Asserts that no case disagrees and that the fixture had at least `min` cases.
fn report(pair: &str, cases: usize, min: usize, crashes: usize, disagreements: &[String]) {
    assert!(
        disagreements.is_empty(),
        "{pair}: {} of {cases} replies disagree (first 10):\n{}",
        disagreements.len(),
        disagreements[..disagreements.len().min(10)].join("\n")
    );
    println!(
        "{pair}: {cases} replies agree with the official evaluator ({crashes} on which it raises)"
    );
    assert!(
        cases >= min,
        "{pair}: only {cases} replies in the fixture (expected {min} or more)"
    );
}

/// The whole-file scorer's record of one reply (as `eaiw eval` scores it).
fn score_one(scorer: &Scorer, pair: Pair, case: &Case) -> record::InstanceRecord {
    let entry = OutputEntry {
        identifier: case.identifier.clone(),
        llm_output: Some(case.llm_output.clone()),
    };
    let mut report = scorer.score(pair, &[entry]).expect("score");
    report.instances.remove(0)
}

/// One line per disagreeing case.
fn describe(i: usize, case: &Case, diffs: &[String]) -> String {
    format!(
        "#{i} {} {:?}\n  {}",
        case.identifier,
        case.llm_output,
        diffs.join("\n  ")
    )
}

#[test]
fn virtualhome_goal_interpretation_agrees_with_the_official_evaluator() {
    let cases = fixture("virtualhome_goal_interpretation");
    let data = EaiData::fetch_and_open().expect("data");
    let scorer = Scorer::new(&data, None);
    let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
    let mut disagreements = Vec::new();
    let mut crashes = 0;
    for (i, case) in cases.iter().enumerate() {
        let rec = score_one(&scorer, pair, case);
        let official_crash = case.official["crash"].as_str();
        let diffs = match (official_crash, rec.verdict == record::Verdict::Crash) {
            (Some(_), true) => {
                crashes += 1;
                Vec::new()
            }
            (Some(c), false) => vec![format!(
                "the official evaluator raises ({c}); eaiw does not"
            )],
            (None, true) => vec![format!(
                "eaiw expects the official evaluator to raise ({:?}); it does not",
                rec.detail
            )],
            (None, false) => {
                let c = &rec.counts;
                let n = |k: &str| c[k].as_i64().unwrap_or(0);
                let native = json!({
                    "json_error": rec.verdict == record::Verdict::FormatError,
                    "format_wrong_goals": n("format_wrong_goals"),
                    "hallucination_goals": n("hallucination_goals"),
                    "node": [n("tp_node"), n("fp_node"), n("fn_node")],
                    "edge": [n("tp_edge"), n("fp_edge"), n("fn_edge")],
                    "action": [n("tp_action"), n("fp_action"), n("fn_action")],
                });
                differences(&case.official, &native)
            }
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    report(
        "virtualhome goal_interpretation",
        cases.len(),
        3000,
        crashes,
        &disagreements,
    );
}

#[test]
fn behavior_goal_interpretation_agrees_with_the_official_evaluator() {
    let cases = fixture("behavior_goal_interpretation");
    let data = EaiData::fetch_and_open().expect("data");
    let scorer = Scorer::new(&data, None);
    let pair = Pair::new(Env::Behavior, Task::GoalInterpretation);
    let mut disagreements = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let rec = score_one(&scorer, pair, case);
        let diffs = differences(&case.official, &rec.counts);
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    report(
        "behavior goal_interpretation",
        cases.len(),
        3000,
        0,
        &disagreements,
    );
}

#[test]
fn virtualhome_action_sequencing_agrees_with_the_official_evaluator() {
    let cases = fixture("virtualhome_action_sequencing");
    let data = EaiData::fetch_and_open().expect("data");
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
        .expect("pair");
    let mut prepared: HashMap<String, AsInstance> = HashMap::new();
    for inst in set.iter() {
        let script = inst.data.vh_script().expect("vh");
        let scene = data.vh_scene(&script.file_id).expect("scene");
        prepared.insert(
            script.file_id.clone(),
            AsInstance::new(inst, &scene).expect("instance"),
        );
    }
    let mut disagreements = Vec::new();
    let mut crashes = 0;
    for (i, case) in cases.iter().enumerate() {
        let inst = &prepared[&case.identifier];
        let r = score(inst, &case.llm_output);
        let official_crash = case.official["crash"].as_str();
        let diffs = match (official_crash, &r.official_crash) {
            (Some(_), Some(_)) => {
                crashes += 1;
                Vec::new()
            }
            (Some(c), None) => vec![format!(
                "the official evaluator raises ({c}); eaiw does not"
            )],
            (None, Some(c)) => vec![format!(
                "eaiw expects the official evaluator to raise ({c}); it does not"
            )],
            (None, None) => differences(&case.official, &vh_as_decision(&r)),
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    report(
        "virtualhome action_sequencing",
        cases.len(),
        6000,
        crashes,
        &disagreements,
    );
}
