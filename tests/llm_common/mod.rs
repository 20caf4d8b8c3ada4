//! Shared setup for the `llm_*` integration tests: a provider config pointed
//! at the loopback server, with fast retries.

#![allow(dead_code)]

use eaiw::llm::mock_server::MockServer;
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
