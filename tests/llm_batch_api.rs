//! The real `eaiw batch` through the loopback server's batch endpoints
//! (`mode = "batch"` / `--provider-batch`): all 342 VirtualHome goal
//! interpretation instances give the outputs file of a synchronous run, at
//! the batch price, under the same cache keys; `kill -9` once the job exists
//! and a rerun creates no second job and loses nothing; an expired job's
//! answered lines are recorded once and the rest finish (in a new job, on a
//! rerun after another `kill -9`, or synchronously); per-line errors and a
//! failed job give the failure records a synchronous run gives.

use eaiw::llm::mock_server::{Behavior, MockServer};
use serde_json::Value;
use std::path::PathBuf;

use std::time::Duration;

mod cli_common;

use cli_common::{Work, kill9, official};

/// A working directory with an `eaiw.toml` naming the mock server three
/// ways: `sync`, `bulk` (batch mode, jobs of at most 100 lines) and
/// `bulk_sync` (batch mode, re-queued lines sent synchronously); its own
/// sessions dir and response cache.
fn work_for(server: &MockServer) -> Work {
    let common = format!(
        "base_url = \"{}\"\nmodel = \"mock-model\"\nconcurrency = 16\nmax_retries = 3\nretry_base_ms = 5\nretry_max_secs = 1\ntimeout_secs = 20\ntemperature = 0.0\nprice_input = 2.0\nprice_output = 8.0\n",
        server.base_url()
    );
    Work::with_config(&format!(
        "[providers.sync]\n{common}\n[providers.bulk]\n{common}mode = \"batch\"\nbatch_poll_secs = 0.05\nbatch_max_requests = 100\n\n[providers.bulk_sync]\n{common}mode = \"batch\"\nbatch_poll_secs = 0.05\nbatch_requeue = \"sync\"\n"
    ))
}

/// What these tests read of a working directory.
trait BatchWork {
    fn session_file(&self, session: &str, file: &str) -> PathBuf;
    fn outputs_text(&self, out: &str) -> String;
    fn metrics(&self, out: &str) -> Value;
    fn records(&self, session: &str) -> Vec<(String, Result<String, String>)>;
    fn ledger(&self, session: &str) -> Value;
    fn created_jobs(&self, session: &str) -> usize;
}

impl BatchWork for Work {
    fn session_file(&self, session: &str, file: &str) -> PathBuf {
        self.path().join("sessions").join(session).join(file)
    }

    fn outputs_text(&self, out: &str) -> String {
        std::fs::read_to_string(
            self.path()
                .join(out)
                .join("virtualhome_goal_interpretation_outputs.json"),
        )
        .unwrap()
    }

    fn metrics(&self, out: &str) -> Value {
        serde_json::from_str(
            &std::fs::read_to_string(
                self.path()
                    .join(out)
                    .join("virtualhome_goal_interpretation_metrics.json"),
            )
            .unwrap(),
        )
        .unwrap()
    }

    /// The records of a session: identifier, reply text or error.
    fn records(&self, session: &str) -> Vec<(String, Result<String, String>)> {
        std::fs::read_to_string(self.session_file(session, "records.jsonl"))
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str::<Value>(l).ok())
            .map(|v| {
                let id = v["identifier"].as_str().unwrap().to_string();
                let r = match v["reply"]["text"].as_str() {
                    Some(t) => Ok(t.to_string()),
                    None => Err(v["error"].as_str().unwrap_or("").to_string()),
                };
                (id, r)
            })
            .collect()
    }

    fn ledger(&self, session: &str) -> Value {
        std::fs::read_to_string(self.session_file(session, "batch_jobs.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(Value::Null)
    }

    /// Jobs of the session's ledger whose creation the provider confirmed.
    fn created_jobs(&self, session: &str) -> usize {
        self.ledger(session)["jobs"].as_array().map_or(0, |j| {
            j.iter().filter(|j| j["batch_id"].is_string()).count()
        })
    }
}

fn ids(n: usize) -> String {
    cli_common::dev_ids(cli_common::VH_GOAL, n)
}

/// `eaiw batch` of VirtualHome goal interpretation, template `official`;
/// `ids` empty means all 342 instances.
fn batch<'a>(provider: &'a str, ids: &'a str, out: &'a str, session: &'a str) -> Vec<&'a str> {
    let mut a = official("batch", provider, &["--out", out, "--session", session]);
    if !ids.is_empty() {
        a.extend(["--ids", ids]);
    }
    a
}

fn chat_requests(server: &MockServer) -> usize {
    server
        .recorded()
        .iter()
        .filter(|r| r.path == "/v1/chat/completions")
        .count()
}

/// [`cli_common::wait_for`] for at most 120 s.
fn wait_for(what: &str, done: impl FnMut() -> bool) {
    cli_common::wait_for(what, 120, done);
}

/// Each identifier's records with a reply: all ones means none is duplicated.
fn replies_per_id(records: &[(String, Result<String, String>)]) -> Vec<usize> {
    let mut counts = std::collections::BTreeMap::new();
    for (id, r) in records {
        if r.is_ok() {
            *counts.entry(id.clone()).or_insert(0) += 1;
        }
    }
    counts.into_values().collect()
}

#[test]
fn all_342_instances_through_batch_jobs_give_the_synchronous_outputs_file() {
    let server = MockServer::start();
    let work = work_for(&server);
    work.ok(&[
        batch("sync", "", "out-sync", "s").as_slice(),
        &["--no-cache"],
    ]
    .concat());
    let sync_chat = chat_requests(&server);
    assert_eq!(sync_chat, 342);

    let said = work.ok(&[
        batch("bulk", "", "out-batch", "b").as_slice(),
        &["--no-cache"],
    ]
    .concat());
    assert!(said.contains("at the batch price"), "{said}");
    assert_eq!(chat_requests(&server), sync_chat, "no synchronous call");
    let c = server.batch_counters();
    assert_eq!(
        c.lines_per_job,
        [100, 100, 100, 42],
        "split by batch_max_requests"
    );
    assert_eq!((c.uploads, c.jobs_created), (4, 4));
    assert_eq!(
        work.outputs_text("out-batch"),
        work.outputs_text("out-sync"),
        "byte-identical outputs files"
    );
    let (ms, mb) = (work.metrics("out-sync"), work.metrics("out-batch"));
    assert_eq!(ms["summary"], mb["summary"], "the same scores");
    let (cs, cb) = (
        ms["usage"]["cost_usd"].as_f64().unwrap(),
        mb["usage"]["cost_usd"].as_f64().unwrap(),
    );
    assert!(
        cs > 0.0 && (cb * 2.0 - cs).abs() < 1e-9,
        "batch price: {cb} vs {cs}"
    );
    assert_eq!(work.created_jobs("b"), 4);

    // Same cache keys: what a batch run cached answers a synchronous run.
    let ids = ids(20);
    work.ok(&batch("bulk", &ids, "out-cached-batch", "cb"));
    assert_eq!(server.batch_counters().jobs_created, 5);
    let before = chat_requests(&server);
    work.ok(&batch("sync", &ids, "out-cached-sync", "cs"));
    assert_eq!(chat_requests(&server), before, "all 20 from the cache");
    assert!(
        work.records("cs").len() == 20,
        "{:?}",
        work.records("cs").len()
    );
    let show = work.ok(&["sessions", "show", "cb"]);
    assert!(
        show.contains("batch jobs: 1 (0 pending") && show.contains("completed"),
        "{show}"
    );
}

#[test]
fn kill_9_after_the_job_exists_then_a_rerun_creates_no_second_job_and_loses_nothing() {
    let n = 30;
    let ids = ids(n);
    let server = MockServer::start();
    server.set_batch_delay(Duration::from_secs(3));
    let work = work_for(&server);
    let args = [batch("bulk", &ids, "out", "k").as_slice(), &["--no-cache"]].concat();
    let mut child = work.spawn(&args);
    wait_for("the job id in the ledger", || work.created_jobs("k") == 1);
    kill9(&mut child);
    assert_eq!(server.batch_counters().jobs_created, 1);
    assert!(work.records("k").is_empty(), "killed before the job ended");
    let show = work.ok(&["sessions", "show", "k"]);
    assert!(
        show.contains("batch jobs: 1 (1 pending") && show.contains("[pending]"),
        "{show}"
    );

    work.ok(&args);
    let c = server.batch_counters();
    assert_eq!((c.uploads, c.jobs_created), (1, 1), "no second job");
    assert_eq!(chat_requests(&server), 0);
    let records = work.records("k");
    assert_eq!(replies_per_id(&records), vec![1; n], "each once");
    assert_eq!(
        work.outputs_text("out").matches("\"identifier\"").count(),
        n
    );
}

#[test]
fn cancelled_jobs_end_with_their_lines_asked_again_on_rerun() {
    let n = 12;
    let ids = ids(n);
    let server = MockServer::start();
    server.set_batch_delay(Duration::from_secs(30));
    let work = work_for(&server);
    let args = [batch("bulk", &ids, "out", "c").as_slice(), &["--no-cache"]].concat();
    let mut child = work.spawn(&args);
    wait_for("the job id in the ledger", || work.created_jobs("c") == 1);
    kill9(&mut child); // the session lock's holder is gone
    let said = work.ok(&["sessions", "cancel-jobs", "c"]);
    assert!(
        said.contains(": cancelling") && said.contains("1 job(s)"),
        "{said}"
    );
    assert_eq!(server.batch_counters().cancels, 1);
    server.set_batch_delay(Duration::ZERO);
    work.ok(&args);
    let c = server.batch_counters();
    assert_eq!(
        c.lines_per_job,
        [12, 12],
        "the cancelled lines in a new job"
    );
    assert_eq!(replies_per_id(&work.records("c")), vec![1; n]);
    assert!(
        work.ok(&["sessions", "show", "c"]).contains("cancelled"),
        "the ledger keeps the cancelled job"
    );
}

#[test]
fn an_expired_job_records_its_answered_lines_once_and_the_rest_finish_on_rerun() {
    let n = 20;
    let ids = ids(n);
    let server = MockServer::start();
    server.set_batch_delay(Duration::from_millis(300));
    server.expire_next_batch(8);
    let work = work_for(&server);
    let args = [batch("bulk", &ids, "out", "e").as_slice(), &["--no-cache"]].concat();
    let mut child = work.spawn(&args);
    wait_for("the first job", || {
        server.batch_counters().jobs_created == 1
    });
    // The job that takes the re-queued lines runs long enough to be killed.
    server.set_batch_delay(Duration::from_secs(3));
    wait_for("the re-queue job and the 8 answered lines", || {
        work.created_jobs("e") == 2 && replies_per_id(&work.records("e")).len() == 8
    });
    kill9(&mut child);
    let records = work.records("e");
    assert_eq!(replies_per_id(&records), vec![1; 8], "the 8 answered lines");
    assert_eq!(server.batch_counters().lines_per_job, [20, 12]);

    work.ok(&args);
    assert_eq!(
        server.batch_counters().lines_per_job,
        [20, 12],
        "the rerun polls the re-queue job"
    );
    assert_eq!(replies_per_id(&work.records("e")), vec![1; n]);
    assert_eq!(chat_requests(&server), 0);

    // Re-queued synchronously by choice: the 5 unanswered lines go to the chat endpoint.
    let ids = self::ids(10);
    server.set_batch_delay(Duration::ZERO);
    server.expire_next_batch(5);
    work.ok(&[
        batch("bulk_sync", &ids, "out-s", "es").as_slice(),
        &["--no-cache"],
    ]
    .concat());
    assert_eq!(chat_requests(&server), 5);
    assert_eq!(server.batch_counters().jobs_created, 3);
    assert_eq!(replies_per_id(&work.records("es")), vec![1; 10]);
}

#[test]
fn per_line_errors_and_a_failed_job_give_the_failure_records_of_a_synchronous_run() {
    let n = 6;
    let ids = ids(n);
    let server = MockServer::start();
    let work = work_for(&server);
    // A line of the first instance's prompt that no other prompt has.
    work.ok(&[
        batch("sync", &ids, "out-probe", "probe").as_slice(),
        &["--no-cache"],
    ]
    .concat());
    let probe = work.records("probe");
    let prompts: Vec<String> = probe.iter().map(|(_, r)| r.clone().unwrap()).collect();
    let needle = prompts[0]
        .lines()
        .find(|l| l.len() > 20 && prompts[1..].iter().all(|p| !p.contains(l)))
        .expect("a line only the first prompt has")
        .to_string();
    server.when_prompt_contains(&needle, Behavior::status(400));

    let sync = work
        .cmd(
            &[
                batch("sync", &ids, "out-s", "s").as_slice(),
                &["--no-cache"],
            ]
            .concat(),
        )
        .output()
        .unwrap();
    assert_eq!(sync.status.code(), Some(3), "one instance without a reply");
    // The same provider through its batch API (`--provider-batch`).
    let batch_run = work
        .cmd(
            &[
                batch("sync", &ids, "out-b", "b").as_slice(),
                &["--no-cache", "--provider-batch"],
            ]
            .concat(),
        )
        .output()
        .unwrap();
    assert_eq!(
        batch_run.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&batch_run.stderr)
    );
    let errors = |s: &str| -> Vec<(String, String)> {
        work.records(s)
            .into_iter()
            .filter_map(|(id, r)| r.err().map(|e| (id, e)))
            .collect()
    };
    let (es, eb) = (errors("s"), errors("b"));
    assert_eq!(es.len(), 1);
    assert!(
        es[0].1.contains("HTTP 400") && es[0].1.contains("mock error 400"),
        "{es:?}"
    );
    assert_eq!(es, eb, "the same failure record");
    assert_eq!(server.batch_counters().jobs_created, 1);

    // A job the provider fails: every line fails naming the job; a rerun
    // asks again in a new job.
    // (Three instances the 400 rule leaves alone.)
    let ids = ids
        .split(',')
        .filter(|id| *id != probe[0].0)
        .take(3)
        .collect::<Vec<_>>()
        .join(",");
    server.fail_next_batch("model not found");
    let failed = work
        .cmd(
            &[
                batch("bulk", &ids, "out-f", "f").as_slice(),
                &["--no-cache"],
            ]
            .concat(),
        )
        .output()
        .unwrap();
    assert_eq!(failed.status.code(), Some(3));
    let ef = errors("f");
    assert_eq!(ef.len(), 3);
    assert!(
        ef.iter()
            .all(|(_, e)| e
                .contains("the provider failed the job: invalid_request: model not found")),
        "{ef:?}"
    );
    let jobs = server.batch_counters().jobs_created;
    work.ok(&[
        batch("bulk", &ids, "out-f", "f").as_slice(),
        &["--no-cache"],
    ]
    .concat());
    assert_eq!(server.batch_counters().jobs_created, jobs + 1);
    assert_eq!(replies_per_id(&work.records("f")), vec![1; 3]);
}

#[test]
fn a_job_whose_creation_reply_was_lost_is_found_by_its_input_file_not_created_again() {
    use eaiw::llm::batch_api::{BatchApiRun, Ledger, Mode};
    use eaiw::llm::{CacheMode, ChatRequest, ProviderConfig};
    use std::sync::Arc;
    let server = MockServer::start();
    let mut config = ProviderConfig::ad_hoc(server.base_url(), "mock-model", None);
    config.mode = Mode::Batch;
    config.batch.poll = Duration::from_millis(20);
    let rt = tokio::runtime::Runtime::new().unwrap();
    let requests: Vec<ChatRequest> = (0..5)
        .map(|i| ChatRequest::user(format!("prompt {i}")).with_key(format!("id{i}")))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let file = Ledger::path(dir.path());
    let run = |requests: Vec<ChatRequest>| {
        let api =
            Arc::new(BatchApiRun::new(config.clone(), None, CacheMode::Off, file.clone()).unwrap());
        rt.block_on(api.run(requests, tokio_util::sync::CancellationToken::new(), None))
    };
    assert_eq!(run(requests.clone()).usage.succeeded, 5);
    // As if the process died between the creation and recording its id,
    // before any reply was saved.
    let mut ledger = Ledger::load(&file).unwrap();
    ledger.jobs[0].batch_id = None;
    ledger.save(&file).unwrap();
    let again = run(requests);
    assert_eq!(again.usage.succeeded, 5, "collected from the job found");
    let c = server.batch_counters();
    assert_eq!((c.jobs_created, c.lists), (1, 1), "looked up, not created");
    assert_eq!(
        Ledger::load(&file).unwrap().jobs[0].batch_id.as_deref(),
        Some("batch_mock2")
    );
}
