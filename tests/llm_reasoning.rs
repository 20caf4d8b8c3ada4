//! The reasoning-model provider tables of docs/CLI.md ("Reasoning models"),
//! each sent to the loopback server: the body carries each API's own fields
//! (OpenAI `reasoning_effort` + `max_completion_tokens` without sampling
//! parameters, Gemini's thinking config, OpenRouter's `reasoning` and
//! `provider` objects, vLLM's `chat_template_kwargs` and JSON-schema
//! `response_format`), and reasoning in the reply is kept apart from the text.

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{ChatRequest, Config, OpenAiCompatible, Provider};
use serde_json::{Value, json};
use std::path::Path;

/// The documented tables, pointed at `server` (and without keys: it needs none).
fn documented(server: &MockServer) -> Config {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/CLI.md")).unwrap();
    let start = doc
        .find("<!-- reasoning providers -->\n```toml\n")
        .expect("the snippet marker in docs/CLI.md");
    let body = &doc[start..].split("```").nth(1).unwrap()["toml\n".len()..];
    let text: String = body
        .lines()
        .map(|l| {
            if l.starts_with("base_url = ") {
                format!("base_url = \"{}\"\n", server.base_url())
            } else if l.starts_with("api_key_env = ") {
                String::new()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    Config::parse(&text, Path::new("docs/CLI.md")).unwrap()
}

async fn sent(server: &MockServer, config: &Config, name: &str) -> Value {
    let p = OpenAiCompatible::new(config.provider(name).unwrap().clone()).unwrap();
    let r = p.complete(&ChatRequest::user("go")).await.unwrap();
    assert_eq!(r.text, "echo: go");
    assert_eq!(r.reasoning.as_deref(), Some("mock reasoning"));
    assert_eq!(r.usage.reasoning_tokens, Some(2));
    server.recorded().last().unwrap().json()
}

#[tokio::test]
async fn each_documented_provider_sends_what_its_api_expects() {
    let server = MockServer::start();
    let config = documented(&server);

    let b = sent(&server, &config, "gpt5").await;
    assert_eq!(b["reasoning_effort"], "high");
    assert_eq!(b["max_completion_tokens"], 32000);
    assert!(
        b.get("max_tokens").is_none() && b.get("temperature").is_none(),
        "{b}"
    );

    let b = sent(&server, &config, "gemini").await;
    assert_eq!(
        b["extra_body"]["google"]["thinking_config"],
        json!({"thinking_budget": 8192, "include_thoughts": true})
    );
    assert_eq!(b["max_tokens"], 32000);

    let b = sent(&server, &config, "qwen3-openrouter").await;
    assert_eq!(b["reasoning"], json!({"effort": "high", "exclude": false}));
    assert_eq!(
        b["provider"],
        json!({"order": ["deepinfra", "together"], "allow_fallbacks": false})
    );

    let b = sent(&server, &config, "qwen3-vllm").await;
    assert_eq!(b["chat_template_kwargs"], json!({"enable_thinking": true}));
    assert_eq!(b["response_format"]["type"], "json_schema");
    assert_eq!(
        b["response_format"]["json_schema"]["schema"],
        json!({"type": "object"})
    );
    assert_eq!(b["temperature"], 0.6);
}

#[tokio::test]
async fn reasoning_parts_never_reach_the_text() {
    let server = MockServer::start();
    let config = documented(&server);
    server.push(Behavior::Body(
        json!({"choices": [{"message": {"content": [
            {"type": "thinking", "thinking": "the cup is {dirty}"},
            {"type": "text", "text": "{\"WALK\": [\"kitchen\", 205]}"}]}}],
            "usage": {"prompt_tokens": 5, "completion_tokens": 40,
                      "completion_tokens_details": {"reasoning_tokens": 31}}})
        .to_string(),
    ));
    let p = OpenAiCompatible::new(config.provider("qwen3-openrouter").unwrap().clone()).unwrap();
    let r = p.complete(&ChatRequest::user("go")).await.unwrap();
    assert_eq!(r.text, "{\"WALK\": [\"kitchen\", 205]}");
    assert_eq!(r.reasoning.as_deref(), Some("the cup is {dirty}"));
    assert_eq!(r.usage.reasoning_tokens, Some(31));
}
