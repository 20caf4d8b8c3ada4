//! The goal counts of the reported branch (`get_action_seq_rst`): its actions
//! replayed from the initial state, each node, edge and action goal checked.

use super::instance::SgInstance;
use super::result::{SgGoalCounts, SgStep};
use super::translate::Act;
use crate::data::{VhEdgeGoal, VhNodeGoal};
use crate::sim::virtualhome::{Rel, St, execute, parse_script_line};
use crate::task::vh_action_sequencing::{GoalCheck, GoalChecks};

/// `get_action_seq_rst`: replay the actions from the initial state and count goals.
pub(super) fn goal_counts(
    inst: &SgInstance,
    actions: &[Act],
) -> Result<(SgGoalCounts, GoalChecks, Vec<SgStep>), String> {
    let scene = &inst.scene;
    let mut state = scene.initial_state();
    let mut steps = Vec::new();
    for a in actions {
        let line = parse_script_line(&a.line).map_err(|e| format!("ScriptParseException: {e}"))?;
        let outcome = execute(scene, &mut state, &line);
        steps.push(SgStep {
            action: a.line.clone(),
            ok: outcome.is_ok(),
            error_type: outcome
                .as_ref()
                .err()
                .and_then(|f| f.code)
                .map(|c| c.name().to_string()),
            change: outcome.unwrap_or_default(),
        });
    }
    let nodes: Vec<GoalCheck<VhNodeGoal>> = inst
        .node_goals
        .iter()
        .map(|g| GoalCheck {
            goal: g.clone(),
            met: scene.class_name(g.id) == Some(g.class_name.as_str())
                && St::parse(&g.state)
                    .is_some_and(|s| s.name() == g.state && state.has_state(scene, g.id, s)),
        })
        .collect();
    let edges: Vec<GoalCheck<VhEdgeGoal>> = inst
        .edge_goals
        .iter()
        .map(|g| GoalCheck {
            goal: g.clone(),
            met: Rel::parse(&g.relation_type)
                .is_some_and(|r| r.name() == g.relation_type && state.has(g.from_id, r, g.to_id)),
        })
        .collect();
    // The official loop stops counting at the first unmet action goal.
    let mut counting = true;
    let goal_actions: Vec<GoalCheck<String>> = inst
        .action_goals
        .iter()
        .map(|goal| {
            counting = counting
                && goal
                    .split('|')
                    .any(|opt| actions.iter().any(|a| a.line.contains(opt)));
            GoalCheck {
                goal: goal.clone(),
                met: counting,
            }
        })
        .collect();
    fn met<G>(checks: &[GoalCheck<G>]) -> usize {
        checks.iter().filter(|c| c.met).count()
    }
    let (node_success, edge_success, action_success) =
        (met(&nodes), met(&edges), met(&goal_actions));
    let counts = SgGoalCounts {
        node_tot: inst.node_goals.len(),
        node_success,
        edge_tot: inst.edge_goals.len(),
        edge_success,
        action_tot: inst.action_goals.len(),
        action_success,
    };
    let checks = GoalChecks {
        nodes,
        edges,
        actions: goal_actions,
    };
    Ok((counts, checks, steps))
}
