//! Streamed replies (`stream = true`) against the loopback server's event
//! streams: the same reply, cache key and session records as a plain call;
//! a dropped stream retried into one record; the idle timeout instead of the
//! total one; error events, servers that ignore `stream`, live chunk counts,
//! and the chaos mix in its stream forms.

mod llm_common;

mod cli_common;
mod data_common;
use cli_common::{official, ok_in as eaiw, provider_toml, vh_goal};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::mock_chaos::Chaos;
use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{BatchEvent, ChatRequest, LlmError, ProviderConfig, Reply, run_batch};
use eaiw::session::Store;
use llm_common::{config, prompts, provider};
use serde_json::Value;

use std::time::{Duration, Instant};
use tokio_util::sync::CancellationToken;

fn streamed(server: &MockServer) -> ProviderConfig {
    let mut c = config(server);
    c.stream = true;
    c
}

/// A reply with its latency zeroed (the one field two calls never share).
fn timeless(mut r: Reply) -> Reply {
    r.latency = Duration::ZERO;
    r
}

#[tokio::test]
async fn a_streamed_reply_is_the_plain_reply_with_the_same_cache_key() {
    let server = MockServer::start();
    let plain = provider(config(&server));
    let stream = provider(streamed(&server));
    let req = ChatRequest::user("wash the clothes please");
    let a = plain.complete(&req).await.unwrap();
    let b = stream.complete(&req).await.unwrap();
    assert_eq!(timeless(a.clone()), timeless(b.clone()));
    assert_eq!(b.text, "echo: wash the clothes please");
    assert_eq!(b.reasoning.as_deref(), Some("mock reasoning"));
    assert_eq!(b.usage.reasoning_tokens, Some(2));
    assert_eq!(b.finish_reason.as_deref(), Some("stop"));
    assert_eq!(
        plain.cache_material(&req),
        stream.cache_material(&req),
        "streaming is not part of the cache key"
    );
    let sent = server.recorded();
    assert_eq!(sent[0].json().get("stream"), None);
    assert_eq!(sent[1].json()["stream"], true);
    assert_eq!(sent[1].json()["stream_options"]["include_usage"], true);
    let mut without = sent[1].json();
    let o = without.as_object_mut().unwrap();
    o.remove("stream");
    o.remove("stream_options");
    assert_eq!(without, sent[0].json(), "the rest of the body is the same");
}

#[tokio::test]
async fn a_dropped_or_stalled_stream_is_retried_and_answers_once() {
    let server = MockServer::start();
    let mut c = streamed(&server);
    c.stream_idle = Duration::from_millis(300);
    let p = provider(c);
    server.push(Behavior::StreamDropped { after: 3 });
    server.push(Behavior::StreamStalled { after: 2 });
    let started = Instant::now();
    let r = p.complete(&ChatRequest::user("x y z")).await.unwrap();
    assert_eq!(
        r.text, "echo: x y z",
        "only the complete attempt is the reply"
    );
    assert_eq!(r.attempts, 3);
    assert_eq!(server.requests(), 3);
    assert!(started.elapsed() < Duration::from_secs(5));
}

#[tokio::test]
async fn the_idle_timeout_replaces_the_total_one() {
    let server = MockServer::start();
    server.set_chunk_delay(Duration::from_millis(60));
    let mut c = streamed(&server);
    // 11 events 60 ms apart take longer than the total timeout, never idle for 300 ms.
    c.timeout = Duration::from_millis(200);
    c.stream_idle = Duration::from_millis(300);
    c.retry.max_retries = 0;
    let p = provider(c.clone());
    let started = Instant::now();
    let r = p.complete(&ChatRequest::user("a b c d")).await.unwrap();
    assert!(started.elapsed() > Duration::from_millis(400));
    assert_eq!(r.text, "echo: a b c d");
    // A stall is caught after the idle time, and named.
    server.push(Behavior::StreamStalled { after: 1 });
    let started = Instant::now();
    let e = p.complete(&ChatRequest::user("a")).await.unwrap_err();
    assert!(matches!(e, LlmError::Stalled { attempts: 1, .. }), "{e}");
    assert!(e.to_string().contains("stream_idle_secs"), "{e}");
    let waited = started.elapsed();
    assert!(
        waited >= Duration::from_millis(300) && waited < Duration::from_secs(3),
        "{waited:?}"
    );
    // A server that sends no headers for longer is caught by the idle timeout too.
    server.set_latency(Duration::from_secs(2));
    let e = provider(c).complete(&ChatRequest::user("b")).await;
    assert!(matches!(e, Err(LlmError::Stalled { .. })), "{e:?}");
}

fn sse(events: &[&str]) -> Behavior {
    Behavior::Sse(events.iter().map(|e| format!("data: {e}\n\n")).collect())
}

#[tokio::test]
async fn error_events_bad_events_missing_done_and_servers_that_ignore_stream() {
    let server = MockServer::start();
    let p = provider(streamed(&server));
    // An error event mid-stream with a retryable code: retried.
    server.push(sse(&[
        r#"{"choices":[{"index":0,"delta":{"content":"par"}}]}"#,
        r#"{"error":{"message":"upstream overloaded","code":503}}"#,
    ]));
    let r = p.complete(&ChatRequest::user("q")).await.unwrap();
    assert_eq!((r.text.as_str(), r.attempts), ("echo: q", 2));
    // Not retryable: a 400 error event, and an event that is not JSON.
    server.push(sse(&[r#"{"error":{"message":"bad schema","code":400}}"#]));
    let e = p.complete(&ChatRequest::user("q")).await.unwrap_err();
    assert!(
        matches!(&e, LlmError::Api { status: 400, message, .. } if message == "bad schema"),
        "{e}"
    );
    server.push(sse(&["{\"choices\": ["]));
    let e = p.complete(&ChatRequest::user("q")).await.unwrap_err();
    assert!(matches!(e, LlmError::BadReply { .. }), "{e}");
    // A stream with a finish reason but no [DONE] is complete; one with neither was cut.
    server.push(sse(&[
        r#"{"model":"m","choices":[{"index":0,"delta":{"content":"done"},"finish_reason":"stop"}]}"#,
    ]));
    let r = p.complete(&ChatRequest::user("q")).await.unwrap();
    assert_eq!((r.text.as_str(), r.model.as_deref()), ("done", Some("m")));
    server.push(sse(&[
        r#"{"choices":[{"index":0,"delta":{"content":"cut"}}]}"#,
    ]));
    let r = p.complete(&ChatRequest::user("q")).await.unwrap();
    assert_eq!((r.text.as_str(), r.attempts), ("echo: q", 2));
    // A server that answers a plain completion to a stream request.
    server.push(Behavior::Body(
        r#"{"choices":[{"message":{"content":"plain"}}]}"#.into(),
    ));
    assert_eq!(
        p.complete(&ChatRequest::user("q")).await.unwrap().text,
        "plain"
    );
    // An HTTP error keeps its status and retry semantics.
    server.push(Behavior::status(500));
    let r = p.complete(&ChatRequest::user("q")).await.unwrap();
    assert_eq!(r.attempts, 2);
}

#[tokio::test]
async fn live_chunk_counts_arrive_while_a_reply_streams() {
    let server = MockServer::start();
    server.set_chunk_delay(Duration::from_millis(120));
    let p = provider(streamed(&server));
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let out = run_batch(
        p,
        vec![ChatRequest::user("one two three four five")],
        CancellationToken::new(),
        Some(tx),
    )
    .await;
    assert_eq!(
        out.results[0].as_ref().unwrap().as_ref().unwrap().text,
        "echo: one two three four five"
    );
    let mut counts = Vec::new();
    let mut finished_after = false;
    while let Ok(e) = rx.try_recv() {
        match e {
            BatchEvent::Streaming { index: 0, chunks } => counts.push(chunks),
            BatchEvent::Finished { .. } => finished_after = !counts.is_empty(),
            _ => {}
        }
    }
    assert!(
        finished_after,
        "chunk counts came before the reply finished"
    );
    assert!(counts.len() >= 3, "{counts:?}");
    assert!(counts.windows(2).all(|w| w[0] < w[1]), "{counts:?}");
    // 2 reasoning chunks and 6 content words.
    assert!(*counts.last().unwrap() <= 8, "{counts:?}");
}

#[tokio::test]
async fn the_chaos_mix_on_streams_answers_every_request_once() {
    let server = MockServer::start();
    server.set_chaos(Chaos {
        seed: 11,
        server_error: 0.1,
        rate_limited: 0.05,
        retry_after_secs: 0,
        hang: 0.05,
        truncated: 0.15,
        dropped: 0.05,
    });
    let mut c = streamed(&server);
    c.stream_idle = Duration::from_millis(300);
    c.retry.max_retries = 12;
    c.limits.concurrency = 8;
    let n = 60;
    let out = run_batch(provider(c), prompts(n), CancellationToken::new(), None).await;
    for (i, r) in out.results.iter().enumerate() {
        let reply = r.as_ref().unwrap().as_ref().unwrap();
        assert_eq!(reply.text, format!("echo: prompt {i}"));
    }
    let f = server.fault_counts();
    assert!(f.truncated > 0 && f.hang > 0, "{f:?}");
    assert_eq!(
        server.requests() as u64,
        f.echo + f.server_error + f.rate_limited + f.hang + f.truncated + f.dropped
    );
    assert_eq!(f.echo, n as u64, "one complete answer per request");
}

const PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

/// A session's records as JSON by identifier, without what differs between
/// any two runs: the timestamps and the latency.
fn records(store: &Store, session: &str) -> Vec<Value> {
    let mut records: Vec<Value> = store
        .load(session)
        .unwrap()
        .records
        .iter()
        .map(|r| {
            let mut v = serde_json::to_value(r).unwrap();
            let o = v.as_object_mut().unwrap();
            o.remove("started_ms");
            o.remove("finished_ms");
            o["reply"].as_object_mut().unwrap().remove("latency");
            v
        })
        .collect();
    records.sort_by_key(|r| r["identifier"].as_str().unwrap_or("").to_string());
    records
}

/// Asserts two sessions' records are equal, naming the first field that differs.
fn same_records(a: &[Value], b: &[Value]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        for (k, v) in x.as_object().unwrap() {
            assert_eq!(Some(v), y.get(k), "`{k}` of {} differs", x["identifier"]);
        }
        assert_eq!(x, y);
    }
}

#[test]
fn streamed_and_plain_runs_write_identical_records_and_share_the_cache() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let id_list = data_common::first_ids(&data, PAIR, 3).join(",");
    let server = MockServer::start();
    let settings = "concurrency = 2\nretry_base_ms = 5\n";
    let work = cli_common::Work::with_config(&format!(
        "{}\n{}",
        provider_toml("mock", &server, settings),
        provider_toml(
            "mock_stream",
            &server,
            &format!("{settings}stream = true\nstream_idle_secs = 5\n")
        )
    ));
    let dir = work.path();
    let run = |session: &str, extra: &[&str]| {
        let args = vh_goal(
            &["run"],
            &[
                "--template",
                "official",
                "--ids",
                &id_list,
                "--postprocess",
                "strip_reasoning,extract_json",
                "--session",
                session,
            ],
        );
        eaiw(dir, &[args.as_slice(), extra].concat());
    };
    let store = Store::new(dir.join("sessions"));

    run("plain", &["--provider", "mock", "--no-cache"]);
    run("streamed", &["--provider", "mock_stream", "--no-cache"]);
    run("flag", &["--provider", "mock", "--stream", "--no-cache"]);
    assert_eq!(server.requests(), 9);
    let sent = server.recorded();
    assert!(sent[..3].iter().all(|r| r.json().get("stream").is_none()));
    assert!(sent[3..].iter().all(|r| r.json()["stream"] == true));
    let plain = records(&store, "plain");
    assert_eq!(plain.len(), 3);
    assert!(plain.iter().all(|r| r["reply"]["attempts"] == 1));
    same_records(&records(&store, "streamed"), &plain);
    same_records(&records(&store, "flag"), &plain);
    assert!(
        store
            .load("streamed")
            .unwrap()
            .meta
            .provider
            .unwrap()
            .stream
    );

    // The cache filled by a plain run answers the streamed run: same keys.
    run("fill", &["--provider", "mock"]);
    run("hit", &["--provider", "mock_stream"]);
    assert_eq!(server.requests(), 12, "the streamed run sent nothing");
    let hit = store.load("hit").unwrap();
    assert!(hit.records.iter().all(|r| r.reply.as_ref().unwrap().cached));
}

#[test]
fn a_dropped_stream_is_retried_without_a_duplicate_record() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let id_list = data_common::first_ids(&data, PAIR, 2).join(",");
    let server = MockServer::start();
    let work = cli_common::Work::mock(
        &server,
        "concurrency = 1\nretry_base_ms = 5\nstream = true\n",
    );
    let dir = work.path();
    let run = |session: &str| {
        eaiw(
            dir,
            &official(
                "run",
                "mock",
                &["--ids", &id_list, "--no-cache", "--session", session],
            ),
        )
    };
    server.push(Behavior::StreamDropped { after: 5 });
    run("dropped");
    assert_eq!(server.requests(), 3, "one retry");
    let store = Store::new(dir.join("sessions"));
    let lines = std::fs::read_to_string(dir.join("sessions/dropped/records.jsonl")).unwrap();
    assert_eq!(
        lines.lines().count(),
        2,
        "one record per instance:\n{lines}"
    );
    let s = store.load("dropped").unwrap();
    let attempts: Vec<u32> = s
        .records
        .iter()
        .map(|r| r.reply.as_ref().unwrap().attempts)
        .collect();
    assert_eq!(attempts, [2, 1]);
    // The retried record is the record of an undisturbed run, attempts aside.
    run("clean");
    let mut dropped = records(&store, "dropped");
    dropped[0]["reply"]["attempts"] = 1.into();
    same_records(&dropped, &records(&store, "clean"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_reports_the_chunks_streamed_so_far_and_none_at_the_end() {
    use eaiw::run::{RunEvent, RunOptions, RunPlan, start};
    use eaiw::template::{Library, select::Choice};
    let data = std::sync::Arc::new(EaiData::fetch_and_open().expect("EAI data"));
    let server = MockServer::start();
    // The echo of an official prompt is about a thousand words, a chunk each.
    server.set_chunk_delay(Duration::from_millis(1));
    let choice = Choice::resolve(&data, &Library::default(), PAIR, "official").unwrap();
    let ids = data_common::first_ids(&data, PAIR, 2);
    let mut c = streamed(&server);
    c.limits.concurrency = 2;
    let plan = RunPlan::build(&data, PAIR, "official", &choice, &c, &ids).unwrap();
    let mut handle = start(
        std::sync::Arc::clone(&data),
        plan,
        provider(c),
        RunOptions::default(),
    );
    let mut seen = Vec::new();
    let mut last = None;
    while let Some(e) = handle.events.recv().await {
        match e {
            RunEvent::Progress(p) => seen.push(p.streamed_chunks),
            RunEvent::Finished(s) => last = Some(s.progress.streamed_chunks),
            _ => {}
        }
    }
    assert!(
        seen.iter().any(|&n| n > 0),
        "no streamed count while the replies arrived: {seen:?}"
    );
    assert_eq!(last, Some(0), "nothing streams once the run is over");
    assert_eq!(seen.last(), Some(&0));
}
