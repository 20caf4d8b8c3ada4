//! What the loopback test server ([`super::mock_server`]) answers: the
//! behaviours a test scripts (`Behavior`), a request as received
//! (`Recorded`), the prompt rules, and the echo completion in its plain and
//! streamed forms. Shared by the server and its batch and chaos parts.

use serde_json::{Value, json};
use std::sync::Mutex;

/// How the server answers one request.
#[derive(Debug, Clone, PartialEq)]
pub enum Behavior {
    /// A chat completion echoing the last user message.
    Echo,
    /// A chat completion answering this content, with usage counted as for
    /// the echo (prompt tokens: whitespace-separated words of every message);
    /// never streamed.
    Reply(String),
    /// Status 200 with this exact body.
    Body(String),
    /// This status and body (`{authorization}` in the body is replaced by the
    /// request's `Authorization` header, as careless servers echo keys), with
    /// an optional `Retry-After` value.
    Status {
        status: u16,
        body: String,
        retry_after: Option<String>,
    },
    /// Never answers; holds the connection until the client gives up.
    Hang,
    /// Announces the full echo body's length, sends half of it, closes.
    Truncated,
    /// Status 200 with a body that is not JSON.
    Malformed,
    /// Closes the connection without answering.
    Dropped,
    /// A streamed echo cut off after this many chunks: the connection closes
    /// without ending the chunked body (a plain request gets [`Behavior::Truncated`]).
    StreamDropped { after: usize },
    /// A streamed echo that stops after this many chunks and holds the
    /// connection until the client gives up (a plain request gets [`Behavior::Hang`]).
    StreamStalled { after: usize },
    /// Status 200, `content-type: text/event-stream`, this exact body.
    Sse(String),
}

impl Behavior {
    /// A status with a JSON error body.
    pub fn status(status: u16) -> Behavior {
        Behavior::Status {
            status,
            body: format!(r#"{{"error":{{"message":"mock error {status}","type":"mock"}}}}"#),
            retry_after: None,
        }
    }

    /// 429 with `Retry-After: <retry_after>`.
    pub fn rate_limited(retry_after: &str) -> Behavior {
        Behavior::Status {
            status: 429,
            body: r#"{"error":{"message":"rate limited","type":"requests"}}"#.into(),
            retry_after: Some(retry_after.into()),
        }
    }
}

/// One request as received.
#[derive(Debug, Clone)]
pub struct Recorded {
    pub method: String,
    pub path: String,
    /// Header names lower-cased, in arrival order.
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Recorded {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The body as JSON (`Null` when it is not).
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or(Value::Null)
    }
}

/// The behaviour a `when_prompt_contains` rule gives a chat body, if any.
pub(crate) fn rule_for(rules: &Mutex<Vec<(String, Behavior)>>, body: &Value) -> Option<Behavior> {
    let last = last_content(body);
    let rules = rules.lock().expect("rules lock");
    rules
        .iter()
        .find(|(needle, _)| last.contains(needle.as_str()))
        .map(|(_, b)| b.clone())
}

/// The echo completion for a request body.
pub(crate) fn echo(req: &Value) -> String {
    completion(req, &format!("echo: {}", last_content(req)))
}

/// The text of a chat body's last message (empty when it has none).
fn last_content(body: &Value) -> &str {
    body.get("messages")
        .and_then(Value::as_array)
        .and_then(|m| m.last())
        .and_then(|m| m.get("content"))
        .and_then(Value::as_str)
        .unwrap_or("")
}

/// A completion answering `content` to a request body; tokens are
/// whitespace-separated words (prompt: of every message's content).
pub(crate) fn completion(req: &Value, content: &str) -> String {
    let messages = req
        .get("messages")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let words = |s: &str| s.split_whitespace().count() as u64;
    let prompt: u64 = messages
        .iter()
        .filter_map(|m| m.get("content").and_then(Value::as_str))
        .map(words)
        .sum();
    let completion = words(content);
    json!({
        "id": "chatcmpl-mock",
        "object": "chat.completion",
        "created": 0,
        "model": req.get("model").cloned().unwrap_or(Value::Null),
        "choices": [{
            "index": 0,
            "message": {"role": "assistant", "content": content, "reasoning_content": "mock reasoning"},
            "finish_reason": "stop"
        }],
        "usage": {
            "prompt_tokens": prompt,
            "completion_tokens": completion + 2,
            "total_tokens": prompt + completion + 2,
            "completion_tokens_details": {"reasoning_tokens": 2}
        }
    })
    .to_string()
}

/// The `chat.completion.chunk`s of the echo of `req`: they fold back into
/// [`echo`]'s body.
pub(crate) fn echo_chunks(req: &Value) -> Vec<String> {
    let full: Value = serde_json::from_str(&echo(req)).expect("the echo is JSON");
    let message = &full["choices"][0]["message"];
    let chunk = |delta: Value, finish: Value| {
        json!({
            "id": full["id"],
            "object": "chat.completion.chunk",
            "created": full["created"],
            "model": full["model"],
            "choices": [{"index": 0, "delta": delta, "finish_reason": finish}],
        })
        .to_string()
    };
    let pieces = |s: &str| -> Vec<String> { s.split_inclusive(' ').map(str::to_string).collect() };
    let mut out = vec![chunk(
        json!({"role": "assistant", "content": ""}),
        Value::Null,
    )];
    for p in pieces(message["reasoning_content"].as_str().unwrap_or("")) {
        out.push(chunk(json!({"reasoning_content": p}), Value::Null));
    }
    for p in pieces(message["content"].as_str().unwrap_or("")) {
        out.push(chunk(json!({"content": p}), Value::Null));
    }
    out.push(chunk(
        json!({}),
        full["choices"][0]["finish_reason"].clone(),
    ));
    if req.pointer("/stream_options/include_usage") == Some(&Value::Bool(true)) {
        out.push(
            json!({
                "id": full["id"],
                "object": "chat.completion.chunk",
                "created": full["created"],
                "model": full["model"],
                "choices": [],
                "usage": full["usage"],
            })
            .to_string(),
        );
    }
    out
}
