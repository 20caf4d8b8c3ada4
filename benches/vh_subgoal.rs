//! Scoring VirtualHome subgoal decomposition on the corpus variant
//! `gt_program` (338 replies, every plan searched and goal-checked); the
//! official evaluator needs ≈ 1,200–1,500 CPU-s for that file (research note §8).
//! Needs `../shared/parity/virtualhome/subgoal_decomposition/gt_program`.
//! Run: `cargo bench --bench vh_subgoal`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::vh_subgoal::{SgInstance, SgVocab, score, summarize};
use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join(
        "../shared/parity/virtualhome/subgoal_decomposition/gt_program/input/virtualhome/subgoal_decomposition/gt_program_outputs.json",
    );
    let Ok(text) = std::fs::read_to_string(&input) else {
        println!("skipped: {} absent", input.display());
        return;
    };
    let responses: Vec<Value> = serde_json::from_str(&text).expect("response list");
    let data = EaiData::fetch_and_open().expect("EAI package");
    let vocab = SgVocab::load(&data).unwrap();
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::SubgoalDecomposition))
        .unwrap();
    let insts: HashMap<String, SgInstance> = set
        .iter()
        .map(|inst| {
            let scene = data
                .vh_scene(&inst.data.vh_script().unwrap().file_id)
                .unwrap();
            let sg = SgInstance::new(inst, &scene).unwrap();
            (sg.id.clone(), sg)
        })
        .collect();
    let work: Vec<(&SgInstance, &str)> = responses
        .iter()
        .map(|r| {
            (
                &insts[r["identifier"].as_str().unwrap()],
                r["llm_output"].as_str().unwrap(),
            )
        })
        .collect();
    let mut group = c.benchmark_group("vh_subgoal");
    group.sample_size(10);
    group.bench_function("score + summarize gt_program (338 replies)", |b| {
        b.iter(|| {
            let results: Vec<_> = work.iter().map(|(i, r)| score(i, &vocab, r)).collect();
            summarize(&results)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
