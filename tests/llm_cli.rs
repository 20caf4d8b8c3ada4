//! `eaiw cache stats` / `eaiw cache clear` on a cache filled by real requests.

mod llm_common;

use eaiw::llm::mock_server::MockServer;
use eaiw::llm::{Cache, CacheMode, ChatRequest, connect};
use std::process::Command;
use std::sync::Arc;

fn eaiw(cache: &std::path::Path, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_eaiw"))
        .args(args)
        .env("EAIW_LLM_CACHE", cache)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap(), text)
}

#[tokio::test]
async fn stats_and_clear() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("llm.sqlite3");
    let (code, text) = eaiw(&file, &["cache", "stats"]);
    assert_eq!(code, 0);
    assert!(text.contains("No response cache yet"), "{text}");

    let server = MockServer::start();
    let cache = Arc::new(Cache::open(&file).unwrap());
    let p = connect(
        llm_common::config(&server),
        Some(cache),
        CacheMode::ReadWrite,
    )
    .unwrap();
    for i in 0..3 {
        p.complete(&ChatRequest::user(format!("q{i}")))
            .await
            .unwrap();
    }
    drop(p);

    let (code, text) = eaiw(&file, &["cache", "stats", "--json"]);
    assert_eq!(code, 0, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["entries"], 3);
    assert_eq!(v["by_model"][0][1], "mock-model");
    let (_, text) = eaiw(&file, &["cache", "stats"]);
    assert!(
        text.contains("3 cached replies") && text.contains("mock-model"),
        "{text}"
    );

    let (code, text) = eaiw(&file, &["cache", "clear"]);
    assert_eq!(code, 0);
    assert!(text.contains("Cleared 3 cached replies"), "{text}");
    assert_eq!(Cache::open(&file).unwrap().stats().unwrap().entries, 0);
}

#[test]
fn clear_removes_a_corrupt_cache_file_that_the_error_sends_you_to_clear() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("llm.sqlite3");
    std::fs::write(&file, vec![0x5a_u8; 8192]).unwrap();
    let (code, text) = eaiw(&file, &["cache", "stats"]);
    assert_ne!(code, 0);
    assert!(text.contains("eaiw cache clear"), "{text}");
    let (code, text) = eaiw(&file, &["cache", "clear"]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("could not be read") && text.contains("removed"),
        "{text}"
    );
    assert!(!file.exists());
    let (code, text) = eaiw(&file, &["cache", "stats"]);
    assert_eq!(code, 0, "{text}");
}
