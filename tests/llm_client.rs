//! The OpenAI-compatible client against the real loopback server: request
//! fields, lenient parsing, retries, 429 handling, timeouts, broken bodies and
//! the concurrency limit.

mod llm_common;

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{ChatRequest, Limits, LlmError, Message, Params, Price, run_batch};
use llm_common::{config, prompts, provider};
use serde_json::json;
use std::time::{Duration, Instant};
use tokio_util::sync::CancellationToken;

#[tokio::test]
async fn reply_is_parsed_and_request_carries_every_field() {
    let server = MockServer::start();
    let mut c = config(&server);
    c.params = Params {
        max_tokens: Some(65536),
        thinking_budget: Some(512),
        temperature: Some(1.0),
        top_p: Some(0.95),
        ..Params::default()
    };
    c.params.extra.insert("verbosity".into(), json!("low"));
    c.price = Some(Price {
        input_per_mtok: 1_000_000.0,
        output_per_mtok: 2_000_000.0,
    });
    let p = provider(c);
    let req = ChatRequest::new(vec![
        Message::system("be brief"),
        Message::user("pick up the cup"),
    ])
    .with_params(Params {
        response_format: Some(json!({"type": "json_object"})),
        ..Params::default()
    });
    let r = p.complete(&req).await.unwrap();
    assert_eq!(r.text, "echo: pick up the cup");
    assert_eq!(r.reasoning.as_deref(), Some("mock reasoning"));
    assert_eq!(r.finish_reason.as_deref(), Some("stop"));
    assert_eq!(r.model.as_deref(), Some("mock-model"));
    assert_eq!(r.usage.prompt_tokens, Some(6));
    assert_eq!(r.usage.completion_tokens, Some(7));
    assert_eq!(r.usage.reasoning_tokens, Some(2));
    assert_eq!(r.cost_usd, Some(6.0 + 14.0));
    assert_eq!((r.attempts, r.cached), (1, false));
    assert!(r.raw_body.contains("\"chat.completion\""));

    let sent = server.recorded().pop().unwrap();
    assert_eq!(sent.path, "/v1/chat/completions");
    assert_eq!(
        sent.header("authorization"),
        None,
        "no key configured, none sent"
    );
    let b = sent.json();
    assert_eq!(
        b["messages"][0],
        json!({"role": "system", "content": "be brief"})
    );
    assert_eq!(b["max_tokens"], 65536);
    assert_eq!(b["top_p"], 0.95);
    assert_eq!(b["verbosity"], "low");
    assert_eq!(b["response_format"], json!({"type": "json_object"}));
    assert_eq!(
        b["extra_body"]["google"]["thinking_config"]["thinking_budget"],
        512
    );
}

#[tokio::test]
async fn lenient_bodies_and_error_objects() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.push(Behavior::Body(
        r#"{"choices":[{"message":{"content":"x","reasoning_content":"r","new_field":{}}}],"extra":1}"#.into(),
    ));
    let r = p.complete(&ChatRequest::user("a")).await.unwrap();
    assert_eq!((r.text.as_str(), r.reasoning.as_deref()), ("x", Some("r")));
    assert_eq!(r.usage.total(), 0);
    assert_eq!(r.cost_usd, None);

    server.push(Behavior::Body(
        r#"{"error":{"message":"context too long","code":400}}"#.into(),
    ));
    let e = p.complete(&ChatRequest::user("a")).await.unwrap_err();
    assert!(
        matches!(
            e,
            LlmError::Api {
                status: 400,
                attempts: 1,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("context too long"));
}

#[tokio::test]
async fn server_errors_are_retried_then_succeed() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.push(Behavior::status(500));
    server.push(Behavior::status(503));
    let r = p.complete(&ChatRequest::user("hi")).await.unwrap();
    assert_eq!(r.attempts, 3);
    assert_eq!(server.requests(), 3);
}

#[tokio::test]
async fn retries_stop_at_the_limit() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.when_prompt_contains("doomed", Behavior::status(500));
    let e = p.complete(&ChatRequest::user("doomed")).await.unwrap_err();
    assert!(
        matches!(
            e,
            LlmError::Api {
                status: 500,
                attempts: 4,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(server.requests(), 4, "1 attempt + max_retries 3");
}

#[tokio::test]
async fn client_errors_are_not_retried() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.push(Behavior::status(401));
    let e = p.complete(&ChatRequest::user("hi")).await.unwrap_err();
    assert!(
        matches!(
            e,
            LlmError::Api {
                status: 401,
                attempts: 1,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("check the key"), "{e}");
    assert_eq!(server.requests(), 1);
}

#[tokio::test]
async fn rate_limit_honours_retry_after() {
    let server = MockServer::start();
    let mut c = config(&server);
    c.retry.max_delay = Duration::from_secs(5);
    let p = provider(c);
    server.push(Behavior::rate_limited("1"));
    let start = Instant::now();
    let r = p.complete(&ChatRequest::user("hi")).await.unwrap();
    // A lower bound only: the 5 ms back-off would retry far sooner.
    assert!(
        start.elapsed() >= Duration::from_millis(950),
        "{:?}",
        start.elapsed()
    );
    assert_eq!(r.attempts, 2);
    assert_eq!(server.requests(), 2);
}

#[tokio::test]
async fn rate_limit_pauses_the_whole_provider() {
    let server = MockServer::start();
    let mut c = config(&server);
    c.retry.max_delay = Duration::from_secs(5);
    let p = provider(c);
    server.push(Behavior::rate_limited("2"));
    let first_req = ChatRequest::user("first");
    let first = p.complete(&first_req);
    let second = async {
        // Starts once the first has had its 429 (and so set the 2 s pause).
        while server.requests() == 0 || server.in_flight() > 0 {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
        let start = Instant::now();
        let r = p.complete(&ChatRequest::user("second")).await.unwrap();
        (start.elapsed(), r)
    };
    let (a, (waited, b)) = tokio::join!(first, second);
    assert_eq!(a.unwrap().attempts, 2);
    assert_eq!(b.attempts, 1, "the second was held back, not refused");
    assert!(
        waited >= Duration::from_millis(1000),
        "second request waited {waited:?}"
    );
}

#[tokio::test]
async fn retry_after_is_capped_by_the_configured_max_delay() {
    let server = MockServer::start();
    // config(): back-off capped at 40 ms; the server asks for 600 s.
    let p = provider(config(&server));
    server.push(Behavior::rate_limited("600"));
    let r = tokio::time::timeout(
        Duration::from_secs(30),
        p.complete(&ChatRequest::user("hi")),
    )
    .await
    .expect("the 600 s Retry-After is capped at retry_max_secs")
    .unwrap();
    assert_eq!(r.attempts, 2);
}

#[tokio::test]
async fn hung_requests_time_out_and_are_retried() {
    let server = MockServer::start();
    let mut c = config(&server);
    c.timeout = Duration::from_millis(300);
    c.retry.max_retries = 1;
    let p = provider(c);
    server.when_prompt_contains("hang", Behavior::Hang);
    let e = p.complete(&ChatRequest::user("hang")).await.unwrap_err();
    assert!(matches!(e, LlmError::Timeout { attempts: 2, .. }), "{e:?}");
    assert_eq!(server.requests(), 2);
}

#[tokio::test]
async fn truncated_bodies_are_retried() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.push(Behavior::Truncated);
    let r = p.complete(&ChatRequest::user("hi")).await.unwrap();
    assert_eq!((r.attempts, r.text.as_str()), (2, "echo: hi"));

    server.when_prompt_contains("always cut", Behavior::Truncated);
    let e = p
        .complete(&ChatRequest::user("always cut"))
        .await
        .unwrap_err();
    assert!(
        matches!(e, LlmError::Connection { attempts: 4, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("reading the reply body"), "{e}");
}

#[tokio::test]
async fn malformed_json_is_an_error_with_an_excerpt() {
    let server = MockServer::start();
    let p = provider(config(&server));
    server.push(Behavior::Malformed);
    let e = p.complete(&ChatRequest::user("hi")).await.unwrap_err();
    assert!(matches!(e, LlmError::BadReply { .. }), "{e:?}");
    assert!(
        e.to_string().contains("invalid JSON") && e.to_string().contains("oops"),
        "{e}"
    );
    assert_eq!(server.requests(), 1);
}

#[tokio::test]
async fn connection_refused_is_reported() {
    let server = MockServer::start();
    let mut c = config(&server);
    drop(server);
    c.retry.max_retries = 1;
    let e = provider(c)
        .complete(&ChatRequest::user("hi"))
        .await
        .unwrap_err();
    assert!(
        matches!(e, LlmError::Connection { attempts: 2, .. }),
        "{e:?}"
    );
}

#[tokio::test]
async fn concurrency_limit_is_respected_by_the_provider() {
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(20));
    let mut c = config(&server);
    c.limits = Limits {
        concurrency: 3,
        ..Limits::default()
    };
    let p = provider(c);
    // 24 independent callers, not a batch: the provider itself must limit.
    let mut tasks = tokio::task::JoinSet::new();
    for req in prompts(24) {
        let p = p.clone();
        tasks.spawn(async move { p.complete(&req).await });
    }
    while let Some(r) = tasks.join_next().await {
        r.unwrap().unwrap();
    }
    assert_eq!(server.requests(), 24);
    assert!(
        server.max_in_flight() <= 3,
        "max in flight {}",
        server.max_in_flight()
    );
    assert!(server.max_in_flight() >= 2, "requests did overlap");
}

#[tokio::test]
async fn batch_keeps_order_and_the_limit() {
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(10));
    let mut c = config(&server);
    c.limits.concurrency = 5;
    server.push(Behavior::status(500));
    server.push(Behavior::rate_limited("0"));
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let out = run_batch(provider(c), prompts(40), CancellationToken::new(), Some(tx)).await;
    assert!(!out.cancelled);
    assert_eq!(out.finished(), 40);
    for (i, r) in out.results.iter().enumerate() {
        assert_eq!(
            r.as_ref().unwrap().as_ref().unwrap().text,
            format!("echo: prompt {i}")
        );
    }
    assert!(server.max_in_flight() <= 5);
    assert_eq!(out.usage.succeeded, 40);
    assert_eq!(out.usage.attempts, 42, "two requests were retried once");
    assert_eq!(out.usage.completion_tokens, 40 * 5);
    let mut started = 0;
    let mut finished = 0;
    let mut retries = Vec::new();
    while let Ok(e) = rx.try_recv() {
        match e {
            eaiw::llm::BatchEvent::Started { index } => {
                assert_eq!(index, started, "started in order");
                started += 1;
            }
            eaiw::llm::BatchEvent::Finished { .. } => finished += 1,
            eaiw::llm::BatchEvent::Retrying { index, notice } => retries.push((index, notice)),
            eaiw::llm::BatchEvent::Jobs(j) => panic!("a synchronous batch reported jobs: {j:?}"),
            eaiw::llm::BatchEvent::Streaming { .. } => panic!("a plain batch reported chunks"),
        }
    }
    assert_eq!((started, finished), (40, 40));
    assert_eq!(retries.len(), 2, "{retries:?}");
    assert!(retries.iter().all(|(_, n)| n.attempt == 1));
    assert!(
        retries
            .iter()
            .any(|(_, n)| !n.rate_limited && n.reason.contains("HTTP 500"))
    );
    assert!(
        retries
            .iter()
            .any(|(_, n)| n.rate_limited && n.reason.contains("HTTP 429"))
    );
}
