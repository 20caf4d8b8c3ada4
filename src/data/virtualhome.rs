//! Loading the VirtualHome scene-1 dev instances of all four tasks from the package.

use super::error::DataError;
use super::ids::InstanceId;
use super::instance::*;
use super::package::Package;
use super::pair::Task;
use serde::Deserialize;
use serde_json::Value;
use std::collections::HashMap;

const RESOURCES: &str = "virtualhome_eval/resources/virtualhome/";
pub(crate) const TASK_STATE: &str =
    "virtualhome_eval/resources/virtualhome/task_state_LTL_formula_accurate.json";
const DATASET: &str = "virtualhome_eval/dataset/programs_processed_precond_nograb_morepreconds/";
const PROGRAMS: &str =
    "executable_programs/TrimmedTestScene1_graph/results_intentions_march-13-18/file";
const GRAPHS: &str =
    "init_and_final_graphs/TrimmedTestScene1_graph/results_intentions_march-13-18/file";
const EVALUATION: &str = "virtualhome_eval/evaluation/";

/// The package member of a script's program text.
pub fn program_member(file_id: &str) -> String {
    format!("{DATASET}{PROGRAMS}{file_id}.txt")
}

/// The package member of a script's initial and final scene graphs.
pub fn graphs_member(file_id: &str) -> String {
    format!("{DATASET}{GRAPHS}{file_id}.json")
}

fn helm_prompts_member(task: Task) -> String {
    format!("{EVALUATION}{}/prompts/helm_prompts.json", task.name())
}

/// One entry of an organizers' prompt file.
#[derive(Deserialize)]
pub(crate) struct HelmPrompt {
    pub identifier: String,
    pub llm_prompt: String,
}

/// The scripts shared by the four VirtualHome tasks, keyed by file id, in the
/// order of `task_state_LTL_formula_accurate.json`.
pub(crate) struct Scripts {
    pub order: Vec<String>,
    pub by_id: HashMap<String, (String, String, VhScript)>,
}

#[derive(Deserialize)]
struct TaskStateEntry {
    vh_goal: RawVhGoal,
    tl_goal: Option<String>,
}

#[derive(Deserialize)]
struct RawVhGoal {
    actions: Vec<String>,
    goal: Vec<Value>,
}

/// Reads every scene-1 script: goal annotation, task name, description, program.
pub(crate) fn load_scripts(pkg: &Package) -> Result<Scripts, DataError> {
    let all: Value = pkg.read_json(TASK_STATE)?;
    let scene = all
        .get("scene_1")
        .and_then(Value::as_object)
        .ok_or_else(|| pkg.format_error(TASK_STATE, "has no `scene_1` object"))?;
    let mut order = Vec::new();
    let mut by_id = HashMap::new();
    for (task_name, scripts) in scene {
        let scripts = scripts.as_object().ok_or_else(|| {
            pkg.format_error(TASK_STATE, format!("scene_1/{task_name} is not an object"))
        })?;
        for (file_id, entry) in scripts {
            let entry: TaskStateEntry = serde_json::from_value(entry.clone()).map_err(|e| {
                pkg.format_error(TASK_STATE, format!("scene_1/{task_name}/{file_id}: {e}"))
            })?;
            let goal = parse_goal(pkg, &entry.vh_goal, task_name, file_id)?;
            let member = program_member(file_id);
            let text = pkg.read_text(&member)?;
            let (header, description, program) = parse_program(&text)
                .map_err(|(line, msg)| pkg.format_error(&member, format!("line {line}: {msg}")))?;
            if header != *task_name {
                return Err(pkg.format_error(
                    &member,
                    format!("line 1 names task `{header}`, the goal file says `{task_name}`"),
                ));
            }
            order.push(file_id.clone());
            let script = VhScript {
                file_id: file_id.clone(),
                goal,
                tl_goal: entry.tl_goal,
                program,
            };
            by_id.insert(file_id.clone(), (task_name.clone(), description, script));
        }
    }
    Ok(Scripts { order, by_id })
}

fn parse_goal(
    pkg: &Package,
    raw: &RawVhGoal,
    task: &str,
    file_id: &str,
) -> Result<VhGoal, DataError> {
    let mut goal = VhGoal {
        actions: raw.actions.clone(),
        ..VhGoal::default()
    };
    let bad =
        |msg: String| pkg.format_error(TASK_STATE, format!("scene_1/{task}/{file_id}: {msg}"));
    for g in &raw.goal {
        let str_field = |k: &str| g.get(k).and_then(Value::as_str).map(str::to_string);
        let id_field = |k: &str| {
            g.get(k)
                .and_then(Value::as_u64)
                .and_then(|v| u32::try_from(v).ok())
        };
        if let (Some(id), Some(class_name), Some(state)) =
            (id_field("id"), str_field("class_name"), str_field("state"))
        {
            goal.nodes.push(VhNodeGoal {
                id,
                class_name,
                state,
            });
        } else if let (Some(from_id), Some(relation_type), Some(to_id)) = (
            id_field("from_id"),
            str_field("relation_type"),
            id_field("to_id"),
        ) {
            goal.edges.push(VhEdgeGoal {
                from_id,
                relation_type,
                to_id,
            });
        } else {
            return Err(bad(format!("goal {g} is neither a node nor an edge goal")));
        }
    }
    Ok(goal)
}

/// Splits a program file into (task name, description, steps). Errors carry
/// the 1-based line number.
pub fn parse_program(text: &str) -> Result<(String, String, Vec<ProgramStep>), (usize, String)> {
    let mut lines = text.lines();
    let header = lines.next().ok_or((1, "empty file".to_string()))?.trim();
    let description = lines.next().unwrap_or("").trim();
    let mut steps = Vec::new();
    for (i, line) in lines.enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        steps.push(parse_step(line).map_err(|msg| (i + 3, msg))?);
    }
    Ok((header.to_string(), description.to_string(), steps))
}

/// `[PUTBACK] <soap> (1.1002) <washing_machine> (1.1001)`
fn parse_step(line: &str) -> Result<ProgramStep, String> {
    let rest = line
        .strip_prefix('[')
        .ok_or_else(|| format!("`{line}` does not start with `[ACTION]`"))?;
    let (action, mut rest) = rest
        .split_once(']')
        .ok_or_else(|| format!("`{line}`: no `]` after the action"))?;
    let mut args = Vec::new();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            break;
        }
        let inner = rest
            .strip_prefix('<')
            .ok_or_else(|| format!("`{line}`: expected `<object>` at `{rest}`"))?;
        let (name, after) = inner
            .split_once('>')
            .ok_or_else(|| format!("`{line}`: unclosed `<`"))?;
        let after = after.trim_start();
        let inner = after
            .strip_prefix('(')
            .ok_or_else(|| format!("`{line}`: expected `(scene.id)` after <{name}>"))?;
        let (num, after) = inner
            .split_once(')')
            .ok_or_else(|| format!("`{line}`: unclosed `(`"))?;
        let id = num
            .rsplit('.')
            .next()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("`{line}`: `({num})` has no numeric object id"))?;
        args.push(ProgramArg {
            name: name.to_string(),
            id,
        });
        rest = after;
    }
    Ok(ProgramStep {
        action: action.to_string(),
        args,
    })
}

/// Builds the instances of one VirtualHome task.
pub(crate) fn load_task(
    pkg: &Package,
    scripts: &Scripts,
    task: Task,
) -> Result<Vec<Instance>, DataError> {
    let prompts: Option<Vec<HelmPrompt>> = match task {
        // The package ships no pre-generated goal-interpretation prompts for VirtualHome.
        Task::GoalInterpretation => None,
        _ => Some(pkg.read_json(&helm_prompts_member(task))?),
    };
    let system = match task {
        Task::SubgoalDecomposition => {
            let member = format!("{EVALUATION}subgoal_decomposition/prompts/system_setup.json");
            let setup: Value = pkg.read_json(&member)?;
            Some(
                setup
                    .get("system_prompt")
                    .and_then(Value::as_str)
                    .ok_or_else(|| pkg.format_error(&member, "has no `system_prompt` string"))?
                    .to_string(),
            )
        }
        _ => None,
    };
    let transition = match task {
        Task::TransitionModeling => Some(TransitionFiles::load(pkg)?),
        _ => None,
    };
    let script_of = |package_id: &str, member: &str| {
        let id = InstanceId::parse(super::pair::Env::VirtualHome, package_id);
        let InstanceId::VirtualHome { file_id, .. } = &id else {
            unreachable!()
        };
        scripts
            .by_id
            .get(file_id)
            .map(|s| (id.clone(), s))
            .ok_or_else(|| {
                pkg.format_error(member, format!("`{package_id}` is not a scene-1 script"))
            })
    };
    let entries: Vec<(String, Option<String>)> = match prompts {
        None => scripts.order.iter().map(|id| (id.clone(), None)).collect(),
        Some(list) => list
            .into_iter()
            .map(|p| (p.identifier, Some(p.llm_prompt)))
            .collect(),
    };
    let prompts_member = helm_prompts_member(task);
    let mut out = Vec::with_capacity(entries.len());
    for (package_id, prompt) in entries {
        let (id, (task_name, description, script)) = script_of(&package_id, &prompts_member)?;
        let data = match task {
            Task::GoalInterpretation => InstanceData::VirtualhomeGoalInterpretation(script.clone()),
            Task::SubgoalDecomposition => {
                InstanceData::VirtualhomeSubgoalDecomposition(script.clone())
            }
            Task::ActionSequencing => InstanceData::VirtualhomeActionSequencing(script.clone()),
            Task::TransitionModeling => {
                let files = transition.as_ref().expect("loaded for this task");
                InstanceData::VirtualhomeTransitionModeling {
                    script: script.clone(),
                    transition: files.instance(pkg, &script.file_id, task_name)?,
                }
            }
        };
        out.push(Instance {
            id,
            task_name: task_name.clone(),
            instruction: description.clone(),
            official_prompt: prompt.map(|user| OfficialPrompt {
                system: system.clone(),
                user,
            }),
            data,
        });
    }
    Ok(out)
}

/// The per-instance transition-modeling tables.
struct TransitionFiles {
    id2action: HashMap<String, Vec<String>>,
    id2category: HashMap<String, Vec<String>>,
    plans: HashMap<String, Vec<String>>,
}

impl TransitionFiles {
    fn load(pkg: &Package) -> Result<Self, DataError> {
        Ok(TransitionFiles {
            id2action: pkg.read_json(&format!("{RESOURCES}id2action.json"))?,
            id2category: pkg.read_json(&format!("{RESOURCES}id2category_2.json"))?,
            plans: pkg.read_json(&format!("{RESOURCES}gold_pddl_plan.json"))?,
        })
    }

    fn instance(
        &self,
        pkg: &Package,
        file_id: &str,
        task_name: &str,
    ) -> Result<VhTransition, DataError> {
        let missing = |file: &str| {
            pkg.format_error(
                &format!("{RESOURCES}{file}"),
                format!("has no entry for `{file_id}`"),
            )
        };
        let problem = format!(
            "{RESOURCES}problem_pddl/{}/{file_id}.pddl",
            task_name.replace(' ', "_")
        );
        Ok(VhTransition {
            problem_pddl: pkg.read_text(&problem)?,
            planner_plan: self.plans.get(file_id).cloned().unwrap_or_default(),
            gold_actions: self
                .id2action
                .get(file_id)
                .cloned()
                .ok_or_else(|| missing("id2action.json"))?,
            categories: self
                .id2category
                .get(file_id)
                .cloned()
                .ok_or_else(|| missing("id2category_2.json"))?,
        })
    }
}

/// The gold action definitions of transition modeling, in file order.
pub(crate) fn load_gold_actions(pkg: &Package) -> Result<Vec<ActionDefinition>, DataError> {
    super::read_gold_actions(pkg, &format!("{RESOURCES}gold_action.json"))
}

/// The VirtualHome domain header (types and predicates, no actions).
pub(crate) const DOMAIN: &str = "virtualhome_eval/resources/virtualhome/virtualhome_pd.pddl";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn program_lines_parse_with_objects_and_ids() {
        let text = "Wash clothes\nPut the soap in.\n\n\n[WALK] <dining_room> (1.201)\n[PUTBACK] <soap> (1.1002) <washing_machine> (1.1001)\n";
        let (task, desc, steps) = parse_program(text).unwrap();
        assert_eq!(task, "Wash clothes");
        assert_eq!(desc, "Put the soap in.");
        assert_eq!(steps.len(), 2);
        assert_eq!(steps[1].action, "PUTBACK");
        assert_eq!(steps[1].args[1].id, 1001);
        assert_eq!(
            steps[1].to_string(),
            "[PUTBACK] <soap> (1002) <washing_machine> (1001)"
        );
    }

    #[test]
    fn a_bad_program_line_is_located() {
        let text = "T\nD\n\n[WALK] <a> (1.2)\nWALK a\n";
        let (line, msg) = parse_program(text).unwrap_err();
        assert_eq!(line, 5);
        assert!(msg.contains("WALK a"), "{msg}");
        let (line, _) = parse_program("T\nD\n[WALK] <a> (1.x)").unwrap_err();
        assert_eq!(line, 3);
    }
}
