//! The replay provider on real outputs files in the official submission shape
//! (the peer outputs in ../shared, when present): every entry loads and is
//! answered through the batch executor, byte for byte.

use eaiw::llm::{ChatRequest, Provider, Replay, run_batch};
use std::sync::Arc;
use tokio_util::sync::CancellationToken;

mod common;

#[tokio::test]
async fn replays_every_peer_outputs_file() {
    let Some(dir) = common::require_shared("peer-outputs/v2") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for file in files {
        let entries: Vec<serde_json::Value> =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let replay: Arc<dyn Provider> = Arc::new(Replay::load(&file).unwrap());
        let requests: Vec<ChatRequest> = entries
            .iter()
            .map(|e| ChatRequest::user("unused").with_key(e["identifier"].as_str().unwrap()))
            .collect();
        let out = run_batch(replay, requests, CancellationToken::new(), None).await;
        assert_eq!(
            out.usage.succeeded as usize,
            entries.len(),
            "{}",
            file.display()
        );
        for (e, r) in entries.iter().zip(&out.results) {
            let reply = r.as_ref().unwrap().as_ref().unwrap();
            assert_eq!(reply.text, e["llm_output"].as_str().unwrap());
        }
        assert_eq!(out.usage.cost_usd, 0.0);
    }
}
