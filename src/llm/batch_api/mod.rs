//! The providers' batch APIs (OpenAI's Batch API, and Gemini's batch mode on
//! its OpenAI-compatible endpoint): a run's requests go out as JSONL files of
//! the same request bodies the synchronous client sends, one batch job per
//! file (split by the provider's count and size limits), polled until the
//! provider ends them; each result line becomes the same [`super::Reply`] or
//! [`super::LlmError`] a synchronous call gives, and lands in the response
//! cache under the same key.
//!
//! | file | job |
//! |---|---|
//! | `client.rs` | the HTTP calls: file upload / download, batch create / retrieve / cancel / list |
//! | `lines.rs` | request lines in, result lines out, splitting by the limits |
//! | `ledger.rs` | the jobs of a session (`<session>/batch_jobs.json`), written as soon as an id exists |
//! | `driver.rs` | [`BatchApiRun`]: cache hits, resuming the ledger's jobs, new jobs, polling, re-queueing |
//!
//! This is not [`super::batch`], the in-process executor that keeps N
//! synchronous requests in flight.

mod client;
mod driver;
pub mod ledger;
mod lines;

pub use client::{BatchClient, JobCounts, ProviderJob};
pub use driver::BatchApiRun;
pub use ledger::{Ledger, LedgerJob};

use std::time::Duration;

/// How a provider answers a run's requests (`"sync"` / `"batch"` in files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// One chat-completions call per request (the default).
    #[default]
    Sync,
    /// The provider's batch API (`mode = "batch"`, `--provider-batch`).
    Batch,
}

/// Where the lines of an expired, cancelled or throttled job go again
/// (`"batch"` / `"sync"` in files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Requeue {
    /// Into a new batch job (the default: still at the batch price).
    Batch,
    /// Through the synchronous client, at once (full price).
    Sync,
}

/// The batch keys of a provider table (`batch_*`).
#[derive(Debug, Clone, PartialEq)]
pub struct BatchSettings {
    /// Wait between two status polls of the pending jobs.
    pub poll: Duration,
    /// Requests per job (OpenAI: 50,000).
    pub max_requests: usize,
    /// Bytes per input file (OpenAI: 200 MB).
    pub max_bytes: usize,
    pub requeue: Requeue,
    /// `completion_window` of a new job (OpenAI accepts only `24h`).
    pub completion_window: String,
}

impl Default for BatchSettings {
    fn default() -> Self {
        BatchSettings {
            poll: Duration::from_secs(30),
            max_requests: 50_000,
            max_bytes: 200_000_000,
            requeue: Requeue::Batch,
            completion_window: "24h".into(),
        }
    }
}
