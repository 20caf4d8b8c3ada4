//! Typed dev instances and their ground truth, one variant per env × task pair.
//! Field names follow the official files where a value crosses into EAI formats.

use super::ids::InstanceId;
use super::pair::{Env, Pair, Task};
use serde::Serialize;
use std::sync::Arc;

/// One dev instance of one pair: what the model is given and what it is scored against.
#[derive(Debug, Clone, Serialize)]
pub struct Instance {
    pub id: InstanceId,
    /// VirtualHome task category ("Wash clothes") or BEHAVIOR activity ("bottling_fruit").
    pub task_name: String,
    /// The natural-language instruction: VirtualHome's script description, BEHAVIOR's goal sentence.
    pub instruction: String,
    /// The organizers' pre-generated prompt, where the package ships one.
    pub official_prompt: Option<OfficialPrompt>,
    pub data: InstanceData,
}

/// The organizers' prompt for one instance, verbatim from the package.
#[derive(Debug, Clone, Serialize)]
pub struct OfficialPrompt {
    /// The shared system prompt of the pair, where the package has one.
    pub system: Option<String>,
    pub user: String,
}

/// What is specific to the pair.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "pair", rename_all = "snake_case")]
pub enum InstanceData {
    VirtualhomeGoalInterpretation(VhScript),
    VirtualhomeSubgoalDecomposition(VhScript),
    VirtualhomeActionSequencing(VhScript),
    VirtualhomeTransitionModeling {
        script: VhScript,
        transition: VhTransition,
    },
    BehaviorGoalInterpretation(BhGoals),
    BehaviorSubgoalDecomposition(BhSubgoals),
    BehaviorActionSequencing(BhActions),
    BehaviorTransitionModeling(BhTransition),
}

impl InstanceData {
    pub fn pair(&self) -> Pair {
        use InstanceData::*;
        let (env, task) = match self {
            VirtualhomeGoalInterpretation(_) => (Env::VirtualHome, Task::GoalInterpretation),
            VirtualhomeSubgoalDecomposition(_) => (Env::VirtualHome, Task::SubgoalDecomposition),
            VirtualhomeActionSequencing(_) => (Env::VirtualHome, Task::ActionSequencing),
            VirtualhomeTransitionModeling { .. } => (Env::VirtualHome, Task::TransitionModeling),
            BehaviorGoalInterpretation(_) => (Env::Behavior, Task::GoalInterpretation),
            BehaviorSubgoalDecomposition(_) => (Env::Behavior, Task::SubgoalDecomposition),
            BehaviorActionSequencing(_) => (Env::Behavior, Task::ActionSequencing),
            BehaviorTransitionModeling(_) => (Env::Behavior, Task::TransitionModeling),
        };
        Pair::new(env, task)
    }

    /// The VirtualHome script behind the instance, for VirtualHome pairs.
    pub fn vh_script(&self) -> Option<&VhScript> {
        use InstanceData::*;
        match self {
            VirtualhomeGoalInterpretation(s)
            | VirtualhomeSubgoalDecomposition(s)
            | VirtualhomeActionSequencing(s)
            | VirtualhomeTransitionModeling { script: s, .. } => Some(s),
            _ => None,
        }
    }
}

// ---------------------------------------------------------------- VirtualHome

/// A VirtualHome scene-1 script: its goal annotation and the human program.
#[derive(Debug, Clone, Serialize)]
pub struct VhScript {
    /// The package's file id (`27_2`).
    pub file_id: String,
    /// The annotated goal (`vh_goal` of `task_state_LTL_formula_accurate.json`).
    pub goal: VhGoal,
    /// The LTL-style goal (`tl_goal`), absent for the four instances with empty goals.
    pub tl_goal: Option<String>,
    /// The human program of `executable_programs/.../file<ID>.txt`.
    pub program: Vec<ProgramStep>,
}

/// Node, edge and action goals of a VirtualHome instance.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct VhGoal {
    pub nodes: Vec<VhNodeGoal>,
    pub edges: Vec<VhEdgeGoal>,
    /// Action goals; `"A|B"` means any of A, B.
    pub actions: Vec<String>,
}

/// A goal on one object's state: `washing_machine.1001 is ON`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct VhNodeGoal {
    pub id: u32,
    pub class_name: String,
    pub state: String,
}

/// A goal on a relation between two objects: `soap.1002 ON washing_machine.1001`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct VhEdgeGoal {
    pub from_id: u32,
    pub relation_type: String,
    pub to_id: u32,
}

/// One line of a VirtualHome program: `[PUTBACK] <soap> (1.1002) <washing_machine> (1.1001)`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ProgramStep {
    pub action: String,
    pub args: Vec<ProgramArg>,
}

/// An object argument of a program step.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ProgramArg {
    pub name: String,
    pub id: u32,
}

impl std::fmt::Display for ProgramStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}]", self.action)?;
        for a in &self.args {
            write!(f, " <{}> ({})", a.name, a.id)?;
        }
        Ok(())
    }
}

/// Transition-modeling data of a VirtualHome instance.
#[derive(Debug, Clone, Serialize)]
pub struct VhTransition {
    /// The PDDL problem (`problem_pddl/<Task_Name>/<ID>.pddl`).
    pub problem_pddl: String,
    /// A plan for that problem under the gold domain, one step per entry
    /// (`gold_pddl_plan.json`; empty when the file has none): the candidate
    /// the planner shortcut validates first.
    pub planner_plan: Vec<String>,
    /// Names of the gold actions the instance needs (`id2action.json`).
    pub gold_actions: Vec<String>,
    /// Predicate categories the instance is scored in (`id2category_2.json`).
    pub categories: Vec<String>,
}

// ---------------------------------------------------------------- BEHAVIOR

/// A BDDL literal: `(not (inside peach.n.03_1 jar.n.01_1))`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize)]
pub struct Literal {
    pub negated: bool,
    pub predicate: String,
    pub args: Vec<String>,
}

impl std::fmt::Display for Literal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let inner = std::iter::once(self.predicate.as_str())
            .chain(self.args.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(" ");
        if self.negated {
            write!(f, "(not ({inner}))")
        } else {
            write!(f, "({inner})")
        }
    }
}

/// BEHAVIOR goal interpretation (`all_conditions.json`, `all_objects.json`).
#[derive(Debug, Clone, Serialize)]
pub struct BhGoals {
    /// Initial literals, in the file's order.
    pub initial: Vec<Literal>,
    /// One entry per top-level goal conjunct; each holds its alternative ground options.
    pub goal_options: Vec<Vec<Vec<Literal>>>,
    /// Legal objects with their possible unary states (`all_objects.json`).
    pub objects: Vec<BhObject>,
}

/// An object of a BEHAVIOR scene with the unary states it can have.
#[derive(Debug, Clone, Serialize)]
pub struct BhObject {
    pub name: String,
    pub states: Vec<String>,
}

/// The parsed BDDL of an activity (`behavior_bddl_info/<demo>.json`) and its source.
#[derive(Debug, Clone, Serialize)]
pub struct Bddl {
    /// `:init` terms, flat as in the file (`["not", "sliced", "strawberry.n.01_1"]`).
    pub initial_condition: Vec<Vec<String>>,
    /// Top-level `:goal` terms, flat, quantifiers unexpanded.
    pub goal_condition: Vec<Vec<String>>,
    /// The ground goal options (`task.ground_goal_state_options`), flat literals.
    pub goal_options: Vec<Vec<Vec<String>>>,
    /// BDDL object → synset (`strawberry.n.01_1` → `strawberry.n.01`), in `:objects` order.
    pub name_category: Vec<(String, String)>,
    /// The BDDL problem text (`pddl_behavior/<demo>.pddl`).
    pub problem: String,
}

/// BEHAVIOR action sequencing: the activity and the human demonstration.
#[derive(Debug, Clone, Serialize)]
pub struct BhActions {
    pub scene_id: String,
    pub bddl: Arc<Bddl>,
    /// The human action annotation (`human_annotations/<demo>.json`).
    pub human_actions: Vec<BhAction>,
}

/// One action of a BEHAVIOR action sequence: `RIGHT_GRASP strawberry_0`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct BhAction {
    pub action: String,
    pub object: String,
}

/// BEHAVIOR subgoal decomposition: the activity and the official initial goal check.
#[derive(Debug, Clone, Serialize)]
pub struct BhSubgoals {
    pub scene_id: String,
    pub bddl: Arc<Bddl>,
    /// `error_list_dict.json[demo]`: the goal check on the initial state.
    pub initial_check: InitialGoalCheck,
}

/// The official goal check of a BEHAVIOR scene before any action.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct InitialGoalCheck {
    pub success: bool,
    /// Top-level goal terms as the check saw them.
    pub subgoals: Vec<Vec<String>>,
    pub subgoal_success: Vec<bool>,
}

/// BEHAVIOR transition modeling.
#[derive(Debug, Clone, Serialize)]
pub struct BhTransition {
    /// The problem shown to the model (`problem_pddl.json[demo].problem_pddl`).
    pub problem_pddl: String,
    /// The gold plan in that problem's names (`problem_pddl.json[demo].actions`).
    pub gold_plan: Vec<String>,
    /// The planner problem the scorer uses (`resources/behavior/problem_pddl/<demo>.pddl`).
    pub planner_problem: String,
    /// A plan for the planner problem under the gold domain
    /// (`resources/behavior/gold_pddl_plan.json`; empty when it has none).
    pub planner_plan: Vec<String>,
    /// Names of the gold actions the instance needs (`id2action.json`).
    pub gold_actions: Vec<String>,
    /// Predicate categories the instance is scored in (`id2category_2.json`).
    pub categories: Vec<String>,
}

/// A gold action definition for transition modeling (`gold_action.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct ActionDefinition {
    pub action_name: String,
    pub action_parameters: String,
    pub action_preconditions: String,
    pub action_effects: String,
}
