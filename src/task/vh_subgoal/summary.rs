//! The official summary over the results of a file (`summary.json` keys,
//! fractions rounded to 4 digits).

use super::result::{SgCategory, SgGoalCounts, SgResult};
use std::collections::HashMap;

/// The official summary, in `summary.json` order (fractions rounded to 4 digits).
pub fn summarize(results: &[SgResult]) -> Vec<(String, f64)> {
    // Results are keyed by identifier: a later duplicate replaces an earlier one.
    let mut by_id: HashMap<&str, &SgResult> = HashMap::new();
    for r in results {
        by_id.insert(r.id.as_str(), r);
    }
    let all: Vec<&SgResult> = by_id.into_values().collect();
    let n = all.len();
    let count = |f: &dyn Fn(&SgResult) -> usize| all.iter().map(|r| f(r)).sum::<usize>();
    let cat = |c: SgCategory| count(&|r| (r.category == c) as usize);
    let runtime = |t: &str| {
        count(&|r| {
            if matches!(r.category, SgCategory::Runtime | SgCategory::Correct) {
                r.errors.iter().filter(|e| e.error_type == t).count()
            } else {
                0
            }
        })
    };
    let with_additional = count(&|r| {
        (matches!(r.category, SgCategory::Runtime | SgCategory::Correct)
            && r.errors.iter().any(|e| e.error_type == "ADDITIONAL_STEP")) as usize
    });
    let param =
        count(&|r| (r.category == SgCategory::Hallucination && r.incorrect_param_length) as usize);
    let frac = |a: usize, b: usize| {
        if b == 0 {
            0.0
        } else {
            format!("{:.4}", a as f64 / b as f64).parse().unwrap_or(0.0)
        }
    };
    let g = |f: &dyn Fn(&SgGoalCounts) -> usize| all.iter().map(|r| f(&r.goals)).sum::<usize>();
    let (nt, ns) = (g(&|c| c.node_tot), g(&|c| c.node_success));
    let (et, es) = (g(&|c| c.edge_tot), g(&|c| c.edge_success));
    let (at, asu) = (g(&|c| c.action_tot), g(&|c| c.action_success));
    let executable = count(&|r| {
        (matches!(
            r.category,
            SgCategory::Correct | SgCategory::GoalUnreachable
        ) || (r.category == SgCategory::Runtime && r.executable)) as usize
    });
    vec![
        (
            "trajectory_evaluation.execution_success_rate".into(),
            frac(executable, n),
        ),
        (
            "trajectory_evaluation.grammar_error.parsing".into(),
            frac(cat(SgCategory::NotParseable), n),
        ),
        (
            "trajectory_evaluation.grammar_error.hallucination".into(),
            frac(cat(SgCategory::Hallucination) - param, n),
        ),
        (
            "trajectory_evaluation.grammar_error.predicate_argument_number".into(),
            frac(param, n),
        ),
        (
            "trajectory_evaluation.runtime_error.wrong_order".into(),
            frac(runtime("WRONG_TEMPORAL_ORDER"), n),
        ),
        (
            "trajectory_evaluation.runtime_error.missing_step".into(),
            frac(runtime("MISSING_STEP"), n),
        ),
        (
            "trajectory_evaluation.runtime_error.additional_step".into(),
            frac(with_additional, n),
        ),
        (
            "trajectory_evaluation.runtime_error.affordance".into(),
            frac(runtime("AFFORDANCE_ERROR"), n),
        ),
        (
            "goal_evaluation.task_success_rate".into(),
            frac(cat(SgCategory::Correct), n),
        ),
        ("goal_evaluation.state_goal".into(), frac(ns, nt)),
        ("goal_evaluation.relation_goal".into(), frac(es, et)),
        ("goal_evaluation.action_goal".into(), frac(asu, at)),
        (
            "goal_evaluation.overall_goal".into(),
            frac(ns + es + asu, nt + et + at),
        ),
    ]
}
