//! Model providers: the [`Provider`] trait, the OpenAI-compatible client
//! ([`OpenAiCompatible`]) with its limiter, retries and timeouts and its
//! streamed replies ([`sse`]), the response
//! [`Cache`], the [`Replay`] provider for outputs files, usage and cost
//! accounting, provider config, the batch executor the run module drives
//! (for the CLI and the TUI alike), and the providers' batch APIs
//! ([`batch_api`]). It knows nothing of EAI.
//!
//! [`mock_server`] is the loopback test server used by the tests and benches.

pub mod batch;
pub mod batch_api;
pub mod cache;
pub mod cached;
pub mod config;
pub mod config_keys;
pub mod error;
pub mod limiter;
pub mod mock_batch;
pub mod mock_chaos;
pub mod mock_reply;
pub mod mock_server;
pub mod openai;
pub mod provider;
pub mod replay;
pub mod reply;
pub mod request;
pub mod retry;
pub mod secret;
pub mod sse;
pub mod usage;

pub use batch::{BatchEvent, BatchResult, run_batch};
pub use cache::{Cache, CacheMode, CacheStats};
pub use cached::CachedProvider;
pub use config::{Config, Limits, Price, ProviderConfig};
pub use error::{ConfigError, LlmError};
pub use openai::OpenAiCompatible;
pub use provider::{BoxFuture, Notice, Observer, Provider, RetryNotice, StreamNotice};
pub use replay::Replay;
pub use reply::{Reply, Usage};
pub use request::{ChatRequest, MaxTokensField, Message, Params, Role};
pub use retry::RetryPolicy;
pub use usage::RunUsage;

use std::sync::Arc;

/// The live provider for `config`, behind `cache` unless the mode is
/// [`CacheMode::Off`] or there is no cache: what `run` and the TUI call.
pub fn connect(
    config: ProviderConfig,
    cache: Option<Arc<Cache>>,
    mode: CacheMode,
) -> Result<Arc<dyn Provider>, LlmError> {
    let live: Arc<dyn Provider> = Arc::new(OpenAiCompatible::new(config)?);
    Ok(match cache {
        Some(cache) if mode != CacheMode::Off => Arc::new(CachedProvider::new(live, cache, mode)),
        _ => live,
    })
}
