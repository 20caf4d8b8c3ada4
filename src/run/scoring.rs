//! The scoring thread of a run: scores each finished reply with the pair's
//! official parse and scorer, appends the record to the session, updates the
//! counts, and at the end scores the session's latest replies as a whole and
//! writes the final metadata. One thread, so records are written in one place.
//! In a scaffold run each reply is first finished by `scaffold::Drafter::finish`
//! and its converted EAI output is what gets scored. The run's
//! post-processing steps (`postprocess::apply`) then turn that text into the
//! `llm_output` that is scored; the record keeps both. A panic while
//! finishing or scoring one reply becomes that record's error; the run goes on.

use super::plan::{PlannedItem, RenderFailure};
use super::{Progress, RunEvent, RunOptions, RunSummary};
use crate::clock::now_ms;
use crate::data::{EaiData, Pair};
use crate::llm::{LlmError, Reply, RunUsage};
use crate::postprocess::{self, Step};
use crate::scaffold::{Drafter, ScaffoldResult, Settings};
use crate::session::store::{Session, Store};
use crate::session::summary::summarize;
use crate::session::{SessionRecord, SessionStatus};
use crate::task::outputs::OutputEntry;
use crate::task::scorer::Scorer;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;
use tokio::sync::mpsc::UnboundedSender;

/// Work for the scoring thread.
pub(super) enum Job {
    Reply {
        item: Box<PlannedItem>,
        started_ms: Option<u64>,
        result: Box<Result<Reply, LlmError>>,
    },
    RenderFailed(RenderFailure),
    End {
        cancelled: bool,
    },
}

/// How replies are finished before they are scored.
pub(super) struct Finishing {
    pub scaffold: Option<Settings>,
    pub postprocess: Vec<Step>,
}

pub(super) fn spawn(
    data: Arc<EaiData>,
    pair: Pair,
    finishing: Finishing,
    options: RunOptions,
    tx: UnboundedSender<RunEvent>,
    progress: Arc<Mutex<Progress>>,
    started: Instant,
) -> (Sender<Job>, JoinHandle<RunSummary>) {
    let (jobs, rx) = channel();
    let handle = std::thread::spawn(move || {
        let scorer = Scorer::new(&data, options.planner.clone());
        let Finishing {
            scaffold,
            postprocess,
        } = finishing;
        let scaffold = scaffold.map(|settings| Scaffold {
            drafter: Drafter::new(&data, pair.env).map_err(|e| e.to_string()),
            settings,
        });
        Worker {
            scorer,
            data: &data,
            scaffold,
            postprocess,
            pair,
            options,
            tx,
            progress,
            started,
            records: Vec::new(),
            usage: RunUsage::default(),
            unsaved: None,
        }
        .run(rx)
    });
    (jobs, handle)
}

/// A scaffold run's finishing: the drafter (or why there is none) and the settings.
struct Scaffold<'a> {
    drafter: Result<Drafter<'a>, String>,
    settings: Settings,
}

struct Worker<'a> {
    scorer: Scorer<'a>,
    data: &'a EaiData,
    scaffold: Option<Scaffold<'a>>,
    postprocess: Vec<Step>,
    pair: Pair,
    options: RunOptions,
    tx: UnboundedSender<RunEvent>,
    progress: Arc<Mutex<Progress>>,
    started: Instant,
    /// This run's records (the summary's input when there is no session).
    records: Vec<SessionRecord>,
    usage: RunUsage,
    /// Records the session could not save: how many, and the first error.
    unsaved: Option<(usize, String)>,
}

impl Worker<'_> {
    fn run(mut self, rx: Receiver<Job>) -> RunSummary {
        if let Some(w) = &mut self.options.session {
            let r = w.update_meta(|m| m.status = SessionStatus::Running);
            if let Err(e) = r {
                let _ = self.tx.send(RunEvent::Warning(e.to_string()));
            }
        }
        let mut cancelled = false;
        for job in rx {
            match job {
                Job::Reply {
                    item,
                    started_ms,
                    result,
                } => self.reply(&item, started_ms, *result),
                Job::RenderFailed(f) => self.finish(SessionRecord::failed(
                    f.identifier,
                    f.output_id,
                    format!("render: {}", f.message),
                    now_ms(),
                )),
                Job::End { cancelled: c } => {
                    cancelled = c;
                    break;
                }
            }
        }
        self.end(cancelled)
    }

    fn reply(
        &mut self,
        item: &PlannedItem,
        started_ms: Option<u64>,
        result: Result<Reply, LlmError>,
    ) {
        self.usage.add(&result);
        self.progress
            .lock()
            .expect("progress lock")
            .usage
            .add(&result);
        let mut record = SessionRecord {
            identifier: item.identifier.clone(),
            output_id: item.output_id.clone(),
            prompt_sha256: Some(item.prompt_sha256.clone()),
            reply: None,
            error: None,
            score: None,
            score_error: None,
            started_ms,
            finished_ms: now_ms(),
            scaffold: None,
            postprocess: None,
        };
        match result {
            Ok(reply) => {
                let output = match &self.scaffold {
                    None => Ok(reply.text.clone()),
                    Some(s) => self
                        .finish_scaffold(s, &item.identifier, &reply.text)
                        .map(|r| {
                            let out = r.output.clone();
                            record.scaffold = Some(Box::new(r));
                            out
                        }),
                };
                let output = output.map(|text| {
                    if self.postprocess.is_empty() {
                        return text;
                    }
                    let p = postprocess::apply(&self.postprocess, self.pair, &text);
                    let out = p.output.clone();
                    record.postprocess = Some(p);
                    out
                });
                let entry = OutputEntry {
                    identifier: item.output_id.clone(),
                    llm_output: Some(output.clone().unwrap_or_default()),
                };
                match output.and_then(|_| {
                    self.scorer
                        .score(self.pair, &[entry])
                        .map_err(|e| e.to_string())
                }) {
                    Ok(report) => match report.instances.into_iter().next() {
                        Some(r) => record.score = Some(r),
                        None => {
                            record.score_error =
                                Some(crate::session::record::NO_GROUND_TRUTH.into())
                        }
                    },
                    Err(e) => record.score_error = Some(e),
                }
                record.reply = Some(reply);
            }
            Err(e) => record.error = Some(e.to_string()),
        }
        self.finish(record);
    }

    /// The scaffold's finishing of one reply (an error when the instance cannot be drafted).
    fn finish_scaffold(
        &self,
        s: &Scaffold<'_>,
        identifier: &str,
        text: &str,
    ) -> Result<ScaffoldResult, String> {
        let drafter = s.drafter.as_ref().map_err(|e| format!("scaffold: {e}"))?;
        let set = self.data.pair(self.pair).map_err(|e| e.to_string())?;
        let inst = set.find(identifier).map_err(|e| e.to_string())?;
        // A panic here is a bug in eaiw; it costs this record, not the run.
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            drafter.finish(
                inst,
                text,
                s.settings.finish,
                &s.settings.filters,
                self.options.planner.as_ref(),
                s.settings.timeout(),
            )
        }))
        .map_err(|_| "scaffold: eaiw panicked finishing this reply (a bug in eaiw)".to_string())?
        .map_err(|e| format!("scaffold: {e}"))
    }

    fn finish(&mut self, record: SessionRecord) {
        if let Some(w) = &mut self.options.session
            && let Err(e) = w.append(&record)
        {
            let u = self.unsaved.get_or_insert_with(|| (0, e.to_string()));
            u.0 += 1;
            let _ = self.tx.send(RunEvent::Warning(e.to_string()));
        }
        let snapshot = {
            let mut p = self.progress.lock().expect("progress lock");
            p.done += 1;
            if record.reply.is_none() {
                p.failed += 1;
            }
            if record.reply.as_ref().is_some_and(|r| r.cached) {
                p.cached += 1;
            }
            if record.success() {
                p.succeeded += 1;
            }
            p.elapsed = self.started.elapsed();
            p.clone()
        };
        let _ = self.tx.send(RunEvent::Record(Box::new(record.clone())));
        let _ = self.tx.send(RunEvent::Progress(Box::new(snapshot)));
        self.records.push(record);
    }

    fn end(mut self, cancelled: bool) -> RunSummary {
        let excluded = std::mem::take(&mut self.options.excluded);
        let session = self.options.session.as_ref().and_then(|w| {
            let store = Store::new(w.dir().parent().unwrap_or(w.dir()));
            match store.load(w.name()) {
                Ok(s) => Some(s),
                Err(e) => {
                    let _ = self.tx.send(RunEvent::Warning(e.to_string()));
                    None
                }
            }
        });
        let session = session.unwrap_or_else(|| Session {
            meta: crate::session::SessionMeta::new(
                "run",
                self.pair,
                crate::session::Source::Run,
                crate::session::TemplateInfo::imported(),
            ),
            records: std::mem::take(&mut self.records),
            truncated_line: None,
        });
        let summary =
            (!session.records.is_empty()).then(|| summarize(&self.scorer, &session, &excluded));
        let done = session.done();
        let answered = session
            .meta
            .instances
            .iter()
            .filter(|id| done.contains(*id))
            .count();
        let status = SessionStatus::ended(cancelled, answered, session.meta.instances.len());
        let usage = self.usage.clone();
        let name = self.options.session.as_ref().map(|w| w.name().to_string());
        if let Some(w) = &mut self.options.session {
            let r = w.update_meta(|m| {
                m.status = status;
                m.summary = summary.clone();
                crate::session::meta::add_usage(&mut m.usage, &usage);
            });
            if let Err(e) = r {
                let _ = self.tx.send(RunEvent::Warning(e.to_string()));
            }
        }
        let mut progress = self.progress.lock().expect("progress lock").clone();
        progress.in_flight = 0;
        progress.elapsed = self.started.elapsed();
        RunSummary {
            cancelled,
            progress,
            summary,
            session: name,
            unsaved: self.unsaved.take(),
        }
    }
}
