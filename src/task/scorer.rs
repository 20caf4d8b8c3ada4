//! Scoring a whole outputs file for one pair: looks up each instance,
//! applies the pair's official parse and scorer, plans transition-modeling
//! domains, and aggregates the official summary. Holds the caches a session
//! reuses across runs (name maps, loaded tables).
//!
//! A panic while scoring (a bug in eaiw) never takes the run with it: the
//! file is scored again entry by entry, each entry that panics gets a
//! `scorer_panic` record out of the metrics, and the rest are scored together.

use super::error::ScoreError;
use super::outputs::OutputEntry;
use super::record::{InstanceRecord, Report, Verdict};
use super::{bh_goal, lenient, transition, vh_goal};
use crate::data::{EaiData, Env, InstanceData, Pair, Task};
use crate::pddl::fast_downward::{FastDownward, PlanJob};
use crate::sim::behavior::InitRules;
use serde_json::{Value, json};
use std::collections::HashMap;
use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

/// The message of a caught panic.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The official planner time limits (seconds): 100 VirtualHome, 200 BEHAVIOR.
pub fn planner_timeout(env: Env) -> Duration {
    Duration::from_secs(match env {
        Env::VirtualHome => 100,
        Env::Behavior => 200,
    })
}

/// A VirtualHome name → id map, shared between runs.
type NameMap = Arc<Vec<(String, i64)>>;

/// A scorer over the EAI data, with caches.
pub struct Scorer<'a> {
    data: &'a EaiData,
    planner: Option<FastDownward>,
    names: Mutex<HashMap<String, NameMap>>,
    bh_rules: InitRules,
}

impl<'a> Scorer<'a> {
    pub fn new(data: &'a EaiData, planner: Option<FastDownward>) -> Self {
        Scorer {
            data,
            planner,
            names: Mutex::new(HashMap::new()),
            bh_rules: InitRules::default(),
        }
    }

    /// The initial-state rules of the symbolic BEHAVIOR scenes (all on by default).
    pub fn with_init_rules(mut self, rules: InitRules) -> Self {
        self.bh_rules = rules;
        self
    }

    fn name_map(&self, file_id: &str) -> Result<Arc<Vec<(String, i64)>>, ScoreError> {
        if let Some(m) = self
            .names
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(file_id)
        {
            return Ok(m.clone());
        }
        let map = Arc::new(self.data.derived().get_or(
            super::vh_names::CACHE_KIND,
            file_id,
            || {
                let scene = self.data.vh_scene_json(file_id)?;
                super::vh_names::name_to_id(&scene)
                    .map_err(|e| ScoreError::Scene(file_id.to_string(), e.to_string()))
            },
        )?);
        self.names
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .insert(file_id.to_string(), map.clone());
        Ok(map)
    }

    /// Scores the entries of an outputs file for `pair`.
    pub fn score(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let attempt = |entries: &[OutputEntry]| {
            std::panic::catch_unwind(AssertUnwindSafe(|| self.score_unguarded(pair, entries)))
        };
        let first = match attempt(entries) {
            Ok(report) => return report,
            Err(p) => p,
        };
        let mut kept = Vec::new();
        let mut panicked = Vec::new();
        for e in entries {
            match attempt(std::slice::from_ref(e)) {
                Ok(_) => kept.push(e.clone()),
                Err(p) => panicked.push((e.identifier.clone(), panic_text(&*p))),
            }
        }
        if panicked.is_empty() {
            return Err(ScoreError::Panic(panic_text(&*first)));
        }
        let mut report = attempt(&kept).map_err(|p| ScoreError::Panic(panic_text(&*p)))??;
        for (id, why) in panicked {
            let mut rec = crash_record(
                &id,
                &format!("eaiw's scorer panicked on this instance (a bug in eaiw): {why}"),
            );
            rec.errors = vec!["scorer_panic".into()];
            report.instances.push(rec);
        }
        Ok(report)
    }

    fn score_unguarded(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        match (pair.env, pair.task) {
            (Env::VirtualHome, Task::GoalInterpretation) => self.vh_goal(pair, entries),
            (Env::Behavior, Task::GoalInterpretation) => self.bh_goal(pair, entries),
            (_, Task::TransitionModeling) => self.transition(pair, entries),
            (Env::VirtualHome, Task::ActionSequencing) => {
                super::vh_simulated::action_sequencing(self.data, pair, entries)
            }
            (Env::Behavior, Task::ActionSequencing) => {
                super::bh_simulated::action_sequencing(self.data, pair, entries, self.bh_rules)
            }
            (Env::Behavior, Task::SubgoalDecomposition) => {
                super::bh_simulated::subgoal_decomposition(self.data, pair, entries, self.bh_rules)
            }
            (Env::VirtualHome, Task::SubgoalDecomposition) => {
                super::vh_simulated::subgoal_decomposition(self.data, pair, entries)
            }
        }
    }

    fn vh_goal(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let set = self.data.pair(pair)?;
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
        self.prefetch_names(&need)?;
        let mut total = vh_goal::Counts::default();
        let mut records = Vec::new();
        for (e, inst) in jobs {
            let script = inst.data.vh_script().expect("VirtualHome instance");
            let Some(reply) = e.llm_output.as_deref() else {
                records.push(crash_record(&e.identifier, "llm_output is not a string"));
                crash.get_or_insert(format!("{}: llm_output is not a string", e.identifier));
                continue;
            };
            let names = match vh_goal::official_parse(reply) {
                Ok(_) => self.name_map(&script.file_id)?,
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
                let names = self.name_map(&script.file_id).ok()?;
                vh_goal::score_value(&script.goal, &names, v).ok()
            });
            records.push(rec);
        }
        Ok(Report {
            env: pair.env,
            task: pair.task,
            scored: records
                .iter()
                .filter(|r| r.verdict != Verdict::Crash)
                .count(),
            skipped,
            metrics: vh_goal::summary(&total),
            instances: records,
            official_crash: crash,
            diagnostics: vh_goal::diagnostics(&total),
        })
    }

    fn prefetch_names(&self, ids: &[String]) -> Result<(), ScoreError> {
        let todo: Vec<&String> = {
            let cache = self.names.lock().unwrap_or_else(PoisonError::into_inner);
            ids.iter().filter(|i| !cache.contains_key(*i)).collect()
        };
        crate::par::map(&todo, |id| self.name_map(id))
            .into_iter()
            .find_map(Result::err)
            .map_or(Ok(()), Err)
    }

    fn bh_goal(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let set = self.data.pair(pair)?;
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
                records.push(crash_record(&id, "llm_output is not a string"));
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

    fn transition(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let set = self.data.pair(pair)?;
        let tables = transition::tables(self.data, pair.env)?;
        let known = transition::success_ids(self.data, pair.env)?;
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
        let verdicts = match (&self.planner, jobs.is_empty()) {
            (_, true) => Vec::new(),
            (Some(fd), false) => fd.plan_all(&jobs, planner_timeout(pair.env)),
            (None, false) => Vec::new(),
        };
        let mut verdicts = verdicts.into_iter();
        let mut solved_of = Vec::new();
        for (s, _) in scored.iter_mut() {
            let solved = if s.domain.is_some() && self.planner.is_some() {
                verdicts.next().map(|v| {
                    let ok = v.solved();
                    (ok, (!ok).then(|| format!("{v:?}")))
                })
            } else {
                None
            };
            transition::with_planner(s, solved.as_ref().map(|x| x.0), solved.and_then(|x| x.1));
            solved_of.push(self.planner.as_ref().map(|_| s.record.success));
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
        Ok(Report {
            env: pair.env,
            task: pair.task,
            scored: records
                .iter()
                .filter(|r| r.verdict != Verdict::Crash)
                .count(),
            skipped,
            metrics,
            instances: records,
            official_crash: crash,
            diagnostics: json!({
                "format_wrong_num": format_wrong,
                "hallucination_num": halluc,
                "total_predict_action_num": predicted,
            }),
        })
    }
}

/// `scene_1_27_2` for `27_2` or `scene_1_27_2`; other scenes unchanged.
fn canonical_vh(id: &str) -> String {
    crate::data::InstanceId::parse(Env::VirtualHome, id).to_string()
}

fn crash_record(identifier: &str, why: &str) -> InstanceRecord {
    InstanceRecord {
        identifier: identifier.to_string(),
        success: false,
        verdict: Verdict::Crash,
        errors: vec!["crash".into()],
        detail: Some(why.to_string()),
        items: Vec::new(),
        counts: Value::Null,
        lenient: None,
        trace: None,
    }
}
