//! Replies written to break the scorer (issue 19, items 1 and 2): nesting that
//! overflowed the stack, and plans that took minutes and gigabytes. Each pair
//! scores them as the official evaluator scores a reply it cannot parse, with
//! a message saying why, through the library, `eaiw eval --outputs` and a
//! `batch` against the loopback server (which is then resumed).

mod cli_common;
mod common;
mod data_common;
mod llm_common;

use eaiw::data::{EaiData, Env, InstanceData, Pair, Task};
use eaiw::llm::mock_server::MockServer;
use eaiw::task::outputs::OutputEntry;
use eaiw::task::record::{InstanceRecord, Verdict};
use eaiw::task::scorer::Scorer;
use serde_json::{Value, json};
use std::process::{Command, Stdio};

fn pair(env: Env, task: Task) -> Pair {
    Pair::new(env, task)
}

/// An instance the scorer scores for `pair`, and one gold action name for
/// transition modeling.
fn instance(data: &EaiData, pair: Pair) -> (String, String) {
    let scorer = Scorer::new(data, None);
    let set = data.pair(pair).unwrap();
    for inst in set.iter() {
        let id = inst.id.to_string();
        let gold = match &inst.data {
            InstanceData::VirtualhomeTransitionModeling { transition, .. } => {
                transition.gold_actions.first().cloned()
            }
            InstanceData::BehaviorTransitionModeling(t) => t.gold_actions.first().cloned(),
            _ => Some(String::new()),
        };
        let probe = [OutputEntry {
            identifier: id.clone(),
            llm_output: Some("{}".into()),
        }];
        if let Some(gold) = gold
            && scorer.score(pair, &probe).is_ok_and(|r| {
                record_of(&r.instances, &id).is_some_and(|i| i.verdict != Verdict::Excluded)
            })
        {
            return (id, gold);
        }
    }
    panic!("no scorable instance for {pair:?}");
}

/// The record of `id` (BEHAVIOR subgoal decomposition reports every demo).
fn record_of<'a>(records: &'a [InstanceRecord], id: &str) -> Option<&'a InstanceRecord> {
    records.iter().find(|r| r.identifier == id)
}

fn nested(open: &str, n: usize, inner: &str, close: &str) -> String {
    format!("{}{inner}{}", open.repeat(n), close.repeat(n))
}

/// The hostile replies of one pair and the text its message must contain.
fn hostile(pair: Pair, gold_action: &str) -> Vec<(String, &'static str)> {
    let plan = |lines: Vec<String>| json!({ "output": lines }).to_string();
    match (pair.env, pair.task) {
        (Env::Behavior, Task::ActionSequencing) => vec![
            (nested("[", 20_000, "", "]"), "too many nested parentheses"),
            (format!("[{}]", "(".repeat(20_000)), "too many nested"),
            (format!("[{}]", "{".repeat(20_000)), "too many nested"),
            (
                format!("[{}1]", "-".repeat(100_000)),
                "unary signs in a row",
            ),
            (nested("[", 4_000, "", "]"), "too many nested"),
        ],
        (_, Task::TransitionModeling) => {
            let deep = |n: usize| {
                format!(
                    "(:action {gold_action} :parameters (?o - object) :precondition {} :effect (and (open ?o)))",
                    nested("(not ", n, "(open ?o)", ")")
                )
            };
            vec![
                (deep(40_000), "RecursionError"),
                (deep(8_000), "RecursionError"),
                (deep(50_000), "over eaiw's limit"),
            ]
        }
        (env, Task::SubgoalDecomposition) => {
            // A primitive of the pair's vocabulary.
            let p = match env {
                Env::VirtualHome => "ON(tv.1)",
                Env::Behavior => "open(tv.1)",
            };
            vec![
                (plan(vec![nested("not ", 50_000, p, "")]), "RecursionError"),
                (plan(vec![nested("(", 20_000, p, ")")]), "RecursionError"),
                (plan(vec![p.to_string(); 4_000]), "over eaiw's limit"),
                (plan(vec![p.to_string(); 10_000]), "over eaiw's limit"),
                (
                    plan(vec![vec![p; 10_000].join(" and ")]),
                    "over eaiw's limit",
                ),
                ("x".repeat(300 * 1024), "over eaiw's limit"),
            ]
        }
        (_, Task::GoalInterpretation) => vec![
            (nested("[", 100_000, "", "]"), ""),
            ("{".repeat(300 * 1024), "over eaiw's limit"),
        ],
        (_, Task::ActionSequencing) => vec![
            (nested("[", 100_000, "", "]"), ""),
            (
                format!("{{\"WALK\": {}}}", nested("[", 50_000, "", "]")),
                "",
            ),
            ("[".repeat(300 * 1024), "over eaiw's limit"),
        ],
    }
}

/// A record of a reply that could not be parsed, saying why.
fn assert_unparseable(pair: Pair, rec: &InstanceRecord, expect: &str) {
    assert!(!rec.success, "{pair:?}: {rec:?}");
    let detail = rec.detail.clone().unwrap_or_default();
    assert!(detail.contains(expect), "{pair:?}: {detail}");
    match pair.task {
        // Deep nesting in one action's body: the structural comparison fails
        // (empty predicate sets) as the official recursion does, nothing else.
        Task::TransitionModeling if !expect.contains("limit") => {
            assert_eq!(rec.verdict, Verdict::Scored, "{pair:?}: {rec:?}");
            assert!(
                rec.items.iter().all(|i| i.kind.starts_with("effect")),
                "{pair:?}: the precondition matched nothing: {:?}",
                rec.items
            );
        }
        Task::SubgoalDecomposition => {
            assert_eq!(rec.errors[0], "NotParseable", "{pair:?}: {rec:?}");
        }
        _ => assert_eq!(rec.verdict, Verdict::FormatError, "{pair:?}: {rec:?}"),
    }
}

#[test]
fn hostile_replies_are_scored_as_unparseable_by_every_pair() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    for pair in Pair::all() {
        let (id, gold) = instance(&data, pair);
        let scorer = Scorer::new(&data, None);
        for (reply, expect) in hostile(pair, &gold) {
            let started = std::time::Instant::now();
            let entry = OutputEntry {
                identifier: id.clone(),
                llm_output: Some(reply.clone()),
            };
            let report = scorer.score(pair, &[entry]).unwrap();
            let rec = record_of(&report.instances, &id).expect("scored");
            assert_unparseable(pair, rec, expect);
            assert!(
                started.elapsed().as_secs() < 30,
                "{pair:?}: {} bytes took {:?}",
                reply.len(),
                started.elapsed()
            );
        }
    }
}

fn eaiw() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_eaiw"));
    c.stdin(Stdio::null());
    c
}

/// Fast Downward as `.ci/run` installs it (transition modeling's `eval`
/// needs it): missing, a failure whether or not in strict mode.
fn fast_downward() -> std::path::PathBuf {
    common::require_fd("0.5.2").expect("Fast Downward under target/fd")
}

#[test]
fn eval_scores_hostile_outputs_files_and_exits_normally() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let dir = tempfile::tempdir().unwrap();
    for pair in Pair::all() {
        let (id, gold) = instance(&data, pair);
        let entries: Vec<Value> = hostile(pair, &gold)
            .into_iter()
            .map(|(reply, _)| json!({"identifier": id, "llm_output": reply}))
            .collect();
        let file = dir
            .path()
            .join(format!("{}_outputs.json", pair.file_stem()));
        std::fs::write(&file, Value::Array(entries).to_string()).unwrap();
        let out = eaiw()
            .env("EAIW_FAST_DOWNWARD", fast_downward())
            .args(["eval", "--env", pair.env.name(), "--task", pair.task.name()])
            .args(["--json", "--outputs"])
            .arg(&file)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{pair:?}: {:?}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(
            v["instances"].as_array().is_some_and(|i| !i.is_empty()),
            "{pair:?}: {v}"
        );
    }
}

#[test]
fn eval_refuses_an_endless_outputs_file_without_reading_it_all() {
    let out = eaiw()
        .args(["eval", "--env", "behavior", "--task", "goal_interpretation"])
        .args(["--outputs", "/dev/zero"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/dev/zero: larger than eaiw's limit"), "{err}");
}

#[test]
fn batch_with_hostile_replies_finishes_and_resumes() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let server = MockServer::start();
    let work = cli_common::Work::mock(
        &server,
        "concurrency = 2\nmax_retries = 0\ntimeout_secs = 20\n",
    );
    for (pair, reply) in [
        (
            pair(Env::Behavior, Task::ActionSequencing),
            nested("[", 4_000, "", "]"),
        ),
        (
            pair(Env::VirtualHome, Task::SubgoalDecomposition),
            json!({"output": vec!["ON(tv.1)"; 4_000]}).to_string(),
        ),
    ] {
        server.when_prompt_contains("", llm_common::completion(&reply, 1, 1));
        let ids = data_common::first_ids(&data, pair, 3);
        let id_list = ids.join(",");
        let session = format!("hostile-{}", pair.file_stem());
        let args = cli_common::official_on(
            pair,
            "batch",
            "mock",
            &["--ids", &id_list, "--out", "out", "--session", &session],
        );
        // The second run resumes the session from the cached replies.
        for round in 0..2 {
            let out = work.cmd(&args).output().unwrap();
            assert!(
                out.status.code().is_some(),
                "{pair:?} round {round}: killed by a signal: {out:?}"
            );
            let records = std::fs::read_to_string(
                work.path()
                    .join("sessions")
                    .join(&session)
                    .join("records.jsonl"),
            )
            .unwrap();
            let scored: Vec<Value> = records
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect();
            assert!(scored.len() >= ids.len(), "{pair:?}: {records}");
            for r in &scored {
                assert!(r["score"].is_object(), "{pair:?}: {r}");
                assert_eq!(r["score"]["success"], false, "{pair:?}: {r}");
            }
        }
    }
}
