//! Runs from the TUI: the chat request for a rendered prompt (as `run`
//! builds it), the offline lookup of replies the response cache already holds,
//! and a started `run::start` (render → provider → score → session) whose
//! events are forwarded into the TUI's event channel, with the state the
//! status line shows while it goes.

use crate::llm::{Cache, ChatRequest, Message, Provider};
use crate::run::{self, RunEvent, RunOptions, RunPlan};
use crate::template::Prompt;
use crate::template::select::Choice;
use std::sync::Arc;
use std::sync::mpsc::Sender;
use tokio_util::sync::CancellationToken;

/// The chat request for one rendered prompt of instance `output_id`, with the
/// template's request parameters: the request `RunPlan::build` makes, so the
/// response cache is shared with `eaiw run`.
pub fn request(choice: &Choice, output_id: &str, prompt: &Prompt) -> ChatRequest {
    let mut messages = Vec::new();
    if let Some(system) = &prompt.system {
        messages.push(Message::system(system.clone()));
    }
    messages.push(Message::user(prompt.user.clone()));
    ChatRequest::new(messages)
        .with_key(output_id)
        .with_params(run::plan::request_params(choice))
}

/// The cached reply for `request` through `provider`, without sending anything.
pub fn cached_reply(
    provider: &dyn Provider,
    cache: &Cache,
    request: &ChatRequest,
) -> Option<String> {
    let material = provider.cache_material(request)?;
    cache
        .get(&Cache::key(&material))
        .ok()
        .flatten()
        .map(|r| r.text)
}

/// A run in progress, as the TUI follows it.
#[derive(Debug)]
pub struct Running {
    pub planned: usize,
    pub progress: run::Progress,
    cancel: CancellationToken,
    /// Challenge-form identifier → reply text, as records arrive.
    pub replies: Vec<(String, String)>,
    /// `identifier: error` of the instances without a reply.
    pub failures: Vec<String>,
    pub warnings: Vec<String>,
}

impl Running {
    pub fn cancel(&self) {
        self.cancel.cancel();
    }

    /// Applies one event; the `Finished` summary is returned to the caller.
    pub fn apply(&mut self, event: RunEvent) -> Option<Box<run::RunSummary>> {
        match event {
            RunEvent::Planned { total, .. } => self.planned = total,
            RunEvent::Progress(p) => self.progress = *p,
            RunEvent::Retrying { .. } => {}
            RunEvent::Record(r) => {
                if let Some(text) = r.scored_output() {
                    self.replies.push((r.identifier.clone(), text.to_string()));
                } else if let Some(e) = &r.error {
                    self.failures.push(format!("{}: {e}", r.identifier));
                }
            }
            RunEvent::Warning(w) => self.warnings.push(w),
            RunEvent::Finished(summary) => return Some(summary),
        }
        None
    }

    /// `running: done 3/10 · in flight 2 · failed 0 · cached 1 · 1234 tokens · $0.0012 · 4.2 s`.
    pub fn line(&self) -> String {
        line("running", self.planned, &self.progress) + " · x cancels"
    }
}

/// The progress line of a run (`what` is `running`, `run done`, `run cancelled`).
pub fn line(what: &str, planned: usize, p: &run::Progress) -> String {
    let u = &p.usage;
    let cost = if u.unpriced > 0 {
        format!("${:.4} (+{} unpriced)", u.cost_usd, u.unpriced)
    } else {
        format!("${:.4}", u.cost_usd)
    };
    let jobs = match &p.jobs {
        Some(j) if j.pending > 0 => format!(
            " · {} batch job(s) {} {}/{}",
            j.pending, j.statuses, j.completed, j.total
        ),
        _ => String::new(),
    };
    format!(
        "{what}: done {}/{} · in flight {} · failed {} · cached {} · {} tokens · {cost} · {:.1} s{jobs}",
        p.done,
        planned.max(p.total),
        p.in_flight,
        p.failed,
        p.cached,
        u.prompt_tokens + u.completion_tokens,
        p.elapsed.as_secs_f64(),
    )
}

/// Starts `plan` on `runtime`; its events go through `wrap` into `tx`.
pub fn start<E: Send + 'static>(
    runtime: &tokio::runtime::Runtime,
    data: Arc<crate::data::EaiData>,
    plan: RunPlan,
    provider: Arc<dyn Provider>,
    options: RunOptions,
    tx: Sender<E>,
    wrap: fn(RunEvent) -> E,
) -> Running {
    let planned = plan.len();
    let _entered = runtime.enter();
    let handle = run::start(data, plan, provider, options);
    let cancel = handle.cancel_token();
    let mut events = handle.events;
    runtime.spawn(async move {
        while let Some(e) = events.recv().await {
            if tx.send(wrap(e)).is_err() {
                break;
            }
        }
    });
    Running {
        planned,
        progress: run::Progress {
            total: planned,
            ..run::Progress::default()
        },
        cancel,
        replies: Vec::new(),
        failures: Vec::new(),
        warnings: Vec::new(),
    }
}
