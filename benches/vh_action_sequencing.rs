//! Scoring VirtualHome action sequencing: all 342 dev instances with the gold
//! program whose first action is duplicated (so every plan is simulated, like
//! the corpus variant `gt_dup_first`). The official evaluator needs ≈ 310 CPU-s
//! for that file (research note §8). Run: `cargo bench --bench vh_action_sequencing`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::vh_action_sequencing::{AsInstance, score, summarize};

fn reply(program: &[eaiw::data::ProgramStep]) -> String {
    let mut steps: Vec<String> = program
        .iter()
        .map(|s| {
            let args: Vec<String> = s
                .args
                .iter()
                .map(|a| format!("\"{}\", {}", a.name, a.id))
                .collect();
            format!("\"{}\": [{}]", s.action, args.join(", "))
        })
        .collect();
    if let Some(first) = steps.first().cloned() {
        steps.insert(0, first);
    }
    format!("{{{}}}", steps.join(", "))
}

fn bench(c: &mut Criterion) {
    let data = EaiData::fetch_and_open().expect("EAI package");
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
        .unwrap();
    let prepared: Vec<(AsInstance, String)> = set
        .iter()
        .map(|inst| {
            let script = inst.data.vh_script().unwrap();
            let scene = data.vh_scene(&script.file_id).unwrap();
            (
                AsInstance::new(inst, &scene).unwrap(),
                reply(&script.program),
            )
        })
        .collect();
    let mut group = c.benchmark_group("vh_action_sequencing");
    group.sample_size(10);
    group.bench_function(
        "score + summarize 342 replies (gold, first step doubled)",
        |b| {
            b.iter(|| {
                let results: Vec<_> = prepared.iter().map(|(i, r)| score(i, r)).collect();
                summarize(&results)
            })
        },
    );
    let first = set.iter().next().unwrap();
    let scene = data
        .vh_scene(&first.data.vh_script().unwrap().file_id)
        .unwrap();
    group.bench_function(
        "prepare one instance (scene, relevant objects, gold test)",
        |b| b.iter(|| AsInstance::new(first, &scene).unwrap()),
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
