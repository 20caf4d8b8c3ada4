//! How long loading every dev instance of the eight pairs takes from the cache.
//! Run: `cargo bench --bench data_load` (fetches the pinned package if needed).

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::{EaiData, Pair};

fn load_all_pairs(c: &mut Criterion) {
    let dir = eaiw::data::cache_dir().expect("cache dir");
    eaiw::data::fetch(&dir, |_| {}).expect("fetch the EAI package");
    let mut group = c.benchmark_group("data");
    group.sample_size(10);
    group.bench_function("open + load all 8 pairs", |b| {
        b.iter(|| {
            let data = EaiData::open_cached().unwrap();
            let n: usize = data.all_pairs().unwrap().iter().map(|s| s.len()).sum();
            assert_eq!(n, 342 + 338 + 342 + 296 + 400);
        })
    });
    for pair in Pair::all() {
        group.bench_function(format!("load {pair}"), |b| {
            b.iter(|| EaiData::open_cached().unwrap().pair(pair).unwrap().len())
        });
    }
    let data = EaiData::open_cached().unwrap();
    group.bench_function("one VirtualHome scene graph + relevant objects", |b| {
        b.iter(|| data.vh_scene("429_1").unwrap().relevant_ids().len())
    });
    group.finish();
}

criterion_group!(benches, load_all_pairs);
criterion_main!(benches);
