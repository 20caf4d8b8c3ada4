//! VirtualHome variables: the relevant-object diff of the initial and final
//! scene graph (`MotionPlanner.filter_unique_subdicts` and the strings its
//! callers build from it), goals and transition-modeling skeletons.
//!
//! Order: the organizers iterate Python sets built from strings and enums, so
//! their order of relevant objects, changed edges and property lists follows
//! the process's hash seed. We print objects by ascending id, properties and
//! states sorted, edges in graph-file order. The text of every line is theirs.

use super::{Drafts, Vars, definition_text, fill_scaffold, predicates_block};
use crate::data::*;
use crate::py::{PyVal, repr_json, str_list};
use serde_json::{Value, json};
use std::collections::HashMap;

const RES: &str = "virtualhome_eval/resources/";

/// Files every instance of a task shares.
pub(super) struct Shared {
    task: Task,
    relation_types: Value,
    action_space: Value,
    rel_obj_pairs: Value,
    object_states: HashMap<String, Vec<String>>,
    gold: HashMap<String, ActionDefinition>,
    predicates: String,
}

impl Shared {
    pub(super) fn load(data: &EaiData, task: Task) -> Result<Self, DataError> {
        let pkg = data.package();
        let (relation_types, action_space, rel_obj_pairs, object_states) =
            if task == Task::GoalInterpretation {
                let raw: serde_json::Map<String, Value> =
                    pkg.read_json(&format!("{RES}object_states_full.json"))?;
                let mut states: HashMap<String, Vec<String>> = HashMap::new();
                for (k, v) in &raw {
                    let list: Vec<String> = v
                        .as_array()
                        .map(|a| {
                            a.iter()
                                .filter_map(|s| s.as_str().map(str::to_string))
                                .collect()
                        })
                        .unwrap_or_default();
                    states.insert(k.clone(), list.clone());
                    // `utils.load_object_states` also files each name without underscores.
                    states.insert(k.replace('_', ""), list);
                }
                (
                    pkg.read_json(&format!("{RES}virtualhome/relation_types.json"))?,
                    pkg.read_json(&format!("{RES}virtualhome/action_space.json"))?,
                    pkg.read_json(&format!("{RES}virtualhome/relation_object_pairs.json"))?,
                    states,
                )
            } else {
                (Value::Null, Value::Null, Value::Null, HashMap::new())
            };
        let (gold, predicates) = if task == Task::TransitionModeling {
            (
                data.gold_actions(Env::VirtualHome)?
                    .into_iter()
                    .map(|a| (a.action_name.clone(), a))
                    .collect(),
                predicates_block(&data.domain_pddl(Env::VirtualHome)?),
            )
        } else {
            (HashMap::new(), String::new())
        };
        Ok(Shared {
            task,
            relation_types,
            action_space,
            rel_obj_pairs,
            object_states,
            gold,
            predicates,
        })
    }

    pub(super) fn fill(
        &self,
        data: &EaiData,
        drafts: Option<&dyn Drafts>,
        inst: &Instance,
        vars: &mut Vars,
    ) -> Result<(), DataError> {
        let script = inst
            .data
            .vh_script()
            .expect("a VirtualHome pair has VirtualHome data");
        if let InstanceData::VirtualhomeTransitionModeling { transition, .. } = &inst.data {
            return self.fill_transition(transition, vars);
        }
        let scene = data.vh_scene(&script.file_id)?;
        let diff = scene.diff();
        match self.task {
            Task::GoalInterpretation => self.fill_goal_interpretation(inst, &scene, &diff, vars),
            Task::SubgoalDecomposition => fill_subgoal(&scene, &diff, &script.goal, vars),
            Task::ActionSequencing => {
                fill_action_sequencing(&scene, &diff, &script.goal, vars);
                let place = |e| {
                    data.package().format_error(
                        &crate::data::graphs_member(&script.file_id),
                        format!("the scaffold's draft problem: {e}"),
                    )
                };
                fill_scaffold(drafts, |d| d.virtualhome(inst, &scene), place, vars)?;
            }
            Task::TransitionModeling => unreachable!("handled above"),
        }
        Ok(())
    }

    fn fill_goal_interpretation(
        &self,
        inst: &Instance,
        scene: &VhScene,
        diff: &SceneDiff,
        vars: &mut Vars,
    ) {
        let mut text = String::new();
        let mut json_objects = Vec::new();
        let mut has_character = false;
        let mut last: Option<(String, String)> = None;
        for id in &diff.relevant {
            let Some(node) = scene.initial.node(*id) else {
                continue;
            };
            has_character |= node.class_name == "character";
            let possible: Vec<String> = self
                .object_states
                .get(&node.class_name)
                .map(|s| s.iter().map(|x| x.to_uppercase()).collect())
                .unwrap_or_default();
            let states = sorted(&node.states);
            text.push_str(&format!(
                "{}, initial states: {}, possible states: {}\n",
                node.class_name,
                str_list(&states),
                str_list(&possible)
            ));
            json_objects.push((node.class_name.clone(), states.clone(), possible.clone()));
            last = Some((str_list(&states), str_list(&possible)));
        }
        if !has_character {
            // The organizers print the *last* object's states for the missing character.
            let (states, possible) = last.unwrap_or_else(|| ("[]".into(), "[]".into()));
            text.push_str(&format!(
                "character, initial states: {states}, possible states: {possible}\n"
            ));
        }
        vars.set("object_in_scene", text);
        vars.set(
            "goal_str",
            format!(
                "Goal name: {}\nGoal description: {}\n",
                inst.task_name, inst.instruction
            ),
        );
        vars.set("relation_types", repr_json(&self.relation_types));
        vars.set("action_space", repr_json(&self.action_space));
        vars.set("rel_obj_pairs", py_sets(&self.rel_obj_pairs).repr());
        vars.set("relevant_objects_json", objects_json(json_objects));
        let mut rel = String::from("| relation | meaning | allowed targets |\n|---|---|---|\n");
        if let Some(map) = self.relation_types.as_object() {
            for (name, meaning) in map {
                let targets = self
                    .rel_obj_pairs
                    .get(name)
                    .and_then(Value::as_array)
                    .map(|a| {
                        a.iter()
                            .filter_map(Value::as_str)
                            .collect::<Vec<_>>()
                            .join(", ")
                    })
                    .unwrap_or_else(|| "any".into());
                rel.push_str(&format!(
                    "| {name} | {} | {targets} |\n",
                    meaning.as_str().unwrap_or("")
                ));
            }
        }
        vars.set("relation_table", rel);
        let mut act = String::from("| action | meaning |\n|---|---|\n");
        if let Some(map) = self.action_space.as_object() {
            for (name, meaning) in map {
                act.push_str(&format!(
                    "| {name} | {} |\n",
                    meaning.as_str().unwrap_or("")
                ));
            }
        }
        vars.set("action_table", act);
    }

    fn fill_transition(&self, t: &VhTransition, vars: &mut Vars) -> Result<(), DataError> {
        let mut handlers = String::new();
        let mut full = String::new();
        for name in &t.gold_actions {
            let params = self
                .gold
                .get(name)
                .map(|a| a.action_parameters.as_str())
                .unwrap_or("()");
            handlers.push_str(&format!(
                "(:action {name}\n  :parameters {params}\n  :precondition ()\n  :effect ()\n)\n"
            ));
            if let Some(a) = self.gold.get(name) {
                full.push_str(&definition_text(a));
            }
        }
        vars.set("problem_file", t.problem_pddl.clone());
        vars.set("action_handlers", handlers);
        vars.set("action_names", t.gold_actions.join(", "));
        vars.set("gold_action_definitions", full);
        vars.set("domain_predicates", self.predicates.clone());
        Ok(())
    }
}

/// The goal-interpretation objects as JSON, in an order the prompt's text
/// also determines (by name, then states): the prompt shows no ids.
pub(crate) fn objects_json(mut objects: Vec<(String, Vec<String>, Vec<String>)>) -> String {
    objects.sort();
    let list: Vec<Value> = objects
        .into_iter()
        .map(|(name, states, possible)| {
            json!({"name": name, "initial_states": states, "possible_states": possible})
        })
        .collect();
    serde_json::to_string_pretty(&list).unwrap_or_default()
}

fn sorted(v: &[String]) -> Vec<String> {
    let mut v = v.to_vec();
    v.sort();
    v
}

/// The organizers' `id_to_name`: initial graph names, then final-graph-only ones.
/// An edge as the organizers' state literal: `RELATION(from.id, to.id)`.
fn edge_literal(scene: &VhScene, relation_type: &str, from: u32, to: u32) -> String {
    format!(
        "{}({}.{from}, {}.{to})",
        state_predicate(&relation(relation_type)),
        name_of(scene, from),
        name_of(scene, to),
    )
}

fn name_of(scene: &VhScene, id: u32) -> String {
    scene
        .initial
        .node(id)
        .or_else(|| scene.final_state.node(id))
        .map(|n| n.class_name.clone())
        .unwrap_or_default()
}

/// `str(GraphNode)`: `<name> (id)`.
fn node_str(graph: &SceneGraph, id: u32) -> String {
    format!(
        "<{}> ({id})",
        graph.node(id).map(|n| n.class_name.as_str()).unwrap_or("")
    )
}

/// `state_transform_dictionary` of the subgoal prompts, for edge relations after [`relation`].
fn state_predicate(relation: &str) -> &str {
    match relation {
        "CLOSE" => "NEXT_TO",
        "SITTINGRELATION" => "ONTOP",
        other => other,
    }
}

fn fill_subgoal(scene: &VhScene, diff: &SceneDiff, goal: &VhGoal, vars: &mut Vars) {
    let none_if_empty = |lines: Vec<String>| {
        if lines.is_empty() {
            "None".to_string()
        } else {
            lines.join("\n")
        }
    };
    let relevant: Vec<String> = scene
        .initial
        .nodes
        .iter()
        .filter(|n| diff.relevant.contains(&n.id))
        .map(|n| {
            format!(
                "| {}.{} | {} | {} |",
                n.class_name,
                n.id,
                n.category.as_deref().unwrap_or("None"),
                str_list(&sorted(&n.properties))
            )
        })
        .collect();
    let mut initial = Vec::new();
    for id in &diff.changed {
        if let Some(n) = scene.initial.node(*id) {
            for s in sorted(&n.states) {
                initial.push(format!("{s}({}.{})", n.class_name, n.id));
            }
        }
    }
    for e in &diff.initial_only_edges {
        // The organizers' BETWEEN pairing never fires (its list starts empty), and CLOSE is skipped.
        if e.relation_type == "BETWEEN" || e.relation_type == "CLOSE" {
            continue;
        }
        initial.push(edge_literal(scene, &e.relation_type, e.from_id, e.to_id));
    }
    let mut finals: Vec<String> = goal
        .nodes
        .iter()
        .map(|n| format!("{}({}.{})", n.state, n.class_name, n.id))
        .collect();
    let mut edges: Vec<String> = Vec::new();
    for e in &goal.edges {
        if e.relation_type == "BETWEEN" {
            continue;
        }
        let p = edge_literal(scene, &e.relation_type, e.from_id, e.to_id);
        if !edges.contains(&p) {
            edges.push(p);
        }
    }
    finals.extend(edges);
    let actions: Vec<String> = goal
        .actions
        .iter()
        .map(|a| {
            a.split('|')
                .map(|x| x.to_uppercase().replace(' ', ""))
                .collect::<Vec<_>>()
                .join(" or ")
        })
        .collect();
    vars.set(
        "necessity",
        if actions.is_empty() { "No" } else { "Yes" }.into(),
    );
    vars.set("relevant_objects", none_if_empty(relevant));
    vars.set("initial_states", none_if_empty(initial));
    vars.set("final_states", none_if_empty(finals));
    vars.set("final_actions", none_if_empty(actions));
}

/// Edge relation names as the subgoal prompt spells them before translation.
fn relation(r: &str) -> String {
    match r {
        "ON" => "ONTOP".into(),
        "SITTING" => "SITTINGRELATION".into(),
        other => other.into(),
    }
}

fn fill_action_sequencing(scene: &VhScene, diff: &SceneDiff, goal: &VhGoal, vars: &mut Vars) {
    let mut objects = String::from("Objects in the scene:\n");
    let mut json_objects = Vec::new();
    for id in &diff.relevant {
        if let Some(n) = scene.initial.node(*id) {
            let props = sorted(&n.properties);
            objects.push_str(&format!(
                "{}, id: {}, properties: {}\n",
                n.class_name,
                n.id,
                str_list(&props)
            ));
            json_objects.push(json!({"id": n.id, "name": n.class_name,
                "properties": props, "initial_states": sorted(&n.states)}));
        }
    }
    objects.push_str("-----------------\n");
    let mut change = String::from("Nodes:\n");
    for id in &diff.changed {
        if let Some(n) = scene.initial.node(*id) {
            change.push_str(&format!(
                "{}, states: {}, properties:{}\n",
                n.class_name,
                str_list(&sorted(&n.states)),
                str_list(&sorted(&n.properties))
            ));
        }
    }
    change.push_str("\nEdges:\n");
    for e in &diff.initial_only_edges {
        let rel = if e.relation_type == "CLOSE" {
            "NEAR"
        } else {
            &e.relation_type
        };
        change.push_str(&format!(
            "{} is {rel} to {}\n",
            node_str(&scene.initial, e.from_id),
            node_str(&scene.initial, e.to_id)
        ));
    }
    change.push_str("-----------------\n");
    let mut nodes = String::new();
    for n in &goal.nodes {
        nodes.push_str(&format!("{} is {}\n", n.class_name, n.state));
    }
    nodes.push_str("-----------------\n");
    let mut edges = String::new();
    for e in &goal.edges {
        edges.push_str(&format!(
            "{} is {} to {}\n",
            name_of(scene, e.from_id),
            e.relation_type,
            name_of(scene, e.to_id)
        ));
    }
    edges.push_str("-----------------\n");
    let actions = if goal.actions.is_empty() {
        "There is no action requirement.\n".to_string()
    } else {
        let mut s = String::from("The following action(s) should be included:\n");
        for a in &goal.actions {
            // As the organizers do: the alternatives joined by " or ", then the raw goal again.
            s.push_str(&a.split('|').collect::<Vec<_>>().join(" or "));
            s.push('\n');
            s.push_str(a);
            s.push('\n');
        }
        s.push_str("-----------------\n");
        s
    };
    vars.set("object_in_scene", objects);
    vars.set("cur_change", change);
    vars.set("node_goals", nodes);
    vars.set("edge_goals", edges);
    vars.set("action_goals", actions);
    vars.set(
        "relevant_objects_json",
        serde_json::to_string_pretty(&json_objects).unwrap_or_default(),
    );
}

/// A dict of lists turned into a dict of sets (`relation_object_paris[k] = set(v)`), file order.
fn py_sets(v: &Value) -> PyVal {
    match v {
        Value::Object(m) => PyVal::Dict(
            m.iter()
                .map(|(k, v)| {
                    let mut seen = Vec::new();
                    for item in v.as_array().into_iter().flatten() {
                        let p = PyVal::from_json(item);
                        if !seen.contains(&p) {
                            seen.push(p);
                        }
                    }
                    (PyVal::str(k.as_str()), PyVal::Set(seen))
                })
                .collect(),
        ),
        other => PyVal::from_json(other),
    }
}
