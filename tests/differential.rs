//! Differential tests against the official evaluator.
//!
//! `tests/fixtures/differential/<pair>.jsonl.gz` holds replies made by the
//! seeded generators of `tools/differential/` (mutations of gold plans and of
//! real replies, random walks, format slips) together with what the official
//! evaluator (eai-eval 1.0.5) decided for each, recorded by the harness there.
//! Every reply is scored natively and must agree field by field; each test
//! also asserts how many replies it compared, so a missing or truncated
//! fixture fails instead of passing.

mod common;
mod parity_common;

use eaiw::data::{EaiData, Env, InstanceData, Pair, Task};
use eaiw::pddl::fast_downward::PlanJob;
use eaiw::pddl::shortcut;
use eaiw::sim::behavior::{InitRules, Scene};
use eaiw::task::outputs::OutputEntry;
use eaiw::task::record;
use eaiw::task::scorer::Scorer;
use eaiw::task::vh_action_sequencing::{AsInstance, InstanceResult, Verdict, score};
use eaiw::task::vh_subgoal::{SgCategory, SgInstance, SgResult, SgVocab};
use eaiw::task::{
    bh_action_sequencing as bas, bh_scene, bh_simulated, bh_subgoal as bsd, transition,
};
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

/// The gold action names and the planner's problem of a transition-modeling instance.
fn tm_instance(data: &EaiData, pair: Pair, id: &str) -> (Vec<String>, String) {
    let set = data.pair(pair).expect("pair");
    let inst = set
        .get(id)
        .unwrap_or_else(|| panic!("{id}: not a {pair} instance"));
    match &inst.data {
        InstanceData::VirtualhomeTransitionModeling { transition: t, .. } => {
            (t.gold_actions.clone(), t.problem_pddl.clone())
        }
        InstanceData::BehaviorTransitionModeling(t) => {
            (t.gold_actions.clone(), t.planner_problem.clone())
        }
        _ => panic!("{id}: not a transition-modeling instance"),
    }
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
        20000,
        crashes,
        &disagreements,
    );
}

/// The stand-in scene of every BEHAVIOR demo (the parity shim's initial-state rules).
fn bh_scenes(data: &EaiData, cases: &[Case]) -> HashMap<String, Scene> {
    let mut scenes = HashMap::new();
    for case in cases {
        if !scenes.contains_key(&case.identifier) {
            let scene = bh_scene::scene(data, &case.identifier, InitRules::default())
                .unwrap_or_else(|e| panic!("{}: {e}", case.identifier));
            scenes.insert(case.identifier.clone(), scene);
        }
    }
    scenes
}

/// Goal rates compared to 1e-9 (sums of thirds).
fn rounded(v: &Value) -> Value {
    match v {
        Value::Number(n) => json!((n.as_f64().expect("number") * 1e9).round() / 1e9),
        Value::Object(m) => Value::Object(m.iter().map(|(k, x)| (k.clone(), rounded(x))).collect()),
        _ => v.clone(),
    }
}

/// What `tools/differential/official_bh.py` records for action sequencing,
/// computed from a native result.
fn bh_as_decision(r: &bas::AsResult) -> Value {
    let g = &r.goal;
    json!({
        "error_type": r.error_type,
        "goal_rst": rounded(&json!({
            "all_goal_satisfied_ig": g.all_goal_satisfied_ig,
            "all_goal_satisfied_graph": g.all_goal_satisfied_graph,
            "tot_edge_predicates": g.tot_edge_predicates,
            "tot_node_predicates": g.tot_node_predicates,
            "satisfied_edge_predicates": g.satisfied_edge_predicates,
            "satisfied_node_predicates": g.satisfied_node_predicates,
        })),
        "steps": r.steps.iter().map(|s| json!({
            "action": s.action,
            "object": s.object,
            "execution_success": s.execution_success,
            "errors": s.errors.iter()
                .map(|(t, why)| json!([t, if t == "unknown_execution_error" { "" } else { why }]))
                .collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

#[test]
fn behavior_action_sequencing_agrees_with_the_official_code_on_the_stand_in() {
    let cases = fixture("behavior_action_sequencing");
    let data = EaiData::fetch_and_open().expect("data");
    let scenes = bh_scenes(&data, &cases);
    let mut disagreements = Vec::new();
    let mut crashes = 0;
    let results = eaiw::par::map(&cases, |case| {
        bas::score(
            &scenes[&case.identifier],
            &case.identifier,
            Some(&case.llm_output),
        )
    });
    for (i, (case, r)) in cases.iter().zip(results).enumerate() {
        let diffs = match (case.official["crash"].as_str(), &r.crash) {
            (Some(_), Some(_)) => {
                crashes += 1;
                Vec::new()
            }
            (Some(c), None) => vec![format!("the official code raises ({c}); eaiw does not")],
            (None, Some(c)) => vec![format!(
                "eaiw expects the official code to raise ({c}); it does not"
            )],
            (None, None) => {
                let mut official = case.official.clone();
                official["goal_rst"] = rounded(&official["goal_rst"]);
                differences(&official, &bh_as_decision(&r))
            }
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    report(
        "behavior action_sequencing",
        cases.len(),
        5500,
        crashes,
        &disagreements,
    );
}

/// `[failed subgoal, [action, object], error types, error infos]` of one
/// official runtime-report entry.
fn sd_runtime_entry(e: &Value) -> Value {
    let subgoal = match e["failed_subgoal"].as_str() {
        Some("None") | None => Value::Null,
        Some(s) => json!(s),
    };
    let action = match &e["failed_action"] {
        Value::Null => Value::Null,
        a => json!([a["action"], a["object"]]),
    };
    json!([
        subgoal,
        action,
        e["error_info"]["error_type"],
        e["error_info"]["error_info"]
    ])
}

fn action_pairs(seq: &Value) -> Value {
    json!(
        seq.as_array()
            .map(|a| a.as_slice())
            .unwrap_or(&[])
            .iter()
            .map(|x| json!([x["action"], x["object"]]))
            .collect::<Vec<_>>()
    )
}

/// The compared fields of the official report tuple (`evaluate_task`).
fn sd_official(official: &Value) -> Value {
    let rep = &official["report"];
    let kind = rep[0].as_str().unwrap_or("");
    let mut out = json!({"kind": kind, "goal_info": Value::Null});
    match kind {
        "Hallucination" if rep[1].get("IncorrectParamLength").is_some() => {
            // The semantic check: its flags are False where the check failed.
            out["hallucination"] = json!({
                "unknown_primitive": false,
                "param_length": rep[1]["IncorrectParamLength"] == json!(false),
                "not_in_scene": rep[1]["ObjectNotInScene"] == json!(false),
                "message": rep[1]["error_info"],
            });
        }
        "Hallucination" => {
            out["hallucination"] = json!({
                "unknown_primitive": rep[1]["error_type"] == json!("UnknownPrimitive"),
                "param_length": false, "not_in_scene": false, "message": Value::Null,
            });
        }
        "Runtime" | "GoalUnreachable" | "Correct" => {
            let entries = if kind == "Correct" { &rep[3] } else { &rep[2] };
            let entries = entries.as_array().map(|a| a.as_slice()).unwrap_or(&[]);
            out["executable"] = rep[1].clone();
            out["runtime_report"] = json!(entries.iter().map(sd_runtime_entry).collect::<Vec<_>>());
            if kind == "Correct" {
                out["actions"] = action_pairs(&rep[2][0]);
            } else if let Some(e) = entries.first() {
                out["actions"] = action_pairs(&e["failed_action_sequence"]);
            }
            if let Some(g) = official["goal_info"].as_object() {
                out["goal_info"] = json!([g["success"], g["subgoal_success"]]);
            }
        }
        _ => {}
    }
    out
}

/// The same fields of a native result.
fn sd_native(r: &bsd::SdResult) -> Value {
    let pair = |(a, o): &(String, String)| json!([a, o]);
    json!({
        "kind": r.kind,
        "hallucination": r.hallucination.as_ref().map(|h| json!({
            "unknown_primitive": h.unknown_primitive,
            "param_length": h.param_length,
            "not_in_scene": h.not_in_scene,
            "message": if h.unknown_primitive { Value::Null } else { json!(h.message) },
        })),
        "executable": r.executable,
        "runtime_report": r.runtime_report.iter().map(|e| json!([
            e.subgoal, e.action.as_ref().map(pair), e.error_type, e.error_info,
        ])).collect::<Vec<_>>(),
        "actions": r.actions.iter().map(pair).collect::<Vec<_>>(),
        "goal_info": r.goal_info.as_ref().map(|g| json!([g.success, g.subgoal_success])),
    })
}

#[test]
fn behavior_subgoal_decomposition_agrees_with_the_official_code_on_the_stand_in() {
    let cases = fixture("behavior_subgoal_decomposition");
    let data = EaiData::fetch_and_open().expect("data");
    let vocab = bh_simulated::sd_vocab(&data).expect("vocabulary");
    let scenes = bh_scenes(&data, &cases);
    let mut disagreements = Vec::new();
    // Plans that met a choice between differing `or` alternatives: the
    // harness decided them with every choice taking the first alternative,
    // one of the outcomes the official `random.choice` can draw and the one
    // eaiw reports (flagged nondeterministic).
    let mut first_alternative = 0;
    let results = eaiw::par::map(&cases, |case| {
        bsd::score(
            &scenes[&case.identifier],
            &vocab,
            &case.identifier,
            Some(&case.llm_output),
        )
    });
    for (i, (case, r)) in cases.iter().zip(results).enumerate() {
        if case.official["or_first"] == json!(true) {
            first_alternative += 1;
        }
        let diffs = match case.official["crash"].as_str() {
            Some(c) => vec![format!("the official code raises ({c})")],
            None => differences(&sd_official(&case.official), &sd_native(&r)),
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    println!(
        "behavior subgoal_decomposition: {first_alternative} plans decided with the first `or` alternatives"
    );
    report(
        "behavior subgoal_decomposition",
        cases.len(),
        6000,
        0,
        &disagreements,
    );
}

/// The compared fields of an official VirtualHome report tuple
/// (`subgoal_sim_utils.evaluate_task`, recorded by `official_vh_sd.py`).
fn vh_sd_official(report: &Value) -> Value {
    let kind = report[0].as_str().unwrap_or("");
    let mut out = json!({ "kind": kind });
    let detail = &report[1];
    match kind {
        "Hallucination" if detail.get("IncorrectParamLength").is_some() => {
            // The semantic check: a flag is true where its check failed; both
            // checks run, each failure adds a line to `error_info`.
            out["hallucination"] = json!({
                "unknown_primitive": false,
                "param_length": detail["IncorrectParamLength"],
                "not_in_scene": detail["ObjectNotInScene"],
                "message": detail["error_info"],
            });
        }
        "Hallucination" => {
            out["hallucination"] = json!({
                "unknown_primitive": detail["error_type"] == json!("UnknownPrimitive"),
                "param_length": false,
                "not_in_scene": false,
            });
        }
        "Runtime" | "GoalUnreachable" | "Correct" => {
            let correct = kind == "Correct";
            let entries = &report[if correct { 3 } else { 2 }];
            let entries = entries.as_array().map(Vec::as_slice).unwrap_or(&[]);
            out["executable"] = detail.clone();
            out["runtime_report"] = json!(
                entries
                    .iter()
                    .map(|e| {
                        let subgoal = match e["failed_subgoal"].as_str() {
                            Some("None") | None => Value::Null,
                            Some(s) => json!(s),
                        };
                        json!([subgoal, e["failed_action"], e["error_info"]["error_type"]])
                    })
                    .collect::<Vec<_>>()
            );
            if correct {
                out["actions"] = report[2][0].clone();
            } else if let Some(e) = entries.first() {
                out["actions"] = e["failed_action_sequence"].clone();
            }
            let g = &report[if correct { 4 } else { 3 }];
            out["goal_info"] = json!(
                [
                    "node_tot_num",
                    "node_success_num",
                    "edge_tot_num",
                    "edge_success_num",
                    "action_tot_num",
                    "action_success_num",
                    "full_tot_num",
                    "full_success_num"
                ]
                .map(|k| g[k].clone())
            );
        }
        _ => {}
    }
    out
}

/// The same fields of a native result.
fn vh_sd_native(r: &SgResult) -> Value {
    let kind = match r.category {
        SgCategory::NotParseable => "NotParseable",
        SgCategory::Hallucination => "Hallucination",
        SgCategory::Runtime => "Runtime",
        SgCategory::GoalUnreachable => "GoalUnreachable",
        SgCategory::Correct => "Correct",
    };
    let g = &r.goals;
    json!({
        "kind": kind,
        "hallucination": if r.unknown_primitive {
            json!({"unknown_primitive": true, "param_length": false, "not_in_scene": false})
        } else {
            json!({
                "unknown_primitive": false,
                "param_length": r.incorrect_param_length,
                "not_in_scene": r.object_not_in_scene,
                "message": r.message,
            })
        },
        "executable": r.executable,
        "runtime_report": r.errors.iter()
            .map(|e| json!([e.subgoal, e.action, [e.error_type]]))
            .collect::<Vec<_>>(),
        "actions": r.actions,
        "goal_info": [
            g.node_tot, g.node_success, g.edge_tot, g.edge_success, g.action_tot, g.action_success,
            g.node_tot + g.edge_tot + g.action_tot, g.node_success + g.edge_success + g.action_success,
        ],
    })
}

#[test]
fn virtualhome_subgoal_decomposition_agrees_with_the_official_evaluator() {
    let cases = fixture("virtualhome_subgoal_decomposition");
    let data = EaiData::fetch_and_open().expect("data");
    let vocab = SgVocab::load(&data).expect("vocabulary");
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::SubgoalDecomposition))
        .expect("pair");
    let mut prepared: HashMap<String, SgInstance> = HashMap::new();
    for inst in set.iter() {
        let scene = data
            .vh_scene(&inst.data.vh_script().expect("vh").file_id)
            .expect("scene");
        let sg = SgInstance::new(inst, &scene).expect("instance");
        prepared.insert(sg.id.clone(), sg);
    }
    // Plans that met a choice between differing `or` alternatives were
    // decided with every choice taking the first alternative (one of the
    // outcomes the official `random.choice` can draw, the one eaiw reports).
    let first_alternative = cases
        .iter()
        .filter(|c| c.official["or_first"] == json!(true))
        .count();
    let results = eaiw::par::map(&cases, |case| {
        let inst = prepared
            .get(&case.identifier)
            .unwrap_or_else(|| panic!("{}: not a dev instance", case.identifier));
        eaiw::task::vh_subgoal::score(inst, &vocab, &case.llm_output)
    });
    let mut disagreements = Vec::new();
    for (i, (case, r)) in cases.iter().zip(results).enumerate() {
        let diffs = match case.official["crash"].as_str() {
            Some(c) => vec![format!("the official code raises ({c})")],
            None => differences(&vh_sd_official(&case.official["report"]), &vh_sd_native(&r)),
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    println!(
        "virtualhome subgoal_decomposition: {first_alternative} plans decided with the first `or` alternatives"
    );
    report(
        "virtualhome subgoal_decomposition",
        cases.len(),
        19600,
        0,
        &disagreements,
    );
}

/// What `tools/differential/official_tm.py` records, computed from a native
/// result: the counters per category, per action and per predicate (non-zero
/// only), and the SHA-256 of the domain handed to the planner.
fn tm_decision(s: &transition::TmScored) -> Value {
    let format_wrong = s.counts.format_wrong_num == 1;
    let mut tallies: [HashMap<String, [i64; 3]>; 4] = Default::default();
    for item in &s.record.items {
        let slot = match item.status {
            record::MatchStatus::TruePositive => 0,
            record::MatchStatus::FalsePositive => 1,
            record::MatchStatus::FalseNegative => 2,
            _ => continue,
        };
        let Some((part, action)) = item.kind.split_once(':') else {
            continue;
        };
        let base = if part == "precondition" { 0 } else { 2 };
        tallies[base].entry(action.to_string()).or_insert([0; 3])[slot] += 1;
        tallies[base + 1].entry(item.item.clone()).or_insert([0; 3])[slot] += 1;
    }
    let table = |m: &HashMap<String, [i64; 3]>| {
        Value::Object(
            m.iter()
                .filter(|(_, v)| v.iter().any(|x| *x != 0))
                .map(|(k, v)| (k.clone(), json!(v)))
                .collect(),
        )
    };
    json!({
        "skipped": false,
        "format_wrong": format_wrong,
        "hallucination_num": s.counts.hallucination_num,
        "total_predict_action_num": s.counts.total_predict_action_num,
        "precond": table(&s.counts.precond),
        "effect": table(&s.counts.effect),
        "precond_action": table(&tallies[0]),
        "precond_predicate": table(&tallies[1]),
        "effect_action": table(&tallies[2]),
        "effect_predicate": table(&tallies[3]),
        "domain_sha256": if format_wrong { Value::Null } else {
            json!(s.domain.as_deref().map(|d| eaiw::digest::sha256_hex(d.as_bytes())))
        },
    })
}

/// Scores every transition-modeling case natively and compares it with the
/// official decision (the planner verdict aside: `tm_planner_verdicts`).
fn tm_agrees(env: Env, name: &str, min: usize, min_planned: usize) {
    let cases = fixture(name);
    let data = EaiData::fetch_and_open().expect("data");
    let pair = Pair::new(env, Task::TransitionModeling);
    let tables = transition::tables(&data, env).expect("tables");
    let mut gold: HashMap<String, Vec<String>> = HashMap::new();
    let mut disagreements = Vec::new();
    let (mut crashes, mut planned) = (0, 0);
    for (i, case) in cases.iter().enumerate() {
        let names = gold
            .entry(case.identifier.clone())
            .or_insert_with(|| tm_instance(&data, pair, &case.identifier).0);
        let s = transition::score(&case.identifier, names, &tables, &case.llm_output);
        if !case.official["planner"].is_null() {
            planned += 1;
        }
        let native_crash = s.record.verdict == record::Verdict::Crash;
        let diffs = match (case.official["crash"].as_str(), native_crash) {
            (Some(_), true) => {
                crashes += 1;
                Vec::new()
            }
            (Some(c), false) => vec![format!("the official scorer raises ({c}); eaiw does not")],
            (None, true) => vec![format!(
                "eaiw expects the official scorer to raise ({:?}); it does not",
                s.record.detail
            )],
            (None, false) => {
                let mut official = case.official.clone();
                official
                    .as_object_mut()
                    .expect("decision")
                    .remove("planner");
                differences(&official, &tm_decision(&s))
            }
        };
        if !diffs.is_empty() {
            disagreements.push(describe(i, case, &diffs));
        }
    }
    report(
        &format!("{env:?} transition_modeling"),
        cases.len(),
        min,
        crashes,
        &disagreements,
    );
    assert!(
        planned >= min_planned,
        "{name}: {planned} replies with an official planner verdict (expected {min_planned} or more)"
    );
}

#[test]
fn virtualhome_transition_modeling_agrees_with_the_official_scorer() {
    tm_agrees(
        Env::VirtualHome,
        "virtualhome_transition_modeling",
        3000,
        500,
    );
}

#[test]
fn behavior_transition_modeling_agrees_with_the_official_scorer() {
    tm_agrees(Env::Behavior, "behavior_transition_modeling", 3000, 500);
}

/// The replies of a transition-modeling fixture that the official run
/// planned, each with the job eaiw hands its planner: the completed domain,
/// the problem and the gold plan (the shortcut's candidate).
fn planned_jobs(data: &EaiData, env: Env, name: &str) -> (Vec<Case>, Vec<PlanJob>) {
    let pair = Pair::new(env, Task::TransitionModeling);
    let tables = transition::tables(data, env).expect("tables");
    let set = data.pair(pair).expect("pair");
    fixture(name)
        .into_iter()
        .filter(|c| c.official["planner"].is_boolean())
        .map(|c| {
            let (names, problem) = tm_instance(data, pair, &c.identifier);
            let plan = match &set.get(&c.identifier).expect("instance").data {
                InstanceData::VirtualhomeTransitionModeling { transition: t, .. } => {
                    t.planner_plan.clone()
                }
                InstanceData::BehaviorTransitionModeling(t) => t.planner_plan.clone(),
                _ => unreachable!("a transition-modeling instance"),
            };
            let s = transition::score(&c.identifier, &names, &tables, &c.llm_output);
            let job = PlanJob {
                domain: s.domain.expect("a planned reply has a domain"),
                problem,
                candidates: vec![plan],
            };
            (c, job)
        })
        .unzip()
}

/// The planner verdicts of the fixtures: eaiw's Fast Downward adapter on the
/// domains eaiw completes, against the official verdicts (minutes: FD runs
/// once per distinct domain and problem, cached under target/planner-cache).
#[test]
#[ignore = "runs Fast Downward on every planned fixture reply (minutes); cargo test --test differential -- --ignored"]
fn transition_modeling_planner_verdicts_agree_with_the_official_ones() {
    let Some((new, old)) = common::require_tm_fd() else {
        return;
    };
    let fd = parity_common::planner(new, old).without_shortcuts();
    let data = EaiData::fetch_and_open().expect("data");
    for (env, name, min) in [
        (Env::VirtualHome, "virtualhome_transition_modeling", 500),
        (Env::Behavior, "behavior_transition_modeling", 500),
    ] {
        let (cases, jobs) = planned_jobs(&data, env, name);
        let verdicts = fd.plan_all(&jobs, eaiw::task::transition::planner_timeout(env));
        let disagreements: Vec<String> = cases
            .iter()
            .zip(&verdicts)
            .enumerate()
            .filter(|(_, (c, v))| c.official["planner"] != json!(v.solved()))
            .map(|(i, (c, v))| {
                describe(
                    i,
                    c,
                    &[format!("official {}, eaiw {v:?}", c.official["planner"])],
                )
            })
            .collect();
        report(
            &format!("{name} planner"),
            cases.len(),
            min,
            0,
            &disagreements,
        );
    }
}

/// The planner shortcut (`pddl::shortcut`: a gold plan validated, or the
/// goal unreachable in the delete relaxation) on every planned fixture reply:
/// each verdict it proves is the official one. Seconds, no Fast Downward.
#[test]
fn planner_shortcut_proofs_agree_with_the_official_verdicts() {
    let data = EaiData::fetch_and_open().expect("data");
    for (env, name, min_proved) in [
        (Env::VirtualHome, "virtualhome_transition_modeling", 585),
        (Env::Behavior, "behavior_transition_modeling", 380),
    ] {
        let (cases, jobs) = planned_jobs(&data, env, name);
        let proofs = eaiw::par::map(&jobs, |j| {
            let plans: Vec<&[String]> = j.candidates.iter().map(Vec::as_slice).collect();
            shortcut::prove(&j.domain, &j.problem, &plans)
        });
        let (mut plans, mut none) = (0, 0);
        let mut disagreements = Vec::new();
        for (i, (c, p)) in cases.iter().zip(&proofs).enumerate() {
            let solved = match p {
                Some(shortcut::Proof::Plan(_)) => {
                    plans += 1;
                    true
                }
                Some(shortcut::Proof::NoPlan(_)) => {
                    none += 1;
                    false
                }
                None => continue,
            };
            if c.official["planner"] != json!(solved) {
                disagreements.push(describe(
                    i,
                    c,
                    &[format!(
                        "official {}, shortcut {p:?}",
                        c.official["planner"]
                    )],
                ));
            }
        }
        eprintln!(
            "{name}: {} planned replies, {plans} proved solvable, {none} proved unsolvable, {} left to Fast Downward",
            cases.len(),
            cases.len() - plans - none
        );
        report(
            &format!("{name} shortcut"),
            cases.len(),
            500,
            0,
            &disagreements,
        );
        assert!(
            plans + none >= min_proved,
            "{name}: the shortcut proved {} verdicts (expected {min_proved} or more)",
            plans + none
        );
    }
}
