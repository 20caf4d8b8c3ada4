//! Our richer variables from the organizers' values a prompt holds: what the
//! prompt's content determines is derived (with the package's shared files,
//! never the instance's data); the rest is marked unavailable with the reason,
//! so a template that needs it says so.

use crate::data::{ActionDefinition, DataError, EaiData, Env, Pair, Task};
use crate::py::PyVal;
use crate::py::literal::eval_literal;
use crate::template::vars::{
    Vars, definition_text, predicates_block, scaffold_names, without_identity_facts,
};
use serde_json::json;
use std::collections::HashMap;

/// The package's files the derivations of one pair read.
pub(super) struct Shared {
    pair: Pair,
    gold: HashMap<String, ActionDefinition>,
    predicates: String,
    /// VirtualHome goal interpretation: the order of the sets a prompt prints
    /// in hash-seeded order (allowed targets per relation, possible states per
    /// class), as the package's resource files list them.
    targets: HashMap<String, Vec<String>>,
    possible: HashMap<String, Vec<String>>,
}

const NO_SCENE: &str =
    "it is computed from the instance's scene graph, which a prompt does not hold";
const NO_BDDL: &str =
    "it is computed from the instance's BDDL problem, which a prompt does not hold";
const NO_TEXT: &str = "the organizers' prompt of this pair does not contain it";

impl Shared {
    pub(super) fn load(data: &EaiData, pair: Pair) -> Result<Self, DataError> {
        let (gold, predicates) = if pair.task == Task::TransitionModeling {
            (
                data.gold_actions(pair.env)?
                    .into_iter()
                    .map(|a| (a.action_name.clone(), a))
                    .collect(),
                predicates_block(&data.domain_pddl(pair.env)?),
            )
        } else {
            (HashMap::new(), String::new())
        };
        let (mut targets, mut possible) = (HashMap::new(), HashMap::new());
        if pair == Pair::new(Env::VirtualHome, Task::GoalInterpretation) {
            const RES: &str = "virtualhome_eval/resources/";
            let lists = |member: &str| -> Result<HashMap<String, Vec<String>>, DataError> {
                let raw: serde_json::Map<String, serde_json::Value> =
                    data.package().read_json(&format!("{RES}{member}"))?;
                Ok(raw
                    .into_iter()
                    .map(|(k, v)| {
                        let items = v
                            .as_array()
                            .into_iter()
                            .flatten()
                            .filter_map(|s| s.as_str().map(str::to_string))
                            .collect();
                        (k, items)
                    })
                    .collect())
            };
            targets = lists("virtualhome/relation_object_pairs.json")?;
            for (k, v) in lists("object_states_full.json")? {
                let upper: Vec<String> = v.iter().map(|s| s.to_uppercase()).collect();
                // As `utils.load_object_states`: each name also without underscores.
                possible.insert(k.replace('_', ""), upper.clone());
                possible.insert(k, upper);
            }
        }
        Ok(Shared {
            pair,
            gold,
            predicates,
            targets,
            possible,
        })
    }

    /// The organizers' `values` and what follows from them. `Err` names the
    /// variable whose text does not read and why.
    pub(super) fn derive(&self, values: &[(String, String)]) -> Result<Vars, (String, String)> {
        let mut vars = Vars::default();
        for (k, v) in values {
            vars.set(k, v.clone());
        }
        let get = |name: &str| {
            values
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.clone())
                .unwrap_or_default()
        };
        use Env::*;
        use Task::*;
        let mut unavailable: Vec<(&str, &str)> = Vec::new();
        match (self.pair.env, self.pair.task) {
            (VirtualHome, GoalInterpretation) => {
                let goal = get("goal_str");
                let field = |key: &str| {
                    goal.lines()
                        .find_map(|l| l.strip_prefix(key))
                        .map(str::to_string)
                        .ok_or_else(|| ("goal_str".to_string(), format!("no `{key}` line")))
                };
                vars.set("task_name", field("Goal name: ")?);
                vars.set("instruction", field("Goal description: ")?);
                let relation_types = dict(&get("relation_types"), "relation_types")?;
                let pairs = dict(&get("rel_obj_pairs"), "rel_obj_pairs")?;
                let mut rel =
                    String::from("| relation | meaning | allowed targets |\n|---|---|---|\n");
                for (name, meaning) in &relation_types {
                    let targets = pairs
                        .iter()
                        .find(|(k, _)| k == name)
                        .map(|(_, v)| match v {
                            PyVal::Set(items) | PyVal::List(items) => {
                                let items: Vec<String> =
                                    items.iter().map(PyVal::to_py_str).collect();
                                in_package_order(items, self.targets.get(name)).join(", ")
                            }
                            other => other.to_py_str(),
                        })
                        .unwrap_or_else(|| "any".into());
                    rel.push_str(&format!(
                        "| {name} | {} | {targets} |\n",
                        meaning.to_py_str()
                    ));
                }
                vars.set("relation_table", rel);
                let mut act = String::from("| action | meaning |\n|---|---|\n");
                for (name, meaning) in dict(&get("action_space"), "action_space")? {
                    act.push_str(&format!("| {name} | {} |\n", meaning.to_py_str()));
                }
                vars.set("action_table", act);
                vars.set(
                    "relevant_objects_json",
                    gi_objects(&get("object_in_scene"), &self.possible)?,
                );
            }
            (VirtualHome, SubgoalDecomposition) => unavailable.push(("instruction", NO_TEXT)),
            (VirtualHome, ActionSequencing) => {
                unavailable.extend([
                    ("task_name", NO_TEXT),
                    ("instruction", NO_TEXT),
                    ("relevant_objects_json", NO_SCENE),
                ]);
                unavailable.extend(scaffold_names().map(|n| (n, NO_SCENE)));
            }
            (VirtualHome, TransitionModeling) => {
                unavailable.extend([("task_name", NO_TEXT), ("instruction", NO_TEXT)]);
                self.fill_transition(&get("action_handlers"), &mut vars);
            }
            (Behavior, GoalInterpretation) => {
                let text = get("instructions_str");
                let read: serde_json::Value = serde_json::from_str(&text)
                    .map_err(|e| ("instructions_str".to_string(), format!("not JSON: {e}")))?;
                let field = |key: &str| {
                    read.get(key)
                        .and_then(|v| v.as_str())
                        .map(str::to_string)
                        .ok_or_else(|| {
                            ("instructions_str".to_string(), format!("no string `{key}`"))
                        })
                };
                vars.set("task_name", field("Task Name")?);
                vars.set("instruction", field("Goal Instructions")?);
                let mut bddl = Vec::new();
                for line in get("all_initial_states").lines() {
                    bddl.push(bddl_literal(line).ok_or_else(|| {
                        (
                            "all_initial_states".to_string(),
                            format!("{:?} is not a literal list", super::frame::clip(line)),
                        )
                    })?);
                }
                vars.set("initial_states_bddl", bddl.join("\n"));
                let mut objects = Vec::new();
                for line in get("object_in_scene").lines() {
                    let bad = || {
                        (
                            "object_in_scene".to_string(),
                            format!("{:?} is not `name: [states]`", super::frame::clip(line)),
                        )
                    };
                    let (name, states) = line.split_once(": ").ok_or_else(bad)?;
                    let states = match eval_literal(states) {
                        Ok(PyVal::List(items)) => {
                            items.iter().map(PyVal::to_py_str).collect::<Vec<_>>()
                        }
                        _ => return Err(bad()),
                    };
                    objects.push(json!({"name": name, "possible_states": states}));
                }
                vars.set(
                    "relevant_objects_json",
                    serde_json::to_string_pretty(&objects).unwrap_or_default(),
                );
            }
            (Behavior, SubgoalDecomposition) => unavailable.extend([
                ("instruction", NO_TEXT),
                ("bddl_objects", NO_BDDL),
                ("bddl_initial", NO_BDDL),
                ("bddl_goal", NO_BDDL),
            ]),
            (Behavior, ActionSequencing) => {
                unavailable.extend([
                    ("task_name", NO_TEXT),
                    ("instruction", NO_TEXT),
                    ("bddl_objects", NO_BDDL),
                    ("bddl_initial", NO_BDDL),
                    ("bddl_goal", NO_BDDL),
                ]);
                unavailable.extend(scaffold_names().map(|n| (n, NO_BDDL)));
            }
            (Behavior, TransitionModeling) => {
                unavailable.extend([("task_name", NO_TEXT), ("instruction", NO_TEXT)]);
                let problem = get("problem_file");
                if problem.contains(" (same_obj ") {
                    vars.set("problem_file", without_identity_facts(&problem));
                    vars.set("problem_file_full", problem);
                } else {
                    unavailable.push((
                        "problem_file_full",
                        "this prompt shows the problem without its `same_obj` facts",
                    ));
                }
                self.fill_transition(&get("action_handler"), &mut vars);
            }
        }
        for (name, why) in unavailable {
            vars.mark_unavailable(name, why);
        }
        Ok(vars)
    }

    /// `action_names`, `gold_action_definitions`, `domain_predicates` from the skeletons.
    fn fill_transition(&self, skeletons: &str, vars: &mut Vars) {
        let names: Vec<&str> = skeletons
            .lines()
            .filter_map(|l| l.strip_prefix("(:action "))
            .map(|n| n.trim_end_matches(')').trim())
            .collect();
        vars.set("action_names", names.join(", "));
        vars.set(
            "gold_action_definitions",
            names
                .iter()
                .filter_map(|n| self.gold.get(*n))
                .map(definition_text)
                .collect(),
        );
        vars.set("domain_predicates", self.predicates.clone());
    }
}

/// `relevant_objects_json` from the `name, initial states: [...], possible
/// states: [...]` lines, without the line the organizers add for a missing
/// character (the last line, `character` with the states of the line before).
fn gi_objects(
    text: &str,
    possible_order: &HashMap<String, Vec<String>>,
) -> Result<String, (String, String)> {
    let mut objects = Vec::new();
    for line in text.lines() {
        let bad = || {
            (
                "object_in_scene".to_string(),
                format!(
                    "{:?} is not `name, initial states: [...], possible states: [...]`",
                    super::frame::clip(line)
                ),
            )
        };
        let (name, rest) = line.split_once(", initial states: ").ok_or_else(bad)?;
        let (states, possible) = rest.split_once(", possible states: ").ok_or_else(bad)?;
        let list = |t: &str| match eval_literal(t) {
            Ok(PyVal::List(items)) => Ok(items.iter().map(PyVal::to_py_str).collect::<Vec<_>>()),
            _ => Err(bad()),
        };
        let mut states = list(states)?;
        states.sort();
        let possible = in_package_order(list(possible)?, possible_order.get(name));
        objects.push((name.to_string(), states, possible));
    }
    let characters = objects.iter().filter(|o| o.0 == "character").count();
    if let [.., before, last] = objects.as_slice()
        && last.0 == "character"
        && characters == 1
        && (&last.1, &last.2) == (&before.1, &before.2)
    {
        objects.pop();
    }
    Ok(crate::template::vars::objects_json(objects))
}

/// `items` (a set the prompt printed in hash-seeded order) in the order of
/// `package`, the resource file's list, where both hold the same items.
fn in_package_order(items: Vec<String>, package: Option<&Vec<String>>) -> Vec<String> {
    match package {
        Some(list) => {
            let mut a = items.clone();
            let mut b = list.clone();
            a.sort();
            b.sort();
            b.dedup();
            if a == b { list.clone() } else { items }
        }
        None => items,
    }
}

/// A Python dict literal of `name` as (key, value) pairs, keys as `str()`.
fn dict(text: &str, name: &str) -> Result<Vec<(String, PyVal)>, (String, String)> {
    match eval_literal(text) {
        Ok(PyVal::Dict(items)) => Ok(items.into_iter().map(|(k, v)| (k.to_py_str(), v)).collect()),
        _ => Err((name.to_string(), "not a Python dict literal".into())),
    }
}

/// `['not', ['inside', 'a', 'b']]` → `(not (inside a b))`; `['open', 'a']` → `(open a)`.
fn bddl_literal(line: &str) -> Option<String> {
    let words = |items: &[PyVal]| -> Option<String> {
        let w: Option<Vec<String>> = items
            .iter()
            .map(|i| match i {
                PyVal::Str(s) => Some(s.clone()),
                _ => None,
            })
            .collect();
        w.map(|w| w.join(" "))
    };
    match eval_literal(line).ok()? {
        PyVal::List(items) => match items.as_slice() {
            [PyVal::Str(not), PyVal::List(inner)] if not == "not" => {
                Some(format!("(not ({}))", words(inner)?))
            }
            _ => Some(format!("({})", words(&items)?)),
        },
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_literal_lists_become_bddl() {
        assert_eq!(
            bddl_literal("['not', ['inside', 'a.n.01_1', 'b.n.01_1']]").as_deref(),
            Some("(not (inside a.n.01_1 b.n.01_1))")
        );
        assert_eq!(bddl_literal("['open', 'a']").as_deref(), Some("(open a)"));
        assert_eq!(bddl_literal("open a"), None);
    }
}
