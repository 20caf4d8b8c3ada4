//! The symbolic BEHAVIOR simulator: building the 100 demo scenes from package
//! data, and scoring the 100 human action annotations on them (the official
//! evaluator needs iGibson and minutes per demo). Run:
//! `cargo bench --bench bh_action_sequencing`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::{EaiData, Env, InstanceData, Pair, Task};
use eaiw::sim::behavior::{InitRules, Scene};
use eaiw::task::{bh_action_sequencing as bas, bh_scene};

fn bench(c: &mut Criterion) {
    let data = EaiData::fetch_and_open().expect("EAI package");
    let set = data
        .pair(Pair::new(Env::Behavior, Task::ActionSequencing))
        .unwrap();
    let demos: Vec<(String, String)> = set
        .iter()
        .map(|inst| {
            let InstanceData::BehaviorActionSequencing(a) = &inst.data else {
                panic!("BEHAVIOR action sequencing")
            };
            (
                inst.id.to_string(),
                serde_json::to_string(&a.human_actions).unwrap(),
            )
        })
        .collect();
    let build = || -> Vec<Scene> {
        demos
            .iter()
            .map(|(id, _)| bh_scene::scene(&data, id, InitRules::default()).unwrap())
            .collect()
    };
    let scenes = build();
    let mut group = c.benchmark_group("bh_action_sequencing");
    group.sample_size(10);
    group.bench_function("build 100 scenes", |b| b.iter(build));
    group.bench_function("score + summarize 100 human annotations", |b| {
        b.iter(|| {
            let results: Vec<_> = scenes
                .iter()
                .zip(&demos)
                .map(|(s, (id, reply))| bas::score(s, id, Some(reply)))
                .collect();
            bas::summarize(&results.iter().collect::<Vec<_>>())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
