//! Runs rendered prompts through a provider in the background (a tokio
//! runtime on a thread of its own, `llm::run_batch`) and reports progress and
//! the finished replies into the TUI's event channel; cancellable. Also the
//! offline lookup of replies the response cache already holds for prompts.

use crate::llm::{BatchEvent, Cache, ChatRequest, Message, Provider, RunUsage, run_batch};
use crate::template::Prompt;
use std::sync::Arc;
use std::sync::mpsc::Sender;
use std::time::Instant;
use tokio_util::sync::CancellationToken;

/// The chat request for one rendered prompt of instance `id`.
pub fn request(id: &str, prompt: &Prompt) -> ChatRequest {
    let mut messages = Vec::new();
    if let Some(system) = &prompt.system {
        messages.push(Message::system(system.clone()));
    }
    messages.push(Message::user(prompt.user.clone()));
    ChatRequest::new(messages).with_key(id)
}

/// The cached reply for `request` through `provider`, without sending anything.
pub fn cached_reply(provider: &dyn Provider, cache: &Cache, request: &ChatRequest) -> Option<String> {
    let material = provider.cache_material(request)?;
    cache.get(&Cache::key(&material)).ok().flatten().map(|r| r.text)
}

/// What a background run reports.
#[derive(Debug)]
pub enum RunMsg {
    /// One request changed state (index into the run's identifiers).
    Batch(BatchEvent),
    /// The run ended: every finished request's reply or error, by identifier.
    Done {
        results: Vec<(String, Result<String, String>)>,
        usage: RunUsage,
        cancelled: bool,
    },
}

/// A run in progress, as the status line shows it.
#[derive(Debug)]
pub struct Progress {
    pub ids: Vec<String>,
    pub started: Instant,
    pub in_flight: usize,
    pub done: usize,
    pub failed: usize,
    pub cached: usize,
    pub usage: RunUsage,
    pub cancel: CancellationToken,
}

impl Progress {
    /// Applies one batch event.
    pub fn apply(&mut self, event: &BatchEvent) {
        match event {
            BatchEvent::Started { .. } => self.in_flight += 1,
            BatchEvent::Retrying { .. } => {}
            BatchEvent::Finished { result, .. } => {
                self.in_flight = self.in_flight.saturating_sub(1);
                self.done += 1;
                match result.as_ref() {
                    Ok(r) if r.cached => self.cached += 1,
                    Ok(_) => {}
                    Err(_) => self.failed += 1,
                }
                self.usage.add(result);
            }
        }
    }

    /// `done 3/10 · in flight 2 · failed 0 · cached 1 · 1234 tokens · $0.0012 · 4.2 s`.
    pub fn line(&self) -> String {
        let u = &self.usage;
        let cost = if u.unpriced > 0 {
            format!("${:.4} (+{} unpriced)", u.cost_usd, u.unpriced)
        } else {
            format!("${:.4}", u.cost_usd)
        };
        format!(
            "running: done {}/{} · in flight {} · failed {} · cached {} · {} tokens · {cost} · {:.1} s · x cancels",
            self.done,
            self.ids.len(),
            self.in_flight,
            self.failed,
            self.cached,
            u.prompt_tokens + u.completion_tokens,
            self.started.elapsed().as_secs_f64(),
        )
    }
}

/// Starts `requests` (one per identifier of `ids`) through `provider`; every
/// event goes through `wrap` into `tx`.
pub fn start<E: Send + 'static>(
    provider: Arc<dyn Provider>,
    ids: Vec<String>,
    requests: Vec<ChatRequest>,
    tx: Sender<E>,
    wrap: fn(RunMsg) -> E,
) -> Result<Progress, String> {
    let cancel = CancellationToken::new();
    let token = cancel.clone();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| format!("cannot start the run's async runtime: {e}"))?;
    let names = ids.clone();
    std::thread::spawn(move || {
        let (etx, mut erx) = tokio::sync::mpsc::unbounded_channel();
        let forward = tx.clone();
        let result = runtime.block_on(async move {
            let batch = tokio::spawn(run_batch(provider, requests, token, Some(etx)));
            while let Some(e) = erx.recv().await {
                if forward.send(wrap(RunMsg::Batch(e))).is_err() {
                    break;
                }
            }
            batch.await
        });
        let msg = match result {
            Ok(b) => RunMsg::Done {
                results: names
                    .into_iter()
                    .zip(b.results)
                    .filter_map(|(id, r)| {
                        r.map(|r| (id, r.map(|reply| reply.text).map_err(|e| e.to_string())))
                    })
                    .collect(),
                usage: b.usage,
                cancelled: b.cancelled,
            },
            Err(e) => RunMsg::Done {
                results: Vec::new(),
                usage: RunUsage::default(),
                cancelled: e.is_cancelled(),
            },
        };
        let _ = tx.send(wrap(msg));
    });
    Ok(Progress {
        ids,
        started: Instant::now(),
        in_flight: 0,
        done: 0,
        failed: 0,
        cached: 0,
        usage: RunUsage::default(),
        cancel,
    })
}
