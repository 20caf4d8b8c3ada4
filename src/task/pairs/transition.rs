//! Transition modeling in both environments as a whole-file report: each
//! reply's predicted `(:action …)`s scored against the gold ones
//! ([`transition`]), the completed domains planned by Fast Downward when a
//! planner is there, and the official summary over the file.

use crate::data::{Env, InstanceData, Pair, Task};
use crate::pddl::fast_downward::PlanJob;
use crate::task::error::ScoreError;
use crate::task::outputs::OutputEntry;
use crate::task::pair_scorer::{Context, PairScorer, canonical_vh};
use crate::task::record::{InstanceRecord, Report, Verdict};
use crate::task::{lenient, transition};
use serde_json::{Value, json};

/// Transition modeling in one environment.
pub struct TransitionModeling(pub Env);

impl PairScorer for TransitionModeling {
    fn pair(&self) -> Pair {
        Pair::new(self.0, Task::TransitionModeling)
    }

    fn uses_planner(&self) -> bool {
        true
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let pair = self.pair();
        let set = cx.data.pair(pair)?;
        let tables = transition::tables(cx.data, pair.env)?;
        let known = transition::success_ids(cx.data, pair.env)?;
        let mut skipped = Vec::new();
        let mut crash = None;
        let (mut scored, mut jobs) = (Vec::new(), Vec::new());
        for e in entries {
            let package_id = match pair.env {
                Env::VirtualHome => canonical_vh(&e.identifier)
                    .strip_prefix("scene_1_")
                    .map(str::to_string)
                    .unwrap_or_default(),
                Env::Behavior => e.identifier.clone(),
            };
            let inst = set
                .get(&e.identifier)
                .filter(|_| known.contains(&package_id));
            let Some(inst) = inst else {
                if !e.identifier.starts_with("scene_") || e.identifier.starts_with("scene_1_") {
                    crash.get_or_insert(format!(
                        "{}: not in success_task.json; the official evaluator then fails (TypeError writing its log)",
                        e.identifier
                    ));
                }
                skipped.push(e.identifier.clone());
                continue;
            };
            let (gold_names, categories, problem, plan) = match &inst.data {
                InstanceData::VirtualhomeTransitionModeling { transition: t, .. } => (
                    &t.gold_actions,
                    &t.categories,
                    &t.problem_pddl,
                    &t.planner_plan,
                ),
                InstanceData::BehaviorTransitionModeling(t) => (
                    &t.gold_actions,
                    &t.categories,
                    &t.planner_problem,
                    &t.planner_plan,
                ),
                _ => continue,
            };
            let Some(reply) = e.llm_output.as_deref() else {
                crash.get_or_insert(format!("{}: llm_output is not a string", e.identifier));
                skipped.push(e.identifier.clone());
                continue;
            };
            let mut s = transition::score(&e.identifier, gold_names, &tables, reply);
            s.record.lenient = lenient::note_transition(reply, &s.record);
            if s.record.verdict == Verdict::Crash {
                crash.get_or_insert(format!(
                    "{}: {}",
                    e.identifier,
                    s.record.detail.clone().unwrap_or_default()
                ));
            }
            if let Some(domain) = &s.domain {
                jobs.push(PlanJob {
                    domain: domain.clone(),
                    problem: problem.clone(),
                    candidates: vec![plan.clone()],
                });
            }
            scored.push((s, categories.clone()));
        }
        let verdicts = match (&cx.planner, jobs.is_empty()) {
            (_, true) => Vec::new(),
            (Some(fd), false) => fd.plan_all(&jobs, transition::planner_timeout(pair.env)),
            (None, false) => Vec::new(),
        };
        let mut verdicts = verdicts.into_iter();
        let mut solved_of = Vec::new();
        for (s, _) in scored.iter_mut() {
            let solved = if s.domain.is_some() && cx.planner.is_some() {
                verdicts.next().map(|v| {
                    let ok = v.solved();
                    (ok, (!ok).then(|| format!("{v:?}")))
                })
            } else {
                None
            };
            transition::with_planner(s, solved.as_ref().map(|x| x.0), solved.and_then(|x| x.1));
            solved_of.push(cx.planner.as_ref().map(|_| s.record.success));
        }
        let items: Vec<(&transition::TmCounts, &[String], Option<bool>)> = scored
            .iter()
            .zip(&solved_of)
            .filter(|((s, _), _)| s.record.verdict != Verdict::Crash)
            .map(|((s, c), ok)| (&s.counts, c.as_slice(), *ok))
            .collect();
        let metrics = match transition::summary(&items, entries.len()) {
            Ok(m) => m,
            Err(raise) => {
                crash.get_or_insert(raise);
                Value::Null
            }
        };
        let format_wrong: i64 = scored.iter().map(|(s, _)| s.counts.format_wrong_num).sum();
        let halluc: i64 = scored.iter().map(|(s, _)| s.counts.hallucination_num).sum();
        let predicted: i64 = scored
            .iter()
            .map(|(s, _)| s.counts.total_predict_action_num)
            .sum();
        let records: Vec<InstanceRecord> = scored.into_iter().map(|(s, _)| s.record).collect();
        Ok(Report::counting_records(
            pair,
            records,
            skipped,
            metrics,
            crash,
            json!({
                "format_wrong_num": format_wrong,
                "hallucination_num": halluc,
                "total_predict_action_num": predicted,
            }),
        ))
    }
}
