//! Saving a scored outputs file as a session (an import), so any outputs
//! file joins the ablation table: what `eaiw eval --outputs F --session NAME`
//! and the TUI's import do.

use super::summary::{apply_exclusions, of_report};
use super::{
    Session, SessionError, SessionMeta, SessionRecord, SessionStatus, Source, Store, TemplateInfo,
};
use crate::clock::now_ms;
use crate::data::{InstanceId, Pair};
use crate::llm::Reply;
use crate::postprocess::Step;
use crate::task::outputs::OutputEntry;
use crate::task::record::{InstanceRecord, Report};
use crate::task::scorer::Scorer;
use std::collections::HashMap;

/// An outputs file to import: its path, its raw entries, and the
/// post-processing steps its outputs were scored after (none: as they are).
#[derive(Debug, Clone, Copy)]
pub struct OutputsFile<'a> {
    pub path: &'a std::path::Path,
    pub entries: &'a [OutputEntry],
    pub steps: &'a [Step],
}

/// Saves a scored outputs file as session `name`: one record per entry with
/// its reply and score, and the summary (with flagged exclusions). With
/// steps, each record also holds their post-processing of the raw output,
/// and `report` must score the post-processed outputs.
pub fn import(
    store: &Store,
    scorer: &Scorer<'_>,
    name: &str,
    pair: Pair,
    file: OutputsFile<'_>,
    report: &Report,
) -> Result<Session, SessionError> {
    let OutputsFile {
        path: file,
        entries,
        steps,
    } = file;
    let mut meta = SessionMeta::new(
        name,
        pair,
        Source::Import {
            file: file.display().to_string(),
        },
        TemplateInfo::imported(),
    );
    let challenge = |id: &str| InstanceId::parse(pair.env, id).to_string();
    meta.instances = entries.iter().map(|e| challenge(&e.identifier)).collect();
    meta.postprocess = steps.to_vec();
    let mut writer = store.create(meta)?;
    let scored: HashMap<&str, &InstanceRecord> = report
        .instances
        .iter()
        .map(|r| (r.identifier.as_str(), r))
        .collect();
    let now = now_ms();
    for e in entries {
        let score = scored.get(e.identifier.as_str()).map(|r| (*r).clone());
        let record = SessionRecord {
            identifier: challenge(&e.identifier),
            output_id: e.identifier.clone(),
            prompt_sha256: None,
            reply: e
                .llm_output
                .as_ref()
                .map(|text| Reply::offline(text.clone(), String::new())),
            error: e
                .llm_output
                .is_none()
                .then(|| "llm_output is not a string".to_string()),
            score_error: score
                .is_none()
                .then(|| "not scored: no ground truth, or superseded by a later entry".to_string()),
            score,
            started_ms: None,
            finished_ms: now,
            scaffold: None,
            postprocess: e
                .llm_output
                .as_ref()
                .filter(|_| !steps.is_empty())
                .map(|text| crate::postprocess::apply(steps, pair, text)),
        };
        writer.append(&record)?;
    }
    let mut session = store.load(name)?;
    let excluded = store.flags(pair)?.excluded();
    let mut summary = of_report(report);
    let latest = crate::session::summary::entries(&session);
    apply_exclusions(scorer, pair, &latest, &excluded, &mut summary);
    writer.update_meta(|m| {
        m.status = SessionStatus::Finished;
        m.summary = Some(summary.clone());
    })?;
    session.meta = writer.meta().clone();
    Ok(session)
}
