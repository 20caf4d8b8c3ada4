//! The errors of the `llm` module. Every message names the provider or file and
//! what to do; none ever contains an API key (messages built from server bodies
//! are redacted by the provider that holds the key).

use std::path::PathBuf;
use std::time::Duration;

/// A failed request, a bad config or a cache problem.
///
/// Errors are plain data (`Clone`), so a batch can both stream them as events
/// and return them in its result.
#[derive(Debug, Clone, thiserror::Error)]
pub enum LlmError {
    #[error("{0}")]
    Config(#[from] ConfigError),
    #[error(
        "provider `{provider}`: the environment variable {var} holding the API key is not set; export it (the key is read from the environment only)"
    )]
    MissingApiKey { provider: String, var: String },
    #[error("provider `{provider}`: HTTP {status} after {attempts} attempt(s): {message}")]
    Api {
        provider: String,
        status: u16,
        message: String,
        attempts: u32,
    },
    #[error(
        "provider `{provider}`: no reply within {after:?} (the per-request timeout) after {attempts} attempt(s); raise `timeout_secs` (or `--timeout`) or check the server"
    )]
    Timeout {
        provider: String,
        after: Duration,
        attempts: u32,
    },
    #[error(
        "provider `{provider}`: the stream sent nothing for {after:?} (the idle timeout) after {attempts} attempt(s); raise `stream_idle_secs` or check the server"
    )]
    Stalled {
        provider: String,
        after: Duration,
        attempts: u32,
    },
    #[error("provider `{provider}`: connection failed after {attempts} attempt(s): {message}")]
    Connection {
        provider: String,
        message: String,
        attempts: u32,
    },
    #[error(
        "provider `{provider}`: the reply is not a chat completion ({message}); body starts: {excerpt}"
    )]
    BadReply {
        provider: String,
        message: String,
        excerpt: String,
    },
    #[error("the request was cancelled")]
    Cancelled,
    #[error("replay file {}: no llm_output for identifier `{key}`", file.display())]
    ReplayMissing { file: PathBuf, key: String },
    #[error("replay provider: the request has no identifier (`key`), so it cannot be answered from {}", file.display())]
    ReplayNoKey { file: PathBuf },
    #[error("replay file {}: {message}", file.display())]
    ReplayFile { file: PathBuf, message: String },
    #[error("provider `{provider}`: batch job {job}: {message}")]
    Batch {
        provider: String,
        job: String,
        message: String,
    },
    #[error("batch jobs file {}: {message}", file.display())]
    BatchLedger { file: PathBuf, message: String },
    #[error("response cache {}: {message}; delete the file or run `eaiw cache clear`", file.display())]
    Cache { file: PathBuf, message: String },
}

impl LlmError {
    /// How many HTTP attempts were made before this error (0 when none was).
    pub fn attempts(&self) -> u32 {
        match self {
            LlmError::Api { attempts, .. }
            | LlmError::Timeout { attempts, .. }
            | LlmError::Stalled { attempts, .. }
            | LlmError::Connection { attempts, .. } => *attempts,
            _ => 0,
        }
    }
}

/// A provider config file that cannot be used: names the file, line and key.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ConfigError {
    #[error("{}: {message}", file.display())]
    Syntax { file: PathBuf, message: String },
    #[error("{}:{line}: `{key}`: {message}", file.display())]
    Key {
        file: PathBuf,
        line: usize,
        key: String,
        message: String,
    },
    #[error("{}: cannot read it: {message}", file.display())]
    Read { file: PathBuf, message: String },
    #[error("--base-url `{url}`: {message}")]
    BaseUrl { url: String, message: String },
    #[error(
        "no provider given: use --provider NAME, or --base-url URL --model MODEL [--api-key-env VAR]"
    )]
    NoProvider,
    #[error(
        "no provider named `{name}` (known: {known}); add `[providers.{name}]` to ./eaiw.toml or {user_file}"
    )]
    UnknownProvider {
        name: String,
        known: String,
        user_file: String,
    },
}
