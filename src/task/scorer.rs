//! Scoring a whole outputs file for one pair: the pair's [`PairScorer`] from
//! the table in `task::pairs` scores it in a [`Context`] that holds the caches
//! a session reuses across runs (name maps, loaded tables).
//!
//! A panic while scoring (a bug in eaiw) never takes the run with it: the
//! file is scored again entry by entry, each entry that panics gets a
//! `scorer_panic` record out of the metrics, and the rest are scored together.

use super::error::ScoreError;
use super::outputs::OutputEntry;
use super::pair_scorer::{Context, PairScorer};
use super::pairs::scorer_for;
use super::record::{InstanceRecord, Report};
use crate::data::{EaiData, Pair};
use crate::pddl::fast_downward::FastDownward;
use crate::sim::behavior::InitRules;
use std::panic::AssertUnwindSafe;

/// The message of a caught panic.
fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// A scorer over the EAI data, with caches.
pub struct Scorer<'a> {
    cx: Context<'a>,
}

impl<'a> Scorer<'a> {
    pub fn new(data: &'a EaiData, planner: Option<FastDownward>) -> Self {
        Scorer {
            cx: Context::new(data, planner),
        }
    }

    /// The initial-state rules of the symbolic BEHAVIOR scenes (all on by default).
    pub fn with_init_rules(mut self, rules: InitRules) -> Self {
        self.cx.bh_rules = rules;
        self
    }

    /// Scores the entries of an outputs file for `pair`.
    pub fn score(&self, pair: Pair, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        let scorer: &dyn PairScorer = scorer_for(pair);
        let attempt = |entries: &[OutputEntry]| {
            std::panic::catch_unwind(AssertUnwindSafe(|| scorer.score(&self.cx, entries)))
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
            let mut rec = InstanceRecord::crash(
                &id,
                &format!("eaiw's scorer panicked on this instance (a bug in eaiw): {why}"),
            );
            rec.errors = vec!["scorer_panic".into()];
            report.instances.push(rec);
        }
        Ok(report)
    }
}
