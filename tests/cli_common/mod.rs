//! Driving the real `eaiw` binary against the loopback server: a working
//! directory with an `eaiw.toml` naming the server (provider `mock`), its
//! own sessions directory and response cache.
#![allow(dead_code)]

use eaiw::data::{EaiData, Pair};
use eaiw::llm::mock_server::MockServer;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub struct Work {
    dir: tempfile::TempDir,
}

impl Work {
    /// Provider `mock`: the server, `concurrency` in flight, 2 quick retries.
    pub fn new(server: &MockServer, concurrency: usize) -> Work {
        Work::retrying(server, concurrency, 2)
    }

    /// Provider `mock` with `max_retries` quick retries.
    pub fn retrying(server: &MockServer, concurrency: usize, max_retries: u32) -> Work {
        Work::with_config(&format!(
            "[providers.mock]\nbase_url = \"{}\"\nmodel = \"mock-model\"\nconcurrency = {concurrency}\nmax_retries = {max_retries}\nretry_base_ms = 5\nretry_max_secs = 1\ntimeout_secs = 20\ntemperature = 0.0\n",
            server.base_url()
        ))
    }

    /// A working directory whose `eaiw.toml` is `config`.
    pub fn with_config(config: &str) -> Work {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("eaiw.toml"), config).unwrap();
        Work { dir }
    }

    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    pub fn cmd(&self, args: &[&str]) -> Command {
        cmd_in(self.path(), args)
    }

    /// Runs `eaiw args`, which must succeed; its stdout.
    pub fn ok(&self, args: &[&str]) -> String {
        ok_in(self.path(), args)
    }

    /// Runs `eaiw args`, which must succeed; its stdout as JSON.
    pub fn json(&self, args: &[&str]) -> serde_json::Value {
        serde_json::from_str(&self.ok(args)).unwrap()
    }
}

/// `eaiw args` run in `dir`, with `dir`'s own sessions directory and
/// response cache.
pub fn cmd_in(dir: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_eaiw"));
    c.args(args)
        .current_dir(dir)
        .env("EAIW_SESSIONS", dir.join("sessions"))
        .env("EAIW_LLM_CACHE", dir.join("cache.sqlite3"))
        .stdin(Stdio::null());
    c
}

/// Runs `eaiw args` in `dir`, which must succeed; its stdout.
pub fn ok_in(dir: &Path, args: &[&str]) -> String {
    let out = cmd_in(dir, args).output().unwrap();
    assert_ok(&out, args);
    String::from_utf8(out.stdout).unwrap()
}

pub fn assert_ok(out: &Output, args: &[&str]) {
    assert!(
        out.status.success(),
        "eaiw {args:?} failed ({:?}):\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `[{"identifier", key}]` of a JSON file as pairs.
pub fn entries(file: &Path, key: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["identifier"].as_str().unwrap().to_string(),
                e[key].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// The first `n` dev instances of `pair`, comma-separated (for `--ids`).
pub fn dev_ids(pair: Pair, n: usize) -> String {
    let data = EaiData::fetch_and_open().unwrap();
    let set = data.pair(pair).unwrap();
    set.iter()
        .take(n)
        .map(|i| i.id.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// Records with a reply in a session's `records.jsonl` (0 when it does not exist).
pub fn records_with_reply(file: &Path) -> usize {
    std::fs::read_to_string(file)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|v| !v["reply"].is_null())
        .count()
}

/// After a SIGKILL: waits until the server has taken in what the killed
/// process had sent (at most 10 s), and a little longer.
pub fn settle(server: &MockServer) {
    let t = Instant::now();
    while server.in_flight() > 0 && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
}
