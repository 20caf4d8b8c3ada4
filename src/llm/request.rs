//! What a caller asks a provider: the messages and the request parameters.
//!
//! Parameters come from two places, the provider's config and the request
//! (a template may ask for a `response_format`); [`Params::overlay`] merges them,
//! the request winning.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// Who speaks a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    System,
    User,
    Assistant,
}

/// One chat message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Message {
    pub role: Role,
    pub content: String,
}

impl Message {
    pub fn system(content: impl Into<String>) -> Self {
        Message {
            role: Role::System,
            content: content.into(),
        }
    }

    pub fn user(content: impl Into<String>) -> Self {
        Message {
            role: Role::User,
            content: content.into(),
        }
    }
}

/// Which body field carries the output-token limit. OpenAI's reasoning models
/// want `max_completion_tokens`; most compatible servers take `max_tokens`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MaxTokensField {
    MaxTokens,
    MaxCompletionTokens,
}

impl MaxTokensField {
    /// The field name in the request body.
    pub fn name(self) -> &'static str {
        match self {
            MaxTokensField::MaxTokens => "max_tokens",
            MaxTokensField::MaxCompletionTokens => "max_completion_tokens",
        }
    }

    /// The default for a model: `max_completion_tokens` for OpenAI's reasoning
    /// families (gpt-5*, o1*, o3*, o4*), `max_tokens` otherwise.
    pub fn default_for(model: &str) -> Self {
        if is_openai_reasoning_model(model) {
            MaxTokensField::MaxCompletionTokens
        } else {
            MaxTokensField::MaxTokens
        }
    }
}

/// OpenAI's reasoning families (gpt-5*, o1*, o3*, o4*; a `vendor/` prefix is
/// ignored): they take `max_completion_tokens` and refuse `temperature` and
/// `top_p`, so neither is sent to them.
pub fn is_openai_reasoning_model(model: &str) -> bool {
    let m = model.rsplit('/').next().unwrap_or(model);
    ["gpt-5", "o1", "o3", "o4"].iter().any(|p| m.starts_with(p))
}

/// Request parameters; every field is optional and absent ones are not sent.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Params {
    pub max_tokens: Option<u64>,
    pub max_tokens_field: Option<MaxTokensField>,
    /// OpenAI-style `reasoning_effort` (`minimal`, `low`, `medium`, `high`).
    pub reasoning_effort: Option<String>,
    /// Gemini thinking budget in tokens, sent as
    /// `extra_body.google.thinking_config.thinking_budget` (Gemini's
    /// OpenAI-compatible endpoint); other servers take pass-through `extra` keys.
    pub thinking_budget: Option<i64>,
    /// Gemini 3 thinking level (`low`, `high`), sent beside the budget.
    pub thinking_level: Option<String>,
    pub temperature: Option<f64>,
    pub top_p: Option<f64>,
    pub seed: Option<i64>,
    /// `{"type": "json_object"}` or `{"type": "json_schema", "json_schema": {...}}`, sent as given.
    pub response_format: Option<Value>,
    /// Any other body fields, passed through unchanged (they win over the above).
    pub extra: Map<String, Value>,
}

impl Params {
    /// `self` with every field that `top` sets replaced by `top`'s value.
    pub fn overlay(&self, top: &Params) -> Params {
        let mut extra = self.extra.clone();
        extra.extend(top.extra.iter().map(|(k, v)| (k.clone(), v.clone())));
        Params {
            max_tokens: top.max_tokens.or(self.max_tokens),
            max_tokens_field: top.max_tokens_field.or(self.max_tokens_field),
            reasoning_effort: top
                .reasoning_effort
                .clone()
                .or_else(|| self.reasoning_effort.clone()),
            thinking_budget: top.thinking_budget.or(self.thinking_budget),
            thinking_level: top
                .thinking_level
                .clone()
                .or_else(|| self.thinking_level.clone()),
            temperature: top.temperature.or(self.temperature),
            top_p: top.top_p.or(self.top_p),
            seed: top.seed.or(self.seed),
            response_format: top
                .response_format
                .clone()
                .or_else(|| self.response_format.clone()),
            extra,
        }
    }
}

/// One chat request.
///
/// `key` is the caller's identifier for the request (an instance id). Only the
/// replay provider reads it, and it is **not** part of the cache key: the cache
/// is content-addressed, so two requests with the same messages and parameters
/// share one cached reply whatever their identifiers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChatRequest {
    pub key: Option<String>,
    pub messages: Vec<Message>,
    pub params: Params,
}

impl ChatRequest {
    pub fn new(messages: Vec<Message>) -> Self {
        ChatRequest {
            key: None,
            messages,
            params: Params::default(),
        }
    }

    /// A request of one user message.
    pub fn user(content: impl Into<String>) -> Self {
        ChatRequest::new(vec![Message::user(content)])
    }

    pub fn with_key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }

    pub fn with_params(mut self, params: Params) -> Self {
        self.params = params;
        self
    }

    /// A rough token count of the messages (4 bytes a token), for rate limiting.
    pub fn estimated_prompt_tokens(&self) -> u64 {
        let bytes: usize = self.messages.iter().map(|m| m.content.len() + 4).sum();
        (bytes as u64).div_ceil(4)
    }
}
