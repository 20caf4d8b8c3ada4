//! Orchestration of a run: a [`RunPlan`] (template × instances × provider,
//! rendered into requests) goes through `llm::run_batch` (the provider's
//! concurrency, cache, retries); each reply is scored with the pair's official
//! parse and scorer on a scoring thread, appended to the session as it
//! arrives, and reported as a stream of [`RunEvent`]s — progress counts (done,
//! in flight, failed, cached), tokens, cost, elapsed, one record per finished
//! instance — ending with [`RunEvent::Finished`]. A run is cancelled through
//! its [`RunHandle`]; what finished is kept.
//!
//! [`start`] must be called inside a tokio runtime (it spawns onto it). The
//! events arrive on an unbounded channel: `recv().await` in async code, or
//! `try_recv()` from a synchronous draw loop.

pub mod error;
pub mod plan;
mod scoring;
pub mod source;
pub mod vars;

pub use error::RunError;
pub use plan::{PlannedItem, RenderFailure, RunPlan};

use crate::data::EaiData;
use crate::llm::batch::JobsProgress;
use crate::llm::batch_api::BatchApiRun;
use crate::llm::{BatchEvent, CacheMode, Provider, RetryNotice, RunUsage, run_batch};
use crate::pddl::fast_downward::FastDownward;
use crate::session::meta::cache_mode_name;
use crate::session::{SessionMeta, SessionRecord, SessionWriter, Source, Summary};
use scoring::Job;
use serde::Serialize;
use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};
use tokio_util::sync::CancellationToken;

/// Counts of a run so far. `done` counts every finished instance; `failed`
/// (no reply: the request or the rendering failed) and `cached` (answered
/// from the response cache) are parts of it.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Progress {
    pub total: usize,
    pub done: usize,
    pub in_flight: usize,
    pub failed: usize,
    pub cached: usize,
    /// Of the replies, those the official scorer counts as a success.
    pub succeeded: usize,
    /// Tokens, cost, attempts and latency of the finished requests.
    pub usage: RunUsage,
    /// Content and reasoning chunks the streamed requests in flight have
    /// received so far (about one token each; their usage counts once they finish).
    pub streamed_chunks: u64,
    pub elapsed: Duration,
    /// The provider batch jobs as last polled (a batch API run).
    pub jobs: Option<JobsProgress>,
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// True when the run stopped on its cancel handle.
    pub cancelled: bool,
    pub progress: Progress,
    /// The official metrics over the session's latest replies (this run's
    /// replies when there is no session); `None` when nothing finished.
    pub summary: Option<Summary>,
    /// The session written, if any.
    pub session: Option<String>,
    /// Records the session could not save (e.g. a full disk): how many, and the first error.
    pub unsaved: Option<(usize, String)>,
}

/// One step of a run, in order: `Planned` first, `Finished` last.
#[derive(Debug, Clone)]
pub enum RunEvent {
    Planned {
        total: usize,
        render_failures: usize,
    },
    /// The counts changed (a request started, streamed or finished; boxed:
    /// the counts are large beside the other events).
    Progress(Box<Progress>),
    /// A request failed an attempt and will be retried.
    Retrying {
        identifier: String,
        notice: RetryNotice,
    },
    /// An instance finished (boxed: a record holds the raw reply); already
    /// appended to the session when there is one.
    Record(Box<SessionRecord>),
    /// Something went wrong that does not stop the run (a session write, a cache write).
    Warning(String),
    Finished(Box<RunSummary>),
}

/// Options of a run beyond the plan.
#[derive(Debug, Default)]
pub struct RunOptions {
    /// Where records go (from `Store::create`, or `Store::reopen` for a resume).
    pub session: Option<SessionWriter>,
    /// The planner transition modeling's scoring needs (`FastDownward::from_env`).
    pub planner: Option<FastDownward>,
    /// Challenge-form identifiers left out of the second set of summary metrics
    /// (the flags marked for exclusion, `Store::flags(pair)?.excluded()`).
    pub excluded: BTreeSet<String>,
    /// The cache mode the provider was connected with, recorded in the session.
    pub cache_mode: Option<CacheMode>,
    /// When set, the requests go through the provider's batch API (jobs
    /// polled until they end) instead of one call each through the provider.
    pub batch_api: Option<Arc<BatchApiRun>>,
}

/// A started run: its events, and the way to stop it.
pub struct RunHandle {
    pub events: UnboundedReceiver<RunEvent>,
    cancel: CancellationToken,
    /// The run itself; its output is also the `Finished` event's.
    pub task: tokio::task::JoinHandle<RunSummary>,
}

impl RunHandle {
    /// Stops the run: no new requests, those in flight are dropped, finished
    /// replies are still scored and saved, then `Finished` arrives.
    pub fn cancel(&self) {
        self.cancel.cancel();
    }

    /// A token that cancels this run (e.g. for a Ctrl-C handler).
    pub fn cancel_token(&self) -> CancellationToken {
        self.cancel.clone()
    }
}

impl RunPlan {
    /// The metadata of a new session for this plan.
    pub fn session_meta(&self, name: &str, cache_mode: Option<CacheMode>) -> SessionMeta {
        let mut meta = SessionMeta::new(name, self.pair, Source::Run, self.template.clone());
        meta.provider = Some(self.provider.clone());
        meta.cache_mode = cache_mode.map(|m| cache_mode_name(m).to_string());
        meta.instances = self.instance_ids();
        meta.scaffold = self.scaffold.clone();
        meta.postprocess = self.postprocess.clone();
        meta.prompts = self.prompts.clone();
        meta
    }

    /// A session name for this plan: `<env>_<task>-<template>-<UTC time>`.
    pub fn default_session_name(&self) -> String {
        let template = crate::session::store::name_part(&self.template.name);
        format!(
            "{}-{template}-{}",
            self.pair.file_stem(),
            crate::clock::compact_utc(crate::clock::now_ms())
        )
    }
}

/// Starts `plan` on `provider` (inside a tokio runtime).
pub fn start(
    data: Arc<EaiData>,
    plan: RunPlan,
    provider: Arc<dyn Provider>,
    options: RunOptions,
) -> RunHandle {
    let (tx, events) = unbounded_channel();
    let cancel = CancellationToken::new();
    let task = tokio::spawn(drive(data, plan, provider, options, tx, cancel.clone()));
    RunHandle {
        events,
        cancel,
        task,
    }
}

async fn drive(
    data: Arc<EaiData>,
    plan: RunPlan,
    provider: Arc<dyn Provider>,
    mut options: RunOptions,
    tx: UnboundedSender<RunEvent>,
    cancel: CancellationToken,
) -> RunSummary {
    let batch_api = options.batch_api.take();
    let started = Instant::now();
    let progress = Arc::new(Mutex::new(Progress {
        total: plan.len(),
        ..Progress::default()
    }));
    let _ = tx.send(RunEvent::Planned {
        total: plan.len(),
        render_failures: plan.render_failures.len(),
    });
    let (jobs, scorer) = scoring::spawn(
        data,
        plan.pair,
        scoring::Finishing {
            scaffold: plan.scaffold.clone(),
            postprocess: plan.postprocess.clone(),
        },
        options,
        tx.clone(),
        Arc::clone(&progress),
        started,
    );
    for f in &plan.render_failures {
        let _ = jobs.send(Job::RenderFailed(f.clone()));
    }
    let items: Vec<PlannedItem> = plan.items;
    let requests = items.iter().map(|i| i.request.clone()).collect();
    let (btx, mut brx) = unbounded_channel();
    let batch = match batch_api {
        Some(api) => tokio::spawn(api.run(requests, cancel.clone(), Some(btx))),
        None => tokio::spawn(run_batch(provider, requests, cancel.clone(), Some(btx))),
    };
    let mut started_ms = vec![None; items.len()];
    let mut streamed = vec![0u64; items.len()];
    let snapshot = |p: &Mutex<Progress>| {
        let mut p = p.lock().expect("progress lock");
        p.elapsed = started.elapsed();
        p.clone()
    };
    while let Some(ev) = brx.recv().await {
        match ev {
            BatchEvent::Started { index } => {
                started_ms[index] = Some(crate::clock::now_ms());
                progress.lock().expect("progress lock").in_flight += 1;
                let _ = tx.send(RunEvent::Progress(Box::new(snapshot(&progress))));
            }
            BatchEvent::Streaming { index, chunks } => {
                let mut p = progress.lock().expect("progress lock");
                p.streamed_chunks = p.streamed_chunks - streamed[index] + chunks;
                streamed[index] = chunks;
                drop(p);
                let _ = tx.send(RunEvent::Progress(Box::new(snapshot(&progress))));
            }
            BatchEvent::Retrying { index, notice } => {
                progress.lock().expect("progress lock").streamed_chunks -= streamed[index];
                streamed[index] = 0;
                let _ = tx.send(RunEvent::Retrying {
                    identifier: items[index].identifier.clone(),
                    notice,
                });
            }
            BatchEvent::Jobs(jobs) => {
                progress.lock().expect("progress lock").jobs = Some(jobs);
                let _ = tx.send(RunEvent::Progress(Box::new(snapshot(&progress))));
            }
            BatchEvent::Finished { index, result } => {
                {
                    let mut p = progress.lock().expect("progress lock");
                    p.in_flight = p.in_flight.saturating_sub(1);
                    p.streamed_chunks -= streamed[index];
                }
                streamed[index] = 0;
                let _ = jobs.send(Job::Reply {
                    item: Box::new(items[index].clone()),
                    started_ms: started_ms[index],
                    result,
                });
            }
        }
    }
    let cancelled = match batch.await {
        Ok(r) => r.cancelled,
        Err(e) if e.is_panic() => std::panic::resume_unwind(e.into_panic()),
        Err(_) => true,
    };
    {
        let mut p = progress.lock().expect("progress lock");
        p.in_flight = 0;
        p.streamed_chunks = 0;
    }
    let _ = jobs.send(Job::End { cancelled });
    drop(jobs);
    let summary = tokio::task::spawn_blocking(move || scorer.join())
        .await
        .ok()
        .and_then(Result::ok)
        .unwrap_or_else(|| RunSummary {
            cancelled,
            progress: snapshot(&progress),
            summary: None,
            session: None,
            unsaved: None,
        });
    let _ = tx.send(RunEvent::Finished(Box::new(summary.clone())));
    summary
}
