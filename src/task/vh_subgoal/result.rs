//! What scoring one reply gives: the official category, the reported
//! branch's actions, errors and replayed steps, and its goal counts.

use super::instance::SgInstance;
use crate::sim::virtualhome::StepChange;
use crate::task::vh_action_sequencing::GoalChecks;
use serde::Serialize;

/// The official report kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SgCategory {
    NotParseable,
    Hallucination,
    Runtime,
    GoalUnreachable,
    Correct,
}

/// One error entry of the reported branch.
#[derive(Debug, Clone, Serialize)]
pub struct SgError {
    /// `MISSING_STEP`, ..., `GOAL_FAILED`.
    pub error_type: String,
    pub subgoal: Option<String>,
    pub action: Option<String>,
    pub messages: Vec<String>,
}

/// Goal counts of the chosen action list (`my_scene_evaluate`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SgGoalCounts {
    pub node_tot: usize,
    pub node_success: usize,
    pub edge_tot: usize,
    pub edge_success: usize,
    pub action_tot: usize,
    pub action_success: usize,
}

/// One action of the reported branch replayed from the initial state, with
/// the state change it caused.
#[derive(Debug, Clone, Serialize)]
pub struct SgStep {
    pub action: String,
    pub ok: bool,
    pub error_type: Option<String>,
    pub change: StepChange,
}

/// The result of one instance.
#[derive(Debug, Clone, Serialize)]
pub struct SgResult {
    pub id: String,
    pub category: SgCategory,
    /// The exception text (NotParseable) or the check that failed.
    pub message: String,
    pub executable: bool,
    pub incorrect_param_length: bool,
    pub object_not_in_scene: bool,
    pub unknown_primitive: bool,
    /// The subgoals after parsing, one per line of `output`.
    pub subgoals: Vec<String>,
    /// The reported branch: its actions and errors.
    pub actions: Vec<String>,
    pub errors: Vec<SgError>,
    /// The reported actions replayed from the initial state (what the goal counts see).
    pub steps: Vec<SgStep>,
    /// Counts for Runtime / GoalUnreachable / Correct; raw goal totals with 0
    /// successes otherwise.
    pub goals: SgGoalCounts,
    /// Each goal and whether the official count includes it (action goals up
    /// to the first unmet one); empty where the reply never reached the check.
    pub goal_checks: GoalChecks,
    /// An `or` with differing alternatives (the official pick is random).
    pub nondeterministic: bool,
}

impl SgResult {
    pub(super) fn new(inst: &SgInstance, category: SgCategory, message: String) -> SgResult {
        SgResult {
            id: inst.id.clone(),
            category,
            message,
            executable: false,
            incorrect_param_length: false,
            object_not_in_scene: false,
            unknown_primitive: false,
            subgoals: Vec::new(),
            actions: Vec::new(),
            errors: Vec::new(),
            steps: Vec::new(),
            goals: SgGoalCounts {
                node_tot: inst.node_goals.len(),
                edge_tot: inst.raw_edge_goals,
                action_tot: inst.action_goals.len(),
                ..SgGoalCounts::default()
            },
            goal_checks: GoalChecks::default(),
            nondeterministic: false,
        }
    }
}
