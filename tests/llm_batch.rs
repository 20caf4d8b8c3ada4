//! Cancelling a batch against the real loopback server: it stops promptly
//! (even with a request hanging) and returns what finished.

mod llm_common;

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{BatchEvent, ChatRequest, run_batch};
use llm_common::{config, prompts, provider};
use std::time::Duration;
use tokio_util::sync::CancellationToken;

#[tokio::test]
async fn cancel_stops_and_keeps_the_finished() {
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(50));
    let mut c = config(&server);
    c.limits.concurrency = 2;
    let cancel = CancellationToken::new();
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let watcher = {
        let cancel = cancel.clone();
        tokio::spawn(async move {
            let mut finished = 0;
            while let Some(e) = rx.recv().await {
                if matches!(e, BatchEvent::Finished { .. }) {
                    finished += 1;
                    if finished == 3 {
                        cancel.cancel();
                    }
                }
            }
            finished
        })
    };
    let out = run_batch(provider(c), prompts(100), cancel, Some(tx)).await;
    assert!(out.cancelled);
    let done = out.finished();
    assert!(
        (3..100).contains(&done),
        "stopped early, kept the finished: {done}"
    );
    assert_eq!(
        watcher.await.unwrap(),
        done,
        "one Finished event per kept result"
    );
    assert!(server.requests() < 100);
    assert_eq!(out.usage.succeeded as usize, done);
    for r in out.results.iter().flatten() {
        assert!(r.as_ref().unwrap().text.starts_with("echo: prompt "));
    }
}

#[tokio::test]
async fn cancel_aborts_a_hanging_request() {
    let server = std::sync::Arc::new(MockServer::start());
    server.when_prompt_contains("hang", Behavior::Hang);
    let mut c = config(&server);
    c.timeout = Duration::from_secs(3600);
    let cancel = CancellationToken::new();
    let requests = vec![ChatRequest::user("quick"), ChatRequest::user("hang")];
    let stopper = {
        let cancel = cancel.clone();
        let server = server.clone();
        tokio::spawn(async move {
            while server.requests() < 2 {
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
            cancel.cancel();
        })
    };
    // Without prompt cancellation this would wait an hour for the hung request.
    let out = tokio::time::timeout(
        Duration::from_secs(60),
        run_batch(provider(c), requests, cancel, None),
    )
    .await
    .expect("the batch returned after cancel");
    stopper.await.unwrap();
    assert!(out.cancelled);
    assert!(out.results[1].is_none(), "the hung request did not finish");
    assert_eq!(server.requests(), 2, "and was not retried");
}
