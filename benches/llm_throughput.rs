//! Throughput of the LLM path: 1000 requests through the real client and the
//! batch executor against the loopback server at 50 ms latency, concurrency 64.
//! The ideal is ceil(1000/64) x 50 ms = 800 ms; the bench prints the measured
//! wall time as a ratio of it (target: at most 1.15).

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::llm::mock_server::MockServer;
use eaiw::llm::{ChatRequest, Limits, OpenAiCompatible, Provider, ProviderConfig, run_batch};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio_util::sync::CancellationToken;

const REQUESTS: usize = 1000;
const CONCURRENCY: usize = 64;
const LATENCY: Duration = Duration::from_millis(50);

fn throughput(c: &mut Criterion) {
    let server = MockServer::start();
    server.set_latency(LATENCY);
    let mut config = ProviderConfig::ad_hoc(server.base_url(), "bench-model", None);
    config.limits = Limits {
        concurrency: CONCURRENCY,
        ..Limits::default()
    };
    let provider: Arc<dyn Provider> = Arc::new(OpenAiCompatible::new(config).unwrap());
    let rt = tokio::runtime::Runtime::new().unwrap();
    let requests: Vec<ChatRequest> = (0..REQUESTS)
        .map(|i| ChatRequest::user(format!("bench prompt number {i}")))
        .collect();
    let ideal = LATENCY * REQUESTS.div_ceil(CONCURRENCY) as u32;
    let walls = Mutex::new(Vec::new());

    let mut group = c.benchmark_group("llm");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("1000 requests, 50 ms latency, concurrency 64", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let start = Instant::now();
                let out = rt.block_on(run_batch(
                    provider.clone(),
                    requests.clone(),
                    CancellationToken::new(),
                    None,
                ));
                let wall = start.elapsed();
                assert_eq!(
                    out.usage.succeeded as usize, REQUESTS,
                    "every request succeeded"
                );
                walls.lock().unwrap().push(wall);
                total += wall;
            }
            total
        })
    });
    group.finish();

    let mut walls = walls.into_inner().unwrap();
    walls.sort();
    let ratio = |d: Duration| d.as_secs_f64() / ideal.as_secs_f64();
    println!(
        "llm throughput: ideal {ideal:?}; over {} runs: best {:.3}x, median {:.3}x, worst {:.3}x of ideal (target <= 1.15x); server max in flight {}",
        walls.len(),
        ratio(walls[0]),
        ratio(walls[walls.len() / 2]),
        ratio(walls[walls.len() - 1]),
        server.max_in_flight()
    );
}

criterion_group!(benches, throughput);
criterion_main!(benches);
