//! A streamed chat completion (`text/event-stream`): [`Decoder`] cuts the
//! bytes into server-sent events, [`Assembler`] folds their
//! `chat.completion.chunk` payloads (`delta.content`, `delta.reasoning_content`
//! / `reasoning` / `thinking`, `finish_reason`, the usage chunk that
//! `stream_options.include_usage` asks for, `[DONE]`) into the
//! `chat.completion` body a non-streamed call returns, so a streamed reply is
//! parsed, cached and recorded exactly like one that was not streamed.
//!
//! Hand-written: the SSE framing the servers use is a few lines (`data:`
//! fields, blank-line ends, `:` comments), and fed chunk by chunk it needs
//! neither reqwest's `stream` feature nor a futures adapter.

use super::reply::error_object;
use serde_json::{Map, Value, json};

/// The longest event eaiw accepts (a stream that never ends a line is refused).
pub const MAX_EVENT_BYTES: usize = 16 << 20;

/// Cuts a byte stream into the `data` of its events.
#[derive(Debug, Default)]
pub struct Decoder {
    line: Vec<u8>,
    data: Option<String>,
}

impl Decoder {
    /// The events completed by `bytes`, in order (their `data` fields joined
    /// by newlines); an error when one line outgrows [`MAX_EVENT_BYTES`].
    pub fn feed(&mut self, bytes: &[u8]) -> Result<Vec<String>, String> {
        let mut events = Vec::new();
        for &b in bytes {
            if b != b'\n' {
                self.line.push(b);
                if self.line.len() > MAX_EVENT_BYTES {
                    return Err(format!(
                        "a stream line is longer than {MAX_EVENT_BYTES} bytes"
                    ));
                }
                continue;
            }
            if self.line.last() == Some(&b'\r') {
                self.line.pop();
            }
            let line = String::from_utf8_lossy(&std::mem::take(&mut self.line)).into_owned();
            self.line_done(&line, &mut events);
        }
        Ok(events)
    }

    /// The event left open when the stream ended without a blank line.
    pub fn finish(&mut self) -> Option<String> {
        if !self.line.is_empty() {
            let line = String::from_utf8_lossy(&std::mem::take(&mut self.line)).into_owned();
            let mut events = Vec::new();
            self.line_done(&line, &mut events);
            if let Some(e) = events.pop() {
                return Some(e);
            }
        }
        self.data.take()
    }

    fn line_done(&mut self, line: &str, events: &mut Vec<String>) {
        if line.is_empty() {
            events.extend(self.data.take());
            return;
        }
        let (field, value) = line.split_once(':').unwrap_or((line, ""));
        if field == "data" {
            let value = value.strip_prefix(' ').unwrap_or(value);
            match &mut self.data {
                Some(d) => {
                    d.push('\n');
                    d.push_str(value);
                }
                None => self.data = Some(value.to_string()),
            }
        }
        // A comment (`: keep-alive`) and the `event`, `id`, `retry` fields carry no reply.
    }
}

/// What one event did to the reply.
#[derive(Debug, Clone, PartialEq)]
pub enum Fold {
    /// A chunk (or nothing of interest) was folded in.
    Chunk,
    /// `[DONE]`: the stream is complete.
    Done,
    /// An `{"error": …}` event: the server gave up mid-stream.
    Error { code: Option<u16>, message: String },
}

/// Folds the chunks of one streamed completion into its body.
#[derive(Debug, Default)]
pub struct Assembler {
    head: Map<String, Value>,
    index: Option<Value>,
    role: Option<String>,
    content: Option<String>,
    reasoning: Option<(String, String)>,
    finish_reason: Option<Value>,
    usage: Option<Value>,
    chunks: u64,
    done: bool,
}

/// The delta fields that carry reasoning, as the servers name them.
const REASONING_KEYS: [&str; 3] = ["reasoning_content", "reasoning", "thinking"];

impl Assembler {
    /// Folds the `data` of one event in; an error when it is not JSON.
    pub fn push(&mut self, data: &str) -> Result<Fold, String> {
        if data.trim() == "[DONE]" {
            self.done = true;
            return Ok(Fold::Done);
        }
        let v: Value =
            serde_json::from_str(data).map_err(|e| format!("a stream event is not JSON ({e})"))?;
        let Some(obj) = v.as_object() else {
            return Err("a stream event is JSON but not an object".into());
        };
        let choices = obj.get("choices").and_then(Value::as_array);
        if let Some((code, message)) = error_object(obj) {
            return Ok(Fold::Error { code, message });
        }
        for (k, v) in obj {
            match k.as_str() {
                "choices" => {}
                "usage" => {
                    if !v.is_null() {
                        self.usage = Some(v.clone());
                    }
                }
                _ => {
                    self.head.entry(k.clone()).or_insert_with(|| v.clone());
                }
            }
        }
        if let Some(choice) = choices.and_then(|c| c.first()) {
            self.choice(choice);
        }
        Ok(Fold::Chunk)
    }

    fn choice(&mut self, choice: &Value) {
        if self.index.is_none() {
            self.index = choice.get("index").cloned();
        }
        if let Some(r) = choice.get("finish_reason").filter(|r| !r.is_null()) {
            self.finish_reason = Some(r.clone());
        }
        let Some(delta) = choice.get("delta").or_else(|| choice.get("message")) else {
            return;
        };
        if let Some(role) = delta.get("role").and_then(Value::as_str) {
            self.role.get_or_insert_with(|| role.to_string());
        }
        let mut grew = false;
        if let Some(text) = delta.get("content").and_then(piece) {
            self.content.get_or_insert_with(String::new).push_str(&text);
            grew |= !text.is_empty();
        }
        for key in REASONING_KEYS {
            if let Some(text) = delta.get(key).and_then(piece) {
                let (_, r) = self
                    .reasoning
                    .get_or_insert_with(|| (key.to_string(), String::new()));
                r.push_str(&text);
                grew |= !text.is_empty();
            }
        }
        if grew {
            self.chunks += 1;
        }
    }

    /// Chunks that carried content or reasoning so far.
    pub fn chunks(&self) -> u64 {
        self.chunks
    }

    /// Whether the stream said it is complete: `[DONE]`, or a finish reason
    /// (some servers close the stream without `[DONE]`).
    pub fn complete(&self) -> bool {
        self.done || self.finish_reason.is_some()
    }

    /// The `chat.completion` body of the stream: the chunks' top-level fields
    /// (first value of each), one choice whose message holds the joined
    /// content and reasoning, the finish reason, and the usage when sent.
    pub fn body(&self) -> String {
        let mut body = Map::new();
        for (k, v) in &self.head {
            let v = if k == "object" {
                json!("chat.completion")
            } else {
                v.clone()
            };
            body.insert(k.clone(), v);
        }
        let mut message = Map::new();
        message.insert(
            "role".into(),
            json!(self.role.as_deref().unwrap_or("assistant")),
        );
        message.insert("content".into(), json!(self.content));
        if let Some((key, text)) = &self.reasoning {
            message.insert(key.clone(), json!(text));
        }
        body.insert(
            "choices".into(),
            json!([{
                "index": self.index.clone().unwrap_or(json!(0)),
                "message": message,
                "finish_reason": self.finish_reason.clone().unwrap_or(Value::Null),
            }]),
        );
        if let Some(u) = &self.usage {
            body.insert("usage".into(), u.clone());
        }
        Value::Object(body).to_string()
    }
}

/// The text of a delta field: a string, or the text parts of a list.
fn piece(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Array(parts) => Some(
            parts
                .iter()
                .filter_map(|p| p.as_str().or_else(|| p.get("text").and_then(Value::as_str)))
                .collect(),
        ),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_split_across_reads_with_crlf_comments_and_multiline_data() {
        let mut d = Decoder::default();
        let mut got = d.feed(b": keep-alive\r\n\r\ndata: {\"a\"").unwrap();
        got.extend(
            d.feed(b":1}\r\n\r\nevent: x\ndata: one\ndata: two\n\n")
                .unwrap(),
        );
        got.extend(d.feed(b"data: [DONE]").unwrap());
        got.extend(d.finish());
        assert_eq!(got, ["{\"a\":1}", "one\ntwo", "[DONE]"]);
        assert_eq!(d.finish(), None);
    }

    #[test]
    fn chunks_fold_into_the_completion_body() {
        let mut a = Assembler::default();
        for data in [
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{"role":"assistant","content":""},"finish_reason":null}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{"reasoning_content":"think "},"finish_reason":null}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{"reasoning_content":"hard"},"finish_reason":null}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{"content":"{\"a\""},"finish_reason":null}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{"content":": 1}"},"finish_reason":null}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[{"index":0,"delta":{},"finish_reason":"stop"}]}"#,
            r#"{"id":"c1","object":"chat.completion.chunk","created":5,"model":"m","choices":[],"usage":{"prompt_tokens":3,"completion_tokens":4,"total_tokens":7}}"#,
        ] {
            assert_eq!(a.push(data).unwrap(), Fold::Chunk);
        }
        assert!(a.complete());
        assert_eq!(a.push("[DONE]").unwrap(), Fold::Done);
        assert_eq!(a.chunks(), 4);
        assert_eq!(
            a.body(),
            r#"{"id":"c1","object":"chat.completion","created":5,"model":"m","choices":[{"index":0,"message":{"role":"assistant","content":"{\"a\": 1}","reasoning_content":"think hard"},"finish_reason":"stop"}],"usage":{"prompt_tokens":3,"completion_tokens":4,"total_tokens":7}}"#
        );
    }

    #[test]
    fn openrouter_reasoning_errors_and_bad_events() {
        let mut a = Assembler::default();
        a.push(r#"{"choices":[{"delta":{"reasoning":"r"}}]}"#)
            .unwrap();
        assert!(!a.complete());
        assert_eq!(
            a.body(),
            r#"{"choices":[{"index":0,"message":{"role":"assistant","content":null,"reasoning":"r"},"finish_reason":null}]}"#
        );
        assert_eq!(
            a.push(r#"{"error":{"message":"overloaded","code":502}}"#)
                .unwrap(),
            Fold::Error {
                code: Some(502),
                message: "overloaded".into()
            }
        );
        assert!(a.push("{\"choices\": [").is_err());
        assert!(a.push("[1]").is_err());
        let mut d = Decoder::default();
        assert!(d.feed(&vec![b'x'; MAX_EVENT_BYTES + 1]).is_err());
    }
}
