//! The soak: the real `eaiw batch` through a loopback server that fails at
//! random (5 % 500, 5 % 429 + `Retry-After`, 2 % hangs past the time-out,
//! 1 % truncated bodies, 1 % dropped connections), each run killed with
//! SIGKILL at seeded random moments and restarted until it finishes.
//! Checked after every run: each instance has exactly one record with a
//! reply, the outputs file equals a clean run's (the echo of each prompt, in
//! the prompts' order), no request after a restart asks again for an
//! instance already recorded, the API key is in no file and no output, and
//! the peak RSS of every process stays flat from round to round.
//!
//! The default suite runs one bounded round (VirtualHome goal
//! interpretation); `EAIW_SOAK_REQUESTS=10000 cargo test --test soak --
//! --ignored --nocapture` runs rounds over six pairs until that many
//! requests were served and prints the figures the README quotes.
//! `EAIW_SOAK_BIN=target/release/eaiw` soaks that binary instead of the
//! test build's (a debug build spends minutes rendering prompts per restart).

mod cli_common;
mod common;

use cli_common::on;
use common::Rng;

use eaiw::llm::mock_chaos::Chaos;
use eaiw::llm::mock_server::MockServer;
use serde_json::Value;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const KEY_VAR: &str = "EAIW_SOAK_KEY";
const KEY: &str = "sk-soak-7f3a9c21e4b84d0f";

const PAIRS: [(&str, &str); 6] = [
    ("virtualhome", "goal_interpretation"),
    ("virtualhome", "action_sequencing"),
    ("virtualhome", "subgoal_decomposition"),
    ("behavior", "goal_interpretation"),
    ("behavior", "action_sequencing"),
    ("behavior", "subgoal_decomposition"),
];

/// One soak: a working directory, the chaotic server, and the tallies.
struct Soak {
    dir: tempfile::TempDir,
    server: MockServer,
    /// Draws for kill moments and chaos seeds.
    rng: Rng,
    /// Each pair's expected outputs: (identifier, echo of its prompt), in order.
    expected: HashMap<(String, String), Vec<(String, String)>>,
    /// Everything the processes printed (searched for the key at the end).
    printed: Vec<u8>,
    kills: usize,
    runs: usize,
    /// Peak RSS in KiB per (round, pair).
    peaks: BTreeMap<(usize, String), u64>,
}

impl Soak {
    fn new(seed: u64) -> Soak {
        let server = MockServer::start();
        server.set_latency(Duration::from_millis(2));
        server.set_chaos(Chaos {
            seed,
            server_error: 0.05,
            rate_limited: 0.05,
            retry_after_secs: 1,
            hang: 0.02,
            truncated: 0.01,
            dropped: 0.01,
        });
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("eaiw.toml"),
            format!(
                "[providers.soak]\nbase_url = \"{}\"\nmodel = \"soak-model\"\napi_key_env = \"{KEY_VAR}\"\nconcurrency = 16\nmax_retries = 8\nretry_base_ms = 20\nretry_max_secs = 2\ntimeout_secs = 2\ntemperature = 0.0\n",
                server.base_url()
            ),
        )
        .unwrap();
        Soak {
            dir,
            server,
            rng: Rng(seed),
            expected: HashMap::new(),
            printed: Vec::new(),
            kills: 0,
            runs: 0,
            peaks: BTreeMap::new(),
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn cmd(&self, round: usize, args: &[&str]) -> Command {
        let bin = std::env::var_os("EAIW_SOAK_BIN")
            .map(|p| std::fs::canonicalize(&p).expect("EAIW_SOAK_BIN names a file"))
            .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_eaiw")));
        let mut c = Command::new(bin);
        c.args(args)
            .current_dir(self.path())
            .env("EAIW_SESSIONS", self.path().join("sessions"))
            // A cache per round, so every round asks the server anew.
            .env(
                "EAIW_LLM_CACHE",
                self.path().join(format!("cache-{round}.sqlite3")),
            )
            .env(KEY_VAR, KEY)
            .stdin(Stdio::null());
        c
    }

    /// The official prompts of a pair, echoed: what a clean run writes.
    fn expected(&mut self, env: &str, task: &str) -> Vec<(String, String)> {
        let key = (env.to_string(), task.to_string());
        if let Some(e) = self.expected.get(&key) {
            return e.clone();
        }
        let file = self.path().join(format!("{env}_{task}_prompts.json"));
        cli_common::succeed(&mut self.cmd(
            0,
            &on(
                &["prompts"],
                env,
                task,
                &["--template", "official", "--out", file.to_str().unwrap()],
            ),
        ));
        let v: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let e: Vec<(String, String)> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                (
                    p["identifier"].as_str().unwrap().to_string(),
                    format!("echo: {}", p["llm_prompt"].as_str().unwrap()),
                )
            })
            .collect();
        self.expected.insert(key, e.clone());
        e
    }

    /// Runs one pair to the end through `kills` SIGKILLs, then checks it.
    fn pair_run(&mut self, round: usize, env: &str, task: &str, kills: usize) {
        let expected = self.expected(env, task);
        let session = format!("soak-{round}-{env}-{task}");
        let out_dir = format!("out-{round}");
        let args = on(
            &["batch"],
            env,
            task,
            &[
                "--template",
                "official",
                "--provider",
                "soak",
                "--out",
                &out_dir,
                "--session",
                &session,
            ],
        );
        let records = self
            .path()
            .join("sessions")
            .join(&session)
            .join("records.jsonl");
        let label = format!("{env}_{task}");
        let mut finished = false;
        let mut attempt = 0;
        while !finished {
            assert!(
                attempt < kills + 6,
                "{label}: no finish after {attempt} runs"
            );
            let recorded = recorded_echoes(&records);
            let seen = self.server.recorded().len();
            let kill_at = (attempt < kills).then(|| self.rng.millis(200, 4_000));
            let (status, peak) = self.spawn(round, &args, kill_at);
            self.runs += 1;
            let entry = self.peaks.entry((round, label.clone())).or_default();
            *entry = (*entry).max(peak);
            cli_common::settle(&self.server);
            let again: Vec<String> = self.server.recorded()[seen..]
                .iter()
                .filter_map(|r| last_message(&r.json()))
                .filter(|p| recorded.contains(&format!("echo: {p}")))
                .collect();
            assert!(
                again.is_empty(),
                "{label}: a restart asked again for {} recorded instance(s)",
                again.len()
            );
            match status {
                None => self.kills += 1,
                Some(0) => finished = true,
                // Exit 3: some instance failed after its retries; a rerun asks for it.
                Some(3) => {}
                Some(code) => panic!(
                    "{label}: batch exited {code}:\n{}",
                    String::from_utf8_lossy(&self.printed)
                ),
            }
            attempt += 1;
        }
        let per_instance = replies_per_instance(&records);
        for (id, _) in &expected {
            assert_eq!(
                per_instance.get(id).copied().unwrap_or(0),
                1,
                "{label}: {id} must have exactly one record with a reply"
            );
        }
        assert_eq!(
            per_instance.len(),
            expected.len(),
            "{label}: records for unknown instances"
        );
        let written = outputs(
            &self
                .path()
                .join(&out_dir)
                .join(format!("{label}_outputs.json")),
        );
        assert_eq!(written.len(), expected.len(), "{label}: outputs count");
        assert!(
            written == expected,
            "{label}: the outputs differ from a clean run's"
        );
    }

    /// Runs the binary, killing it at `kill_at`; its exit code (None: killed)
    /// and peak RSS in KiB.
    fn spawn(
        &mut self,
        round: usize,
        args: &[&str],
        kill_at: Option<Duration>,
    ) -> (Option<i32>, u64) {
        let log = self.path().join("last-run.log");
        let file = std::fs::File::create(&log).unwrap();
        let mut child = self
            .cmd(round, args)
            .stdout(file.try_clone().unwrap())
            .stderr(file)
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        let mut peak = 0;
        let status = loop {
            peak = peak.max(vm_hwm_kib(child.id()).unwrap_or(0));
            if let Some(s) = child.try_wait().unwrap() {
                break s.code();
            }
            if kill_at.is_some_and(|k| t0.elapsed() >= k) {
                child.kill().unwrap();
                child.wait().unwrap();
                break None;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(900),
                "batch ran past 15 minutes"
            );
            std::thread::sleep(Duration::from_millis(25));
        };
        self.printed.extend(std::fs::read(&log).unwrap());
        (status, peak)
    }

    /// No file under the working directory and nothing printed holds the key.
    fn assert_key_nowhere(&self) {
        assert!(
            self.server
                .recorded()
                .iter()
                .any(|r| r.header("authorization") == Some(&format!("Bearer {KEY}"))),
            "the key was sent to the server"
        );
        let printed = String::from_utf8_lossy(&self.printed);
        assert!(!printed.contains(KEY), "the key was printed");
        let files = cli_common::assert_no_file_holds(self.path(), KEY);
        assert!(files >= 6, "searched only {files} files");
    }

    fn report(&self, started: Instant) {
        let f = self.server.fault_counts();
        println!(
            "soak: {} requests, {} batch processes, {} SIGKILLs, {:.0} s",
            self.server.requests(),
            self.runs,
            self.kills,
            started.elapsed().as_secs_f64()
        );
        println!(
            "faults: {} echo, {} 500, {} 429, {} hang, {} truncated, {} dropped",
            f.echo, f.server_error, f.rate_limited, f.hang, f.truncated, f.dropped
        );
        for ((round, pair), kib) in &self.peaks {
            println!(
                "peak RSS round {round} {pair}: {:.1} MB",
                *kib as f64 / 1024.0
            );
        }
    }

    /// Peak RSS must not grow from the first round to the last, per pair.
    fn assert_flat_memory(&self) {
        let last = self.peaks.keys().map(|(r, _)| *r).max().unwrap_or(0);
        for ((_, pair), first) in self.peaks.iter().filter(|((r, _), _)| *r == 0) {
            if let Some(end) = self.peaks.get(&(last, pair.clone())) {
                assert!(
                    *end as f64 <= *first as f64 * 1.25 + 4096.0,
                    "{pair}: peak RSS grew from {first} KiB to {end} KiB"
                );
            }
        }
    }
}

fn last_message(body: &Value) -> Option<String> {
    body.pointer("/messages")?
        .as_array()?
        .last()?
        .get("content")?
        .as_str()
        .map(str::to_string)
}

fn record_lines(file: &Path) -> Vec<Value> {
    std::fs::read_to_string(file)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .collect()
}

/// The reply texts already recorded.
fn recorded_echoes(file: &Path) -> HashSet<String> {
    record_lines(file)
        .iter()
        .filter_map(|v| v["reply"]["text"].as_str().map(str::to_string))
        .collect()
}

fn replies_per_instance(file: &Path) -> HashMap<String, usize> {
    let mut n = HashMap::new();
    for v in record_lines(file) {
        if !v["reply"].is_null() {
            *n.entry(v["output_id"].as_str().unwrap().to_string())
                .or_default() += 1;
        }
    }
    n
}

fn outputs(file: &PathBuf) -> Vec<(String, String)> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["identifier"].as_str().unwrap().to_string(),
                e["llm_output"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

fn vm_hwm_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn batch_through_random_faults_and_sigkills_records_each_instance_once() {
    let started = Instant::now();
    let mut soak = Soak::new(11);
    soak.pair_run(0, "virtualhome", "goal_interpretation", 3);
    soak.assert_key_nowhere();
    soak.report(started);
    assert!(soak.kills >= 1, "no run was killed");
}

#[test]
#[ignore = "long: EAIW_SOAK_REQUESTS=10000 cargo test --test soak -- --ignored --nocapture"]
fn soak_ten_thousand_requests() {
    let target: usize = std::env::var("EAIW_SOAK_REQUESTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000);
    let started = Instant::now();
    let mut soak = Soak::new(2026);
    let mut round = 0;
    while soak.server.requests() < target {
        for (env, task) in PAIRS {
            soak.pair_run(round, env, task, 3);
        }
        round += 1;
    }
    soak.assert_key_nowhere();
    soak.report(started);
    soak.assert_flat_memory();
}
