//! A session's metadata (`meta.json`): what ran — pair, template (name, full
//! text, SHA-256), provider (endpoint, model, every parameter; never the key),
//! the instance set — its state, and the summary metrics of its records.

use crate::data::{Env, Pair, Task};
use crate::digest::sha256_hex;
use crate::llm::batch_api::{BatchSettings, Mode, Requeue};
use crate::llm::{CacheMode, Params, Price, ProviderConfig, RetryPolicy, RunUsage};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The `meta.json` format version this build writes.
pub const FORMAT: u32 = 1;

/// The tool version recorded in every session.
pub const TOOL_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Where a session's replies came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Source {
    /// A run of a template through a provider (`eaiw run`, `eaiw batch`, the TUI).
    Run,
    /// An outputs file scored by `eaiw eval --outputs FILE --session NAME`.
    Import { file: String },
}

/// Whether the session is complete.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SessionStatus {
    /// Started and not ended: still running (its lock is held), or killed
    /// (shown as interrupted; `run` / `batch` with its name resume it).
    Running,
    /// Every planned instance has a reply.
    Finished,
    /// Stopped by Ctrl-C / SIGINT / SIGTERM (or the TUI's cancel).
    Cancelled,
    /// Ended with some planned instances without a reply (errors after retries).
    Partial,
    /// Ended with no planned instance answered.
    Failed,
}

impl SessionStatus {
    /// The status after a run ended: `done` of `planned` instances have a reply.
    pub fn ended(cancelled: bool, done: usize, planned: usize) -> SessionStatus {
        if cancelled {
            SessionStatus::Cancelled
        } else if done >= planned {
            SessionStatus::Finished
        } else if done == 0 {
            SessionStatus::Failed
        } else {
            SessionStatus::Partial
        }
    }

    /// The word shown in listings: `interrupted` for a `Running` session
    /// that no live process holds.
    pub fn shown(self, held: bool) -> &'static str {
        match self {
            SessionStatus::Running if held => "running",
            SessionStatus::Running => "interrupted",
            SessionStatus::Finished => "finished",
            SessionStatus::Cancelled => "cancelled",
            SessionStatus::Partial => "partial",
            SessionStatus::Failed => "failed",
        }
    }
}

/// The template a session ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TemplateInfo {
    pub name: String,
    /// SHA-256 (hex) of `text`; for `official`, of the name and the package version.
    pub sha256: String,
    /// The template file's full text (`None` for `official` and imports).
    pub text: Option<String>,
    /// The file it was read from.
    pub file: Option<String>,
    /// The template's post-processing steps as its front matter names them
    /// (`postprocess`); what a run applied is `SessionMeta::postprocess`.
    #[serde(default)]
    pub postprocess: Vec<String>,
}

impl TemplateInfo {
    /// A template file's record: its text and that text's hash.
    pub fn from_text(
        name: &str,
        file: Option<String>,
        text: String,
        postprocess: Vec<String>,
    ) -> Self {
        TemplateInfo {
            name: name.to_string(),
            sha256: sha256_hex(text.as_bytes()),
            text: Some(text),
            file,
            postprocess,
        }
    }

    /// The organizers' prompts of the pinned package.
    pub fn official(package_version: &str) -> Self {
        TemplateInfo {
            name: crate::template::select::OFFICIAL.to_string(),
            sha256: sha256_hex(format!("official eai-eval {package_version}").as_bytes()),
            text: None,
            file: None,
            postprocess: Vec::new(),
        }
    }

    /// An imported outputs file: no template is known.
    pub fn imported() -> Self {
        TemplateInfo {
            name: "imported".to_string(),
            sha256: String::new(),
            text: None,
            file: None,
            postprocess: Vec::new(),
        }
    }
}

/// The provider a session ran on: everything that shapes a reply, never the key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProviderInfo {
    pub name: String,
    pub base_url: String,
    pub model: String,
    /// The environment variable the key is read from (the name only).
    pub api_key_env: Option<String>,
    pub params: Params,
    pub concurrency: usize,
    pub requests_per_minute: Option<u32>,
    pub tokens_per_minute: Option<u64>,
    pub timeout_secs: u64,
    /// Streamed replies (`stream = true`); absent in sessions before streaming.
    #[serde(default)]
    pub stream: bool,
    #[serde(default = "default_stream_idle_secs")]
    pub stream_idle_secs: u64,
    pub max_retries: u32,
    pub retry_base_ms: u64,
    pub retry_max_secs: u64,
    pub price_input: Option<f64>,
    pub price_output: Option<f64>,
    /// Synchronous calls or the provider's batch API (`mode = "batch"`), and
    /// the `batch_*` settings; absent in sessions before batch mode (sync).
    #[serde(default)]
    pub mode: Mode,
    #[serde(default = "default_batch_poll_secs")]
    pub batch_poll_secs: f64,
    #[serde(default = "default_batch_max_requests")]
    pub batch_max_requests: usize,
    #[serde(default = "default_batch_max_bytes")]
    pub batch_max_bytes: usize,
    #[serde(default = "default_batch_requeue")]
    pub batch_requeue: Requeue,
    #[serde(default = "default_batch_completion_window")]
    pub batch_completion_window: String,
    /// `batch_price_input` / `batch_price_output` as configured (without
    /// them a batch reply costs half the price above).
    #[serde(default)]
    pub batch_price_input: Option<f64>,
    #[serde(default)]
    pub batch_price_output: Option<f64>,
}

fn default_stream_idle_secs() -> u64 {
    crate::llm::config::DEFAULT_STREAM_IDLE.as_secs()
}

fn default_batch_poll_secs() -> f64 {
    BatchSettings::default().poll.as_secs_f64()
}

fn default_batch_max_requests() -> usize {
    BatchSettings::default().max_requests
}

fn default_batch_max_bytes() -> usize {
    BatchSettings::default().max_bytes
}

fn default_batch_requeue() -> Requeue {
    BatchSettings::default().requeue
}

fn default_batch_completion_window() -> String {
    BatchSettings::default().completion_window
}

/// Both halves of a price, or none.
fn price_of(input: Option<f64>, output: Option<f64>) -> Option<Price> {
    match (input, output) {
        (Some(i), Some(o)) => Some(Price {
            input_per_mtok: i,
            output_per_mtok: o,
        }),
        _ => None,
    }
}

impl ProviderInfo {
    pub fn from_config(c: &ProviderConfig) -> Self {
        ProviderInfo {
            name: c.name.clone(),
            base_url: c.base_url.clone(),
            model: c.model.clone(),
            api_key_env: c.api_key_env.clone(),
            params: c.params.clone(),
            concurrency: c.limits.concurrency,
            requests_per_minute: c.limits.requests_per_minute,
            tokens_per_minute: c.limits.tokens_per_minute,
            timeout_secs: c.timeout.as_secs(),
            stream: c.stream,
            stream_idle_secs: c.stream_idle.as_secs(),
            max_retries: c.retry.max_retries,
            retry_base_ms: c.retry.base.as_millis() as u64,
            retry_max_secs: c.retry.max_delay.as_secs(),
            price_input: c.price.map(|p| p.input_per_mtok),
            price_output: c.price.map(|p| p.output_per_mtok),
            mode: c.mode,
            batch_poll_secs: c.batch.poll.as_secs_f64(),
            batch_max_requests: c.batch.max_requests,
            batch_max_bytes: c.batch.max_bytes,
            batch_requeue: c.batch.requeue,
            batch_completion_window: c.batch.completion_window.clone(),
            batch_price_input: c.batch_price_given.map(|p| p.input_per_mtok),
            batch_price_output: c.batch_price_given.map(|p| p.output_per_mtok),
        }
    }

    /// The provider config this describes (what `export` and `batch` run again).
    pub fn to_config(&self) -> ProviderConfig {
        let mut c = ProviderConfig::ad_hoc(&self.base_url, &self.model, self.api_key_env.clone());
        c.name = self.name.clone();
        c.params = self.params.clone();
        c.limits.concurrency = self.concurrency.max(1);
        c.limits.requests_per_minute = self.requests_per_minute;
        c.limits.tokens_per_minute = self.tokens_per_minute;
        c.timeout = std::time::Duration::from_secs(self.timeout_secs.max(1));
        c.stream = self.stream;
        c.stream_idle = std::time::Duration::from_secs(self.stream_idle_secs.max(1));
        c.retry = RetryPolicy {
            max_retries: self.max_retries,
            base: std::time::Duration::from_millis(self.retry_base_ms),
            max_delay: std::time::Duration::from_secs(self.retry_max_secs),
        };
        c.price = price_of(self.price_input, self.price_output);
        c.mode = self.mode;
        let defaults = BatchSettings::default();
        c.batch = BatchSettings {
            poll: std::time::Duration::try_from_secs_f64(self.batch_poll_secs)
                .ok()
                .filter(|d| !d.is_zero())
                .unwrap_or(defaults.poll),
            max_requests: self.batch_max_requests.max(1),
            max_bytes: self.batch_max_bytes.max(1),
            requeue: self.batch_requeue,
            completion_window: self.batch_completion_window.clone(),
        };
        c.batch_price_given = price_of(self.batch_price_input, self.batch_price_output);
        c
    }
}

/// The summary of a session's records: the official metrics over its latest
/// reply per instance, and again without the instances flagged for exclusion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Same keys, values and units as the official summary file.
    pub metrics: Value,
    /// Instances scored (crash records excluded).
    pub scored: usize,
    /// Instances whose latest reply counts as a success.
    pub succeeded: usize,
    /// Flagged instances left out of `metrics_excluding_flags`.
    #[serde(default)]
    pub excluded: Vec<String>,
    /// The metrics without `excluded` (absent when nothing is excluded).
    pub metrics_excluding_flags: Option<Value>,
    /// Set when the official evaluator would stop on these replies.
    pub official_crash: Option<String>,
    /// Why the records could not be scored as a whole (e.g. no planner).
    pub error: Option<String>,
}

impl Summary {
    /// The metrics a comparison should use: without flagged instances when any are excluded.
    pub fn effective_metrics(&self) -> &Value {
        self.metrics_excluding_flags
            .as_ref()
            .unwrap_or(&self.metrics)
    }
}

/// `meta.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionMeta {
    pub format: u32,
    pub name: String,
    pub env: Env,
    pub task: Task,
    pub created_ms: u64,
    pub updated_ms: u64,
    pub tool_version: String,
    pub source: Source,
    pub template: TemplateInfo,
    /// `None` for imports.
    pub provider: Option<ProviderInfo>,
    /// `read_write`, `refresh` or `off`.
    pub cache_mode: Option<String>,
    /// The planned instance set, challenge-form identifiers.
    pub instances: Vec<String>,
    pub status: SessionStatus,
    /// Token, cost and request totals over every run that wrote to this session.
    #[serde(default)]
    pub usage: RunUsage,
    pub summary: Option<Summary>,
    /// A scaffold run's finishing path and post-filters (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaffold: Option<crate::scaffold::Settings>,
    /// The post-processing steps applied to each reply before scoring, in
    /// order (the template's `postprocess:` default or `--postprocess`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub postprocess: Vec<crate::postprocess::Step>,
    /// The prompt file the instances came from (`--prompts` / `--prompts-dir`),
    /// as given; absent for the package's dev set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prompts: Option<String>,
}

impl SessionMeta {
    /// A new session, `Running`, created now.
    pub fn new(name: &str, pair: Pair, source: Source, template: TemplateInfo) -> Self {
        let now = crate::clock::now_ms();
        SessionMeta {
            format: FORMAT,
            name: name.to_string(),
            env: pair.env,
            task: pair.task,
            created_ms: now,
            updated_ms: now,
            tool_version: TOOL_VERSION.to_string(),
            source,
            template,
            provider: None,
            cache_mode: None,
            instances: Vec::new(),
            status: SessionStatus::Running,
            usage: RunUsage::default(),
            summary: None,
            scaffold: None,
            postprocess: Vec::new(),
            prompts: None,
        }
    }

    pub fn pair(&self) -> Pair {
        Pair::new(self.env, self.task)
    }

    /// The model, or `-` for imports.
    pub fn model(&self) -> &str {
        self.provider.as_ref().map_or("-", |p| p.model.as_str())
    }
}

/// The name written in sessions for a cache mode.
pub fn cache_mode_name(mode: CacheMode) -> &'static str {
    match mode {
        CacheMode::ReadWrite => "read_write",
        CacheMode::Refresh => "refresh",
        CacheMode::Off => "off",
    }
}

/// Adds the totals of `more` (another run on the same session) to `total`.
pub fn add_usage(total: &mut RunUsage, more: &RunUsage) {
    total.succeeded += more.succeeded;
    total.cached += more.cached;
    total.failed += more.failed;
    total.prompt_tokens += more.prompt_tokens;
    total.completion_tokens += more.completion_tokens;
    total.reasoning_tokens += more.reasoning_tokens;
    total.cost_usd += more.cost_usd;
    total.unpriced += more.unpriced;
    total.attempts += more.attempts;
    total.latency_total += more.latency_total;
    total.latency_max = total.latency_max.max(more.latency_max);
}
