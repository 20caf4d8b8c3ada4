//! Shared setup for the tests that talk to the loopback server in process: a
//! provider config pointed at it, with fast retries, and the chat completion
//! it answers with.

#![allow(dead_code)]

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{ChatRequest, OpenAiCompatible, Provider, ProviderConfig, RetryPolicy};
use std::sync::Arc;
use std::time::Duration;

pub fn config(server: &MockServer) -> ProviderConfig {
    let mut c = ProviderConfig::ad_hoc(server.base_url(), "mock-model", None);
    c.retry = RetryPolicy {
        max_retries: 3,
        base: Duration::from_millis(5),
        max_delay: Duration::from_millis(40),
    };
    c.timeout = Duration::from_secs(20);
    c
}

pub fn provider(config: ProviderConfig) -> Arc<dyn Provider> {
    Arc::new(OpenAiCompatible::new(config).expect("provider"))
}

pub fn prompts(n: usize) -> Vec<ChatRequest> {
    (0..n)
        .map(|i| ChatRequest::user(format!("prompt {i}")).with_key(format!("id{i}")))
        .collect()
}

/// The body of an OpenAI chat completion whose message is `content`, with
/// `prompt_tokens` and `completion_tokens` of usage.
pub fn completion_json(
    content: &str,
    prompt_tokens: u64,
    completion_tokens: u64,
) -> serde_json::Value {
    serde_json::json!({
        "id": "mock", "object": "chat.completion", "created": 0, "model": "mock-model",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content},
                     "finish_reason": "stop"}],
        "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                  "total_tokens": prompt_tokens + completion_tokens}
    })
}

/// The server's answer: [`completion_json`].
pub fn completion(content: &str, prompt_tokens: u64, completion_tokens: u64) -> Behavior {
    Behavior::Body(completion_json(content, prompt_tokens, completion_tokens).to_string())
}
