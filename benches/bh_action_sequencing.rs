//! The symbolic BEHAVIOR simulator: building the 100 demo scenes from package
//! data, scoring the 100 human action annotations on them (action
//! sequencing), and scoring subgoal plans derived from the same annotations
//! (subgoal decomposition; each action becomes the state it produces). The
//! official evaluator needs iGibson. Run: `cargo bench --bench bh_action_sequencing`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::BhAction;
use eaiw::data::{EaiData, Env, InstanceData, Pair, Task};
use eaiw::sim::behavior::{InitRules, Scene};
use eaiw::task::{bh_action_sequencing as bas, bh_scene, bh_simulated, bh_subgoal};

/// A subgoal plan from an action annotation: each action as the state it produces.
fn plan(actions: &[BhAction]) -> String {
    let tl = bh_subgoal::tl_name;
    let (mut right, mut left) = (String::new(), String::new());
    let mut lines = Vec::new();
    for a in actions {
        let objs: Vec<String> = a.object.split(',').map(|o| tl(o.trim())).collect();
        let o = objs[0].clone();
        let held = if a.action.starts_with("LEFT_") {
            &mut left
        } else {
            &mut right
        };
        let rest = a
            .action
            .trim_start_matches("LEFT_")
            .trim_start_matches("RIGHT_");
        let line = match rest {
            "GRASP" => {
                *held = o.clone();
                let h = if a.action.starts_with("LEFT_") {
                    "lh"
                } else {
                    "rh"
                };
                format!("holds_{h}({o})")
            }
            "PLACE_INSIDE" => format!("inside({held}, {o})"),
            "PLACE_ONTOP" => format!("ontop({held}, {o})"),
            "PLACE_NEXTTO" => format!("nextto({held}, {o})"),
            "PLACE_UNDER" => format!("under({held}, {o})"),
            "PLACE_NEXTTO_ONTOP" => format!("ontop({held}, {}) and nextto({held}, {o})", objs[1]),
            "OPEN" => format!("open({o})"),
            "CLOSE" => format!("not open({o})"),
            "TOGGLE_ON" => format!("toggledon({o})"),
            "TOGGLE_OFF" => format!("not toggledon({o})"),
            "SLICE" => format!("sliced({o})"),
            "SOAK" => format!("soaked({o})"),
            "FREEZE" => format!("frozen({o})"),
            "UNFREEZE" => format!("not frozen({o})"),
            "COOK" => format!("cooked({o})"),
            "CLEAN" => format!("not dusty({o})"),
            _ => continue,
        };
        lines.push(line);
    }
    serde_json::json!({ "output": lines }).to_string()
}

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
    let plans: Vec<String> = set
        .iter()
        .map(|inst| match &inst.data {
            InstanceData::BehaviorActionSequencing(a) => plan(&a.human_actions),
            _ => unreachable!("BEHAVIOR action sequencing"),
        })
        .collect();
    let vocab = bh_simulated::sd_vocab(&data).unwrap();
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
    group.bench_function(
        "score 100 subgoal plans derived from the annotations",
        |b| {
            b.iter(|| {
                scenes
                    .iter()
                    .zip(&demos)
                    .zip(&plans)
                    .map(|((s, (id, _)), p)| bh_subgoal::score(s, &vocab, id, Some(p)).success())
                    .filter(|&ok| ok)
                    .count()
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
