//! Scene building against the reference export `../shared/parity/behavior/symbolic_scenes.json`
//! (objects, initial state, official truncated goal options, initial goal check) for all 100 demos.

mod common;
mod parity_common;

use eaiw::data::EaiData;
use eaiw::sim::behavior::InitRules;
use eaiw::sim::behavior::scene::Kind;
use eaiw::task::bh_scene;
use serde_json::{Value, json};

fn kind(k: Kind) -> &'static str {
    match k {
        Kind::Floor => "floor",
        Kind::Scene => "scene",
        Kind::Added => "added",
        Kind::Agent => "agent",
    }
}

#[test]
fn scenes_match_the_reference_export() {
    let Some(path) = common::require_shared("parity/behavior/symbolic_scenes.json") else {
        return;
    };
    let want: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let data = EaiData::fetch_and_open().unwrap();
    let mut diffs = Vec::new();
    let demos = want.as_object().unwrap();
    assert_eq!(demos.len(), 100, "the reference export covers every demo");
    for (demo, w) in demos {
        let scene = bh_scene::scene(&data, demo, InitRules::default()).unwrap();
        let objects: Vec<Value> = scene
            .objects
            .iter()
            .map(|o| {
                if o.kind == Kind::Agent {
                    return json!({"bddl_name": o.bddl_name, "kind": "agent"});
                }
                let mut props: Vec<&str> = o.props.iter().map(|p| p.name()).collect();
                props.sort();
                json!({"bddl_name": o.bddl_name, "ig_name": o.ig_name, "ig_category": o.ig_category,
                       "kind": kind(o.kind), "room": o.room, "sliceable_parts": o.parts,
                       "unary_properties": props,
                       "volume": (o.volume * 1e6).round() / 1e6})
            })
            .collect();
        let want_objects: Vec<Value> = w["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                if o["kind"] == "agent" {
                    return json!({"bddl_name": o["bddl_name"], "kind": "agent"});
                }
                json!({"bddl_name": o["bddl_name"], "ig_name": o["ig_name"], "ig_category": o["ig_category"],
                       "kind": o["kind"], "room": o["room"], "sliceable_parts": o["sliceable_parts"],
                       "unary_properties": o["unary_properties"],
                       "volume": (o["volume_heuristic"].as_f64().unwrap() * 1e6).round() / 1e6})
            })
            .collect();
        if objects != want_objects {
            diffs.push(format!(
                "{demo}: objects\n  got  {objects:?}\n  want {want_objects:?}"
            ));
        }
        let sd = scene.initial.state_dict();
        let mut unary: Vec<Value> = sd
            .nodes
            .iter()
            .flat_map(|(n, s)| s.states.iter().map(move |st| json!([st, n])))
            .collect();
        unary.sort_by_key(|v| v.to_string());
        let mut rel: Vec<Value> = sd.edges.iter().map(|(f, r, t)| json!([r, f, t])).collect();
        rel.sort_by_key(|v| v.to_string());
        let sorted = |v: &Value| {
            let mut v = v.as_array().unwrap().clone();
            v.sort_by_key(|x| x.to_string());
            v
        };
        if unary != sorted(&w["initial_state"]["unary_true"]) {
            diffs.push(format!(
                "{demo}: unary {unary:?} vs {}",
                w["initial_state"]["unary_true"]
            ));
        }
        if rel != sorted(&w["initial_state"]["relations"]) {
            diffs.push(format!(
                "{demo}: relations {rel:?} vs {}",
                w["initial_state"]["relations"]
            ));
        }
        let goals = w["goal_conditions"].as_array().unwrap();
        if goals.len() != scene.goals.len() {
            diffs.push(format!(
                "{demo}: {} goals vs {}",
                scene.goals.len(),
                goals.len()
            ));
        }
        for (i, (g, wg)) in scene.goals.iter().zip(goals).enumerate() {
            if json!(g.terms) != wg["terms"] {
                diffs.push(format!(
                    "{demo} goal {i}: terms {:?} vs {}",
                    g.terms, wg["terms"]
                ));
            }
            let opts: Vec<Value> = g
                .options
                .iter()
                .map(|o| Value::Array(o.iter().map(|l| l.to_json()).collect()))
                .collect();
            if Value::Array(opts.clone()) != wg["official_flattened_options"] {
                diffs.push(format!(
                    "{demo} goal {i}: {} options vs {}",
                    opts.len(),
                    wg["official_flattened_options"]
                        .as_array()
                        .map_or(0, Vec::len)
                ));
            }
        }
        let check = sd.check(&scene.goals, &|b| scene.ig(b).map(str::to_string));
        let want_check = &w["initial_subgoal_success"]["symbolic"];
        match check {
            Ok(c) if json!(c.subgoal_success) == *want_check => {}
            other => diffs.push(format!("{demo}: initial check {other:?} vs {want_check}")),
        }
    }
    parity_common::assert_no_diffs(&diffs);
}

/// The initial graph check against the official one (`error_list_dict.json`,
/// iGibson's physical initial state) on the 97 demos whose goal definitions
/// agree: 352/355 goals with `:init` alone, 354/355 with the `extra_nextto` rule.
#[test]
fn initial_goal_check_against_the_official_error_list() {
    use eaiw::data::{Env, InstanceData, Pair, Task};
    let data = EaiData::fetch_and_open().unwrap();
    let set = data
        .pair(Pair::new(Env::Behavior, Task::SubgoalDecomposition))
        .unwrap();
    let count = |rules: InitRules| {
        let (mut agree, mut total) = (0, 0);
        for inst in set.iter() {
            let InstanceData::BehaviorSubgoalDecomposition(sd) = &inst.data else {
                panic!()
            };
            let scene = bh_scene::scene(&data, &inst.id.to_string(), rules).unwrap();
            let terms: Vec<Vec<String>> = scene.goals.iter().map(|g| g.terms.clone()).collect();
            if terms != sd.initial_check.subgoals {
                continue;
            }
            let check = scene
                .initial
                .state_dict()
                .check(&scene.goals, &|b| scene.ig(b).map(str::to_string))
                .unwrap();
            total += check.subgoal_success.len();
            agree += check
                .subgoal_success
                .iter()
                .zip(&sd.initial_check.subgoal_success)
                .filter(|(a, b)| a == b)
                .count();
        }
        (agree, total)
    };
    let only_init = InitRules {
        extra_nextto: false,
        ..InitRules::default()
    };
    assert_eq!(count(only_init), (352, 355));
    assert_eq!(count(InitRules::default()), (354, 355));
}
