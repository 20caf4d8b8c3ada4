//! Goal interpretation in both environments as whole-file reports: each
//! reply through the official parse and scorer ([`vh_goal`], [`bh_goal`]),
//! its lenient note beside it, and the official summary over the file.

use crate::data::{Env, InstanceData, Pair, Task};
use crate::task::error::ScoreError;
use crate::task::outputs::OutputEntry;
use crate::task::pair_scorer::{Context, PairScorer, canonical_vh};
use crate::task::record::{InstanceRecord, Report, Verdict};
use crate::task::{bh_goal, lenient, vh_goal};
use serde_json::{Value, json};
use std::collections::HashMap;
use std::sync::Arc;

/// VirtualHome goal interpretation.
pub struct VhGoalInterpretation;

/// BEHAVIOR goal interpretation.
pub struct BhGoalInterpretation;

impl PairScorer for VhGoalInterpretation {
    fn pair(&self) -> Pair {
        Pair::new(Env::VirtualHome, Task::GoalInterpretation)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let pair = self.pair();
        let set = cx.data.pair(pair)?;
        let mut skipped = Vec::new();
        let mut jobs = Vec::new();
        let mut crash = None;
        for e in entries {
            match set.get(&e.identifier) {
                Some(inst) if inst.id.to_string() == canonical_vh(&e.identifier) => {
                    jobs.push((e, inst))
                }
                _ => {
                    if canonical_vh(&e.identifier).starts_with("scene_1_") {
                        crash.get_or_insert(format!(
                            "{}: unknown identifier; the official evaluator raises KeyError (id2task)",
                            e.identifier
                        ));
                    }
                    skipped.push(e.identifier.clone())
                }
            }
        }
        // Name maps are the expensive part (a 1 MB scene per instance): fill
        // the cache in parallel first.
        let need: Vec<String> = jobs
            .iter()
            .filter(|(e, _)| {
                e.llm_output
                    .as_deref()
                    .is_some_and(|r| vh_goal::official_parse(r).is_ok())
            })
            .filter_map(|(_, i)| i.data.vh_script().map(|s| s.file_id.clone()))
            .collect();
        cx.prefetch_names(&need)?;
        let mut total = vh_goal::Counts::default();
        let mut records = Vec::new();
        for (e, inst) in jobs {
            let script = inst.data.vh_script().expect("VirtualHome instance");
            let Some(reply) = e.llm_output.as_deref() else {
                records.push(InstanceRecord::crash(
                    &e.identifier,
                    "llm_output is not a string",
                ));
                crash.get_or_insert(format!("{}: llm_output is not a string", e.identifier));
                continue;
            };
            let names = match vh_goal::official_parse(reply) {
                Ok(_) => cx.name_map(&script.file_id)?,
                Err(_) => Arc::new(Vec::new()),
            };
            let (mut rec, counts) = vh_goal::score(&e.identifier, &script.goal, &names, reply);
            if rec.verdict == Verdict::Crash {
                crash.get_or_insert(format!(
                    "{}: {}",
                    e.identifier,
                    rec.detail.clone().unwrap_or_default()
                ));
            } else {
                total.add(&counts);
            }
            rec.lenient = lenient::note_vh_goal(reply, &rec, |v| {
                let names = cx.name_map(&script.file_id).ok()?;
                vh_goal::score_value(&script.goal, &names, v).ok()
            });
            records.push(rec);
        }
        Ok(Report::counting_records(
            pair,
            records,
            skipped,
            vh_goal::summary(&total),
            crash,
            vh_goal::diagnostics(&total),
        ))
    }
}

impl PairScorer for BhGoalInterpretation {
    fn pair(&self) -> Pair {
        Pair::new(Env::Behavior, Task::GoalInterpretation)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let pair = self.pair();
        let set = cx.data.pair(pair)?;
        let mut last: HashMap<&str, usize> = HashMap::new();
        for (i, e) in entries.iter().enumerate() {
            last.insert(e.identifier.as_str(), i);
        }
        let mut skipped = Vec::new();
        for (i, e) in entries.iter().enumerate() {
            if set.get(&e.identifier).is_none() || last[e.identifier.as_str()] != i {
                skipped.push(e.identifier.clone());
            }
        }
        let mut records = Vec::new();
        let mut results = Vec::new();
        let mut crash = None;
        let mut missing = Vec::new();
        for inst in set.iter() {
            let id = inst.id.to_string();
            let Some(&i) = last.get(id.as_str()) else {
                missing.push(id);
                continue;
            };
            let InstanceData::BehaviorGoalInterpretation(gold) = &inst.data else {
                continue;
            };
            let Some(reply) = entries[i].llm_output.as_deref() else {
                records.push(InstanceRecord::crash(&id, "llm_output is not a string"));
                crash.get_or_insert(format!("{id}: llm_output is not a string"));
                continue;
            };
            let (mut rec, demo) = bh_goal::score(&id, gold, reply);
            match demo {
                Some(d) => results.push(d),
                None => {
                    crash
                        .get_or_insert(format!("{id}: {}", rec.detail.clone().unwrap_or_default()));
                }
            }
            rec.lenient = lenient::note_bh_goal(reply, &rec, |v| {
                bh_goal::evaluate(gold, v).ok().map(|(d, _)| d)
            });
            records.push(rec);
        }
        if !missing.is_empty() && crash.is_none() {
            crash = Some(format!(
                "the official evaluator needs every demo and raises KeyError on the {} missing (first: {})",
                missing.len(),
                missing[0]
            ));
        }
        let refs: Vec<&bh_goal::DemoResult> = results.iter().collect();
        let metrics = match bh_goal::summary(&refs) {
            Ok(m) => m,
            Err(raise) => {
                crash.get_or_insert(raise);
                Value::Null
            }
        };
        Ok(Report {
            env: pair.env,
            task: pair.task,
            scored: results.len(),
            skipped,
            metrics,
            instances: records,
            official_crash: crash,
            diagnostics: json!({"missing_demos": missing}),
        })
    }
}
