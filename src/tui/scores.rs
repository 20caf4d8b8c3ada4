//! Scored runs as the TUI keeps them: the replies of one run (imported from an
//! outputs file, read from the response cache, or fetched live), the official
//! scorer's report over them, and per-instance lookups for the list columns,
//! filters, the inspect view and the metrics panel.

use super::scoring::ScoringService;
use crate::data::{EaiData, InstanceSet, Pair};
use crate::task::outputs::OutputEntry;
use crate::task::record::{InstanceRecord, MatchStatus, Report, Verdict};
use serde_json::Value;
use std::collections::{BTreeSet, HashMap};

/// Where the replies of a run came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// An outputs file (the replay provider's format).
    Replay(String),
    /// The response cache, for the prompts the template renders now.
    Cache,
    /// A run through a provider, saved as `session` when there is a store.
    Live {
        provider: String,
        session: Option<String>,
    },
    /// A saved session, reopened.
    Session(String),
}

impl Source {
    /// The session the run is saved as, if it is one.
    pub fn session(&self) -> Option<&str> {
        match self {
            Source::Session(name)
            | Source::Live {
                session: Some(name),
                ..
            } => Some(name),
            _ => None,
        }
    }
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Replay(file) => write!(f, "replay {file}"),
            Source::Cache => write!(f, "cache"),
            // The session name is in the status line when the run ends.
            Source::Live { provider, .. } => write!(f, "run {provider}"),
            Source::Session(s) => write!(f, "session {s}"),
        }
    }
}

/// One scored run of one pair.
#[derive(Debug, Clone)]
pub struct Run {
    pub pair: Pair,
    pub template: String,
    pub source: Source,
    /// Canonical identifier → the reply text.
    pub replies: HashMap<String, String>,
    pub report: Report,
    /// The instances of this run flagged for exclusion (canonical form).
    pub excluded: Vec<String>,
    /// The official metrics without `excluded` (`None` when nothing is excluded).
    pub metrics_excluding: Option<Value>,
    /// Canonical identifier → index into `report.instances`.
    by_id: HashMap<String, usize>,
}

impl Run {
    /// Scores `replies` (canonical identifier, reply) with the official scorer.
    pub fn score(
        data: &EaiData,
        scorer: &ScoringService,
        pair: Pair,
        template: &str,
        source: Source,
        replies: Vec<(String, String)>,
        excluded: &BTreeSet<String>,
    ) -> Result<Run, String> {
        let set = data.pair(pair).map_err(|e| e.to_string())?;
        let entries: Vec<OutputEntry> = replies
            .iter()
            .map(|(id, reply)| OutputEntry {
                identifier: package_id(&set, pair, id),
                llm_output: Some(reply.clone()),
            })
            .collect();
        let report = scorer.score(pair, entries)?;
        let by_id = report
            .instances
            .iter()
            .enumerate()
            .filter_map(|(n, r)| set.get(&r.identifier).map(|i| (i.id.to_string(), n)))
            .collect();
        let mut run = Run {
            pair,
            template: template.to_string(),
            source,
            replies: replies.into_iter().collect(),
            report,
            excluded: Vec::new(),
            metrics_excluding: None,
            by_id,
        };
        run.exclude(data, scorer, excluded)?;
        Ok(run)
    }

    /// Leaves the flagged instances `excluded` out of the metrics: scores the
    /// other replies again when any reply is flagged.
    pub fn exclude(
        &mut self,
        data: &EaiData,
        scorer: &ScoringService,
        excluded: &BTreeSet<String>,
    ) -> Result<(), String> {
        let mut hit: Vec<String> = self
            .replies
            .keys()
            .filter(|id| excluded.contains(*id))
            .cloned()
            .collect();
        hit.sort();
        if hit == self.excluded {
            return Ok(());
        }
        self.metrics_excluding = if hit.is_empty() {
            None
        } else {
            let set = data.pair(self.pair).map_err(|e| e.to_string())?;
            let mut kept: Vec<(&String, &String)> = self
                .replies
                .iter()
                .filter(|(id, _)| !excluded.contains(*id))
                .collect();
            kept.sort();
            let kept: Vec<OutputEntry> = kept
                .into_iter()
                .map(|(id, reply)| OutputEntry {
                    identifier: package_id(&set, self.pair, id),
                    llm_output: Some(reply.clone()),
                })
                .collect();
            Some(scorer.score(self.pair, kept)?.metrics)
        };
        self.excluded = hit;
        Ok(())
    }

    /// The metrics to show: without the flagged instances when any are flagged.
    pub fn metrics(&self) -> &Value {
        self.metrics_excluding
            .as_ref()
            .unwrap_or(&self.report.metrics)
    }

    /// The record of the instance `id` (canonical form), if it was scored.
    pub fn record(&self, id: &str) -> Option<&InstanceRecord> {
        self.by_id.get(id).map(|&n| &self.report.instances[n])
    }

    /// Same pair, template, source and replies: scoring both gives one result.
    pub fn same_replies(&self, other: &Run) -> bool {
        self.pair == other.pair
            && self.template == other.template
            && self.source == other.source
            && self.replies == other.replies
    }

    /// A short label for the metrics panel and the status line.
    pub fn label(&self) -> String {
        format!(
            "{} · {} · {} scored",
            self.template, self.source, self.report.scored
        )
    }

    /// Error categories present in this run, in first-seen order.
    pub fn categories(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.report.instances {
            for c in r
                .errors
                .iter()
                .chain(r.items.iter().filter_map(|i| i.category.as_ref()))
            {
                if !out.contains(c) {
                    out.push(c.clone());
                }
            }
        }
        out
    }
}

/// The identifier form the official evaluator expects for `id`.
fn package_id(set: &InstanceSet, pair: Pair, id: &str) -> String {
    set.get(id)
        .map(|i| i.id.package_form(pair.task))
        .unwrap_or_else(|| id.to_string())
}

/// The verdict mark of the instance list.
pub fn mark(record: Option<&InstanceRecord>) -> (&'static str, Outcome) {
    match record {
        None => ("·", Outcome::None),
        Some(r) => match r.verdict {
            Verdict::Crash => ("☠", Outcome::Fail),
            Verdict::Excluded => ("–", Outcome::None),
            Verdict::FormatError => ("!", Outcome::Fail),
            Verdict::Scored if r.success => ("✓", Outcome::Pass),
            Verdict::Scored => ("✗", Outcome::Fail),
        },
    }
}

/// How a list row is coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Pass,
    Fail,
    None,
}

/// The share of counted items that matched, `matched / (matched + extra +
/// missing)`: a per-instance summary for the list column, not an official metric.
pub fn item_score(record: &InstanceRecord) -> Option<f64> {
    let (mut tp, mut all) = (0usize, 0usize);
    for i in &record.items {
        match i.status {
            MatchStatus::TruePositive => {
                tp += 1;
                all += 1;
            }
            MatchStatus::FalsePositive | MatchStatus::FalseNegative => all += 1,
            MatchStatus::NotCounted => {}
        }
    }
    (all > 0).then(|| tp as f64 / all as f64)
}

/// Whether an instance passes (success) in a run; `None` when not scored there.
pub fn passed(run: &Run, id: &str) -> Option<bool> {
    run.record(id)
        .filter(|r| r.verdict != Verdict::Excluded)
        .map(|r| r.verdict == Verdict::Scored && r.success)
}

/// A sparkline of `values` scaled between their minimum and maximum.
pub fn sparkline(values: &[f64]) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    values
        .iter()
        .map(|&v| {
            if hi - lo <= f64::EPSILON {
                BARS[3]
            } else {
                BARS[(((v - lo) / (hi - lo)) * 7.0).round() as usize]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparklines_scale() {
        assert_eq!(sparkline(&[0.0, 0.5, 1.0]), "▁▅█");
        assert_eq!(sparkline(&[2.0, 2.0]), "▄▄");
    }
}
