//! BEHAVIOR variables: goal interpretation's objects, initial literals and
//! instruction JSON; transition modeling's action skeletons; the organizers'
//! action-sequencing and subgoal variables ([`super::bh_organizers`]) and the
//! BDDL views our templates use for those two tasks.

use super::bh_organizers::OrganizersVars;
use super::{Drafts, Vars, definition_text, fill_scaffold, predicates_block, section};
use crate::data::*;
use crate::py::PyVal;
use crate::py::dumps::json_dumps_indent4;
use serde_json::json;
use std::collections::HashMap;
use std::sync::Arc;

pub(super) struct Shared {
    /// Action sequencing's instances, whose prompts carry the BDDL → iGibson
    /// name mapping (both action sequencing and subgoal decomposition need it).
    mapping_source: Option<Arc<InstanceSet>>,
    gold: HashMap<String, ActionDefinition>,
    predicates: String,
}

impl Shared {
    pub(super) fn load(data: &EaiData, task: Task) -> Result<Self, DataError> {
        let mapping_source = match task {
            Task::ActionSequencing | Task::SubgoalDecomposition => {
                Some(data.pair(Pair::new(Env::Behavior, Task::ActionSequencing))?)
            }
            _ => None,
        };
        Ok(if task == Task::TransitionModeling {
            Shared {
                mapping_source,
                gold: data
                    .gold_actions(Env::Behavior)?
                    .into_iter()
                    .map(|a| (a.action_name.clone(), a))
                    .collect(),
                predicates: predicates_block(&data.domain_pddl(Env::Behavior)?),
            }
        } else {
            Shared {
                mapping_source,
                gold: HashMap::new(),
                predicates: String::new(),
            }
        })
    }

    pub(super) fn fill(
        &self,
        data: &EaiData,
        drafts: Option<&dyn Drafts>,
        inst: &Instance,
        vars: &mut Vars,
    ) -> Result<(), DataError> {
        match &inst.data {
            InstanceData::BehaviorGoalInterpretation(g) => fill_goals(inst, g, vars),
            InstanceData::BehaviorSubgoalDecomposition(s) => {
                let o = self.organizers(data, inst, &s.bddl)?;
                vars.set("relevant_objects", o.relevant_objects());
                vars.set("initial_states", o.initial_states());
                vars.set("goal_states", o.goal_states());
                fill_bddl(&s.bddl, vars)
            }
            InstanceData::BehaviorActionSequencing(a) => {
                let o = self.organizers(data, inst, &a.bddl)?;
                vars.set("init_state", o.init_state());
                vars.set("target_state", o.target_state());
                vars.set("obj_list", o.obj_list());
                fill_bddl(&a.bddl, vars);
                let place = |e| {
                    data.package().format_error(
                        "behavior_eval/evaluation/transition_modeling/resources/pddl_behavior",
                        format!("the scaffold's draft problem of {}: {e}", inst.id),
                    )
                };
                fill_scaffold(drafts, |d| d.behavior(inst), place, vars)?;
            }
            InstanceData::BehaviorTransitionModeling(t) => self.fill_transition(t, vars),
            _ => unreachable!("a BEHAVIOR pair has BEHAVIOR data"),
        }
        Ok(())
    }

    /// The organizers' variables of `inst`, with the name mapping of its demo's
    /// action-sequencing prompt.
    fn organizers(
        &self,
        data: &EaiData,
        inst: &Instance,
        bddl: &Bddl,
    ) -> Result<OrganizersVars, DataError> {
        const AS_PROMPTS: &str =
            "behavior_eval/evaluation/action_sequencing/resources/prompts/helm_prompts.json";
        let demo = inst.id.to_string();
        let prompt = self
            .mapping_source
            .as_ref()
            .and_then(|set| set.get(&demo))
            .and_then(|i| i.official_prompt.as_ref())
            .map(|p| p.user.as_str())
            .ok_or_else(|| {
                data.package()
                    .format_error(AS_PROMPTS, format!("{demo}: no action-sequencing prompt"))
            })?;
        OrganizersVars::new(&bddl.problem, prompt).map_err(|e| {
            data.package()
                .format_error(AS_PROMPTS, format!("{demo}: {e}"))
        })
    }

    fn fill_transition(&self, t: &BhTransition, vars: &mut Vars) {
        // The organizers collect the plan's action names in a Python set (hash-seeded
        // order); we keep the order of first use in the gold plan.
        let mut names: Vec<&str> = Vec::new();
        for step in &t.gold_plan {
            let name = step.split(' ').next().unwrap_or("").trim();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        let mut handlers = String::new();
        let mut full = String::new();
        for name in &names {
            let params = self
                .gold
                .get(*name)
                .map(|a| a.action_parameters.as_str())
                .unwrap_or("()");
            handlers.push_str(&format!(
                "(:action {name})\n:parameters {params}\n:precondition ()\n:effect ()\n)\n"
            ));
            if let Some(a) = self.gold.get(*name) {
                full.push_str(&definition_text(a));
            }
        }
        // The package's prompts show the problem without its `(same_obj a a)`
        // identity facts (an older problem_pddl.json); the full text is kept too.
        vars.set("problem_file", without_identity_facts(&t.problem_pddl));
        vars.set("problem_file_full", t.problem_pddl.clone());
        vars.set("action_handler", handlers);
        vars.set("action_names", names.join(", "));
        vars.set("gold_action_definitions", full);
        vars.set("domain_predicates", self.predicates.clone());
    }
}

/// `problem` without its ` (same_obj …)` facts.
pub(crate) fn without_identity_facts(problem: &str) -> String {
    let mut out = String::with_capacity(problem.len());
    let mut rest = problem;
    while let Some(i) = rest.find(" (same_obj ") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        match after.find(')') {
            Some(j) => rest = &after[j + 1..],
            None => {
                rest = &rest[i..];
                break;
            }
        }
    }
    out.push_str(rest);
    out
}

fn literal_py(l: &Literal) -> PyVal {
    let inner = PyVal::strs(std::iter::once(&l.predicate).chain(&l.args));
    if l.negated {
        PyVal::List(vec![PyVal::str("not"), inner])
    } else {
        inner
    }
}

fn fill_goals(inst: &Instance, g: &BhGoals, vars: &mut Vars) {
    vars.set(
        "object_in_scene",
        g.objects
            .iter()
            .map(|o| format!("{}: {}", o.name, PyVal::strs(&o.states).repr()))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    vars.set(
        "all_initial_states",
        g.initial
            .iter()
            .map(|l| literal_py(l).repr())
            .collect::<Vec<_>>()
            .join("\n"),
    );
    vars.set(
        "instructions_str",
        json_dumps_indent4(
            &json!({"Task Name": inst.task_name, "Goal Instructions": inst.instruction}),
        ),
    );
    vars.set(
        "initial_states_bddl",
        g.initial
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join("\n"),
    );
    let objects: Vec<_> = g
        .objects
        .iter()
        .map(|o| json!({"name": o.name, "possible_states": o.states}))
        .collect();
    vars.set(
        "relevant_objects_json",
        serde_json::to_string_pretty(&objects).unwrap_or_default(),
    );
}

/// A flat BDDL term (`["not", "sliced", "x"]`) in BDDL syntax.
fn flat_term(t: &[String]) -> String {
    match t.split_first() {
        Some((first, rest)) if first == "not" => format!("(not ({}))", rest.join(" ")),
        _ => format!("({})", t.join(" ")),
    }
}

fn fill_bddl(b: &Bddl, vars: &mut Vars) {
    vars.set(
        "bddl_objects",
        b.name_category
            .iter()
            .map(|(n, c)| format!("{n} - {c}"))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    vars.set(
        "bddl_initial",
        b.initial_condition
            .iter()
            .map(|t| flat_term(t))
            .collect::<Vec<_>>()
            .join("\n"),
    );
    vars.set("bddl_goal", goal_section(&b.problem));
}

/// The `(:goal …)` section of a BDDL problem, balanced parentheses, or empty.
fn goal_section(problem: &str) -> String {
    section(problem, "(:goal").unwrap_or_default().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_print_as_python_lists() {
        let l = Literal {
            negated: true,
            predicate: "inside".into(),
            args: vec!["a.n.01_1".into(), "b.n.01_1".into()],
        };
        assert_eq!(
            literal_py(&l).repr(),
            "['not', ['inside', 'a.n.01_1', 'b.n.01_1']]"
        );
    }

    #[test]
    fn identity_facts_are_dropped() {
        assert_eq!(
            without_identity_facts("(:init (ontop a b) (same_obj a a) (same_obj b b))"),
            "(:init (ontop a b))"
        );
    }

    #[test]
    fn goal_section_is_balanced() {
        let p = "(define (problem x) (:init (a b)) (:goal (and (c d) (not (e f)))) )";
        assert_eq!(goal_section(p), "(:goal (and (c d) (not (e f))))");
        assert_eq!(
            flat_term(&["not".into(), "sliced".into(), "x".into()]),
            "(not (sliced x))"
        );
    }
}
