//! Loading the 100 BEHAVIOR dev demos of all four tasks from the package.

use super::error::DataError;
use super::ids::InstanceId;
use super::instance::*;
use super::package::Package;
use super::pair::Task;
use super::virtualhome::HelmPrompt;
use serde::Deserialize;
use serde_json::Value;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

const DATA: &str = "behavior_eval/data/";
const EVALUATION: &str = "behavior_eval/evaluation/";
const GI: &str = "behavior_eval/evaluation/goal_interpretation/resources/";
const TM: &str = "behavior_eval/evaluation/transition_modeling/resources/";
/// Where the official scorer keeps BEHAVIOR transition-modeling data.
const TM_SCORING: &str = "virtualhome_eval/resources/behavior/";

/// The BEHAVIOR domain header (types and predicates, no actions) the scorer completes.
pub(crate) const DOMAIN: &str = "virtualhome_eval/resources/behavior/behavior_pd.pddl";

#[derive(Deserialize)]
struct DemoStats {
    task: String,
    scene_id: String,
}

/// What every BEHAVIOR task shares: the demo list, activities, scenes and
/// instructions, and each demo's parsed BDDL (read once, shared by action
/// sequencing and subgoal decomposition).
pub(crate) struct Demos {
    order: Vec<String>,
    stats: HashMap<String, DemoStats>,
    instructions: HashMap<String, String>,
    bddl: Mutex<HashMap<String, Arc<Bddl>>>,
}

impl Demos {
    fn bddl(&self, pkg: &Package, demo: &str) -> Result<Arc<Bddl>, DataError> {
        if let Some(b) = self
            .bddl
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(demo)
        {
            return Ok(b.clone());
        }
        let parsed = Arc::new(bddl(pkg, demo)?);
        self.bddl
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(demo.to_string(), parsed.clone());
        Ok(parsed)
    }
}

pub(crate) fn load_demos(pkg: &Package) -> Result<Demos, DataError> {
    let order: Vec<String> = pkg.read_json(&format!("{DATA}demo_names.json"))?;
    let stats: HashMap<String, DemoStats> = pkg.read_json(&format!("{DATA}demo_stats.json"))?;
    let instructions_member = format!("{GI}data/instructions_by_activity_name.json");
    let instructions: HashMap<String, String> = pkg.read_json(&instructions_member)?;
    for demo in &order {
        let activity = &stats
            .get(demo)
            .ok_or_else(|| {
                pkg.format_error(
                    &format!("{DATA}demo_stats.json"),
                    format!("has no entry for `{demo}`"),
                )
            })?
            .task;
        if !instructions.contains_key(activity) {
            return Err(pkg.format_error(
                &instructions_member,
                format!("has no instruction for `{activity}`"),
            ));
        }
    }
    Ok(Demos {
        order,
        stats,
        instructions,
        bddl: Mutex::default(),
    })
}

fn system_prompt(pkg: &Package, member: &str) -> Result<String, DataError> {
    let setup: Value = pkg.read_json(member)?;
    setup
        .get("system_prompt")
        .and_then(Value::as_str)
        .map(str::to_string)
        .ok_or_else(|| pkg.format_error(member, "has no `system_prompt` string"))
}

/// Looks a demo up in a per-demo table, naming the table when it is missing.
fn entry<'a, T>(
    pkg: &Package,
    table: &'a HashMap<String, T>,
    member: &str,
    demo: &str,
) -> Result<&'a T, DataError> {
    table
        .get(demo)
        .ok_or_else(|| pkg.format_error(member, format!("has no entry for `{demo}`")))
}

/// Builds the instances of one BEHAVIOR task.
pub(crate) fn load_task(
    pkg: &Package,
    demos: &Demos,
    task: Task,
) -> Result<Vec<Instance>, DataError> {
    let (prompts, system) = prompts(pkg, task)?;
    let loader = TaskFiles::load(pkg, task)?;
    let mut out = Vec::with_capacity(demos.order.len());
    for demo in &demos.order {
        let stats = &demos.stats[demo];
        let user = prompts.get(demo).cloned();
        out.push(Instance {
            id: InstanceId::Behavior(demo.clone()),
            task_name: stats.task.clone(),
            instruction: demos.instructions[&stats.task].clone(),
            official_prompt: user.map(|user| OfficialPrompt {
                system: system.clone(),
                user,
            }),
            data: loader.instance(pkg, demos, demo, &stats.scene_id)?,
        });
    }
    Ok(out)
}

/// The organizers' prompts of a task by demo, and its system prompt if any.
fn prompts(
    pkg: &Package,
    task: Task,
) -> Result<(HashMap<String, String>, Option<String>), DataError> {
    Ok(match task {
        // The evaluator reads `llm_prompts.json`; `prompts/user_prompts.json` names one
        // cleaning_up_after_a_meal demo differently (Merom_1 for Wainscott_0).
        Task::GoalInterpretation => (
            pkg.read_json(&format!("{GI}data/llm_prompts.json"))?,
            Some(system_prompt(
                pkg,
                &format!("{GI}prompts/system_setup.json"),
            )?),
        ),
        Task::SubgoalDecomposition => {
            let dir = format!("{EVALUATION}subgoal_decomposition/resources/prompts/");
            (
                helm_by_id(pkg, &format!("{dir}helm_prompts.json"))?,
                Some(system_prompt(pkg, &format!("{dir}system_setup.json"))?),
            )
        }
        Task::ActionSequencing => (
            helm_by_id(
                pkg,
                &format!("{EVALUATION}action_sequencing/resources/prompts/helm_prompts.json"),
            )?,
            None,
        ),
        Task::TransitionModeling => (
            helm_by_id(pkg, &format!("{TM}prompts/helm_prompts.json"))?,
            None,
        ),
    })
}

fn helm_by_id(pkg: &Package, member: &str) -> Result<HashMap<String, String>, DataError> {
    let list: Vec<HelmPrompt> = pkg.read_json(member)?;
    Ok(list
        .into_iter()
        .map(|p| (p.identifier, p.llm_prompt))
        .collect())
}

#[derive(Deserialize)]
struct GiConditions {
    initial_conditions: serde_json::Map<String, Value>,
    goal_conditions: serde_json::Map<String, Value>,
}

#[derive(Deserialize)]
struct BddlInfo {
    initial_condition: Vec<Vec<String>>,
    goal_condition: Vec<Vec<String>>,
    goal_option: Vec<Vec<Vec<String>>>,
    name_category: serde_json::Map<String, Value>,
}

#[derive(Deserialize)]
struct TmProblem {
    problem_pddl: String,
    actions: Vec<String>,
}

/// The tables a task reads once, before building each demo.
enum TaskFiles {
    Goals {
        conditions: HashMap<String, GiConditions>,
        objects: HashMap<String, serde_json::Map<String, Value>>,
    },
    Actions,
    Subgoals {
        checks: HashMap<String, InitialGoalCheck>,
    },
    Transition {
        problems: HashMap<String, TmProblem>,
        id2action: HashMap<String, Vec<String>>,
        id2category: HashMap<String, Vec<String>>,
        plans: HashMap<String, Vec<String>>,
    },
}

const GI_CONDITIONS: &str =
    "behavior_eval/evaluation/goal_interpretation/resources/data/all_conditions.json";
const GI_OBJECTS: &str =
    "behavior_eval/evaluation/goal_interpretation/resources/data/all_objects.json";
const SD_CHECKS: &str =
    "behavior_eval/evaluation/subgoal_decomposition/resources/error_list_dict.json";
const TM_PROBLEMS: &str =
    "behavior_eval/evaluation/transition_modeling/resources/problem_pddl.json";

impl TaskFiles {
    fn load(pkg: &Package, task: Task) -> Result<Self, DataError> {
        Ok(match task {
            Task::GoalInterpretation => TaskFiles::Goals {
                conditions: pkg.read_json(GI_CONDITIONS)?,
                objects: pkg.read_json(GI_OBJECTS)?,
            },
            Task::ActionSequencing => TaskFiles::Actions,
            Task::SubgoalDecomposition => TaskFiles::Subgoals {
                checks: pkg.read_json(SD_CHECKS)?,
            },
            Task::TransitionModeling => TaskFiles::Transition {
                problems: pkg.read_json(TM_PROBLEMS)?,
                id2action: pkg.read_json(&format!("{TM_SCORING}id2action.json"))?,
                id2category: pkg.read_json(&format!("{TM_SCORING}id2category_2.json"))?,
                plans: pkg.read_json(&format!("{TM_SCORING}gold_pddl_plan.json"))?,
            },
        })
    }

    fn instance(
        &self,
        pkg: &Package,
        demos: &Demos,
        demo: &str,
        scene_id: &str,
    ) -> Result<InstanceData, DataError> {
        Ok(match self {
            TaskFiles::Goals {
                conditions,
                objects,
            } => {
                let cond = entry(pkg, conditions, GI_CONDITIONS, demo)?;
                let objs = entry(pkg, objects, GI_OBJECTS, demo)?;
                InstanceData::BehaviorGoalInterpretation(goals(pkg, demo, cond, objs)?)
            }
            TaskFiles::Actions => {
                let member = format!(
                    "{EVALUATION}action_sequencing/resources/human_annotations/{demo}.json"
                );
                InstanceData::BehaviorActionSequencing(BhActions {
                    scene_id: scene_id.to_string(),
                    bddl: demos.bddl(pkg, demo)?,
                    human_actions: pkg.read_json(&member)?,
                })
            }
            TaskFiles::Subgoals { checks } => {
                InstanceData::BehaviorSubgoalDecomposition(BhSubgoals {
                    scene_id: scene_id.to_string(),
                    bddl: demos.bddl(pkg, demo)?,
                    initial_check: entry(pkg, checks, SD_CHECKS, demo)?.clone(),
                })
            }
            TaskFiles::Transition {
                problems,
                id2action,
                id2category,
                plans,
            } => {
                let problem = entry(pkg, problems, TM_PROBLEMS, demo)?;
                InstanceData::BehaviorTransitionModeling(BhTransition {
                    problem_pddl: problem.problem_pddl.clone(),
                    gold_plan: problem.actions.clone(),
                    planner_plan: plans.get(demo).cloned().unwrap_or_default(),
                    planner_problem: pkg
                        .read_text(&format!("{TM_SCORING}problem_pddl/{demo}.pddl"))?,
                    gold_actions: entry(
                        pkg,
                        id2action,
                        &format!("{TM_SCORING}id2action.json"),
                        demo,
                    )?
                    .clone(),
                    categories: entry(
                        pkg,
                        id2category,
                        &format!("{TM_SCORING}id2category_2.json"),
                        demo,
                    )?
                    .clone(),
                })
            }
        })
    }
}

fn bddl(pkg: &Package, demo: &str) -> Result<Bddl, DataError> {
    let info_member = format!("{TM}behavior_bddl_info/{demo}.json");
    let info: BddlInfo = pkg.read_json(&info_member)?;
    let name_category = info
        .name_category
        .into_iter()
        .map(|(k, v)| match v {
            Value::String(s) => Ok((k, s)),
            other => Err(pkg.format_error(
                &info_member,
                format!("name_category[{k}] is {other}, not a synset string"),
            )),
        })
        .collect::<Result<_, _>>()?;
    Ok(Bddl {
        initial_condition: info.initial_condition,
        goal_condition: info.goal_condition,
        goal_options: info.goal_option,
        name_category,
        problem: pkg.read_text(&format!("{TM}pddl_behavior/{demo}.pddl"))?,
    })
}

fn goals(
    pkg: &Package,
    demo: &str,
    cond: &GiConditions,
    objects: &serde_json::Map<String, Value>,
) -> Result<BhGoals, DataError> {
    let bad = |what: String| pkg.format_error(GI_CONDITIONS, format!("{demo}: {what}"));
    let initial = cond
        .initial_conditions
        .iter()
        .map(|(k, v)| {
            nested_literal(v)
                .ok_or_else(|| bad(format!("initial_conditions[{k}] = {v} is not a literal")))
        })
        .collect::<Result<_, _>>()?;
    let mut goal_options = Vec::new();
    for (k, options) in &cond.goal_conditions {
        let bad_goal = || {
            bad(format!(
                "goal_conditions[{k}] is not a list of options of literals"
            ))
        };
        let options = options.as_array().ok_or_else(bad_goal)?;
        let mut parsed = Vec::with_capacity(options.len());
        for option in options {
            let lits = option.as_array().ok_or_else(bad_goal)?;
            parsed.push(
                lits.iter()
                    .map(|l| nested_literal(l).ok_or_else(bad_goal))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        goal_options.push(parsed);
    }
    let objects = objects
        .iter()
        .map(|(name, states)| {
            let states = states
                .as_array()
                .and_then(|a| a.iter().map(|s| s.as_str().map(str::to_string)).collect())
                .ok_or_else(|| {
                    pkg.format_error(
                        GI_OBJECTS,
                        format!("{demo}/{name}: states are not a list of strings"),
                    )
                })?;
            Ok(BhObject {
                name: name.clone(),
                states,
            })
        })
        .collect::<Result<_, DataError>>()?;
    Ok(BhGoals {
        initial,
        goal_options,
        objects,
    })
}

/// `["inside", "a", "b"]` or `["not", ["inside", "a", "b"]]`.
fn nested_literal(v: &Value) -> Option<Literal> {
    let items = v.as_array()?;
    if items.len() == 2 && items[0] == "not" && items[1].is_array() {
        let inner = nested_literal(&items[1])?;
        return (!inner.negated).then_some(Literal {
            negated: true,
            ..inner
        });
    }
    let words: Vec<&str> = items.iter().map(Value::as_str).collect::<Option<_>>()?;
    let (predicate, args) = words.split_first()?;
    Some(Literal {
        negated: false,
        predicate: predicate.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
    })
}

/// The gold action definitions of BEHAVIOR transition modeling, in file order.
pub(crate) fn load_gold_actions(pkg: &Package) -> Result<Vec<ActionDefinition>, DataError> {
    super::read_gold_actions(pkg, &format!("{TM_SCORING}gold_action.json"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn literals_read_both_polarities() {
        let l = nested_literal(&json!(["not", ["inside", "a", "b"]])).unwrap();
        assert!(l.negated);
        assert_eq!(l.to_string(), "(not (inside a b))");
        let l = nested_literal(&json!(["sliced", "peach.n.03_1"])).unwrap();
        assert_eq!(l.to_string(), "(sliced peach.n.03_1)");
    }

    #[test]
    fn malformed_literals_are_refused() {
        for v in [
            json!([]),
            json!(["not", ["not", ["open", "x"]]]),
            json!(["open", 3]),
            json!("open x"),
        ] {
            assert!(nested_literal(&v).is_none(), "{v}");
        }
    }
}
