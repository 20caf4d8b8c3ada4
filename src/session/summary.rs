//! A session's summary: its latest reply per instance scored together as one
//! outputs file (so the metrics are the official summary's), once with every
//! instance and once without the instances flagged for exclusion.

use super::error::SessionError;
use super::meta::{SessionStatus, Summary};
use super::store::{Session, Store};
use crate::task::outputs::OutputEntry;
use crate::task::record::Report;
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
    let mut summary = match scorer.score(pair, &all) {
        Ok(report) => of_report(&report),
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
    apply_exclusions(scorer, pair, entries, excluded, &mut summary);
    summary
}

/// The summary of a scored file, before any exclusion.
pub fn of_report(report: &Report) -> Summary {
    Summary {
        metrics: report.metrics.clone(),
        scored: report.scored,
        succeeded: report.instances.iter().filter(|r| r.success).count(),
        excluded: Vec::new(),
        metrics_excluding_flags: None,
        official_crash: report.official_crash.clone(),
        error: None,
    }
}

/// Sets `summary`'s exclusions: the flagged instances among `entries` and
/// the metrics without them (scored again only when any are flagged).
pub fn apply_exclusions(
    scorer: &Scorer<'_>,
    pair: crate::data::Pair,
    entries: &[(String, OutputEntry)],
    excluded: &BTreeSet<String>,
    summary: &mut Summary,
) {
    summary.excluded = entries
        .iter()
        .filter(|(id, _)| excluded.contains(id))
        .map(|(id, _)| id.clone())
        .collect();
    summary.metrics_excluding_flags = (!summary.excluded.is_empty()).then(|| {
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
}

/// The latest reply of each instance of `session` as an outputs entry beside
/// its challenge-form identifier (a scaffold run's converted output).
pub fn entries(session: &Session) -> Vec<(String, OutputEntry)> {
    session
        .latest()
        .into_iter()
        .filter_map(|r| {
            r.scored_output().map(|text| {
                (
                    r.identifier.clone(),
                    OutputEntry {
                        identifier: r.output_id.clone(),
                        llm_output: Some(text.to_string()),
                    },
                )
            })
        })
        .collect()
}

/// The summary of `session`'s latest replies, without `excluded` instances in
/// the second set of metrics.
pub fn summarize(scorer: &Scorer<'_>, session: &Session, excluded: &BTreeSet<String>) -> Summary {
    summarize_entries(scorer, session.meta.pair(), &entries(session), excluded)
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

/// Recomputes and saves `session`'s summary when it is missing or was computed
/// with other exclusions than `excluded`. Returns true when it changed.
pub fn refresh(
    store: &Store,
    scorer: &Scorer<'_>,
    session: &mut Session,
    excluded: &BTreeSet<String>,
) -> Result<bool, SessionError> {
    let ids: BTreeSet<String> = session
        .records
        .iter()
        .filter(|r| r.has_reply())
        .map(|r| r.identifier.clone())
        .collect();
    if session
        .meta
        .summary
        .as_ref()
        .is_some_and(|s| is_current(s, &ids, excluded))
        || session.records.is_empty()
    {
        return Ok(false);
    }
    // A finished session's base metrics are those of its records: only the
    // exclusions need scoring again.
    let reusable = session.meta.status != SessionStatus::Running;
    let summary = match session.meta.summary.take() {
        Some(mut s) if reusable && s.error.is_none() => {
            apply_exclusions(
                scorer,
                session.meta.pair(),
                &entries(session),
                excluded,
                &mut s,
            );
            s
        }
        _ => summarize(scorer, session, excluded),
    };
    session.meta.summary = Some(summary);
    store.save_meta(&session.meta)?;
    Ok(true)
}
