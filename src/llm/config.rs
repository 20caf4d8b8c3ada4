//! Provider configuration: `[providers.NAME]` and `[prices.MODEL]` tables of
//! `./eaiw.toml` and the user config file (`docs/CLI.md`), and the unnamed
//! provider of `--base-url/--model/--api-key-env`.
//!
//! Known keys are typed (a wrong type is an error naming file, line and key);
//! every other key of a provider table is passed through in the request body.
//! Prices are USD per million tokens; reasoning tokens are billed as output.
//!
//! ```toml
//! [providers.gpt5]
//! base_url = "https://api.openai.com/v1"   # required
//! model = "gpt-5"                          # required
//! api_key_env = "OPENAI_API_KEY"           # optional; no key is sent without it
//! reasoning_effort = "medium"              # or thinking_budget = 1024 / thinking_level = "high"
//! max_tokens = 128000                      # sent as max_completion_tokens for gpt-5/o*,
//! max_tokens_field = "max_completion_tokens" #   else max_tokens; this overrides the choice
//! temperature = 1.0                        # top_p, seed, response_format = { type = "json_object" }
//! concurrency = 16                         # default 8
//! requests_per_minute = 500                # tokens_per_minute = 2000000
//! timeout_secs = 600                       # per attempt; max_retries = 6, retry_base_ms = 1000, retry_max_secs = 60
//! stream = true                            # SSE (default false; `--stream`): no total timeout, instead
//! stream_idle_secs = 60                    #   an attempt fails when no byte arrives for this long
//! price_input = 1.25                       # USD / 1M tokens, else [prices."gpt-5"] input/output
//! price_output = 10.0
//! mode = "batch"                           # the provider's batch API (default "sync"; `--provider-batch`)
//! batch_poll_secs = 30                     # batch_max_requests = 50000, batch_max_bytes = 200000000
//! batch_requeue = "batch"                  # expired / cancelled lines: "batch" (a new job) or "sync"
//! batch_price_input = 0.625                # default: half of the price above
//! batch_price_output = 5.0
//! ```
//!
//! Keys live in the environment only: a key or value that looks like a
//! secret (`api_key`, `headers`, `Authorization`, `"Bearer …"`, see
//! [`config_keys`]) is refused, and so is an unknown key near a known one
//! (`concurency`: "did you mean `concurrency`?"), and any key of the file
//! outside `[providers.*]` and `[prices.*]`.

use super::batch_api::{BatchSettings, Mode, Requeue};
use super::config_keys;
use super::error::ConfigError;
use super::request::{MaxTokensField, Params};
use super::retry::RetryPolicy;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The project config file, looked up in the current directory.
pub const PROJECT_FILE: &str = "eaiw.toml";

/// `stream_idle_secs` when it is not given.
pub const DEFAULT_STREAM_IDLE: Duration = Duration::from_secs(60);

/// Price of a model, USD per million tokens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Price {
    pub input_per_mtok: f64,
    pub output_per_mtok: f64,
}

impl Price {
    /// Cost of one call (completion tokens include reasoning tokens).
    pub fn cost(&self, prompt_tokens: u64, completion_tokens: u64) -> f64 {
        (prompt_tokens as f64 * self.input_per_mtok
            + completion_tokens as f64 * self.output_per_mtok)
            / 1e6
    }
}

/// Throughput limits of one provider.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Requests in flight at once.
    pub concurrency: usize,
    pub requests_per_minute: Option<u32>,
    pub tokens_per_minute: Option<u64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            concurrency: 8,
            requests_per_minute: None,
            tokens_per_minute: None,
        }
    }
}

/// Everything needed to talk to one OpenAI-compatible endpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct ProviderConfig {
    /// The config name, or `base_url` for an unnamed provider.
    pub name: String,
    /// Up to and including `/v1`; `/chat/completions` is appended.
    pub base_url: String,
    pub model: String,
    /// The environment variable that holds the key; `None` sends no key (local servers).
    pub api_key_env: Option<String>,
    pub params: Params,
    pub limits: Limits,
    pub retry: RetryPolicy,
    /// Per-attempt timeout, from send to the end of the body (not applied
    /// to a streamed attempt, which has `stream_idle` instead).
    pub timeout: Duration,
    /// Ask for the reply as server-sent events (`stream = true`).
    pub stream: bool,
    /// A streamed attempt fails when no byte arrives for this long.
    pub stream_idle: Duration,
    pub price: Option<Price>,
    /// Synchronous calls, or the provider's batch API.
    pub mode: Mode,
    /// The `batch_*` keys (used in batch mode).
    pub batch: BatchSettings,
    /// `batch_price_input` / `batch_price_output`, when given.
    pub batch_price_given: Option<Price>,
}

impl ProviderConfig {
    /// The price of a batch reply: `batch_price_*`, else half the price
    /// (OpenAI's and Gemini's batch discount).
    pub fn batch_price(&self) -> Option<Price> {
        self.batch_price_given.or(self.price.map(|p| Price {
            input_per_mtok: p.input_per_mtok / 2.0,
            output_per_mtok: p.output_per_mtok / 2.0,
        }))
    }

    /// An unnamed provider with default limits and no price.
    pub fn ad_hoc(
        base_url: impl Into<String>,
        model: impl Into<String>,
        api_key_env: Option<String>,
    ) -> Self {
        let base_url = base_url.into();
        ProviderConfig {
            name: base_url.clone(),
            base_url,
            model: model.into(),
            api_key_env,
            params: Params::default(),
            limits: Limits::default(),
            retry: RetryPolicy::default(),
            timeout: Duration::from_secs(600),
            stream: false,
            stream_idle: DEFAULT_STREAM_IDLE,
            price: None,
            mode: Mode::Sync,
            batch: BatchSettings::default(),
            batch_price_given: None,
        }
    }
}

/// The named providers and the price table, from one or more files.
#[derive(Debug, Clone, Default)]
pub struct Config {
    pub providers: BTreeMap<String, ProviderConfig>,
    pub prices: BTreeMap<String, Price>,
    /// The files read, lowest priority first.
    pub sources: Vec<PathBuf>,
}

/// `<config dir>/eaiw/config.toml`.
pub fn user_config_file() -> Option<PathBuf> {
    dirs::config_dir().map(|d| d.join("eaiw").join("config.toml"))
}

impl Config {
    /// Reads the user config file, then `./eaiw.toml` (which wins per provider
    /// and per price); absent files are skipped.
    pub fn load_default() -> Result<Config, ConfigError> {
        let mut files: Vec<PathBuf> = user_config_file().into_iter().collect();
        files.push(PathBuf::from(PROJECT_FILE));
        Config::load_files(files.iter().filter(|f| f.is_file()))
    }

    /// Reads `files` in order; later files win.
    pub fn load_files<P: AsRef<Path>>(
        files: impl IntoIterator<Item = P>,
    ) -> Result<Config, ConfigError> {
        let mut config = Config::default();
        for file in files {
            let file = file.as_ref();
            let src = std::fs::read_to_string(file).map_err(|e| ConfigError::Read {
                file: file.to_path_buf(),
                message: e.to_string(),
            })?;
            let one = Config::parse(&src, file)?;
            config.prices.extend(one.prices);
            config.providers.extend(one.providers);
            config.sources.push(file.to_path_buf());
        }
        let prices = config.prices.clone();
        for p in config.providers.values_mut() {
            if p.price.is_none() {
                p.price = prices.get(&p.model).copied();
            }
        }
        Ok(config)
    }

    /// Parses one file's text (`file` names it in errors).
    pub fn parse(src: &str, file: &Path) -> Result<Config, ConfigError> {
        let table: toml::Table = toml::from_str(src).map_err(|e| ConfigError::Syntax {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        let at = Locator { src, file };
        for (k, v) in &table {
            if k == "prices" || k == "providers" {
                continue;
            }
            if let Some(why) = config_keys::secret_in(k, k, &toml_to_json(v)) {
                let why = why.split_once(": ").map_or(why.as_str(), |(_, m)| m);
                return Err(at.error(k, None, why));
            }
            return Err(at.error(
                k,
                None,
                &config_keys::unknown_key_message(k, ["providers", "prices"]),
            ));
        }
        let mut config = Config::default();
        if let Some(prices) = table.get("prices") {
            let prices = prices
                .as_table()
                .ok_or_else(|| at.error("prices", None, "must be a table of `[prices.MODEL]`"))?;
            for (model, v) in prices {
                let section = format!("prices.{model}");
                let t = v.as_table().ok_or_else(|| {
                    at.error(&section, None, "must be a table with `input` and `output`")
                })?;
                if let Some(k) = t
                    .keys()
                    .find(|k| !["input", "output"].contains(&k.as_str()))
                {
                    return Err(at.error(
                        &section,
                        Some(k),
                        &config_keys::unknown_key_message(k, ["input", "output"]),
                    ));
                }
                let num = |k: &str| -> Result<f64, ConfigError> {
                    t.get(k).and_then(as_f64).ok_or_else(|| {
                        at.error(
                            &section,
                            Some(k),
                            "must be a number (USD per million tokens)",
                        )
                    })
                };
                config.prices.insert(
                    model.clone(),
                    Price {
                        input_per_mtok: num("input")?,
                        output_per_mtok: num("output")?,
                    },
                );
            }
        }
        if let Some(providers) = table.get("providers") {
            let providers = providers.as_table().ok_or_else(|| {
                at.error("providers", None, "must be a table of `[providers.NAME]`")
            })?;
            for (name, v) in providers {
                let section = format!("providers.{name}");
                let t = v
                    .as_table()
                    .ok_or_else(|| at.error(&section, None, "must be a table"))?;
                config.providers.insert(
                    name.clone(),
                    parse_provider(name, t, &at.section(&section))?,
                );
            }
        }
        Ok(config)
    }

    /// The provider named `name`.
    pub fn provider(&self, name: &str) -> Result<&ProviderConfig, ConfigError> {
        self.providers
            .get(name)
            .ok_or_else(|| ConfigError::UnknownProvider {
                name: name.to_string(),
                known: if self.providers.is_empty() {
                    "none".to_string()
                } else {
                    self.providers
                        .keys()
                        .cloned()
                        .collect::<Vec<_>>()
                        .join(", ")
                },
                user_file: user_config_file()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "the user config file".into()),
            })
    }

    /// The provider a command line names: `--provider NAME` (with
    /// `--api-key-env` overriding its variable), or `--base-url` + `--model`.
    pub fn resolve(
        &self,
        name: Option<&str>,
        base_url: Option<&str>,
        model: Option<&str>,
        api_key_env: Option<&str>,
    ) -> Result<ProviderConfig, ConfigError> {
        let mut p = match (name, base_url, model) {
            (Some(name), _, _) => self.provider(name)?.clone(),
            (None, Some(url), Some(model)) => {
                check_base_url(url).map_err(|message| ConfigError::BaseUrl {
                    url: url.to_string(),
                    message,
                })?;
                self.ad_hoc(url, model, None)
            }
            _ => return Err(ConfigError::NoProvider),
        };
        if let Some(var) = api_key_env {
            p.api_key_env = Some(var.to_string());
        }
        Ok(p)
    }

    /// An unnamed provider, priced from the price table when its model is in it.
    pub fn ad_hoc(
        &self,
        base_url: &str,
        model: &str,
        api_key_env: Option<String>,
    ) -> ProviderConfig {
        let mut p = ProviderConfig::ad_hoc(base_url, model, api_key_env);
        p.price = self.prices.get(model).copied();
        p
    }
}

fn parse_provider(
    name: &str,
    t: &toml::Table,
    at: &SectionLocator<'_>,
) -> Result<ProviderConfig, ConfigError> {
    let string = |k: &str| -> Result<Option<String>, ConfigError> {
        t.get(k)
            .map(|v| {
                v.as_str()
                    .map(str::to_string)
                    .ok_or_else(|| at.error(k, "must be a string"))
            })
            .transpose()
    };
    let uint = |k: &str| -> Result<Option<u64>, ConfigError> {
        t.get(k)
            .map(|v| {
                v.as_integer()
                    .and_then(|i| u64::try_from(i).ok())
                    .ok_or_else(|| at.error(k, "must be a non-negative integer"))
            })
            .transpose()
    };
    let float = |k: &str| number(t, at, k);
    check_keys(t, at)?;
    let base_url = string("base_url")?
        .ok_or_else(|| at.error("base_url", "is missing (e.g. `https://api.openai.com/v1`)"))?;
    check_base_url(&base_url).map_err(|m| at.error("base_url", &m))?;
    let model = string("model")?.ok_or_else(|| at.error("model", "is missing"))?;
    let max_tokens_field = match string("max_tokens_field")?.as_deref() {
        None => None,
        Some("max_tokens") => Some(MaxTokensField::MaxTokens),
        Some("max_completion_tokens") => Some(MaxTokensField::MaxCompletionTokens),
        Some(_) => {
            return Err(at.error(
                "max_tokens_field",
                "must be \"max_tokens\" or \"max_completion_tokens\"",
            ));
        }
    };
    let concurrency = uint("concurrency")?.unwrap_or(Limits::default().concurrency as u64);
    if concurrency == 0 {
        return Err(at.error("concurrency", "must be at least 1"));
    }
    let rpm = uint("requests_per_minute")?;
    if rpm == Some(0) {
        return Err(at.error(
            "requests_per_minute",
            "must be at least 1 (leave it out for no limit)",
        ));
    }
    let tpm = uint("tokens_per_minute")?;
    if tpm == Some(0) {
        return Err(at.error(
            "tokens_per_minute",
            "must be at least 1 (leave it out for no limit)",
        ));
    }
    let response_format = t.get("response_format").map(toml_to_json);
    let price = price(at, "price", float("price_input")?, float("price_output")?)?;
    let mut retry = RetryPolicy::default();
    if let Some(n) = uint("max_retries")? {
        retry.max_retries =
            u32::try_from(n).map_err(|_| at.error("max_retries", "is too large"))?;
    }
    if let Some(ms) = uint("retry_base_ms")? {
        retry.base = Duration::from_millis(ms);
    }
    if let Some(s) = float("retry_max_secs")? {
        retry.max_delay = Duration::try_from_secs_f64(s)
            .map_err(|_| at.error("retry_max_secs", "must be a non-negative number"))?;
    }
    let timeout = match float("timeout_secs")? {
        Some(s) => Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| at.error("timeout_secs", "must be a positive number of seconds"))?,
        None => Duration::from_secs(600),
    };
    let stream = t
        .get("stream")
        .map(|v| {
            v.as_bool()
                .ok_or_else(|| at.error("stream", "must be true or false"))
        })
        .transpose()?
        .unwrap_or(false);
    let stream_idle = match float("stream_idle_secs")? {
        Some(s) => Duration::try_from_secs_f64(s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or_else(|| at.error("stream_idle_secs", "must be a positive number of seconds"))?,
        None => DEFAULT_STREAM_IDLE,
    };
    let (mode, batch, batch_price_given) = batch_keys(t, at)?;
    let extra = t
        .iter()
        .filter(|(k, _)| !KNOWN_KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), toml_to_json(v)))
        .collect();
    Ok(ProviderConfig {
        name: name.to_string(),
        base_url,
        model,
        api_key_env: string("api_key_env")?,
        params: Params {
            max_tokens: uint("max_tokens")?,
            max_tokens_field,
            reasoning_effort: string("reasoning_effort")?,
            thinking_budget: t
                .get("thinking_budget")
                .map(|v| {
                    v.as_integer().ok_or_else(|| {
                        at.error("thinking_budget", "must be an integer (-1 = dynamic)")
                    })
                })
                .transpose()?,
            thinking_level: string("thinking_level")?,
            temperature: float("temperature")?,
            top_p: float("top_p")?,
            seed: t
                .get("seed")
                .map(|v| {
                    v.as_integer()
                        .ok_or_else(|| at.error("seed", "must be an integer"))
                })
                .transpose()?,
            response_format,
            extra,
        },
        limits: Limits {
            concurrency: concurrency as usize,
            requests_per_minute: rpm
                .map(|n| {
                    u32::try_from(n).map_err(|_| at.error("requests_per_minute", "is too large"))
                })
                .transpose()?,
            tokens_per_minute: tpm,
        },
        retry,
        timeout,
        stream,
        stream_idle,
        price,
        mode,
        batch,
        batch_price_given,
    })
}

/// `mode` and the `batch_*` keys of a provider table.
fn batch_keys(
    t: &toml::Table,
    at: &SectionLocator<'_>,
) -> Result<(Mode, BatchSettings, Option<Price>), ConfigError> {
    let mode = match t.get("mode").map(|v| v.as_str()) {
        None | Some(Some("sync")) => Mode::Sync,
        Some(Some("batch")) => Mode::Batch,
        Some(_) => return Err(at.error("mode", "must be \"sync\" or \"batch\"")),
    };
    let mut s = BatchSettings::default();
    if let Some(v) = t.get("batch_poll_secs") {
        s.poll = as_f64(v)
            .and_then(|x| Duration::try_from_secs_f64(x).ok())
            .filter(|d| !d.is_zero())
            .ok_or_else(|| at.error("batch_poll_secs", "must be a positive number of seconds"))?;
    }
    let positive = |k: &str| -> Result<Option<usize>, ConfigError> {
        t.get(k)
            .map(|v| {
                v.as_integer()
                    .and_then(|i| usize::try_from(i).ok())
                    .filter(|n| *n > 0)
                    .ok_or_else(|| at.error(k, "must be a positive integer"))
            })
            .transpose()
    };
    if let Some(n) = positive("batch_max_requests")? {
        s.max_requests = n;
    }
    if let Some(n) = positive("batch_max_bytes")? {
        s.max_bytes = n;
    }
    s.requeue = match t.get("batch_requeue").map(|v| v.as_str()) {
        None | Some(Some("batch")) => Requeue::Batch,
        Some(Some("sync")) => Requeue::Sync,
        Some(_) => return Err(at.error("batch_requeue", "must be \"batch\" or \"sync\"")),
    };
    if let Some(v) = t.get("batch_completion_window") {
        s.completion_window = v
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| at.error("batch_completion_window", "must be a string (\"24h\")"))?;
    }
    let num = |k: &str| number(t, at, k);
    let price = price(
        at,
        "batch_price",
        num("batch_price_input")?,
        num("batch_price_output")?,
    )?;
    Ok((mode, s, price))
}

/// An endpoint must be an `http://` or `https://` URL with a host, checked
/// before any request (a bad one would otherwise be retried for a minute).
pub fn check_base_url(url: &str) -> Result<(), String> {
    let parsed = reqwest::Url::parse(url).map_err(|e| {
        format!("is not a URL ({e}); give the endpoint up to and including /v1, e.g. http://127.0.0.1:8000/v1")
    })?;
    if !matches!(parsed.scheme(), "http" | "https") {
        return Err(format!(
            "scheme `{}` is not supported: use http:// or https://",
            parsed.scheme()
        ));
    }
    if parsed.host_str().is_none_or(str::is_empty) {
        return Err("has no host".into());
    }
    if !parsed.username().is_empty() || parsed.password().is_some() {
        return Err(
            "must not carry a user name or password: keys come from `--api-key-env`".into(),
        );
    }
    Ok(())
}

/// Refuses, in a provider table, a secret in any key outside [`KNOWN_KEYS`]
/// and a key that is near a known one (a typo) unless it is a body field
/// servers are known to take ([`PASS_THROUGH`]).
/// The number at `k` of `t`, if there is one.
fn number(t: &toml::Table, at: &SectionLocator<'_>, k: &str) -> Result<Option<f64>, ConfigError> {
    t.get(k)
        .map(|v| as_f64(v).ok_or_else(|| at.error(k, "must be a number")))
        .transpose()
}

/// The price `<prefix>_input` / `<prefix>_output` give (USD per million
/// tokens): both or neither.
fn price(
    at: &SectionLocator<'_>,
    prefix: &str,
    input: Option<f64>,
    output: Option<f64>,
) -> Result<Option<Price>, ConfigError> {
    match (input, output) {
        (Some(i), Some(o)) => Ok(Some(Price {
            input_per_mtok: i,
            output_per_mtok: o,
        })),
        (None, None) => Ok(None),
        _ => Err(at.error(
            &format!("{prefix}_input"),
            &format!("give both `{prefix}_input` and `{prefix}_output` (USD per million tokens)"),
        )),
    }
}

fn check_keys(t: &toml::Table, at: &SectionLocator<'_>) -> Result<(), ConfigError> {
    for (k, v) in t {
        if KNOWN_KEYS.contains(&k.as_str()) {
            continue;
        }
        let path = format!("{}.{k}", at.section);
        if let Some(why) = config_keys::secret_in(&path, k, &toml_to_json(v)) {
            let why = why.split_once(": ").map_or(why.as_str(), |(_, m)| m);
            return Err(at.error(k, why));
        }
        if PASS_THROUGH.contains(&k.as_str()) {
            continue;
        }
        if let Some(near) = config_keys::did_you_mean(k, KNOWN_KEYS.iter().copied()) {
            return Err(at.error(
                k,
                &format!(
                    "unknown key; did you mean `{near}`? (keys eaiw does not read go into the request body)"
                ),
            ));
        }
    }
    Ok(())
}

/// Request-body fields of OpenAI-compatible servers (OpenAI, vLLM,
/// OpenRouter) that are passed through although they are near a known key
/// (`top_k` / `top_p`, `min_tokens` / `max_tokens`).
const PASS_THROUGH: &[&str] = &[
    "top_k",
    "top_a",
    "min_p",
    "min_tokens",
    "stop",
    "n",
    "user",
    "store",
];

/// Provider keys eaiw reads itself; all others go into the request body.
const KNOWN_KEYS: &[&str] = &[
    "base_url",
    "model",
    "api_key_env",
    "max_tokens",
    "max_tokens_field",
    "reasoning_effort",
    "thinking_budget",
    "thinking_level",
    "temperature",
    "top_p",
    "seed",
    "response_format",
    "concurrency",
    "requests_per_minute",
    "tokens_per_minute",
    "timeout_secs",
    "stream",
    "stream_idle_secs",
    "max_retries",
    "retry_base_ms",
    "retry_max_secs",
    "price_input",
    "price_output",
    "mode",
    "batch_poll_secs",
    "batch_max_requests",
    "batch_max_bytes",
    "batch_requeue",
    "batch_completion_window",
    "batch_price_input",
    "batch_price_output",
];

fn as_f64(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// A TOML value as JSON (datetimes become strings).
pub fn toml_to_json(v: &toml::Value) -> serde_json::Value {
    use serde_json::Value as J;
    match v {
        toml::Value::String(s) => J::String(s.clone()),
        toml::Value::Integer(i) => J::from(*i),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f).map_or(J::Null, J::Number),
        toml::Value::Boolean(b) => J::Bool(*b),
        toml::Value::Datetime(d) => J::String(d.to_string()),
        toml::Value::Array(a) => J::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => J::Object(
            t.iter()
                .map(|(k, v)| (k.clone(), toml_to_json(v)))
                .collect(),
        ),
    }
}

/// Finds the line of a section header or of a key within a section, for errors.
struct Locator<'a> {
    src: &'a str,
    file: &'a Path,
}

impl<'a> Locator<'a> {
    fn section(&self, section: &str) -> SectionLocator<'a> {
        SectionLocator {
            src: self.src,
            file: self.file,
            section: section.to_string(),
        }
    }

    fn error(&self, section: &str, key: Option<&str>, message: &str) -> ConfigError {
        let line = line_of(self.src, section, key);
        ConfigError::Key {
            file: self.file.to_path_buf(),
            line,
            key: match key {
                Some(k) => format!("{section}.{k}"),
                None => section.to_string(),
            },
            message: message.to_string(),
        }
    }
}

struct SectionLocator<'a> {
    src: &'a str,
    file: &'a Path,
    section: String,
}

impl SectionLocator<'_> {
    fn error(&self, key: &str, message: &str) -> ConfigError {
        Locator {
            src: self.src,
            file: self.file,
        }
        .error(&self.section, Some(key), message)
    }
}

/// 1-based line of `key` under the `[section]` header (else of the header, else 1).
fn line_of(src: &str, section: &str, key: Option<&str>) -> usize {
    let norm = |s: &str| s.replace(['"', '\'', ' '], "");
    let lines: Vec<&str> = src.lines().collect();
    let header = lines.iter().position(|l| {
        let l = l.trim();
        l.starts_with('[') && norm(l.trim_matches(['[', ']'])) == norm(section)
    });
    let Some(h) = header else { return 1 };
    if let Some(key) = key {
        for (i, l) in lines.iter().enumerate().skip(h + 1) {
            let l = l.trim();
            if l.starts_with('[') {
                break;
            }
            if let Some(rest) = l.strip_prefix(key)
                && rest.trim_start().starts_with('=')
            {
                return i + 1;
            }
        }
    }
    h + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"
[prices."gpt-5"]
input = 1.25
output = 10

[providers.gpt5]
base_url = "https://api.openai.com/v1"
model = "gpt-5"
api_key_env = "OPENAI_API_KEY"
reasoning_effort = "medium"
max_tokens = 128000
concurrency = 16
requests_per_minute = 500
verbosity = "low"

[providers.gemini]
base_url = "https://generativelanguage.googleapis.com/v1beta/openai"
model = "gemini-2.5-pro"
thinking_budget = 32768
temperature = 1.0
top_p = 0.95
max_tokens = 65536
price_input = 1.25
price_output = 10.0
"#;

    #[test]
    fn parses_cli_md_example_and_prices() {
        let c = Config::parse(SRC, Path::new("eaiw.toml")).unwrap();
        let g = &c.providers["gpt5"];
        assert_eq!(g.limits.concurrency, 16);
        assert_eq!(g.limits.requests_per_minute, Some(500));
        assert_eq!(g.params.reasoning_effort.as_deref(), Some("medium"));
        assert_eq!(g.params.max_tokens, Some(128000));
        assert_eq!(g.params.extra["verbosity"], "low");
        assert!(!g.params.extra.contains_key("concurrency"));
        let gem = &c.providers["gemini"];
        assert_eq!(gem.params.thinking_budget, Some(32768));
        assert_eq!(gem.params.top_p, Some(0.95));
        assert_eq!(gem.price.unwrap().output_per_mtok, 10.0);
        assert_eq!(c.prices["gpt-5"].input_per_mtok, 1.25);
    }

    #[test]
    fn price_table_applies_when_loading_files() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("eaiw.toml");
        std::fs::write(&f, SRC).unwrap();
        let c = Config::load_files([&f]).unwrap();
        let p = c.providers["gpt5"].price.unwrap();
        assert!((p.cost(1_000_000, 100_000) - 2.25).abs() < 1e-9);
        assert_eq!(c.ad_hoc("http://x/v1", "gpt-5", None).price, Some(p));
        assert!(
            c.provider("nope")
                .unwrap_err()
                .to_string()
                .contains("gemini, gpt5")
        );
    }

    #[test]
    fn errors_name_file_line_and_key() {
        let src =
            "[providers.a]\nbase_url = \"http://u/v1\"\nmodel = \"m\"\nconcurrency = \"lots\"\n";
        let e = Config::parse(src, Path::new("conf/eaiw.toml"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "conf/eaiw.toml:4: `providers.a.concurrency`: must be a non-negative integer"
        );
        let e = Config::parse("[providers.b]\nmodel = \"m\"\n", Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("x.toml:1: `providers.b.base_url`: is missing"),
            "{e}"
        );
        let src = "[providers.c]\nbase_url = \"http://u/v1\"\nmodel = \"m\"\napi_key = \"sk-1\"\n";
        let e = Config::parse(src, Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "x.toml:4: `providers.c.api_key`: an API key or other secret must not be written"
            ),
            "{e}"
        );
        assert!(!e.contains("sk-1"));
        let e = Config::parse("[providers.b\n", Path::new("x.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml") && e.contains("line 1"), "{e}");
    }

    fn err(src: &str) -> String {
        Config::parse(src, Path::new("x.toml"))
            .unwrap_err()
            .to_string()
    }

    const HEAD: &str = "[providers.p]\nbase_url = \"http://u/v1\"\nmodel = \"m\"\n";

    #[test]
    fn secrets_in_pass_through_keys_are_refused_without_showing_them() {
        for (line, key) in [
            (
                "headers = { Authorization = \"Bearer sk-live-123\" }",
                "headers",
            ),
            ("x_api_key = \"k-123\"", "x_api_key"),
            (
                "extra_body = { auth = { token = \"sk-live-123\" } }",
                "extra_body",
            ),
            ("user = \"sk-proj-abcdefgh1234\"", "user"),
            ("apiKey = \"abc\"", "apiKey"),
        ] {
            let e = err(&format!("{HEAD}{line}\n"));
            assert!(
                e.starts_with(&format!("x.toml:4: `providers.p.{key}`")),
                "{line}: {e}"
            );
            assert!(!e.contains("sk-live") && !e.contains("abcdefgh"), "{e}");
            assert!(
                e.contains("api_key_env") || e.contains("HTTP headers"),
                "{e}"
            );
        }
    }

    #[test]
    fn typos_of_known_keys_are_refused_with_the_known_key() {
        let e = err(&format!("{HEAD}concurency = 4\n"));
        assert_eq!(
            e,
            "x.toml:4: `providers.p.concurency`: unknown key; did you mean `concurrency`? (keys eaiw does not read go into the request body)"
        );
        assert!(err(&format!("{HEAD}temprature = 1\n")).contains("`temperature`"));
        assert!(err("[provider.p]\nmodel = \"m\"\n").contains("did you mean `providers`"));
        assert!(err("[prices.m]\ninput = 1\noutptu = 2\n").contains("did you mean `output`"));
        // Pass-through fields far from any known key, or listed, still go through.
        let c = Config::parse(
            &format!("{HEAD}top_k = 5\nmin_tokens = 1\nverbosity = \"low\"\n"),
            Path::new("x.toml"),
        )
        .unwrap();
        assert_eq!(c.providers["p"].params.extra.len(), 3);
    }

    #[test]
    fn batch_mode_keys_are_read_checked_and_priced_at_half_by_default() {
        let c = Config::parse(
            &format!("{HEAD}mode = \"batch\"\nbatch_poll_secs = 0.5\nbatch_max_requests = 10\nbatch_requeue = \"sync\"\nprice_input = 2\nprice_output = 8\n"),
            Path::new("x.toml"),
        )
        .unwrap();
        let p = &c.providers["p"];
        assert_eq!(p.mode, Mode::Batch);
        assert_eq!(p.batch.poll, Duration::from_millis(500));
        assert_eq!(p.batch.max_requests, 10);
        assert_eq!(p.batch.requeue, Requeue::Sync);
        assert_eq!(p.batch_price().unwrap().output_per_mtok, 4.0);
        assert!(p.params.extra.is_empty(), "batch keys are not sent");
        assert_eq!(
            err(&format!("{HEAD}mode = \"bulk\"\n")),
            "x.toml:4: `providers.p.mode`: must be \"sync\" or \"batch\""
        );
        assert!(
            err(&format!("{HEAD}batch_pol_secs = 1\n")).contains("did you mean `batch_poll_secs`")
        );
        assert!(err(&format!("{HEAD}batch_price_input = 1\n")).contains("give both"));
    }

    #[test]
    fn stream_keys_are_read_checked_and_not_sent_as_body_fields() {
        let c = Config::parse(
            &format!("{HEAD}stream = true\nstream_idle_secs = 2.5\n"),
            Path::new("x.toml"),
        )
        .unwrap();
        let p = &c.providers["p"];
        assert!(p.stream);
        assert_eq!(p.stream_idle, Duration::from_millis(2500));
        assert!(p.params.extra.is_empty());
        let plain = Config::parse(HEAD, Path::new("x.toml")).unwrap();
        assert!(!plain.providers["p"].stream);
        assert_eq!(plain.providers["p"].stream_idle, DEFAULT_STREAM_IDLE);
        assert_eq!(
            err(&format!("{HEAD}stream = \"yes\"\n")),
            "x.toml:4: `providers.p.stream`: must be true or false"
        );
        assert!(err(&format!("{HEAD}stream_idle_secs = 0\n")).contains("positive number"));
        assert!(err(&format!("{HEAD}streem = true\n")).contains("did you mean `stream`"));
    }

    #[test]
    fn base_urls_are_checked_before_any_request() {
        let c = Config::default();
        for (url, want) in [
            ("not a url", "is not a URL"),
            ("ftp://host/v1", "scheme `ftp`"),
            ("http://user:pw@host/v1", "user name or password"),
        ] {
            let e = c
                .resolve(None, Some(url), Some("m"), None)
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("--base-url `{url}`")) && e.contains(want),
                "{e}"
            );
        }
        assert!(
            c.resolve(None, Some("http://127.0.0.1:9/v1"), Some("m"), None)
                .is_ok()
        );
        let e = err("[providers.p]\nbase_url = \"ftp://h/v1\"\nmodel = \"m\"\n");
        assert!(
            e.starts_with("x.toml:2: `providers.p.base_url`: scheme `ftp`"),
            "{e}"
        );
    }
}
