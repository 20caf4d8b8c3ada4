//! A session's summary: its latest reply per instance scored together as one
//! outputs file (so the metrics are the official summary's), once with every
//! instance and once without the instances flagged for exclusion.

use super::meta::Summary;
use super::store::Session;
use crate::task::outputs::OutputEntry;
use crate::task::scorer::Scorer;
use std::collections::BTreeSet;

/// Scores `entries` — each an outputs-file entry beside its challenge-form
/// identifier — for `pair`; `excluded` are challenge-form identifiers.
pub fn summarize_entries(
    scorer: &Scorer<'_>,
    pair: crate::data::Pair,
    entries: &[(String, OutputEntry)],
    excluded: &BTreeSet<String>,
) -> Summary {
    let all: Vec<OutputEntry> = entries.iter().map(|(_, e)| e.clone()).collect();
    let report = match scorer.score(pair, &all) {
        Ok(r) => r,
        Err(e) => {
            return Summary {
                metrics: serde_json::Value::Null,
                scored: 0,
                succeeded: 0,
                excluded: Vec::new(),
                metrics_excluding_flags: None,
                official_crash: None,
                error: Some(e.to_string()),
            };
        }
    };
    let hit: Vec<String> = entries
        .iter()
        .filter(|(id, _)| excluded.contains(id))
        .map(|(id, _)| id.clone())
        .collect();
    let metrics_excluding_flags = (!hit.is_empty()).then(|| {
        let kept: Vec<OutputEntry> = entries
            .iter()
            .filter(|(id, _)| !excluded.contains(id))
            .map(|(_, e)| e.clone())
            .collect();
        scorer
            .score(pair, &kept)
            .map(|r| r.metrics)
            .unwrap_or(serde_json::Value::Null)
    });
    Summary {
        metrics: report.metrics,
        scored: report.scored,
        succeeded: report.instances.iter().filter(|r| r.success).count(),
        excluded: hit,
        metrics_excluding_flags,
        official_crash: report.official_crash,
        error: None,
    }
}

/// The summary of `session`'s latest replies, without `excluded` instances in
/// the second set of metrics.
pub fn summarize(scorer: &Scorer<'_>, session: &Session, excluded: &BTreeSet<String>) -> Summary {
    let entries: Vec<(String, OutputEntry)> = session
        .latest()
        .into_iter()
        .filter_map(|r| {
            r.reply.as_ref().map(|reply| {
                (
                    r.identifier.clone(),
                    OutputEntry {
                        identifier: r.output_id.clone(),
                        llm_output: Some(reply.text.clone()),
                    },
                )
            })
        })
        .collect();
    summarize_entries(scorer, session.meta.pair(), &entries, excluded)
}

/// True when `summary` was computed with exactly the exclusions `excluded`
/// would give for `session` (so it need not be recomputed).
pub fn is_current(
    summary: &Summary,
    session_ids: &BTreeSet<String>,
    excluded: &BTreeSet<String>,
) -> bool {
    let want: BTreeSet<&String> = excluded.intersection(session_ids).collect();
    let have: BTreeSet<&String> = summary.excluded.iter().collect();
    want == have && summary.error.is_none()
}
