//! Overhead of the batch API path on loopback: 342 requests (about 1 KB of
//! prompt each, like a VirtualHome goal-interpretation prompt's order of
//! size) through `BatchApiRun` against the loopback server — upload, job
//! creation, polls, output download, line parsing, one event per request.
//! Two settings: a job the server ends at once (the pure overhead), and one
//! it ends after 500 ms with polls every 100 ms (overhead = wall − 500 ms,
//! which includes waiting for the next poll). Prints medians.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::llm::batch_api::{BatchApiRun, Ledger, Mode};
use eaiw::llm::mock_server::MockServer;
use eaiw::llm::{CacheMode, ChatRequest, ProviderConfig};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio_util::sync::CancellationToken;

const REQUESTS: usize = 342;

fn one_run(
    rt: &tokio::runtime::Runtime,
    config: &ProviderConfig,
    requests: &[ChatRequest],
) -> Duration {
    let dir = tempfile::tempdir().unwrap();
    let api = Arc::new(
        BatchApiRun::new(
            config.clone(),
            None,
            CacheMode::Off,
            Ledger::path(dir.path()),
        )
        .unwrap(),
    );
    let start = Instant::now();
    let out = rt.block_on(api.run(requests.to_vec(), CancellationToken::new(), None));
    let wall = start.elapsed();
    assert_eq!(
        out.usage.succeeded as usize, REQUESTS,
        "every line answered"
    );
    wall
}

fn overhead(c: &mut Criterion) {
    let server = MockServer::start();
    let mut config = ProviderConfig::ad_hoc(server.base_url(), "bench-model", None);
    config.mode = Mode::Batch;
    let rt = tokio::runtime::Runtime::new().unwrap();
    let requests: Vec<ChatRequest> = (0..REQUESTS)
        .map(|i| {
            ChatRequest::user(format!("bench prompt number {i}: {}", "word ".repeat(200)))
                .with_key(format!("id{i}"))
        })
        .collect();
    let mut group = c.benchmark_group("llm_batch_api");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    let mut report = Vec::new();
    for (label, delay, poll) in [
        (
            "job ended at once, poll 100 ms",
            Duration::ZERO,
            Duration::from_millis(100),
        ),
        (
            "job ends after 500 ms, poll 100 ms",
            Duration::from_millis(500),
            Duration::from_millis(100),
        ),
    ] {
        server.set_batch_delay(delay);
        config.batch.poll = poll;
        let walls = Mutex::new(Vec::new());
        group.bench_function(format!("{REQUESTS} requests, {label}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let wall = one_run(&rt, &config, &requests);
                    walls.lock().unwrap().push(wall);
                    total += wall;
                }
                total
            })
        });
        let mut walls = walls.into_inner().unwrap();
        walls.sort();
        let median = walls[walls.len() / 2];
        report.push(format!(
            "{label}: median wall {:.1} ms, overhead {:.1} ms over {} runs",
            median.as_secs_f64() * 1e3,
            median.saturating_sub(delay).as_secs_f64() * 1e3,
            walls.len()
        ));
    }
    group.finish();
    for line in report {
        println!("llm batch api, {REQUESTS} requests: {line}");
    }
}

criterion_group!(benches, overhead);
criterion_main!(benches);
