//! A provider's answer and the lenient parse of a chat-completion body.
//!
//! Compatible servers differ: content may be a string or a list of parts,
//! reasoning may come as `reasoning_content`, `reasoning`, `thinking`,
//! `reasoning_details` or reasoning parts of the content list (never in
//! `text`), usage
//! may be missing or carry `completion_tokens_details.reasoning_tokens`. Unknown
//! and missing fields never fail the parse; the raw body is always kept.

use super::config::Price;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::time::Duration;

/// Token counts as the server reported them (absent when it did not).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Usage {
    pub prompt_tokens: Option<u64>,
    pub completion_tokens: Option<u64>,
    /// Reasoning tokens, a part of `completion_tokens` on OpenAI-style servers.
    pub reasoning_tokens: Option<u64>,
    pub total_tokens: Option<u64>,
}

impl Usage {
    /// Total tokens: the reported total, else prompt + completion.
    pub fn total(&self) -> u64 {
        self.total_tokens.unwrap_or_else(|| {
            self.prompt_tokens.unwrap_or(0) + self.completion_tokens.unwrap_or(0)
        })
    }
}

/// One answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reply {
    /// The message content (empty when the server sent none).
    pub text: String,
    /// Reasoning text, when the server returns it.
    pub reasoning: Option<String>,
    pub usage: Usage,
    /// Cost in USD of the original call, from the price table (None: no price known).
    pub cost_usd: Option<f64>,
    /// Time of the successful attempt, from send to the end of the body. A cached
    /// reply keeps the latency of the call that produced it.
    pub latency: Duration,
    /// True when this reply came from the response cache: it cost nothing now.
    pub cached: bool,
    /// The body exactly as received.
    pub raw_body: String,
    pub finish_reason: Option<String>,
    /// The model the server says answered.
    pub model: Option<String>,
    /// HTTP attempts this call made (0 for cached and replayed replies).
    pub attempts: u32,
}

impl Reply {
    /// A reply no call made now (replayed from a file, imported from an
    /// outputs file): `text`, with `raw_body` as it was read, and nothing
    /// spent.
    pub fn offline(text: String, raw_body: String) -> Reply {
        Reply {
            text,
            reasoning: None,
            usage: Usage::default(),
            cost_usd: None,
            latency: Duration::ZERO,
            cached: false,
            raw_body,
            finish_reason: None,
            model: None,
            attempts: 0,
        }
    }
}

/// What a chat-completion body holds, before latency and cost are known.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedBody {
    pub text: String,
    pub reasoning: Option<String>,
    pub usage: Usage,
    pub finish_reason: Option<String>,
    pub model: Option<String>,
}

impl ParsedBody {
    /// The reply this body makes, `raw_body` being its text: priced at
    /// `price` when the server reported token counts.
    pub fn into_reply(
        self,
        raw_body: String,
        price: Option<Price>,
        latency: Duration,
        attempts: u32,
    ) -> Reply {
        let usage = self.usage;
        let cost_usd = price.and_then(|price| {
            (usage.prompt_tokens.is_some() || usage.completion_tokens.is_some()).then(|| {
                price.cost(
                    usage.prompt_tokens.unwrap_or(0),
                    usage.completion_tokens.unwrap_or(0),
                )
            })
        });
        Reply {
            text: self.text,
            reasoning: self.reasoning,
            usage,
            cost_usd,
            latency,
            cached: false,
            raw_body,
            finish_reason: self.finish_reason,
            model: self.model,
            attempts,
        }
    }
}

/// Outcome of reading a 2xx body: a completion, or an error object some
/// gateways send with status 200.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyParse {
    Completion(ParsedBody),
    /// `{"error": {...}}` with a 2xx status: the HTTP-like code if any and the message.
    ErrorObject {
        code: Option<u16>,
        message: String,
    },
}

/// Parses a chat-completion body leniently. Fails only when the body is not
/// JSON or holds neither `choices` nor an `error` object.
pub fn parse_body(body: &str) -> Result<BodyParse, String> {
    let v: Value = serde_json::from_str(body).map_err(|e| format!("invalid JSON: {e}"))?;
    let Some(obj) = v.as_object() else {
        return Err("the body is JSON but not an object".into());
    };
    if let Some((code, message)) = error_object(obj) {
        return Ok(BodyParse::ErrorObject { code, message });
    }
    let Some(choice) = obj
        .get("choices")
        .and_then(Value::as_array)
        .and_then(|a| a.first())
    else {
        return Err("no `choices` in the body".into());
    };
    let message = choice.get("message").or_else(|| choice.get("delta"));
    let text = message
        .and_then(|m| m.get("content"))
        .map(|c| content_text(c, Parts::Answer))
        .or_else(|| {
            choice
                .get("text")
                .and_then(Value::as_str)
                .map(str::to_string)
        })
        .unwrap_or_default();
    let reasoning = message.and_then(|m| {
        [
            "reasoning_content",
            "reasoning",
            "thinking",
            "reasoning_details",
        ]
        .iter()
        .filter_map(|k| m.get(*k))
        .map(|v| content_text(v, Parts::All))
        .chain(m.get("content").map(|c| content_text(c, Parts::Reasoning)))
        .find(|s| !s.is_empty())
    });
    Ok(BodyParse::Completion(ParsedBody {
        text,
        reasoning,
        usage: obj.get("usage").map(parse_usage).unwrap_or_default(),
        finish_reason: choice
            .get("finish_reason")
            .and_then(Value::as_str)
            .map(str::to_string),
        model: obj.get("model").and_then(Value::as_str).map(str::to_string),
    }))
}

/// The HTTP-like code and message of an `{"error": …}` object that came
/// without choices (a gateway's failure sent with status 200, or as an event
/// of a stream).
pub(crate) fn error_object(obj: &serde_json::Map<String, Value>) -> Option<(Option<u16>, String)> {
    let err = obj.get("error").filter(|e| !e.is_null())?;
    if obj
        .get("choices")
        .is_some_and(|c| c.as_array().is_some_and(|a| !a.is_empty()))
    {
        return None;
    }
    let message = err
        .get("message")
        .and_then(Value::as_str)
        .map(str::to_string)
        .unwrap_or_else(|| err.to_string());
    let code = err
        .get("code")
        .and_then(|c| {
            c.as_u64()
                .or_else(|| c.as_str().and_then(|s| s.parse().ok()))
        })
        .and_then(|c| u16::try_from(c).ok());
    Some((code, message))
}

/// Whether a content part is reasoning: `{"type": "thinking" | "reasoning" |
/// "reasoning.text" | "reasoning.summary", …}` (Anthropic-style thinking
/// parts, OpenRouter's `reasoning_details`).
fn is_reasoning_part(p: &Value) -> bool {
    matches!(
        p.get("type").and_then(Value::as_str),
        Some("thinking" | "reasoning" | "reasoning.text" | "reasoning.summary")
    )
}

/// Which parts of a list [`content_text`] reads.
#[derive(Clone, Copy, PartialEq)]
enum Parts {
    /// The content's answer parts (every part that is not reasoning).
    Answer,
    /// The content's reasoning parts.
    Reasoning,
    /// Every part (a field that holds reasoning only).
    All,
}

/// Text of a value: a string (answer or all), or the text of a list's `parts`.
fn content_text(v: &Value, parts: Parts) -> String {
    match v {
        Value::String(s) if parts != Parts::Reasoning => s.clone(),
        Value::Array(list) => list
            .iter()
            .filter(|p| match parts {
                Parts::Answer => !is_reasoning_part(p),
                Parts::Reasoning => is_reasoning_part(p),
                Parts::All => true,
            })
            .filter_map(|p| {
                p.as_str()
                    .or_else(|| p.get("text").and_then(Value::as_str))
                    .or_else(|| p.get("content").and_then(Value::as_str))
                    .or_else(|| p.get("thinking").and_then(Value::as_str))
                    .or_else(|| p.get("summary").and_then(Value::as_str))
            })
            .collect::<Vec<_>>()
            .join(""),
        _ => String::new(),
    }
}

fn parse_usage(u: &Value) -> Usage {
    let n = |v: Option<&Value>| v.and_then(Value::as_u64);
    let reasoning = n(u.pointer("/completion_tokens_details/reasoning_tokens"))
        .or_else(|| n(u.get("reasoning_tokens")))
        .or_else(|| n(u.pointer("/output_tokens_details/reasoning_tokens")));
    Usage {
        prompt_tokens: n(u.get("prompt_tokens")).or_else(|| n(u.get("input_tokens"))),
        completion_tokens: n(u.get("completion_tokens")).or_else(|| n(u.get("output_tokens"))),
        reasoning_tokens: reasoning,
        total_tokens: n(u.get("total_tokens")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn completion(body: &str) -> ParsedBody {
        match parse_body(body).unwrap() {
            BodyParse::Completion(p) => p,
            other => panic!("not a completion: {other:?}"),
        }
    }

    #[test]
    fn openai_reply_with_reasoning_tokens() {
        let p = completion(
            r#"{"id":"x","object":"chat.completion","model":"gpt-5","choices":[{"index":0,
            "message":{"role":"assistant","content":"hi","refusal":null},"finish_reason":"stop"}],
            "usage":{"prompt_tokens":10,"completion_tokens":30,"total_tokens":40,
            "completion_tokens_details":{"reasoning_tokens":20}},"service_tier":"default"}"#,
        );
        assert_eq!(p.text, "hi");
        assert_eq!(p.finish_reason.as_deref(), Some("stop"));
        assert_eq!(p.model.as_deref(), Some("gpt-5"));
        assert_eq!(p.usage.reasoning_tokens, Some(20));
        assert_eq!(p.usage.total(), 40);
    }

    #[test]
    fn vllm_reasoning_content_and_missing_usage() {
        let p =
            completion(r#"{"choices":[{"message":{"content":null,"reasoning_content":"think"}}]}"#);
        assert_eq!(p.text, "");
        assert_eq!(p.reasoning.as_deref(), Some("think"));
        assert_eq!(p.usage, Usage::default());
        assert_eq!(p.usage.total(), 0);
    }

    #[test]
    fn content_parts_are_joined() {
        let p = completion(
            r#"{"choices":[{"message":{"content":[{"type":"text","text":"a"},{"type":"text","text":"b"}],"reasoning":"r"}}]}"#,
        );
        assert_eq!(p.text, "ab");
        assert_eq!(p.reasoning.as_deref(), Some("r"));
    }

    #[test]
    fn thinking_parts_and_reasoning_details_are_reasoning_not_content() {
        // Anthropic-style thinking parts in the content list (OpenRouter, LiteLLM).
        let p = completion(
            r#"{"choices":[{"message":{"content":[{"type":"thinking","thinking":"let me see {"},{"type":"text","text":"{\"a\": 1}"}]}}]}"#,
        );
        assert_eq!(p.text, "{\"a\": 1}");
        assert_eq!(p.reasoning.as_deref(), Some("let me see {"));
        // OpenRouter's structured reasoning without the `reasoning` string.
        let p = completion(
            r#"{"choices":[{"message":{"content":"ok","reasoning_details":[{"type":"reasoning.text","text":"step 1"}]}}]}"#,
        );
        assert_eq!(
            (p.text.as_str(), p.reasoning.as_deref()),
            ("ok", Some("step 1"))
        );
    }

    #[test]
    fn error_object_with_status_200() {
        let r = parse_body(r#"{"error":{"message":"overloaded","code":502}}"#).unwrap();
        assert_eq!(
            r,
            BodyParse::ErrorObject {
                code: Some(502),
                message: "overloaded".into()
            }
        );
    }

    #[test]
    fn not_json_and_no_choices_fail() {
        assert!(parse_body("{\"choices\": [").is_err());
        assert!(parse_body("[1]").is_err());
        assert!(parse_body("{\"id\":1}").is_err());
    }
}
