//! [`BatchApiRun`]: a run's requests through the batch API, with the result
//! the in-process executor gives ([`BatchResult`], one [`BatchEvent`] per
//! request), so the run module scores and saves batch replies like any
//! other.
//!
//! In order: requests the response cache answers finish at once; requests
//! a job of the session's ledger already carries (same `custom_id`, same
//! cache key; the newest job wins) are left to that job; the rest go out in
//! new jobs, each recorded in the ledger before and after its creation. Then
//! every pending job is polled each `batch_poll_secs` until the provider
//! ends it, its output and error files are read, and each line finishes its
//! request — a reply (stored in the cache under the synchronous key, priced
//! at the batch price) or the error a synchronous call would have given.
//! Lines the provider did not run (expired or cancelled job) or answered
//! with a retryable status are re-queued, into a new job or synchronously
//! (`batch_requeue`), at most `max_retries` times. Cancelling stops the
//! polling only: the jobs go on at the provider and a rerun collects them.

use super::client::{BatchClient, ProviderJob};
use super::ledger::{Ledger, LedgerJob, LedgerLine};
use super::lines::{LineResult, read_results, request_line, split};
use super::{BatchSettings, Requeue};
use crate::clock::now_ms;
use crate::llm::batch::{BatchEvent, BatchResult, JobsProgress, run_batch};
use crate::llm::cache::{Cache, CacheMode};
use crate::llm::config::ProviderConfig;
use crate::llm::error::LlmError;
use crate::llm::openai::{OpenAiCompatible, excerpt, status_message};
use crate::llm::provider::Provider;
use crate::llm::reply::{BodyParse, Reply, parse_body};
use crate::llm::request::ChatRequest;
use crate::llm::retry::retryable_status;
use crate::llm::usage::RunUsage;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc::{UnboundedSender, unbounded_channel};
use tokio_util::sync::CancellationToken;

/// A provider's batch API, ready to run requests for one session.
pub struct BatchApiRun {
    config: ProviderConfig,
    settings: BatchSettings,
    client: BatchClient,
    bodies: OpenAiCompatible,
    cache: Option<Arc<Cache>>,
    mode: CacheMode,
    /// What re-queued lines go through with `batch_requeue = "sync"` (the
    /// synchronous client behind the same cache).
    fallback: Arc<dyn Provider>,
    ledger_file: PathBuf,
}

impl std::fmt::Debug for BatchApiRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchApiRun")
            .field("provider", &self.config.name)
            .field("ledger_file", &self.ledger_file)
            .finish()
    }
}

impl BatchApiRun {
    /// The batch API of `config`, writing its jobs to `ledger_file` (read
    /// now, so a corrupt one is refused before anything is sent).
    pub fn new(
        config: ProviderConfig,
        cache: Option<Arc<Cache>>,
        mode: CacheMode,
        ledger_file: PathBuf,
    ) -> Result<BatchApiRun, LlmError> {
        Ledger::load(&ledger_file)?;
        let cache = cache.filter(|_| mode != CacheMode::Off);
        Ok(BatchApiRun {
            settings: config.batch.clone(),
            client: BatchClient::new(&config)?,
            bodies: OpenAiCompatible::new(config.clone())?,
            fallback: crate::llm::connect(config.clone(), cache.clone(), mode)?,
            cache,
            mode,
            ledger_file,
            config,
        })
    }

    pub fn ledger_file(&self) -> &Path {
        &self.ledger_file
    }

    /// Runs `requests` (see the module doc); `events` get one `Started` and
    /// one `Finished` per request, and `Jobs` after each round of polls.
    pub async fn run(
        self: Arc<Self>,
        requests: Vec<ChatRequest>,
        cancel: CancellationToken,
        events: Option<UnboundedSender<BatchEvent>>,
    ) -> BatchResult {
        let mut run = Run::new(&self, requests, events);
        let cancelled = run.go(&cancel).await;
        BatchResult {
            results: run.results,
            cancelled,
            usage: run.usage,
        }
    }
}

/// What polling a job found.
enum Polled {
    /// The provider is still working on it (or could not be asked now).
    Pending,
    /// It ended and its lines are collected; these are to be asked again.
    Ended(Vec<usize>),
}

/// How one result line ends its request.
enum LineOutcome {
    Reply(Box<Reply>),
    Error(LlmError),
    /// Not answered for good (a retryable status): ask again.
    Again(String),
}

struct Run<'a> {
    api: &'a BatchApiRun,
    requests: Vec<ChatRequest>,
    materials: Vec<Value>,
    keys: Vec<String>,
    ids: Vec<String>,
    results: Vec<Option<Result<Reply, LlmError>>>,
    usage: RunUsage,
    events: Option<UnboundedSender<BatchEvent>>,
    started: Vec<bool>,
    /// Request index → the ledger job that carries it.
    owner: HashMap<usize, usize>,
    /// Ledger jobs being polled.
    active: BTreeSet<usize>,
    requeued: Vec<u32>,
    ledger: Ledger,
}

impl<'a> Run<'a> {
    fn new(
        api: &'a BatchApiRun,
        requests: Vec<ChatRequest>,
        events: Option<UnboundedSender<BatchEvent>>,
    ) -> Run<'a> {
        let materials: Vec<Value> = requests
            .iter()
            .map(|r| {
                api.bodies
                    .cache_material(r)
                    .expect("the OpenAI-compatible client caches every request")
            })
            .collect();
        let keys = materials.iter().map(Cache::key).collect();
        let mut seen = HashSet::new();
        let ids = requests
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let base = r.key.clone().unwrap_or_else(|| i.to_string());
                if seen.insert(base.clone()) {
                    base
                } else {
                    format!("{base}#{i}")
                }
            })
            .collect();
        let n = requests.len();
        Run {
            api,
            requests,
            materials,
            keys,
            ids,
            results: (0..n).map(|_| None).collect(),
            usage: RunUsage::default(),
            events,
            started: vec![false; n],
            owner: HashMap::new(),
            active: BTreeSet::new(),
            requeued: vec![0; n],
            ledger: Ledger::default(),
        }
    }

    fn send(&self, e: BatchEvent) {
        if let Some(tx) = &self.events {
            // A dropped receiver only means nobody is watching.
            let _ = tx.send(e);
        }
    }

    fn start(&mut self, i: usize) {
        if !self.started[i] {
            self.started[i] = true;
            self.send(BatchEvent::Started { index: i });
        }
    }

    fn finish(&mut self, i: usize, result: Result<Reply, LlmError>) {
        self.start(i);
        self.usage.add(&result);
        self.send(BatchEvent::Finished {
            index: i,
            result: Box::new(result.clone()),
        });
        self.results[i] = Some(result);
    }

    fn provider(&self) -> String {
        self.config().name.clone()
    }

    fn config(&self) -> &ProviderConfig {
        &self.api.config
    }

    /// True when the run was cancelled.
    async fn go(&mut self, cancel: &CancellationToken) -> bool {
        let mut open = Vec::new();
        for i in 0..self.requests.len() {
            let hit = match (&self.api.cache, self.api.mode) {
                (Some(cache), CacheMode::ReadWrite) => cache.get(&self.keys[i]).transpose(),
                _ => None,
            };
            match hit {
                Some(result) => self.finish(i, result),
                None => open.push(i),
            }
        }
        self.ledger = match Ledger::load(&self.api.ledger_file) {
            Ok(l) => l,
            Err(e) => {
                for i in open {
                    self.finish(i, Err(e.clone()));
                }
                return false;
            }
        };
        let wanted: HashMap<(String, String), usize> = open
            .iter()
            .map(|&i| ((self.ids[i].clone(), self.keys[i].clone()), i))
            .collect();
        for (j, job) in self.ledger.jobs.iter().enumerate() {
            let errored: HashSet<&str> = job.errored.iter().map(String::as_str).collect();
            for l in job
                .lines
                .iter()
                .filter(|l| !errored.contains(l.custom_id.as_str()))
            {
                if let Some(&i) = wanted.get(&(l.custom_id.clone(), l.key.clone())) {
                    self.owner.insert(i, j);
                }
            }
        }
        self.active = self.owner.values().copied().collect();
        let mut resumed: Vec<usize> = self.owner.keys().copied().collect();
        resumed.sort_unstable();
        for i in resumed {
            self.start(i);
        }
        let fresh: Vec<usize> = open
            .into_iter()
            .filter(|i| !self.owner.contains_key(i))
            .collect();
        self.submit(fresh, cancel).await;
        loop {
            if cancel.is_cancelled() {
                return true;
            }
            let mut again = Vec::new();
            for j in self.active.clone() {
                if let Polled::Ended(lines) = self.poll(j).await {
                    self.active.remove(&j);
                    again.extend(lines);
                }
            }
            self.send(BatchEvent::Jobs(self.progress()));
            if !again.is_empty() {
                self.requeue(again, cancel).await;
            }
            if self.active.is_empty() {
                return cancel.is_cancelled();
            }
            tokio::select! {
                _ = cancel.cancelled() => return true,
                _ = tokio::time::sleep(self.api.settings.poll) => {}
            }
        }
    }

    fn progress(&self) -> JobsProgress {
        let mut statuses: BTreeMap<&str, usize> = BTreeMap::new();
        let mut p = JobsProgress::default();
        for &j in &self.active {
            let job = &self.ledger.jobs[j];
            *statuses
                .entry(job.status.as_deref().unwrap_or("submitting"))
                .or_default() += 1;
            p.pending += 1;
            p.total += job.counts.total;
            p.completed += job.counts.completed;
            p.failed += job.counts.failed;
        }
        p.statuses = statuses
            .iter()
            .map(|(s, n)| {
                if *n > 1 {
                    format!("{s} ×{n}")
                } else {
                    s.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        p
    }

    fn save(&self) -> Result<(), LlmError> {
        self.ledger.save(&self.api.ledger_file)
    }

    /// Sends `indices` in new jobs (split by the limits), each recorded in
    /// the ledger as soon as its file and then its job exist.
    async fn submit(&mut self, indices: Vec<usize>, cancel: &CancellationToken) {
        if indices.is_empty() {
            return;
        }
        let lines: Vec<(usize, String)> = indices
            .iter()
            .map(|&i| {
                let body = self.api.bodies.body(&self.requests[i]);
                (i, request_line(&self.ids[i], &body))
            })
            .collect();
        let s = &self.api.settings;
        let split = split(lines, s.max_requests, s.max_bytes);
        for (i, len) in split.too_big {
            let e = LlmError::Batch {
                provider: self.provider(),
                job: "-".into(),
                message: format!(
                    "the request line has {len} bytes, more than `batch_max_bytes` ({}) allows in one input file",
                    self.api.settings.max_bytes
                ),
            };
            self.finish(i, Err(e));
        }
        for file in split.files {
            if cancel.is_cancelled() {
                return;
            }
            let idx: Vec<usize> = file.iter().map(|(i, _)| *i).collect();
            let mut jsonl = file
                .into_iter()
                .map(|(_, l)| l)
                .collect::<Vec<_>>()
                .join("\n");
            jsonl.push('\n');
            let file_id = match self.api.client.upload(jsonl.as_bytes()).await {
                Ok(id) => id,
                Err(e) => {
                    for i in idx {
                        self.finish(i, Err(e.clone()));
                    }
                    continue;
                }
            };
            self.ledger.jobs.push(LedgerJob {
                input_file_id: file_id,
                batch_id: None,
                created_ms: now_ms(),
                lines: idx
                    .iter()
                    .map(|&i| LedgerLine {
                        custom_id: self.ids[i].clone(),
                        key: self.keys[i].clone(),
                    })
                    .collect(),
                status: None,
                counts: Default::default(),
                polled_ms: None,
                errored: Vec::new(),
            });
            let j = self.ledger.jobs.len() - 1;
            if let Err(e) = self.save() {
                self.ledger.jobs.pop();
                for i in idx {
                    self.finish(i, Err(e.clone()));
                }
                continue;
            }
            for &i in &idx {
                self.owner.insert(i, j);
                self.start(i);
            }
            match self.create_or_adopt(j, false).await {
                Ok(()) => {
                    self.active.insert(j);
                }
                Err(e) => self.fail_job(j, e),
            }
        }
    }

    /// Gives ledger job `j` its provider job: the one already made from its
    /// input file when `look` (a creation whose reply was lost), else a new
    /// one. A creation that failed in transit is looked up before it is
    /// tried again, so a job is never created twice.
    async fn create_or_adopt(&mut self, j: usize, mut look: bool) -> Result<(), LlmError> {
        let file_id = self.ledger.jobs[j].input_file_id.clone();
        let mut attempts = 0;
        loop {
            attempts += 1;
            if look {
                let found = self
                    .api
                    .client
                    .list()
                    .await?
                    .into_iter()
                    .find(|p| p.input_file_id.as_deref() == Some(file_id.as_str()));
                if let Some(p) = found {
                    return self.record_creation(j, &p);
                }
            }
            match self
                .api
                .client
                .create(&file_id, &self.api.settings.completion_window)
                .await
            {
                Ok(p) => return self.record_creation(j, &p),
                Err(e) if transient(&e) && attempts <= self.config().retry.max_retries => {
                    look = true;
                    tokio::time::sleep(self.config().retry.delay(attempts, None)).await;
                }
                Err(e) => return Err(e),
            }
        }
    }

    fn record_creation(&mut self, j: usize, p: &ProviderJob) -> Result<(), LlmError> {
        let job = &mut self.ledger.jobs[j];
        job.batch_id = Some(p.id.clone());
        job.update(p, now_ms());
        self.save()
    }

    /// The unfinished requests job `j` carries, in order.
    fn owned(&self, j: usize) -> Vec<usize> {
        let mut v: Vec<usize> = self
            .owner
            .iter()
            .filter(|(i, jj)| **jj == j && self.results[**i].is_none())
            .map(|(i, _)| *i)
            .collect();
        v.sort_unstable();
        v
    }

    fn fail_job(&mut self, j: usize, e: LlmError) {
        for i in self.owned(j) {
            self.fail_line(j, i, e.clone());
        }
        self.save_errored();
    }

    /// Ends request `i` of job `j` with `e`, noted in the ledger so a rerun
    /// asks again rather than collecting the error again.
    fn fail_line(&mut self, j: usize, i: usize, e: LlmError) {
        self.ledger.jobs[j].errored.push(self.ids[i].clone());
        self.finish(i, Err(e));
    }

    fn save_errored(&self) {
        // At worst a rerun reads the same error from the job again.
        let _ = self.save();
    }

    async fn poll(&mut self, j: usize) -> Polled {
        let batch_id = match self.ledger.jobs[j].batch_id.clone() {
            Some(id) => id,
            None => match self.create_or_adopt(j, true).await {
                Ok(()) => self.ledger.jobs[j].batch_id.clone().expect("just recorded"),
                Err(e) if transient(&e) => return Polled::Pending,
                Err(e) => {
                    self.fail_job(j, e);
                    return Polled::Ended(Vec::new());
                }
            },
        };
        let p = match self.api.client.retrieve(&batch_id).await {
            Ok(p) => p,
            Err(e) if transient(&e) => return Polled::Pending,
            Err(e) => {
                self.fail_job(j, e);
                return Polled::Ended(Vec::new());
            }
        };
        self.ledger.jobs[j].update(&p, now_ms());
        // The status is informative; the ids that matter were saved before.
        let _ = self.save();
        if !p.is_terminal() {
            return Polled::Pending;
        }
        self.collect(j, &p).await
    }

    async fn collect(&mut self, j: usize, p: &ProviderJob) -> Polled {
        let owned = self.owned(j);
        if owned.is_empty() {
            return Polled::Ended(Vec::new());
        }
        if p.status == "failed" {
            let e = LlmError::Batch {
                provider: self.provider(),
                job: p.id.clone(),
                message: format!(
                    "the provider failed the job: {}",
                    p.errors.as_deref().unwrap_or("no reason given")
                ),
            };
            self.fail_job(j, e);
            return Polled::Ended(Vec::new());
        }
        let mut lines = HashMap::new();
        for file in [&p.output_file_id, &p.error_file_id].into_iter().flatten() {
            match self.api.client.download(file).await {
                Ok(text) => lines.extend(read_results(&text)),
                Err(e) if transient(&e) => return Polled::Pending,
                Err(e) => {
                    self.fail_job(j, e);
                    return Polled::Ended(Vec::new());
                }
            }
        }
        let latency = match (p.created_at, p.completed_at) {
            (Some(a), Some(b)) => Duration::from_secs(b.saturating_sub(a)),
            _ => Duration::ZERO,
        };
        let mut again = Vec::new();
        for i in owned {
            let outcome = match lines.get(&self.ids[i]) {
                Some(LineResult::Response { status, body }) => self.line(*status, body, latency),
                Some(LineResult::NotRun { code, message }) => {
                    LineOutcome::Again(format!("{code}: {message}"))
                }
                None => LineOutcome::Again(format!("no result line (job {})", p.status)),
            };
            match outcome {
                LineOutcome::Reply(reply) => {
                    if let Some(cache) = &self.api.cache {
                        // A failed write does not fail the paid-for reply.
                        let _ = cache.put(&self.keys[i], &self.materials[i], &reply);
                    }
                    self.finish(i, Ok(*reply));
                }
                LineOutcome::Error(e) => self.fail_line(j, i, e),
                LineOutcome::Again(why) => {
                    self.requeued[i] += 1;
                    if self.requeued[i] > self.config().retry.max_retries {
                        let e = LlmError::Batch {
                            provider: self.provider(),
                            job: p.id.clone(),
                            message: format!(
                                "not answered after {} jobs (last: {why})",
                                self.requeued[i]
                            ),
                        };
                        self.fail_line(j, i, e);
                    } else {
                        again.push(i);
                    }
                }
            }
        }
        self.save_errored();
        Polled::Ended(again)
    }

    /// One result line as the synchronous client would have read it.
    fn line(&self, status: u16, body: &Value, latency: Duration) -> LineOutcome {
        let text = body.to_string();
        let provider = self.provider();
        if !(200..300).contains(&status) {
            if retryable_status(status) {
                return LineOutcome::Again(format!("HTTP {status}"));
            }
            return LineOutcome::Error(LlmError::Api {
                provider,
                status,
                message: self.api.client.redact(&status_message(&text)),
                attempts: 1,
            });
        }
        match parse_body(&text) {
            Ok(BodyParse::Completion(p)) => LineOutcome::Reply(Box::new(p.into_reply(
                text,
                self.config().batch_price(),
                latency,
                1,
            ))),
            Ok(BodyParse::ErrorObject { code, message }) => {
                if code.is_some_and(retryable_status) {
                    LineOutcome::Again(format!("error object {message}"))
                } else {
                    LineOutcome::Error(LlmError::Api {
                        provider,
                        status: code.unwrap_or(status),
                        message: self.api.client.redact(&message),
                        attempts: 1,
                    })
                }
            }
            Err(message) => LineOutcome::Error(LlmError::BadReply {
                provider,
                message,
                excerpt: self.api.client.redact(&excerpt(&text)),
            }),
        }
    }

    /// Asks again for the lines a job did not answer: in a new job, or
    /// synchronously through the fallback provider.
    async fn requeue(&mut self, indices: Vec<usize>, cancel: &CancellationToken) {
        match self.api.settings.requeue {
            Requeue::Batch => self.submit(indices, cancel).await,
            Requeue::Sync => {
                let requests = indices.iter().map(|&i| self.requests[i].clone()).collect();
                let (tx, mut rx) = unbounded_channel();
                let forward = self.events.clone();
                let map = indices.clone();
                let relay = tokio::spawn(async move {
                    while let Some(e) = rx.recv().await {
                        if let (BatchEvent::Retrying { index, notice }, Some(out)) = (e, &forward) {
                            let _ = out.send(BatchEvent::Retrying {
                                index: map[index],
                                notice,
                            });
                        }
                    }
                });
                let out = run_batch(
                    Arc::clone(&self.api.fallback),
                    requests,
                    cancel.clone(),
                    Some(tx),
                )
                .await;
                let _ = relay.await;
                for (k, result) in out.results.into_iter().enumerate() {
                    if let Some(r) = result {
                        self.finish(indices[k], r);
                    }
                }
            }
        }
    }
}

/// Whether asking again later may succeed (the provider still has the job).
fn transient(e: &LlmError) -> bool {
    match e {
        LlmError::Connection { .. } | LlmError::Timeout { .. } | LlmError::Stalled { .. } => true,
        LlmError::Api { status, .. } => retryable_status(*status),
        _ => false,
    }
}
