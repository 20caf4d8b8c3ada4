//! The `Provider` trait: one chat request in, one [`Reply`] out.
//!
//! It is object safe (`Arc<dyn Provider>`), so the run module and the TUI can
//! hold any provider: [`super::OpenAiCompatible`], [`super::Replay`], or either
//! behind [`super::CachedProvider`]. Cancelling is dropping the future.

use super::error::LlmError;
use super::reply::Reply;
use super::request::ChatRequest;
use std::future::Future;
use std::pin::Pin;
use std::time::Duration;

/// A boxed, sendable future (what `Provider::complete` returns).
pub type BoxFuture<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// A failed attempt that will be retried: what a screen shows while it waits.
#[derive(Debug, Clone, PartialEq)]
pub struct RetryNotice {
    /// The attempt that failed (1 = the first).
    pub attempt: u32,
    /// How long the provider waits before the next attempt.
    pub wait: Duration,
    /// True for a 429: the whole provider pauses for `wait`.
    pub rate_limited: bool,
    /// Why the attempt failed (the error's message; never the key).
    pub reason: String,
}

/// A streamed reply growing: what a progress line shows while it arrives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamNotice {
    /// The attempt the chunks belong to (a retry starts again from zero).
    pub attempt: u32,
    /// Chunks carrying content or reasoning received so far in this attempt
    /// (one token each on vLLM, llama.cpp and OpenAI; the exact token count
    /// comes with the usage at the end).
    pub chunks: u64,
}

/// What a provider tells its caller while a request runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Notice {
    /// An attempt failed and will be retried.
    Retry(RetryNotice),
    /// A streamed attempt received more chunks.
    Streamed(StreamNotice),
}

/// Called for every retry of a request and, when it streams, as it arrives.
pub type Observer<'a> = &'a (dyn Fn(Notice) + Send + Sync);

/// Something that answers chat requests.
pub trait Provider: Send + Sync {
    /// A name for screens and errors (the config name, or `replay:FILE`).
    fn name(&self) -> &str;

    /// Requests this provider runs at once; a batch keeps this many in flight.
    fn concurrency(&self) -> usize;

    /// Everything that determines the reply — endpoint, model, every request
    /// parameter, the full messages, never the key — as JSON, or `None` when
    /// replies of this provider must not be cached.
    fn cache_material(&self, request: &ChatRequest) -> Option<serde_json::Value>;

    /// Answers one request (with this provider's limits and retries),
    /// telling `observe` about each retry and a streamed reply's progress.
    fn complete_observed<'a>(
        &'a self,
        request: &'a ChatRequest,
        observe: Observer<'a>,
    ) -> BoxFuture<'a, Result<Reply, LlmError>>;

    /// Answers one request (with this provider's limits and retries).
    fn complete<'a>(&'a self, request: &'a ChatRequest) -> BoxFuture<'a, Result<Reply, LlmError>> {
        self.complete_observed(request, &|_| {})
    }
}
