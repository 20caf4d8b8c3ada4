//! BEHAVIOR action sequencing against the corpus of the official evolving-graph
//! code run on the symbolic shim (`../shared/parity/behavior/action_sequencing`):
//! every variant's summary, and per demo the error types, goal results and steps.

mod common;
mod parity_common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::sim::behavior::{InitRules, Scene};
use eaiw::task::outputs::read_outputs;
use eaiw::task::scorer::Scorer;
use eaiw::task::{bh_action_sequencing as bas, bh_scene};
use serde_json::{Value, json};
use std::collections::HashMap;

const VARIANTS: [&str; 11] = [
    "human_annotations",
    "missing_step",
    "additional_step",
    "wrong_order",
    "hallucinated_object",
    "hallucinated_action",
    "wrong_arguments",
    "malformed",
    "empty_response",
    "first_half_only",
    "edge_cases",
];

fn pair() -> Pair {
    Pair::new(Env::Behavior, Task::ActionSequencing)
}

/// Our per-demo result in the official log's shape (the compared fields only).
fn as_log(r: &bas::AsResult) -> Value {
    let g = &r.goal;
    let round = |x: f64| (x * 1e9).round() / 1e9;
    json!({
        "error_type": r.error_type,
        "goal_rst": {
            "all_goal_satisfied_ig": g.all_goal_satisfied_ig,
            "all_goal_satisfied_graph": g.all_goal_satisfied_graph,
            "tot_edge_predicates": round(g.tot_edge_predicates),
            "tot_node_predicates": round(g.tot_node_predicates),
            "satisfied_edge_predicates": round(g.satisfied_edge_predicates),
            "satisfied_node_predicates": round(g.satisfied_node_predicates),
        },
        "steps": r.steps.iter().map(|s| json!({
            "action": s.action, "object": s.object, "execution_success": s.execution_success,
            "errors": s.errors.iter().map(|(t, why)| json!([t, if t == "unknown_execution_error" { "" } else { why }])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn official_log(e: &Value) -> Value {
    let r = &e["llm_rst"];
    let g = &r["goal_rst"];
    let num = |v: &Value| (v.as_f64().unwrap_or(0.0) * 1e9).round() / 1e9;
    let steps: Vec<Value> = r["execution_info"]
        .as_array()
        .map(|a| a.as_slice())
        .unwrap_or(&[])
        .iter()
        .map(|s| {
            let errors: Vec<Value> = s["errors"]
                .as_array()
                .map(|a| a.as_slice())
                .unwrap_or(&[])
                .iter()
                .map(|x| {
                    let t = x["error_type"].as_str().unwrap();
                    json!([t, if t == "unknown_execution_error" { "" } else { x["error_reason"].as_str().unwrap() }])
                })
                .collect();
            let success = if errors.iter().any(|x| x[0] == "unknown_execution_error") {
                Value::Null
            } else {
                s["execution_success"].clone()
            };
            json!({"action": s["action"], "object": s["object"], "execution_success": success, "errors": errors})
        })
        .collect();
    json!({
        "error_type": r["error_type"],
        "goal_rst": {
            "all_goal_satisfied_ig": g["all_goal_satisfied_ig"],
            "all_goal_satisfied_graph": g["all_goal_satisfied_graph"],
            "tot_edge_predicates": num(&g["tot_edge_predicates"]),
            "tot_node_predicates": num(&g["tot_node_predicates"]),
            "satisfied_edge_predicates": num(&g["satisfied_edge_predicates"]),
            "satisfied_node_predicates": num(&g["satisfied_node_predicates"]),
        },
        "steps": steps,
    })
}

#[test]
fn every_variant_matches_the_symbolic_reference_per_demo_and_in_summary() {
    let Some(root) = common::require_shared("parity/behavior/action_sequencing") else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, None);
    let mut scenes: HashMap<String, Scene> = HashMap::new();
    let mut diffs = Vec::new();
    for v in VARIANTS {
        let dir = root.join(v);
        let entries = read_outputs(&dir.join(format!("responses/{v}.json"))).unwrap();
        let log: Vec<Value> = serde_json::from_value(parity_common::read_json(
            &dir.join(format!("official_code_symbolic_output/log/{v}.json")),
        ))
        .unwrap();
        let by_id: HashMap<&str, &Value> = log
            .iter()
            .map(|e| (e["identifier"].as_str().unwrap(), e))
            .collect();
        for e in &entries {
            if !scenes.contains_key(&e.identifier) {
                let s = bh_scene::scene(&data, &e.identifier, InitRules::default()).unwrap();
                scenes.insert(e.identifier.clone(), s);
            }
            let r = bas::score(
                &scenes[&e.identifier],
                &e.identifier,
                e.llm_output.as_deref(),
            );
            let (got, want) = (as_log(&r), official_log(by_id[e.identifier.as_str()]));
            if got != want {
                diffs.push(format!(
                    "{v} {}:\n  got  {got}\n  want {want}",
                    e.identifier
                ));
            }
        }
        let report = scorer.score(pair(), &entries).unwrap();
        common::assert_compared(entries.len(), &format!("{v} replies"));
        assert_eq!(report.scored, entries.len(), "{v}: every reply scored");
        if v == "human_annotations" {
            // The regression set: 88/100 annotations reach the goal in the graph.
            assert_eq!(
                report.metrics["goal_evaluation"]["task_success_rate"],
                json!(0.88)
            );
            let reached = report.instances.iter().filter(|r| r.success).count();
            assert_eq!(reached, 88);
        }
        let summary = parity_common::read_json(
            &dir.join(format!("official_code_symbolic_output/summary/{v}.json")),
        );
        parity_common::compare(&summary, &report.metrics, v, &mut diffs);
    }
    parity_common::assert_no_diffs(&diffs);
}

/// The human annotations from the package, each as a reply.
fn human_replies(data: &EaiData) -> Vec<(String, String)> {
    let set = data.pair(pair()).unwrap();
    set.iter()
        .map(|inst| {
            let eaiw::data::InstanceData::BehaviorActionSequencing(a) = &inst.data else {
                panic!("BEHAVIOR AS instance")
            };
            (
                inst.id.to_string(),
                serde_json::to_string(&a.human_actions).unwrap(),
            )
        })
        .collect()
}

/// (task success, execution success) of the human annotations under `rules`.
fn human_rates(data: &EaiData, rules: InitRules) -> (f64, f64) {
    let results: Vec<bas::AsResult> = human_replies(data)
        .iter()
        .map(|(id, reply)| bas::score(&bh_scene::scene(data, id, rules).unwrap(), id, Some(reply)))
        .collect();
    let m = bas::summarize(&results.iter().collect::<Vec<_>>());
    (
        m["goal_evaluation"]["task_success_rate"].as_f64().unwrap(),
        m["trajectory_evaluation"]["execution_success_rate"]
            .as_f64()
            .unwrap(),
    )
}

/// The effect of each initial-state rule on the human annotations, as the
/// reference shim's switches measured it (eai-behavior.md §8.3).
#[test]
fn init_rules_ablation_on_the_human_annotations() {
    let data = EaiData::fetch_and_open().unwrap();
    let all = InitRules::default();
    assert_eq!(human_rates(&data, all), (0.88, 0.95));
    assert_eq!(human_rates(&data, InitRules::NONE), (0.77, 0.85));
    let no_floor = InitRules {
        furniture_on_floor: false,
        ..all
    };
    assert_eq!(human_rates(&data, no_floor), (0.87, 0.95));
    let no_carton = InitRules {
        cartons_open: false,
        ..all
    };
    assert_eq!(human_rates(&data, no_carton), (0.79, 0.85));
}

/// `eaiw eval --json` on real model outputs equals the official code on the symbolic shim.
#[test]
fn peer_outputs_scored_end_to_end_by_eaiw_eval() {
    let Some(input) =
        common::require_shared("peer-outputs/v2/behavior_action_sequencing_outputs.json")
    else {
        return;
    };
    let report = parity_common::assert_eval_matches(
        "behavior",
        "action_sequencing",
        &input,
        "bh_action_sequencing_peer_v2_summary.json",
    );
    assert_eq!(report["scored"], json!(100));
}
