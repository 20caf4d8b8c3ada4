//! Building a BEHAVIOR demo's symbolic scene from the loaded package data:
//! the BDDL problem of the action-sequencing instance, its official prompt
//! (for the BDDL → iGibson names) and the goal-interpretation object states.

use super::error::ScoreError;
use crate::data::{EaiData, Env, InstanceData, Pair, Task};
use crate::sim::behavior::{InitRules, Scene};
use std::collections::HashMap;

/// The scene of `demo` under `rules`.
pub fn scene(data: &EaiData, demo: &str, rules: InitRules) -> Result<Scene, ScoreError> {
    let actions = data.pair(Pair::new(Env::Behavior, Task::ActionSequencing))?;
    let goals = data.pair(Pair::new(Env::Behavior, Task::GoalInterpretation))?;
    let inst = actions.find(demo)?;
    let InstanceData::BehaviorActionSequencing(a) = &inst.data else {
        return Err(ScoreError::Scene(
            demo.into(),
            "not a BEHAVIOR action-sequencing instance".into(),
        ));
    };
    let prompt = inst.official_prompt.as_ref().map(|p| p.user.as_str()).ok_or_else(|| {
        ScoreError::Scene(
            demo.into(),
            "the package has no action-sequencing prompt for it (helm_prompts.json), so its object names are unknown".into(),
        )
    })?;
    let gi = goals.find(demo)?;
    let InstanceData::BehaviorGoalInterpretation(g) = &gi.data else {
        return Err(ScoreError::Scene(
            demo.into(),
            "not a BEHAVIOR goal-interpretation instance".into(),
        ));
    };
    let states: HashMap<String, Vec<String>> = g
        .objects
        .iter()
        .map(|o| (o.name.clone(), o.states.clone()))
        .collect();
    let id = inst.id.to_string();
    Scene::build(&id, &a.bddl.problem, prompt, &states, rules)
        .map_err(|e| ScoreError::Scene(id.clone(), e.to_string()))
}
