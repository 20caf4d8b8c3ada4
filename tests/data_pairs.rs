//! Loading every pair from the pinned package: counts, aliases, and spot checks
//! against the package files and the facts documented in docs/EAI notes.

use eaiw::data::{EaiData, Env, InstanceData, InstanceId, Pair, Task};
use serde_json::Value;
use std::collections::{BTreeMap, HashSet};
use std::sync::OnceLock;

fn data() -> &'static EaiData {
    static DATA: OnceLock<EaiData> = OnceLock::new();
    DATA.get_or_init(|| EaiData::fetch_and_open().expect("fetch and open the EAI package"))
}

fn pair(env: Env, task: Task) -> std::sync::Arc<eaiw::data::InstanceSet> {
    data().pair(Pair::new(env, task)).unwrap()
}

#[test]
fn every_pair_loads_with_the_documented_counts() {
    let expected = [
        (Env::VirtualHome, Task::GoalInterpretation, 342),
        (Env::VirtualHome, Task::SubgoalDecomposition, 338),
        (Env::VirtualHome, Task::ActionSequencing, 342),
        (Env::VirtualHome, Task::TransitionModeling, 296),
        (Env::Behavior, Task::GoalInterpretation, 100),
        (Env::Behavior, Task::SubgoalDecomposition, 100),
        (Env::Behavior, Task::ActionSequencing, 100),
        (Env::Behavior, Task::TransitionModeling, 100),
    ];
    for (env, task, n) in expected {
        let set = pair(env, task);
        assert_eq!(set.len(), n, "{env} {task}");
        for inst in set.iter() {
            assert_eq!(inst.data.pair(), Pair::new(env, task));
            assert!(!inst.instruction.is_empty(), "{}: no instruction", inst.id);
            let has_prompt = !(env == Env::VirtualHome && task == Task::GoalInterpretation);
            assert_eq!(inst.official_prompt.is_some(), has_prompt, "{}", inst.id);
        }
        let ids: HashSet<_> = set.iter().map(|i| i.id.clone()).collect();
        assert_eq!(ids.len(), n, "{env} {task}: identifiers are unique");
    }
}

#[test]
fn virtualhome_goal_totals_match_the_annotation_statistics() {
    // eai-virtualhome.md §2: 340 node goals, 299 edge goals, 162 action goals over 342 instances.
    let set = pair(Env::VirtualHome, Task::GoalInterpretation);
    let (mut nodes, mut edges, mut actions) = (0, 0, 0);
    let mut states = BTreeMap::new();
    for inst in set.iter() {
        let s = inst.data.vh_script().unwrap();
        nodes += s.goal.nodes.len();
        edges += s.goal.edges.len();
        actions += s.goal.actions.len();
        for g in &s.goal.nodes {
            *states.entry(g.state.as_str()).or_insert(0) += 1;
        }
    }
    assert_eq!((nodes, edges, actions), (340, 299, 162));
    assert_eq!(states["ON"], 152);
    assert_eq!(states["PLUGGED_IN"], 98);
    let empty: Vec<String> = set
        .iter()
        .filter(|i| i.data.vh_script().unwrap().tl_goal.is_none())
        .map(|i| i.id.package_form(Task::GoalInterpretation))
        .collect();
    let mut empty_sorted = empty.clone();
    empty_sorted.sort();
    assert_eq!(empty_sorted, ["339_1", "627_1", "84_1", "93_1"]);
}

#[test]
fn wash_clothes_27_2_matches_the_package_files() {
    let set = pair(Env::VirtualHome, Task::GoalInterpretation);
    let inst = set.get("27_2").unwrap();
    assert_eq!(inst.task_name, "Wash clothes");
    let s = inst.data.vh_script().unwrap();
    let states: Vec<_> = s
        .goal
        .nodes
        .iter()
        .map(|g| (g.id, g.state.as_str()))
        .collect();
    assert_eq!(
        states,
        [(1001, "CLOSED"), (1001, "ON"), (1001, "PLUGGED_IN")]
    );
    let edges: Vec<_> = s
        .goal
        .edges
        .iter()
        .map(|e| (e.from_id, e.relation_type.as_str(), e.to_id))
        .collect();
    assert_eq!(edges, [(1003, "ON", 1001), (1002, "ON", 1001)]);
    assert!(
        s.tl_goal
            .as_deref()
            .unwrap()
            .starts_with("(CLOSED(washing_machine.1001) and")
    );
    assert_eq!(s.program.len(), 14);
    assert_eq!(s.program[0].to_string(), "[WALK] <dining_room> (201)");

    // Cross-check every script's goal against the raw JSON file.
    let raw: Value = data()
        .package()
        .read_json("virtualhome_eval/resources/virtualhome/task_state_LTL_formula_accurate.json")
        .unwrap();
    for inst in set.iter() {
        let s = inst.data.vh_script().unwrap();
        let entry = &raw["scene_1"][&inst.task_name][&s.file_id]["vh_goal"];
        assert_eq!(
            entry["goal"].as_array().unwrap().len(),
            s.goal.nodes.len() + s.goal.edges.len(),
            "{}",
            inst.id
        );
        assert_eq!(
            entry["actions"].as_array().unwrap().len(),
            s.goal.actions.len()
        );
    }
}

#[test]
fn action_goals_keep_their_alternatives() {
    let set = pair(Env::VirtualHome, Task::ActionSequencing);
    let s = set.get("scene_1_188_1").unwrap().data.vh_script().unwrap();
    assert_eq!(s.goal.actions, ["TOUCH|PUSH"]);
    assert!(
        s.tl_goal
            .as_deref()
            .unwrap()
            .starts_with("(exists x0. ((TOUCH(x0) or PUSH(x0)))")
    );
}

#[test]
fn virtualhome_aliases_and_hints() {
    let set = pair(Env::VirtualHome, Task::GoalInterpretation);
    let a = set.get("scene_1_429_1").unwrap();
    let b = set.get("429_1").unwrap();
    assert_eq!(a.id, b.id);
    assert_eq!(a.task_name, "Pet cat");
    assert_eq!(a.id.to_string(), "scene_1_429_1");

    let err = set.find("scene_2_429_1").unwrap_err().to_string();
    assert!(
        err.contains("only scene 1 has public ground truth"),
        "{err}"
    );
    let err = set.find("429").unwrap_err().to_string();
    assert!(
        err.contains("did you mean") && err.contains("scene_1_429_1"),
        "{err}"
    );
    let err = set.find("no-such-thing").unwrap_err().to_string();
    assert!(
        err.contains("eaiw instances --env virtualhome --task goal_interpretation"),
        "{err}"
    );
}

#[test]
fn subgoal_decomposition_uses_the_scene_prefixed_identifiers_and_skips_empty_goals() {
    let set = pair(Env::VirtualHome, Task::SubgoalDecomposition);
    for empty in ["339_1", "627_1", "84_1", "93_1"] {
        assert!(
            set.get(empty).is_none(),
            "{empty} has no goal and no prompt"
        );
    }
    let inst = set.get("27_2").unwrap();
    assert_eq!(
        inst.id.package_form(Task::SubgoalDecomposition),
        "scene_1_27_2"
    );
    let prompt = inst.official_prompt.as_ref().unwrap();
    assert!(
        prompt
            .system
            .as_deref()
            .unwrap()
            .starts_with("# Background Introduction")
    );
    assert!(prompt.user.contains("Task category is Wash clothes"));
}

#[test]
fn transition_modeling_instances_are_the_success_tasks() {
    let set = pair(Env::VirtualHome, Task::TransitionModeling);
    let success: Vec<String> = data()
        .package()
        .read_json("virtualhome_eval/resources/virtualhome/success_task.json")
        .unwrap();
    let ours: HashSet<String> = set
        .iter()
        .map(|i| i.id.package_form(Task::TransitionModeling))
        .collect();
    assert_eq!(ours, success.into_iter().collect());
    let InstanceData::VirtualhomeTransitionModeling { transition, .. } =
        &set.get("429_1").unwrap().data
    else {
        panic!("wrong variant")
    };
    assert_eq!(transition.gold_actions, ["walk_towards"]);
    assert!(
        transition
            .problem_pddl
            .starts_with("(define (problem Pet_cat)")
    );
    let defs = data().gold_actions(Env::VirtualHome).unwrap();
    assert_eq!(defs.len(), 33);
    assert_eq!(defs[0].action_name, "walk_towards");
    assert!(
        data()
            .domain_pddl(Env::VirtualHome)
            .unwrap()
            .contains("(define (domain virtualhome)")
    );
}

const BOTTLING: &str = "bottling_fruit_0_Wainscott_0_int_0_2021-05-24_19-46-46";

#[test]
fn behavior_goal_interpretation_reads_options_and_objects() {
    let set = pair(Env::Behavior, Task::GoalInterpretation);
    let inst = set
        .get("cleaning_bathtub_0_Pomaria_0_int_0_2021-09-10_16-22-10")
        .unwrap();
    assert_eq!(inst.task_name, "cleaning_bathtub");
    let InstanceData::BehaviorGoalInterpretation(g) = &inst.data else {
        panic!()
    };
    assert_eq!(g.goal_options.len(), 1);
    assert_eq!(
        g.goal_options[0][0][0].to_string(),
        "(not (stained bathtub.n.01_1))"
    );
    assert_eq!(g.initial[0].to_string(), "(stained bathtub.n.01_1)");
    assert_eq!(g.objects[0].name, "sink.n.01_1");
    assert_eq!(g.objects[0].states, ["ToggledOn", "Stained", "Dusty"]);
    // eai-behavior.md §2.1: 294 goals with one option, 37 with two, up to 256.
    let counts: Vec<usize> = set
        .iter()
        .flat_map(|i| match &i.data {
            InstanceData::BehaviorGoalInterpretation(g) => {
                g.goal_options.iter().map(Vec::len).collect()
            }
            _ => vec![],
        })
        .collect();
    assert_eq!(counts.iter().filter(|&&n| n == 1).count(), 294);
    assert_eq!(counts.iter().filter(|&&n| n == 2).count(), 37);
    assert_eq!(counts.iter().max(), Some(&256));
}

#[test]
fn behavior_action_sequencing_and_subgoals_read_bddl_and_annotations() {
    let set = pair(Env::Behavior, Task::ActionSequencing);
    let inst = set.get(BOTTLING).unwrap();
    let InstanceData::BehaviorActionSequencing(a) = &inst.data else {
        panic!()
    };
    assert_eq!(a.scene_id, "Wainscott_0_int");
    assert_eq!(
        (
            a.human_actions[0].action.as_str(),
            a.human_actions[0].object.as_str()
        ),
        ("OPEN", "fridge_97")
    );
    assert_eq!(
        a.bddl.name_category[0],
        ("strawberry.n.01_1".into(), "strawberry.n.01".into())
    );
    assert_eq!(a.bddl.goal_condition.len(), 5);
    assert_eq!(a.bddl.goal_options.len(), 2);
    assert!(
        a.bddl
            .problem
            .starts_with("(define (problem bottling_fruit_0)")
    );

    let set = pair(Env::Behavior, Task::SubgoalDecomposition);
    let InstanceData::BehaviorSubgoalDecomposition(s) = &set.get(BOTTLING).unwrap().data else {
        panic!()
    };
    assert!(!s.initial_check.success);
    assert_eq!(
        s.initial_check.subgoal_success,
        [false, false, true, false, false]
    );
}

#[test]
fn behavior_transition_modeling_reads_the_scoring_tables() {
    let set = pair(Env::Behavior, Task::TransitionModeling);
    let InstanceData::BehaviorTransitionModeling(t) = &set.get(BOTTLING).unwrap().data else {
        panic!()
    };
    let mut actions = t.gold_actions.clone();
    actions.sort();
    assert_eq!(
        actions,
        [
            "grasp",
            "navigate_to",
            "open",
            "place_inside",
            "place_nextto_ontop",
            "release",
            "slice-carvingknife"
        ]
    );
    assert_eq!(t.gold_plan[0], "navigate_to agent_n_01_1 agent_n_01_1");
    assert!(
        t.problem_pddl
            .starts_with("(define (problem bottling_fruit)")
    );
    assert!(!t.planner_problem.is_empty());
    assert_eq!(data().gold_actions(Env::Behavior).unwrap().len(), 30);
}

#[test]
fn behavior_ids_are_demo_names_everywhere() {
    let names: Vec<String> = data()
        .package()
        .read_json("behavior_eval/data/demo_names.json")
        .unwrap();
    for task in Task::ALL {
        let set = pair(Env::Behavior, task);
        let ours: Vec<String> = set.iter().map(|i| i.id.to_string()).collect();
        assert_eq!(ours, names, "{task}");
        assert!(set.iter().all(|i| matches!(i.id, InstanceId::Behavior(_))));
    }
}

#[test]
fn pet_cat_relevant_objects_come_from_the_scene_graphs() {
    let scene = data().vh_scene("429_1").unwrap();
    let ids = scene.relevant_ids();
    assert!(ids.contains(&65) && ids.contains(&1000), "{ids:?}");
    assert_eq!(scene.initial.node(1000).unwrap().class_name, "cat");
}
