//! Our scoring time against the official evaluator's on the same files: the
//! parity corpus's ground-truth-like variant of each pair (VirtualHome `gt`,
//! BEHAVIOR `perfect`). Each iteration starts cold (a new scorer: VirtualHome
//! name maps rebuilt from the scene files), as the official run does.
//! Transition modeling is timed without the planner; the planner is timed
//! once separately (cold, no cache) when `EAIW_FAST_DOWNWARD` is set.
//! The official evaluator is timed once per pair when `EAIW_OFFICIAL_VENV`
//! points at a venv with `eai-eval==1.0.5` (BEHAVIOR goal interpretation also
//! needs `EAIW_IGIBSON_STUB_DIR`, the corpus's `tools/` with `run_official_gi.py`),
//! otherwise it is reported as not measured.
//!
//! Run: `cargo bench --bench scoring` (needs `../shared/parity`).

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::pddl::fast_downward::FastDownward;
use eaiw::task::outputs::{OutputEntry, read_outputs};
use eaiw::task::scorer::Scorer;
use eaiw::task::transition::planner_timeout;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

struct Case {
    pair: Pair,
    /// Directory holding `<env>/<task>/<model>_outputs.json`.
    response_root: PathBuf,
    entries: Vec<OutputEntry>,
}

fn outputs_in(dir: &Path) -> PathBuf {
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with("_outputs.json") {
                return p;
            }
        }
    }
    panic!("no outputs file under {}", dir.display())
}

fn cases() -> Option<Vec<Case>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/parity");
    if !root.exists() {
        println!("skipped: ../shared/parity absent");
        return None;
    }
    let mk = |env, task, rel: &str, inputs: &str| {
        let variant = root.join(rel);
        let response_root = variant.join(inputs);
        let entries = read_outputs(&outputs_in(&response_root)).unwrap();
        Case {
            pair: Pair::new(env, task),
            response_root,
            entries,
        }
    };
    Some(vec![
        mk(
            Env::VirtualHome,
            Task::GoalInterpretation,
            "virtualhome/goal_interpretation/gt",
            "input",
        ),
        mk(
            Env::Behavior,
            Task::GoalInterpretation,
            "behavior/goal_interpretation/perfect",
            "responses",
        ),
        mk(
            Env::VirtualHome,
            Task::TransitionModeling,
            "virtualhome/transition_modeling/gt",
            "input",
        ),
        mk(
            Env::Behavior,
            Task::TransitionModeling,
            "behavior/transition_modeling/perfect",
            "responses",
        ),
    ])
}

/// Wall seconds of one official run, or why it was not measured.
fn official_seconds(case: &Case) -> Result<f64, String> {
    let venv = std::env::var_os("EAIW_OFFICIAL_VENV").ok_or("EAIW_OFFICIAL_VENV not set")?;
    let venv = PathBuf::from(venv);
    let tmp = tempfile::tempdir().map_err(|e| e.to_string())?;
    let mut cmd = if case.pair == Pair::new(Env::Behavior, Task::GoalInterpretation) {
        let tools =
            std::env::var_os("EAIW_IGIBSON_STUB_DIR").ok_or("EAIW_IGIBSON_STUB_DIR not set")?;
        let mut c = Command::new(venv.join("bin/python"));
        c.arg(PathBuf::from(tools).join("run_official_gi.py"))
            .arg(case.response_root.join("behavior/goal_interpretation"))
            .arg(tmp.path().join("out"));
        c
    } else {
        let mut c = Command::new(venv.join("bin/eai-eval"));
        c.args([
            "--dataset",
            case.pair.env.name(),
            "--eval-type",
            case.pair.task.name(),
        ])
        .args(["--mode", "evaluate_results", "--llm-response-path"])
        .arg(&case.response_root)
        .arg("--output-dir")
        .arg(tmp.path().join("out"));
        c
    };
    let start = Instant::now();
    let status = cmd
        .current_dir(tmp.path())
        .env("PYTHONHASHSEED", "0")
        .output()
        .map_err(|e| e.to_string())?;
    if !status.status.success() {
        return Err(format!(
            "official run failed: {}",
            String::from_utf8_lossy(&status.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ));
    }
    Ok(start.elapsed().as_secs_f64())
}

fn scoring(c: &mut Criterion) {
    let Some(cases) = cases() else { return };
    let data = EaiData::fetch_and_open().expect("EAI data");
    let mut group = c.benchmark_group("scoring");
    group.sample_size(10);
    let mut lines = Vec::new();
    for case in &cases {
        let label = format!("{} ({} replies)", case.pair, case.entries.len());
        group.bench_function(&label, |b| {
            b.iter(|| {
                Scorer::new(&data, None)
                    .score(case.pair, &case.entries)
                    .unwrap()
                    .scored
            })
        });
        let start = Instant::now();
        Scorer::new(&data, None)
            .score(case.pair, &case.entries)
            .unwrap();
        let ours = start.elapsed().as_secs_f64();
        let official = match official_seconds(case) {
            Ok(s) => format!("official {s:.2} s, ratio {:.0}x", s / ours),
            Err(why) => format!("official not measured ({why})"),
        };
        lines.push(format!("{label}: ours {ours:.3} s; {official}"));
        if case.pair.task == Task::TransitionModeling
            && let Ok(fd) = FastDownward::from_env(eaiw::data::cache_dir().ok().as_deref())
        {
            let fd = FastDownward::new_uncached(&fd);
            let start = Instant::now();
            Scorer::new(&data, Some(fd))
                .score(case.pair, &case.entries)
                .unwrap();
            lines.push(format!(
                "  with the planner, cold (timeout {} s): {:.1} s",
                planner_timeout(case.pair.env).as_secs(),
                start.elapsed().as_secs_f64()
            ));
        }
    }
    group.finish();
    for l in lines {
        println!("{l}");
    }
}

criterion_group!(benches, scoring);
criterion_main!(benches);
