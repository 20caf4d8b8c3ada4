//! The API key never leaks: after live requests, 401 and 500 errors (whose
//! bodies echo the key, as careless servers do), a timeout, a refused
//! connection and cache writes, the key appears in no error text, no Debug
//! output, no reply, and no byte of any file written.
//!
//! One test in its own binary: it sets an environment variable.

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{
    Cache, CacheMode, CachedProvider, ChatRequest, Config, LlmError, OpenAiCompatible, Provider,
    ProviderConfig, RetryPolicy, run_batch,
};
use std::path::Path;
use std::sync::Arc;
use tokio_util::sync::CancellationToken;

const VAR: &str = "EAIW_LEAK_TEST_API_KEY";
const KEY: &str = "sk-eaiw-canary-3f9d2c71b8a04e56";

fn files_under(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn leaks(text: &str) -> bool {
    text.contains(KEY) || text.contains(&KEY[KEY.len() - 8..])
}

#[tokio::test]
async fn key_never_appears_in_errors_debug_cache_or_files() {
    // SAFETY: this binary has this single test; nothing else reads the environment concurrently.
    unsafe { std::env::set_var(VAR, KEY) };
    let dir = tempfile::tempdir().unwrap();
    let server = MockServer::start();
    server.when_prompt_contains(
        "unauthorized",
        Behavior::Status {
            status: 401,
            body: r#"{"error":{"message":"Incorrect API key provided: {authorization}"}}"#.into(),
            retry_after: None,
        },
    );
    server.when_prompt_contains(
        "boom",
        Behavior::Status {
            status: 500,
            body: "internal error for {authorization}".into(),
            retry_after: None,
        },
    );
    server.when_prompt_contains("hang", Behavior::Hang);

    let toml = format!(
        "[providers.mock]\nbase_url = \"{}\"\nmodel = \"m\"\napi_key_env = \"{VAR}\"\ntimeout_secs = 0.3\nmax_retries = 1\nretry_base_ms = 1\n",
        server.base_url()
    );
    let config_file = dir.path().join("eaiw.toml");
    std::fs::write(&config_file, toml).unwrap();
    let config = Config::load_files([&config_file]).unwrap();
    let pc = config.provider("mock").unwrap().clone();
    let live = Arc::new(OpenAiCompatible::new(pc.clone()).unwrap());
    let cache = Arc::new(Cache::open(dir.path().join("cache.sqlite3")).unwrap());
    let p: Arc<dyn Provider> = Arc::new(CachedProvider::new(
        live.clone(),
        cache.clone(),
        CacheMode::ReadWrite,
    ));

    let requests: Vec<ChatRequest> = ["ok one", "ok two", "unauthorized", "boom", "hang"]
        .into_iter()
        .map(ChatRequest::user)
        .collect();
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let out = run_batch(p.clone(), requests, CancellationToken::new(), Some(tx)).await;
    let mut events = Vec::new();
    while let Ok(e) = rx.try_recv() {
        events.push(format!("{e:?}"));
    }
    assert!(
        events.iter().any(|e| e.contains("Retrying")),
        "the 500 and the timeout were retried"
    );
    let again = p.complete(&ChatRequest::user("ok one")).await.unwrap();
    assert!(again.cached);

    // The key was sent, as a bearer token, to the server only.
    let rec = server.recorded();
    assert!(
        rec.iter()
            .all(|r| r.header("authorization") == Some(&format!("Bearer {KEY}")[..]))
    );

    // A refused connection and a missing variable, for their messages too.
    let mut refused = pc.clone();
    refused.base_url = "http://127.0.0.1:9/v1".into();
    refused.retry = RetryPolicy {
        max_retries: 0,
        ..RetryPolicy::default()
    };
    let refused_err = OpenAiCompatible::new(refused)
        .unwrap()
        .complete(&ChatRequest::user("x"))
        .await
        .unwrap_err();
    let missing = OpenAiCompatible::new(ProviderConfig::ad_hoc(
        "http://x",
        "m",
        Some("EAIW_LEAK_UNSET".into()),
    ))
    .unwrap_err();

    let mut texts = events;
    texts.extend([
        format!("{out:?}"),
        format!("{again:?}"),
        format!("{live:?}"),
        format!("{pc:?}"),
        format!("{config:?}"),
        format!("{refused_err} {refused_err:?}"),
        format!("{missing} {missing:?}"),
        serde_json::to_string(&again).unwrap(),
    ]);
    let mut errors = 0;
    for r in out.results.iter().flatten() {
        match r {
            Ok(reply) => texts.push(serde_json::to_string(reply).unwrap()),
            Err(e) => {
                errors += 1;
                texts.push(format!("{e}\n{e:?}"));
            }
        }
    }
    assert_eq!(errors, 3, "401, 500 and the timeout failed: {out:?}");
    let e401 = out.results[2].clone().unwrap().unwrap_err();
    assert!(matches!(e401, LlmError::Api { status: 401, .. }));
    assert!(
        e401.to_string().contains("[redacted]"),
        "the echoed key was scrubbed: {e401}"
    );
    for t in &texts {
        assert!(!leaks(t), "key leaked in: {t}");
    }

    drop(p);
    drop(cache);
    let mut files = Vec::new();
    files_under(dir.path(), &mut files);
    assert!(files.iter().any(|f| f.ends_with("cache.sqlite3")));
    for f in files {
        let bytes = std::fs::read(&f).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(!leaks(&text), "key leaked into {}", f.display());
    }
}
