//! The real `eaiw` binary against the loopback server: `batch` killed with
//! SIGKILL mid-run and restarted finishes without redoing or losing a
//! completed instance and gives the same outputs file as an uninterrupted
//! run; a batch through injected faults (500s, 429 + Retry-After, truncated
//! and malformed bodies) writes a file the official evaluator accepts; then
//! `eval --session` import, `sessions list/show/compare`, flags and `export`
//! → `batch --config`.

use eaiw::llm::mock_server::{Behavior, MockServer};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

mod cli_common;
mod common;

use cli_common::{
    Work, assert_ok, dev_ids, entries, kill9, official, records_with_reply, settle, vh_goal,
    wait_for,
};

fn ids(n: usize) -> String {
    dev_ids(cli_common::VH_GOAL, n)
}

/// The entries of an outputs file.
fn outputs(file: &Path) -> Vec<(String, String)> {
    entries(file, "llm_output")
}

fn batch_args<'a>(ids: &'a str, out: &'a str, session: &'a str) -> Vec<&'a str> {
    official(
        "batch",
        "mock",
        &[
            "--no-cache",
            "--ids",
            ids,
            "--out",
            out,
            "--session",
            session,
        ],
    )
}

#[test]
fn batch_killed_with_sigkill_resumes_without_redoing_losing_or_duplicating() {
    let n = 24;
    let ids = ids(n);
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(200));
    let work = Work::retrying(&server, 2, 6);
    let records = work.path().join("sessions/cut/records.jsonl");

    let mut child = work.spawn(&batch_args(&ids, "out-cut", "cut"));
    wait_for("the batch's progress", 120, || {
        records_with_reply(&records) >= 6
    });
    kill9(&mut child);
    let done = records_with_reply(&records);
    assert!(done < n, "killed mid-run: {done} of {n}");
    // Let the server take in whatever the killed process had already sent.
    settle(&server);

    let before = server.requests();
    work.ok(&batch_args(&ids, "out-cut", "cut"));
    assert_eq!(
        server.requests() - before,
        n - done,
        "the restart asks only for the instances without a reply"
    );
    let cut = outputs(
        &work
            .path()
            .join("out-cut/virtualhome_goal_interpretation_outputs.json"),
    );
    assert_eq!(cut.len(), n);

    work.ok(&batch_args(&ids, "out-full", "full"));
    let full = outputs(
        &work
            .path()
            .join("out-full/virtualhome_goal_interpretation_outputs.json"),
    );
    assert_eq!(cut, full, "same file as an uninterrupted run");
    let mut unique: Vec<_> = cut.iter().map(|(id, _)| id.clone()).collect();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), n, "no duplicates");
    // Package-form identifiers, as the official evaluator expects.
    assert!(!cut[0].0.starts_with("scene_1_"), "{}", cut[0].0);

    let s = work.json(&["sessions", "show", "cut", "--json"]);
    assert_eq!(s["instances"].as_array().unwrap().len(), n);
    assert_eq!(s["meta"]["status"], "finished");
}

#[test]
fn batch_through_faults_writes_a_file_the_official_evaluator_accepts_then_sessions_work() {
    let n = 8;
    let ids = ids(n);
    let server = MockServer::start();
    for b in [
        Behavior::status(500),
        Behavior::rate_limited("0"),
        Behavior::Truncated,
        Behavior::Malformed,
        Behavior::status(503),
    ] {
        server.push(b);
    }
    let work = Work::retrying(&server, 3, 6);
    // A malformed 200 body is not retried (llm's policy): that instance ends
    // without a reply, the batch says so and exits 3; rerunning retries it alone.
    let out = work
        .cmd(&batch_args(&ids, "out", "faults"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains(&format!("incomplete: 1 of {n} instance(s) have no reply")),
        "{stderr}"
    );
    assert!(stderr.contains("run the same command again"), "{stderr}");
    assert!(stderr.contains("retrying"), "{stderr}");
    let before = server.requests();
    work.ok(&batch_args(&ids, "out", "faults"));
    assert_eq!(server.requests() - before, 1);
    let file = work
        .path()
        .join("out/virtualhome_goal_interpretation_outputs.json");
    let entries = entries(&file, "llm_output");
    assert_eq!(entries.len(), n);
    assert!(entries.iter().all(|(_, o)| o.starts_with("echo: ")));
    let metrics: Value = serde_json::from_str(
        &std::fs::read_to_string(
            work.path()
                .join("out/virtualhome_goal_interpretation_metrics.json"),
        )
        .unwrap(),
    )
    .unwrap();
    assert!(
        metrics["summary"]["metrics"]["all_f1"].is_number(),
        "{metrics}"
    );

    if let Some(eai) = common::require_eai_eval() {
        let r = work.path().join("R/virtualhome/goal_interpretation");
        std::fs::create_dir_all(&r).unwrap();
        std::fs::copy(&file, r.join("mock-model_outputs.json")).unwrap();
        let o = Command::new(&eai)
            .args([
                "--dataset",
                "virtualhome",
                "--eval-type",
                "goal_interpretation",
            ])
            .args(["--mode", "evaluate_results", "--llm-response-path"])
            .arg(work.path().join("R"))
            .arg("--output-dir")
            .arg(work.path().join("O"))
            .current_dir(work.path())
            .output()
            .unwrap();
        let log =
            String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "eai-eval refused the file:\n{log}");
        assert!(!log.contains("Traceback"), "{log}");
        let official: Value = serde_json::from_str(
            &std::fs::read_to_string(work.path().join(
                "O/virtualhome/evaluate_results/goal_interpretation/mock-model/summary.json",
            ))
            .unwrap(),
        )
        .unwrap();
        let ours = &metrics["summary"]["metrics"];
        for (k, v) in official.as_object().unwrap() {
            assert!(
                (v.as_f64().unwrap() - ours[k].as_f64().unwrap()).abs() < 1e-9,
                "{k}: official {v}, ours {}",
                ours[k]
            );
        }
    }

    // Import the same file as a session and compare it with the batch's.
    let report = work.json(&vh_goal(
        &["eval"],
        &[
            "--outputs",
            file.to_str().unwrap(),
            "--json",
            "--session",
            "imported",
        ],
    ));
    assert_eq!(report["scored"], n);
    let c = work.json(&["sessions", "compare", "faults", "imported", "--json"]);
    assert_eq!(c["paired"], n);
    assert_eq!(c["fixed"].as_array().unwrap().len(), 0);
    assert_eq!(c["mcnemar"]["p_value"], 1.0);
    let list = work.json(&["sessions", "list", "--json"]);
    assert_eq!(list.as_array().unwrap().len(), 2);

    // Flag one instance for exclusion: every summary says so.
    let first = ids.split(',').next().unwrap();
    work.ok(&[
        "sessions",
        "flag",
        first,
        "--env",
        "virtualhome",
        "--task",
        "goal_interpretation",
        "--note",
        "gold goal names the wrong object",
        "--exclude",
    ]);
    let table = work.json(&vh_goal(
        &["sessions", "list"],
        &["--sort", "all_f1", "--json"],
    ));
    for row in table["rows"].as_array().unwrap() {
        assert_eq!(row["excluded"], 1, "{row}");
    }
    let shown = work.ok(&["sessions", "show", "faults"]);
    assert!(shown.contains("excluding 1 flagged"), "{shown}");
    assert!(
        shown.contains("gold goal names the wrong object"),
        "{shown}"
    );
    let c = work.json(&["sessions", "compare", "faults", "imported", "--json"]);
    assert_eq!(c["paired"], n - 1);
    assert_eq!(c["excluded"].as_array().unwrap().len(), 1);

    // Export → batch --config reproduces the run from the pinned config.
    work.ok(&[
        "export",
        "faults",
        "--out",
        "run.toml",
        "--batch-out",
        "again",
    ]);
    let text = std::fs::read_to_string(work.path().join("run.toml")).unwrap();
    assert!(
        text.contains("[[pair]]") && text.contains("mock-model"),
        "{text}"
    );
    // A second pair in the same config: one batch, two official outputs files.
    let bh = bh_ids(2);
    let extra = format!(
        "\n[[pair]]\nenv = \"behavior\"\ntask = \"goal_interpretation\"\ntemplate = \"official\"\nids = [{}]\n",
        bh.iter()
            .map(|i| format!("\"{i}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    std::fs::write(work.path().join("run.toml"), text + &extra).unwrap();
    work.ok(&["batch", "--config", "run.toml", "--no-cache"]);
    assert_eq!(
        outputs(
            &work
                .path()
                .join("again/virtualhome_goal_interpretation_outputs.json")
        ),
        entries
    );
    let bh_out = outputs(
        &work
            .path()
            .join("again/behavior_goal_interpretation_outputs.json"),
    );
    assert_eq!(
        bh_out.iter().map(|(id, _)| id.clone()).collect::<Vec<_>>(),
        bh
    );
    // `official` is pinned by name and package version: no template copy.
    let pinned = work.path().join("run.templates");
    assert!(!pinned.exists(), "official needs no pinned copy");
}

fn bh_ids(n: usize) -> Vec<String> {
    let data = eaiw::data::EaiData::fetch_and_open().unwrap();
    let set = data
        .pair(eaiw::data::Pair::new(
            eaiw::data::Env::Behavior,
            eaiw::data::Task::GoalInterpretation,
        ))
        .unwrap();
    set.iter().take(n).map(|i| i.id.to_string()).collect()
}

#[test]
fn run_saves_a_session_reruns_the_failed_and_never_writes_the_key() {
    let secret = "sk-test-SECRET-4242";
    let ids = ids(3);
    let server = MockServer::start();
    server.push(Behavior::status(400));
    let work = Work::retrying(&server, 1, 6);
    let toml = std::fs::read_to_string(work.path().join("eaiw.toml")).unwrap();
    std::fs::write(
        work.path().join("eaiw.toml"),
        toml + "api_key_env = \"EAIW_TEST_KEY\"\n",
    )
    .unwrap();
    let run = |extra: &[&str], code: i32| {
        let args = official("run", "mock", extra);
        let out = work
            .cmd(&args)
            .env("EAIW_TEST_KEY", secret)
            .output()
            .unwrap();
        let text = (
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        );
        assert_eq!(out.status.code(), Some(code), "{args:?}: {text:?}");
        text
    };
    // One instance without a reply: exit 3, naming why.
    let (stdout, stderr) = run(&["--ids", &ids, "--session", "r1"], 3);
    assert!(
        stderr.contains(
            "incomplete: 1 of 3 instance(s) have no reply (r1: 1 × provider `mock`: HTTP 400"
        ),
        "{stderr}"
    );
    assert!(stdout.contains("3 done (1 failed"), "{stdout}");
    assert!(stdout.contains("session: r1"), "{stdout}");
    assert!(
        stderr.contains("error") && stderr.contains("400"),
        "{stderr}"
    );
    assert_eq!(
        server.recorded()[0].header("authorization"),
        Some(format!("Bearer {secret}").as_str()),
        "the key was sent"
    );
    // Echo replies never succeed: all three are rerun, the cache answers the two that had replies.
    let (stdout, _) = run(&["--failed-from", "r1", "--session", "r2"], 0);
    assert!(stdout.contains("3 done (0 failed, 2 cached)"), "{stdout}");
    let s = work.json(&["sessions", "show", "r2", "--json"]);
    assert_eq!(s["instances"].as_array().unwrap().len(), 3);
    assert_eq!(s["meta"]["provider"]["api_key_env"], "EAIW_TEST_KEY");
    // Nothing written anywhere holds the key.
    let files = cli_common::assert_no_file_holds(work.path(), secret);
    assert!(
        files >= 5,
        "sessions, cache and config were checked ({files} files)"
    );

    // A library template: the session keeps its text and hash, export pins a
    // copy, and a batch refuses the copy once it changed.
    let tdir = work
        .path()
        .join("templates/virtualhome/goal_interpretation");
    std::fs::create_dir_all(&tdir).unwrap();
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("templates/virtualhome/goal_interpretation/relevance_rules.md");
    let text = std::fs::read_to_string(&src).unwrap();
    std::fs::write(tdir.join("relevance_rules.md"), &text).unwrap();
    let two = ids.split(',').take(2).collect::<Vec<_>>().join(",");
    let mut args = vh_goal(
        &["run"],
        &[
            "--template",
            "relevance_rules",
            "--provider",
            "mock",
            "--ids",
            &two,
            "--session",
            "lib",
        ],
    );
    let out = work
        .cmd(&args)
        .env("EAIW_TEST_KEY", secret)
        .output()
        .unwrap();
    assert_ok(&out, &args);
    let s = work.json(&["sessions", "show", "lib", "--json"]);
    assert_eq!(s["meta"]["template"]["text"], text.as_str());
    work.ok(&["export", "lib", "--out", "lib.toml"]);
    let pinned = work
        .path()
        .join("lib.templates/virtualhome/goal_interpretation/relevance_rules.md");
    assert_eq!(std::fs::read_to_string(&pinned).unwrap(), text);
    std::fs::write(&pinned, text.replace("symbolic AI", "cooking")).unwrap();
    args = vec!["batch", "--config", "lib.toml"];
    let out = work
        .cmd(&args)
        .env("EAIW_TEST_KEY", secret)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("relevance_rules.md") && stderr.contains("changed since export"),
        "{stderr}"
    );
}

/// A batch stopped by `signal` exits 128 + its number, says so, marks the
/// session cancelled and keeps what finished; the same command resumes it.
#[cfg(unix)]
fn a_signal_stops_a_batch_and_saves_what_finished(signal: i32, name: &str) {
    let n = 24;
    let ids = ids(n);
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(120));
    let work = Work::retrying(&server, 2, 6);
    let records = work.path().join("sessions/int/records.jsonl");
    let child = work
        .cmd(&batch_args(&ids, "out-int", "int"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("the batch's progress", 120, || {
        records_with_reply(&records) >= 4
    });
    // SAFETY: signalling our own child process by its id.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(128 + signal), "{stderr}");
    assert!(
        stderr.contains(&format!("interrupted by {name}")),
        "{stderr}"
    );
    assert!(!stderr.contains("after retries"), "{stderr}");
    let s = work.json(&["sessions", "show", "int", "--json"]);
    assert_eq!(s["meta"]["status"], "cancelled");
    let saved = outputs(
        &work
            .path()
            .join("out-int/virtualhome_goal_interpretation_outputs.json"),
    );
    assert_eq!(saved.len(), records_with_reply(&records));
    assert!(saved.len() < n);
    assert!(!work.path().join("sessions/int/lock").exists());
    work.ok(&batch_args(&ids, "out-int", "int"));
    assert_eq!(
        work.json(&["sessions", "show", "int", "--json"])["meta"]["status"],
        "finished"
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_a_batch_and_saves_what_finished() {
    a_signal_stops_a_batch_and_saves_what_finished(libc::SIGINT, "SIGINT");
}

#[cfg(unix)]
#[test]
fn sigterm_stops_a_batch_like_ctrl_c() {
    a_signal_stops_a_batch_and_saves_what_finished(libc::SIGTERM, "SIGTERM");
}

/// `eaiw.toml` providers that fail: a closed port, a key variable that is
/// not set, and the mock server with no retries (for time-outs).
fn failing_providers(work: &Work, server: &MockServer) {
    let mut text = std::fs::read_to_string(work.path().join("eaiw.toml")).unwrap();
    text.push_str(&format!(
        "[providers.dead]\nbase_url = \"http://127.0.0.1:1/v1\"\nmodel = \"m\"\nmax_retries = 0\n\
         [providers.keyed]\nbase_url = \"{url}\"\nmodel = \"mock-model\"\napi_key_env = \"EAIW_TEST_UNSET_KEY\"\n\
         [providers.once]\nbase_url = \"{url}\"\nmodel = \"mock-model\"\nmax_retries = 0\n",
        url = server.base_url()
    ));
    std::fs::write(work.path().join("eaiw.toml"), text).unwrap();
}

fn run_args<'a>(provider: &'a str, ids: &'a str, session: &'a str) -> Vec<&'a str> {
    official(
        "run",
        provider,
        &["--no-cache", "--ids", ids, "--session", session],
    )
}

#[test]
fn run_fails_loudly_when_nothing_answers_and_the_same_name_resumes() {
    let ids = ids(2);
    let server = MockServer::start();
    let work = Work::retrying(&server, 2, 6);
    failing_providers(&work, &server);

    // Every instance fails: exit 3, one line naming what happened; status failed.
    let out = work.cmd(&run_args("dead", &ids, "dead")).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("error: incomplete: 2 of 2 instance(s) have no reply (dead: 2 × "),
        "{stderr}"
    );
    assert!(last.contains("--session dead"), "{last}");
    assert_eq!(
        work.json(&["sessions", "show", "dead", "--json"])["meta"]["status"],
        "failed"
    );
    // The same name is resumed, not refused.
    let out = work.cmd(&run_args("dead", &ids, "dead")).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("resuming session dead (failed): 0 of 2"),
        "{text}"
    );

    // A failure at start (the key variable unset) leaves no session behind,
    // and the retry with the variable set runs under the same name.
    let out = work
        .cmd(&run_args("keyed", &ids, "keyed"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("EAIW_TEST_UNSET_KEY"), "{stderr}");
    assert!(!work.path().join("sessions/keyed").exists());
    let out = work
        .cmd(&run_args("keyed", &ids, "keyed"))
        .env("EAIW_TEST_UNSET_KEY", "k-test")
        .output()
        .unwrap();
    assert_ok(&out, &["run", "keyed"]);
    assert_eq!(
        work.json(&["sessions", "show", "keyed", "--json"])["meta"]["status"],
        "finished"
    );
    // A finished session is not run again under its name.
    let out = work
        .cmd(&run_args("keyed", &ids, "keyed"))
        .env("EAIW_TEST_UNSET_KEY", "k-test")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
}

#[test]
fn bad_base_urls_are_refused_before_any_request_and_timeout_bounds_an_attempt() {
    let ids = ids(1);
    let server = MockServer::start();
    let work = Work::retrying(&server, 1, 6);
    failing_providers(&work, &server);
    for (url, want) in [
        ("not a url", "is not a URL"),
        ("ftp://127.0.0.1/v1", "scheme `ftp`"),
    ] {
        let out = work
            .cmd(&vh_goal(
                &["run"],
                &[
                    "--template",
                    "official",
                    "--base-url",
                    url,
                    "--model",
                    "m",
                    "--ids",
                    &ids,
                ],
            ))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(want) && !stderr.contains("retrying"),
            "{stderr}"
        );
    }
    assert!(
        !work.path().join("sessions").exists(),
        "no session was made"
    );
    // --timeout: a server that never answers costs one short attempt.
    server.push(Behavior::Hang);
    let mut args = run_args("once", &ids, "hang");
    args.extend(["--timeout", "0.5"]);
    let out = work.cmd(&args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("no reply within 500ms"), "{stderr}");
    assert_eq!(server.requests(), 1, "one attempt (max_retries = 0)");
}

#[test]
fn a_second_batch_on_a_session_is_refused_naming_the_holder() {
    let n = 40;
    let ids = ids(n);
    let server = MockServer::start();
    // Slow enough that the first batch is still writing, however loaded the machine.
    server.set_latency(Duration::from_millis(2000));
    let work = Work::retrying(&server, 1, 6);
    let records = work.path().join("sessions/locked/records.jsonl");
    let mut first = work.spawn(&batch_args(&ids, "out", "locked"));
    wait_for("the batch's progress", 120, || {
        records_with_reply(&records) >= 2
    });
    let out = work
        .cmd(&batch_args(&ids, "out", "locked"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("is being written by pid {}", first.id())),
        "{stderr}"
    );
    let list = work.ok(&["sessions", "list"]);
    assert!(list.contains("\trunning\t"), "{list}");
    assert!(records_with_reply(&records) < n, "still running");
    kill9(&mut first); // the lock stays, its process is gone
    assert!(work.path().join("sessions/locked/lock").exists());
    let list = work.ok(&["sessions", "list"]);
    assert!(list.contains("\tinterrupted\t"), "{list}");
    settle(&server);
    server.set_latency(Duration::ZERO);
    let text = work.ok(&batch_args(&ids, "out", "locked"));
    assert!(
        text.contains("resuming session locked (interrupted)"),
        "{text}"
    );
    assert_eq!(
        outputs(
            &work
                .path()
                .join("out/virtualhome_goal_interpretation_outputs.json")
        )
        .len(),
        n
    );
}

#[test]
fn empty_records_are_warned_about_and_not_compared() {
    let ids = ids(2);
    let server = MockServer::start();
    let work = Work::retrying(&server, 2, 6);
    work.ok(&batch_args(&ids, "out-a", "a"));
    work.ok(&batch_args(&ids, "out-b", "b"));
    std::fs::write(work.path().join("sessions/b/records.jsonl"), "").unwrap();
    let text = work.ok(&["sessions", "show", "b"]);
    assert!(text.contains("holds no record"), "{text}");
    assert!(
        !text.contains("task_success_rate") && !text.contains("f1"),
        "{text}"
    );
    let out = work
        .cmd(&["sessions", "compare", "a", "b"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("no scored instance in common"), "{stderr}");
    // export into a directory that does not exist names that directory.
    let out = work
        .cmd(&["export", "a", "--out", "no/such/dir/a.toml"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("no/such/dir") && !stderr.contains(".tmp"),
        "{stderr}"
    );
}

#[test]
fn batch_config_narrows_to_ids_and_to_the_failures_of_a_session() {
    let server = MockServer::start();
    let work = Work::new(&server, 2);
    let four = ids(4);
    work.ok(&batch_args(&four, "out", "four"));
    work.ok(&["export", "four", "--out", "run.toml"]);
    let list: Vec<&str> = four.split(',').collect();
    let two = format!("{},{}", list[0], list[1]);

    let before = server.requests();
    let args = ["batch", "--config", "run.toml", "--no-cache", "--ids", &two];
    work.ok(&args);
    assert_eq!(server.requests() - before, 2, "only the two ids");
    let sessions: Vec<String> = std::fs::read_dir(work.path().join("sessions"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "four" && n != "flags")
        .collect();
    assert_eq!(sessions.len(), 1, "a narrowed run is a session of its own");

    let fifth = ids(5).rsplit(',').next().unwrap().to_string();
    let out = work
        .cmd(&["batch", "--config", "run.toml", "--ids", &fifth])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not among the ids"), "{err}");

    // Echoed prompts never succeed: the narrowed session's two fail again.
    let before = server.requests();
    let args = [
        "batch",
        "--config",
        "run.toml",
        "--no-cache",
        "--failed-from",
        &sessions[0],
    ];
    work.ok(&args);
    assert_eq!(
        server.requests() - before,
        2,
        "the failures of that session only"
    );
}
