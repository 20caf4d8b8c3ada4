//! The batch executor: runs many requests through one provider, keeping the
//! provider's concurrency in flight, streaming an event per request, and
//! stopping promptly on cancellation while keeping what already finished.
//! This is the engine `run::start` drives, for the CLI and the TUI alike.

use super::error::LlmError;
use super::provider::{Notice, Provider, RetryNotice};
use super::reply::Reply;
use super::request::ChatRequest;
use super::usage::RunUsage;
use serde::Serialize;
use std::sync::Arc;
use tokio::sync::mpsc::UnboundedSender;
use tokio::task::JoinSet;
use tokio_util::sync::CancellationToken;

/// Progress of a batch, by request index.
#[derive(Debug, Clone)]
pub enum BatchEvent {
    /// The request was handed to the provider (it may still wait for a limiter slot).
    Started { index: usize },
    /// An attempt failed and the request will be retried after `notice.wait`.
    Retrying { index: usize, notice: RetryNotice },
    /// A streamed reply has received `chunks` content or reasoning chunks in
    /// its current attempt.
    Streaming { index: usize, chunks: u64 },
    /// The request finished, with a reply or an error (boxed: a reply is large).
    Finished {
        index: usize,
        result: Box<Result<Reply, LlmError>>,
    },
    /// The provider batch jobs after a round of polls (batch API runs only).
    Jobs(JobsProgress),
}

/// The jobs of a run as last polled, for progress lines.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct JobsProgress {
    /// Jobs the provider is still working on.
    pub pending: usize,
    /// Their statuses with counts (`in_progress ×2, validating`).
    pub statuses: String,
    /// Lines of those jobs: all, done, failed.
    pub total: u64,
    pub completed: u64,
    pub failed: u64,
}

/// What a batch produced.
#[derive(Debug)]
pub struct BatchResult {
    /// One entry per request, in request order; `None` for requests that had
    /// not finished when the batch was cancelled.
    pub results: Vec<Option<Result<Reply, LlmError>>>,
    /// True when the batch stopped on its cancellation token.
    pub cancelled: bool,
    /// Totals over the finished requests.
    pub usage: RunUsage,
}

impl BatchResult {
    /// How many requests finished (with a reply or an error).
    pub fn finished(&self) -> usize {
        self.results.iter().filter(|r| r.is_some()).count()
    }
}

/// Runs `requests` through `provider`, at most `provider.concurrency()` at once,
/// started in order. On `cancel` no more are started, those in flight are
/// dropped (their HTTP requests aborted), and the finished ones are returned.
pub async fn run_batch(
    provider: Arc<dyn Provider>,
    requests: Vec<ChatRequest>,
    cancel: CancellationToken,
    events: Option<UnboundedSender<BatchEvent>>,
) -> BatchResult {
    let n = requests.len();
    let width = provider.concurrency().max(1);
    let mut results: Vec<Option<Result<Reply, LlmError>>> = (0..n).map(|_| None).collect();
    let mut usage = RunUsage::default();
    let mut pending = requests.into_iter().enumerate();
    let mut running = JoinSet::new();
    let send = |e: BatchEvent| {
        if let Some(tx) = &events {
            // A dropped receiver only means nobody is watching.
            let _ = tx.send(e);
        }
    };
    let mut cancelled = false;
    loop {
        while running.len() < width && !cancel.is_cancelled() {
            let Some((index, request)) = pending.next() else {
                break;
            };
            send(BatchEvent::Started { index });
            let provider = Arc::clone(&provider);
            let token = cancel.clone();
            let tx = events.clone();
            running.spawn(async move {
                let observe = move |notice: Notice| {
                    if let Some(tx) = &tx {
                        let _ = tx.send(match notice {
                            Notice::Retry(notice) => BatchEvent::Retrying { index, notice },
                            Notice::Streamed(s) => BatchEvent::Streaming {
                                index,
                                chunks: s.chunks,
                            },
                        });
                    }
                };
                tokio::select! {
                    biased;
                    _ = token.cancelled() => (index, None),
                    r = provider.complete_observed(&request, &observe) => (index, Some(r)),
                }
            });
        }
        let next = tokio::select! {
            biased;
            _ = cancel.cancelled() => None,
            joined = running.join_next() => joined,
        };
        let Some(joined) = next else {
            if cancel.is_cancelled() {
                cancelled = true;
                // Each task sees the token at its next poll; collect what finished first.
                while let Some(joined) = running.join_next().await {
                    record(joined, &mut results, &mut usage, &send);
                }
            }
            break;
        };
        record(joined, &mut results, &mut usage, &send);
    }
    BatchResult {
        results,
        cancelled,
        usage,
    }
}

type Joined = Result<(usize, Option<Result<Reply, LlmError>>), tokio::task::JoinError>;

fn record(
    joined: Joined,
    results: &mut [Option<Result<Reply, LlmError>>],
    usage: &mut RunUsage,
    send: &impl Fn(BatchEvent),
) {
    let (index, outcome) = match joined {
        Ok(v) => v,
        Err(e) if e.is_panic() => std::panic::resume_unwind(e.into_panic()),
        Err(_) => return,
    };
    if let Some(result) = outcome {
        usage.add(&result);
        send(BatchEvent::Finished {
            index,
            result: Box::new(result.clone()),
        });
        results[index] = Some(result);
    }
}
