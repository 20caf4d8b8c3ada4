//! The response cache in front of the real client and loopback server: hits
//! cost nothing and send nothing, any change of parameter or message misses,
//! errors are not stored, and the modes behave as documented.

mod llm_common;

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{
    Cache, CacheMode, CachedProvider, ChatRequest, Params, Price, Provider, run_batch,
};
use llm_common::{config, prompts, provider};
use std::sync::Arc;
use tokio_util::sync::CancellationToken;

fn cached(server: &MockServer, cache: &Arc<Cache>, mode: CacheMode) -> Arc<dyn Provider> {
    let mut c = config(server);
    c.price = Some(Price {
        input_per_mtok: 1.0,
        output_per_mtok: 1.0,
    });
    Arc::new(CachedProvider::new(provider(c), Arc::clone(cache), mode))
}

#[tokio::test]
async fn unchanged_rerun_is_free_and_marked_cached() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Arc::new(Cache::open(dir.path().join("c.sqlite3")).unwrap());
    let server = MockServer::start();
    let p = cached(&server, &cache, CacheMode::ReadWrite);

    let first = run_batch(p.clone(), prompts(10), CancellationToken::new(), None).await;
    assert_eq!((first.usage.succeeded, first.usage.cached), (10, 0));
    assert!(first.usage.cost_usd > 0.0);
    assert_eq!(server.requests(), 10);

    let again = run_batch(p.clone(), prompts(10), CancellationToken::new(), None).await;
    assert_eq!((again.usage.succeeded, again.usage.cached), (10, 10));
    assert_eq!(again.usage.cost_usd, 0.0);
    assert_eq!(again.usage.prompt_tokens, 0);
    assert_eq!(server.requests(), 10, "no request sent on a rerun");
    for (a, b) in first.results.iter().zip(&again.results) {
        let (a, b) = (a.clone().unwrap().unwrap(), b.clone().unwrap().unwrap());
        assert!(b.cached && !a.cached);
        assert_eq!((a.text, a.usage, a.raw_body), (b.text, b.usage, b.raw_body));
    }
    // A new connection to the same file (another process) sees the entries.
    let reopened = Arc::new(Cache::open(cache.file()).unwrap());
    let p2 = cached(&server, &reopened, CacheMode::ReadWrite);
    assert!(p2.complete(&prompts(1)[0]).await.unwrap().cached);
    assert_eq!(reopened.stats().unwrap().entries, 10);
}

#[tokio::test]
async fn every_parameter_and_message_is_in_the_key_but_not_the_identifier() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Arc::new(Cache::open(dir.path().join("c.sqlite3")).unwrap());
    let server = MockServer::start();
    let p = cached(&server, &cache, CacheMode::ReadWrite);
    let base = ChatRequest::user("same prompt").with_key("a");
    assert!(!p.complete(&base).await.unwrap().cached);
    assert!(
        p.complete(&base.clone().with_key("b"))
            .await
            .unwrap()
            .cached,
        "identifier is not in the key"
    );
    let variants = [
        base.clone().with_params(Params {
            temperature: Some(0.5),
            ..Params::default()
        }),
        base.clone().with_params(Params {
            max_tokens: Some(10),
            ..Params::default()
        }),
        ChatRequest::user("same prompt!"),
        ChatRequest::new(vec![
            eaiw::llm::Message::system("s"),
            eaiw::llm::Message::user("same prompt"),
        ]),
    ];
    for v in &variants {
        assert!(!p.complete(v).await.unwrap().cached, "{v:?} must miss");
    }
    // Another model or endpoint misses too.
    let mut other = config(&server);
    other.model = "other-model".into();
    let p_other = CachedProvider::new(provider(other), Arc::clone(&cache), CacheMode::ReadWrite);
    assert!(!p_other.complete(&base).await.unwrap().cached);
    assert_eq!(server.requests(), 1 + variants.len() + 1);
}

#[tokio::test]
async fn errors_are_not_cached() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Arc::new(Cache::open(dir.path().join("c.sqlite3")).unwrap());
    let server = MockServer::start();
    let p = cached(&server, &cache, CacheMode::ReadWrite);
    server.push(Behavior::status(400));
    let req = ChatRequest::user("x");
    assert!(p.complete(&req).await.is_err());
    assert_eq!(cache.stats().unwrap().entries, 0);
    assert!(!p.complete(&req).await.unwrap().cached);
    assert!(p.complete(&req).await.unwrap().cached);
    assert_eq!(server.requests(), 2);
}

#[tokio::test]
async fn off_and_refresh_modes() {
    let dir = tempfile::tempdir().unwrap();
    let cache = Arc::new(Cache::open(dir.path().join("c.sqlite3")).unwrap());
    let server = MockServer::start();
    let req = ChatRequest::user("x");
    let off = cached(&server, &cache, CacheMode::Off);
    assert!(!off.complete(&req).await.unwrap().cached);
    assert!(!off.complete(&req).await.unwrap().cached);
    assert_eq!(
        cache.stats().unwrap().entries,
        0,
        "--no-cache writes nothing"
    );
    let refresh = cached(&server, &cache, CacheMode::Refresh);
    assert!(!refresh.complete(&req).await.unwrap().cached);
    assert!(!refresh.complete(&req).await.unwrap().cached);
    assert_eq!(cache.stats().unwrap().entries, 1);
    assert_eq!(server.requests(), 4);
    let rw = cached(&server, &cache, CacheMode::ReadWrite);
    assert!(rw.complete(&req).await.unwrap().cached);
    assert_eq!(cache.clear().unwrap(), 1);
    assert!(!rw.complete(&req).await.unwrap().cached);
}
