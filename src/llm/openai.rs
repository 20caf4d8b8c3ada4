//! The OpenAI-compatible chat-completions provider (OpenAI, Gemini's
//! compatible endpoint, OpenRouter, vLLM, llama.cpp) over reqwest, with the
//! provider's limiter, retries and per-attempt timeout.
//!
//! With `stream = true` the same body goes out with `"stream": true` and
//! `stream_options.include_usage`; the events are folded into the body a
//! non-streamed call returns ([`super::sse`]), so the reply, its cache key
//! and its record are the same. A streamed attempt has an idle timeout (no
//! byte for `stream_idle_secs`) instead of the total one, reports its chunks
//! as they arrive, and one that ends before `[DONE]` (a dropped stream) is
//! retried like a dropped connection: only the complete attempt is a reply.

use super::config::ProviderConfig;
use super::error::LlmError;
use super::limiter::Limiter;
use super::provider::{BoxFuture, Notice, Observer, Provider, RetryNotice, StreamNotice};
use super::reply::{BodyParse, Reply, parse_body};
use super::request::{ChatRequest, MaxTokensField, is_openai_reasoning_model};
use super::retry::{retry_after, retryable_status};
use super::secret::ApiKey;
use super::sse::{Assembler, Decoder, Fold};
use reqwest::header::{AUTHORIZATION, CONTENT_TYPE, HeaderMap, HeaderValue};
use serde_json::{Map, Value, json};
use std::time::{Duration, Instant};

/// A provider speaking `POST {base_url}/chat/completions`.
#[derive(Debug)]
pub struct OpenAiCompatible {
    config: ProviderConfig,
    key: Option<ApiKey>,
    url: String,
    http: reqwest::Client,
    limiter: Limiter,
}

/// How one attempt ended.
enum Attempt {
    /// Boxed: a reply is large beside a failure.
    Done(Box<Reply>),
    Failed {
        error: LlmError,
        retryable: bool,
        /// The server's `Retry-After`, when it sent one.
        hint: Option<Duration>,
        rate_limited: bool,
    },
}

impl OpenAiCompatible {
    /// Builds the provider, reading the API key from `config.api_key_env`.
    pub fn new(config: ProviderConfig) -> Result<Self, LlmError> {
        let key = api_key(&config)?;
        let http = http_client(
            &config,
            reqwest::Client::builder().pool_max_idle_per_host(config.limits.concurrency.max(1)),
        )?;
        Ok(OpenAiCompatible {
            url: format!("{}/chat/completions", config.base_url.trim_end_matches('/')),
            limiter: Limiter::new(&config.limits),
            key,
            http,
            config,
        })
    }

    pub fn config(&self) -> &ProviderConfig {
        &self.config
    }

    /// The JSON body of `request`: the provider's parameters overlaid with
    /// the request's, and pass-through keys last. This is the cache key's
    /// body; a streamed call sends it with [`stream_fields`] added.
    pub fn body(&self, request: &ChatRequest) -> Value {
        let p = self.config.params.overlay(&request.params);
        let mut body = Map::new();
        body.insert("model".into(), json!(self.config.model));
        body.insert("messages".into(), json!(request.messages));
        if let Some(n) = p.max_tokens {
            let field = p
                .max_tokens_field
                .unwrap_or_else(|| MaxTokensField::default_for(&self.config.model));
            body.insert(field.name().into(), json!(n));
        }
        if let Some(v) = &p.reasoning_effort {
            body.insert("reasoning_effort".into(), json!(v));
        }
        // OpenAI's reasoning models refuse sampling parameters.
        let sampling = !is_openai_reasoning_model(&self.config.model);
        if let Some(v) = p.temperature.filter(|_| sampling) {
            body.insert("temperature".into(), json!(v));
        }
        if let Some(v) = p.top_p.filter(|_| sampling) {
            body.insert("top_p".into(), json!(v));
        }
        if let Some(v) = p.seed {
            body.insert("seed".into(), json!(v));
        }
        if let Some(v) = &p.response_format {
            body.insert("response_format".into(), v.clone());
        }
        if p.thinking_budget.is_some() || p.thinking_level.is_some() {
            let mut tc = Map::new();
            if let Some(b) = p.thinking_budget {
                tc.insert("thinking_budget".into(), json!(b));
            }
            if let Some(l) = &p.thinking_level {
                tc.insert("thinking_level".into(), json!(l));
            }
            tc.insert("include_thoughts".into(), json!(true));
            body.insert(
                "extra_body".into(),
                json!({"google": {"thinking_config": Value::Object(tc)}}),
            );
        }
        let mut body = Value::Object(body);
        merge(&mut body, &Value::Object(p.extra));
        body
    }

    async fn complete_inner(
        &self,
        request: &ChatRequest,
        observe: Observer<'_>,
    ) -> Result<Reply, LlmError> {
        let mut body = self.body(request);
        if self.config.stream {
            stream_fields(&mut body);
        }
        let body = serde_json::to_vec(&body).expect("a JSON value serialises");
        let estimate = request.estimated_prompt_tokens();
        let policy = &self.config.retry;
        let mut attempts = 0;
        loop {
            attempts += 1;
            let permit = self.limiter.acquire(estimate).await;
            let outcome = self.attempt(&body, attempts, observe).await;
            drop(permit);
            match outcome {
                Attempt::Done(reply) => {
                    self.limiter
                        .charge_tokens(reply.usage.total().saturating_sub(estimate));
                    return Ok(*reply);
                }
                Attempt::Failed {
                    error,
                    retryable,
                    hint,
                    rate_limited,
                } => {
                    if !retryable || attempts > policy.max_retries {
                        return Err(error);
                    }
                    let wait = policy.delay(attempts, hint);
                    if rate_limited {
                        self.limiter.pause_for(wait);
                    }
                    observe(Notice::Retry(RetryNotice {
                        attempt: attempts,
                        wait,
                        rate_limited,
                        reason: error.to_string(),
                    }));
                    tokio::time::sleep(wait).await;
                }
            }
        }
    }

    async fn attempt(&self, body: &[u8], attempts: u32, observe: Observer<'_>) -> Attempt {
        let name = &self.config.name;
        let stream = self.config.stream;
        let mut req = self
            .http
            .post(&self.url)
            .header(CONTENT_TYPE, "application/json")
            .body(body.to_vec());
        if !stream {
            req = req.timeout(self.config.timeout);
        }
        if let Some(key) = &self.key {
            match HeaderValue::from_str(&format!("Bearer {}", key.expose())) {
                Ok(mut v) => {
                    v.set_sensitive(true);
                    req = req.header(AUTHORIZATION, v);
                }
                Err(_) => {
                    return Attempt::Failed {
                        error: LlmError::Connection {
                            provider: name.clone(),
                            message: format!(
                                "the API key in {} has characters not allowed in an HTTP header",
                                self.config.api_key_env.as_deref().unwrap_or("?")
                            ),
                            attempts,
                        },
                        retryable: false,
                        hint: None,
                        rate_limited: false,
                    };
                }
            }
        }
        let started = Instant::now();
        let sent = if stream {
            match tokio::time::timeout(self.config.stream_idle, req.send()).await {
                Ok(sent) => sent,
                Err(_) => return self.stalled(attempts),
            }
        } else {
            req.send().await
        };
        let resp = match sent {
            Ok(r) => r,
            Err(e) => return self.transport(e, false, attempts),
        };
        let status = resp.status().as_u16();
        let headers = resp.headers().clone();
        let text = if stream {
            match self.read_stream(resp, status, attempts, observe).await {
                Ok(t) => t,
                Err(failed) => return failed,
            }
        } else {
            match resp.text().await {
                Ok(t) => t,
                Err(e) => return self.transport(e, true, attempts),
            }
        };
        let latency = started.elapsed();
        if !(200..300).contains(&status) {
            return self.http_failure(status, &headers, &text, attempts);
        }
        self.completed(text, status, latency, attempts)
    }

    /// The body of a streamed attempt, every read bounded by the idle
    /// timeout: an event stream's assembled completion, else the body as
    /// sent (an error, or a server that ignored `stream`).
    async fn read_stream(
        &self,
        mut resp: reqwest::Response,
        status: u16,
        attempts: u32,
        observe: Observer<'_>,
    ) -> Result<String, Attempt> {
        let sse = (200..300).contains(&status)
            && resp
                .headers()
                .get(CONTENT_TYPE)
                .and_then(|v| v.to_str().ok())
                .is_some_and(|v| v.trim_start().starts_with("text/event-stream"));
        let mut raw = Vec::new();
        let mut decoder = Decoder::default();
        let mut assembler = Assembler::default();
        let (mut shown, mut shown_at) = (0u64, None::<Instant>);
        let mut done = false;
        while !done {
            let chunk = match tokio::time::timeout(self.config.stream_idle, resp.chunk()).await {
                Err(_) => return Err(self.stalled(attempts)),
                Ok(Err(e)) => return Err(self.transport(e, true, attempts)),
                Ok(Ok(None)) => break,
                Ok(Ok(Some(chunk))) => chunk,
            };
            if !sse {
                raw.extend_from_slice(&chunk);
                continue;
            }
            let events = decoder
                .feed(&chunk)
                .map_err(|m| self.bad_stream(m, &assembler, ""))?;
            for data in events {
                done |= self.fold(&mut assembler, &data, status, attempts)?;
            }
            let chunks = assembler.chunks();
            if chunks > shown && shown_at.is_none_or(|t| t.elapsed() >= NOTICE_EVERY) {
                observe(Notice::Streamed(StreamNotice {
                    attempt: attempts,
                    chunks,
                }));
                (shown, shown_at) = (chunks, Some(Instant::now()));
            }
        }
        if !sse {
            return Ok(String::from_utf8_lossy(&raw).into_owned());
        }
        if !done && let Some(data) = decoder.finish() {
            self.fold(&mut assembler, &data, status, attempts)?;
        }
        if !assembler.complete() {
            return Err(Attempt::Failed {
                error: LlmError::Connection {
                    provider: self.config.name.clone(),
                    message: format!(
                        "the stream ended before `[DONE]` or a finish reason ({} chunks received)",
                        assembler.chunks()
                    ),
                    attempts,
                },
                retryable: true,
                hint: None,
                rate_limited: false,
            });
        }
        Ok(assembler.body())
    }

    /// Folds one event in; true at `[DONE]`, a failed attempt for an error
    /// event or one that is not JSON.
    fn fold(
        &self,
        assembler: &mut Assembler,
        data: &str,
        status: u16,
        attempts: u32,
    ) -> Result<bool, Attempt> {
        match assembler.push(data) {
            Ok(Fold::Chunk) => Ok(false),
            Ok(Fold::Done) => Ok(true),
            Ok(Fold::Error { code, message }) => {
                Err(self.error_object(code, &message, status, attempts))
            }
            Err(message) => Err(self.bad_stream(message, assembler, data)),
        }
    }

    /// A stream that is not one of chat-completion chunks (not retried, as
    /// a body that is not JSON is not); `data` is the event at fault.
    fn bad_stream(&self, message: String, assembler: &Assembler, data: &str) -> Attempt {
        Attempt::Failed {
            error: LlmError::BadReply {
                provider: self.config.name.clone(),
                message: format!("{message}, after {} chunks", assembler.chunks()),
                excerpt: self.redact(&excerpt(data)),
            },
            retryable: false,
            hint: None,
            rate_limited: false,
        }
    }

    /// A streamed attempt that received nothing for `stream_idle_secs`.
    fn stalled(&self, attempts: u32) -> Attempt {
        Attempt::Failed {
            error: LlmError::Stalled {
                provider: self.config.name.clone(),
                after: self.config.stream_idle,
                attempts,
            },
            retryable: true,
            hint: None,
            rate_limited: false,
        }
    }

    /// A transport failure (retried): the total timeout, or the connection
    /// failing while sending the request or `reading` the reply.
    fn transport(&self, e: reqwest::Error, reading: bool, attempts: u32) -> Attempt {
        let provider = self.config.name.clone();
        let error = if e.is_timeout() {
            LlmError::Timeout {
                provider,
                after: self.config.timeout,
                attempts,
            }
        } else {
            let what = if reading {
                "reading the reply body"
            } else {
                "sending the request"
            };
            LlmError::Connection {
                provider,
                message: self.redact(&format!("{what}: {}", error_chain(&e))),
                attempts,
            }
        };
        Attempt::Failed {
            error,
            retryable: true,
            hint: None,
            rate_limited: false,
        }
    }

    /// The failed attempt an error object in a 2xx body (or stream) makes:
    /// its own code, else the HTTP `status`, decides whether to retry.
    fn error_object(
        &self,
        code: Option<u16>,
        message: &str,
        status: u16,
        attempts: u32,
    ) -> Attempt {
        Attempt::Failed {
            error: LlmError::Api {
                provider: self.config.name.clone(),
                status: code.unwrap_or(status),
                message: self.redact(message),
                attempts,
            },
            retryable: code.is_some_and(retryable_status),
            hint: None,
            rate_limited: code == Some(429),
        }
    }

    /// The outcome of a 2xx body: a reply, an error object, or a bad reply.
    fn completed(&self, text: String, status: u16, latency: Duration, attempts: u32) -> Attempt {
        let name = &self.config.name;
        match parse_body(&text) {
            Ok(BodyParse::Completion(p)) => Attempt::Done(Box::new(p.into_reply(
                text,
                self.config.price,
                latency,
                attempts,
            ))),
            Ok(BodyParse::ErrorObject { code, message }) => {
                self.error_object(code, &message, status, attempts)
            }
            Err(message) => Attempt::Failed {
                error: LlmError::BadReply {
                    provider: name.clone(),
                    message,
                    excerpt: self.redact(&excerpt(&text)),
                },
                retryable: false,
                hint: None,
                rate_limited: false,
            },
        }
    }

    fn http_failure(&self, status: u16, headers: &HeaderMap, text: &str, attempts: u32) -> Attempt {
        let mut message = self.redact(&status_message(text));
        if status == 401 || status == 403 {
            message.push_str(&format!(
                " (check the key in {})",
                self.config
                    .api_key_env
                    .as_deref()
                    .unwrap_or("the api_key_env variable; none is set")
            ));
        }
        Attempt::Failed {
            error: LlmError::Api {
                provider: self.config.name.clone(),
                status,
                message,
                attempts,
            },
            retryable: retryable_status(status),
            hint: retry_after(headers),
            rate_limited: status == 429,
        }
    }

    fn redact(&self, text: &str) -> String {
        match &self.key {
            Some(k) => k.redact(text),
            None => text.to_string(),
        }
    }
}

impl Provider for OpenAiCompatible {
    fn name(&self) -> &str {
        &self.config.name
    }

    fn concurrency(&self) -> usize {
        self.limiter.concurrency()
    }

    fn cache_material(&self, request: &ChatRequest) -> Option<Value> {
        Some(json!({
            "base_url": self.config.base_url.trim_end_matches('/'),
            "body": self.body(request),
        }))
    }

    fn complete_observed<'a>(
        &'a self,
        request: &'a ChatRequest,
        observe: Observer<'a>,
    ) -> BoxFuture<'a, Result<Reply, LlmError>> {
        Box::pin(self.complete_inner(request, observe))
    }
}

/// The API key `config` names (`api_key_env`), read from the environment;
/// a named variable that is unset is an error.
pub(crate) fn api_key(config: &ProviderConfig) -> Result<Option<ApiKey>, LlmError> {
    match &config.api_key_env {
        Some(var) => ApiKey::from_env(var)
            .map(Some)
            .ok_or_else(|| LlmError::MissingApiKey {
                provider: config.name.clone(),
                var: var.clone(),
            }),
        None => Ok(None),
    }
}

/// `builder` finished for `config`'s endpoint: the connect time-out, and no
/// proxy for a local server (vLLM, llama.cpp, the test server are never
/// behind `$HTTP_PROXY`).
pub(crate) fn http_client(
    config: &ProviderConfig,
    builder: reqwest::ClientBuilder,
) -> Result<reqwest::Client, LlmError> {
    install_crypto_provider();
    let mut builder = builder.connect_timeout(Duration::from_secs(30).min(config.timeout));
    if is_loopback(&config.base_url) {
        builder = builder.no_proxy();
    }
    builder.build().map_err(|e| LlmError::Connection {
        provider: config.name.clone(),
        message: format!("cannot build the HTTP client: {e}"),
        attempts: 0,
    })
}

/// The message of an error body (`error.message`, `message` or `error`),
/// else its first 300 characters: what a failure record says, for a
/// synchronous call and for a batch result line alike.
pub(crate) fn status_message(text: &str) -> String {
    serde_json::from_str::<Value>(text)
        .ok()
        .and_then(|v| {
            v.pointer("/error/message")
                .or_else(|| v.get("message"))
                .or_else(|| v.get("error"))
                .and_then(Value::as_str)
                .map(str::to_string)
        })
        .unwrap_or_else(|| excerpt(text))
}

/// Makes ring the process's rustls provider (reqwest is built without one).
/// rustls 0.23.48 deprecates ring's provider for lacking post-quantum key
/// exchange; we accept that to keep the long aws-lc C build out of the tree.
#[allow(deprecated)]
fn install_crypto_provider() {
    // An error means a provider is already installed, which is all we need.
    let _ = rustls::crypto::ring::default_provider().install_default();
}

/// Whether `base_url` names this machine (localhost, 127.0.0.0/8, ::1).
fn is_loopback(base_url: &str) -> bool {
    let Some(host) = reqwest::Url::parse(base_url)
        .ok()
        .and_then(|u| u.host_str().map(|h| h.trim_matches(['[', ']']).to_string()))
    else {
        return false;
    };
    host.eq_ignore_ascii_case("localhost")
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// How often a streamed attempt reports its chunks at most.
const NOTICE_EVERY: Duration = Duration::from_millis(100);

/// Asks for the reply as server-sent events, with the usage in a last chunk.
/// Added to the wire body only: the cache key's body is the same for a
/// streamed and a non-streamed call.
fn stream_fields(body: &mut Value) {
    if let Value::Object(b) = body {
        b.insert("stream".into(), json!(true));
        b.insert("stream_options".into(), json!({"include_usage": true}));
    }
}

/// Deep-merges `top` into `base`: objects merge key by key, anything else replaces.
fn merge(base: &mut Value, top: &Value) {
    match (base, top) {
        (Value::Object(b), Value::Object(t)) => {
            for (k, v) in t {
                match b.get_mut(k) {
                    Some(existing) if existing.is_object() && v.is_object() => merge(existing, v),
                    _ => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, t) => *b = t.clone(),
    }
}

/// A reqwest error with its causes (its own message rarely says what failed).
fn error_chain(e: &reqwest::Error) -> String {
    let mut s = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(cause) = src {
        s.push_str(": ");
        s.push_str(&cause.to_string());
        src = cause.source();
    }
    s
}

/// The first 300 characters of a body, for error messages.
pub(crate) fn excerpt(text: &str) -> String {
    let t: String = text.chars().take(300).collect();
    if t.len() < text.len() {
        format!("{t}…")
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::request::{Message, Params};

    fn provider(model: &str, params: Params) -> OpenAiCompatible {
        let mut c = ProviderConfig::ad_hoc("http://127.0.0.1:9/v1/", model, None);
        c.params = params;
        OpenAiCompatible::new(c).unwrap()
    }

    #[test]
    fn body_for_gpt5_uses_max_completion_tokens() {
        let p = provider(
            "gpt-5",
            Params {
                max_tokens: Some(128000),
                reasoning_effort: Some("medium".into()),
                temperature: Some(0.0),
                top_p: Some(0.9),
                ..Params::default()
            },
        );
        let req = ChatRequest::new(vec![Message::system("s"), Message::user("u")]);
        let b = p.body(&req);
        assert_eq!(
            b,
            json!({"model":"gpt-5","messages":[{"role":"system","content":"s"},{"role":"user","content":"u"}],
                   "max_completion_tokens":128000,"reasoning_effort":"medium"})
        );
        assert_eq!(p.url, "http://127.0.0.1:9/v1/chat/completions");
        assert!(is_loopback(&p.config.base_url) && is_loopback("http://localhost:8000/v1"));
        assert!(is_loopback("http://[::1]:8000/v1"));
        assert!(!is_loopback("https://api.openai.com/v1") && !is_loopback("not a url"));
    }

    #[test]
    fn body_for_gemini_with_thinking_sampling_and_extras() {
        let mut extra = Map::new();
        extra.insert(
            "extra_body".into(),
            json!({"google": {"cached_content": "c"}}),
        );
        let p = provider(
            "gemini-2.5-pro",
            Params {
                max_tokens: Some(65536),
                thinking_budget: Some(1024),
                temperature: Some(1.0),
                top_p: Some(0.95),
                extra,
                ..Params::default()
            },
        );
        let req = ChatRequest::user("u").with_params(Params {
            response_format: Some(json!({"type": "json_object"})),
            temperature: Some(0.0),
            ..Params::default()
        });
        let b = p.body(&req);
        assert_eq!(b["max_tokens"], 65536);
        assert_eq!(b["temperature"], 0.0);
        assert_eq!(b["top_p"], 0.95);
        assert_eq!(b["response_format"]["type"], "json_object");
        assert_eq!(
            b["extra_body"]["google"],
            json!({"thinking_config": {"thinking_budget": 1024, "include_thoughts": true}, "cached_content": "c"})
        );
        assert!(b.get("key").is_none());
    }
}
