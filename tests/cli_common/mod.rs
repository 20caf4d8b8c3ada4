//! Driving the real `eaiw` binary against the loopback server: a working
//! directory with an `eaiw.toml` naming the server (provider `mock`), its
//! own sessions directory and response cache; the argument lists the tests
//! repeat (`--env … --task … --template official --provider …`); running a
//! command that must succeed; starting, awaiting and SIGKILLing a child.
#![allow(dead_code)]

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::mock_server::MockServer;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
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
        Work::mock(
            server,
            &format!(
                "concurrency = {concurrency}\nmax_retries = {max_retries}\nretry_base_ms = 5\nretry_max_secs = 1\ntimeout_secs = 20\ntemperature = 0.0\n"
            ),
        )
    }

    /// Provider `mock` ([`provider_toml`]) with `settings`.
    pub fn mock(server: &MockServer, settings: &str) -> Work {
        Work::with_config(&provider_toml("mock", server, settings))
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

    /// Starts `eaiw args` with its output discarded.
    pub fn spawn(&self, args: &[&str]) -> Child {
        spawn_in(self.path(), args)
    }

    /// Runs `eaiw args`, which must succeed; its stdout.
    pub fn ok(&self, args: &[&str]) -> String {
        ok_in(self.path(), args)
    }

    /// Runs `eaiw args`, which must succeed; its stdout as JSON.
    pub fn json(&self, args: &[&str]) -> serde_json::Value {
        json_in(self.path(), args)
    }
}

/// `[providers.NAME]` on the server with model `mock-model`, then
/// `settings` (TOML lines).
pub fn provider_toml(name: &str, server: &MockServer, settings: &str) -> String {
    format!(
        "[providers.{name}]\nbase_url = \"{}\"\nmodel = \"mock-model\"\n{settings}",
        server.base_url()
    )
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

/// Starts `eaiw args` in `dir` ([`cmd_in`]) with its output discarded.
pub fn spawn_in(dir: &Path, args: &[&str]) -> Child {
    cmd_in(dir, args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Runs `eaiw args` in `dir`, which must succeed; its stdout.
pub fn ok_in(dir: &Path, args: &[&str]) -> String {
    let out = cmd_in(dir, args).output().unwrap();
    assert_ok(&out, args);
    String::from_utf8(out.stdout).unwrap()
}

/// VirtualHome goal interpretation, the pair most CLI tests drive.
pub const VH_GOAL: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

/// `command --env ENV --task TASK` (`command` one or more words:
/// `["sessions", "list"]`), then `rest`.
pub fn on<'a>(command: &[&'a str], env: &'a str, task: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    let mut a = command.to_vec();
    a.extend(["--env", env, "--task", task]);
    a.extend_from_slice(rest);
    a
}

/// [`on`] `pair`.
pub fn on_pair<'a>(command: &[&'a str], pair: Pair, rest: &[&'a str]) -> Vec<&'a str> {
    on(command, pair.env.name(), pair.task.name(), rest)
}

/// [`on_pair`] on [`VH_GOAL`].
pub fn vh_goal<'a>(command: &[&'a str], rest: &[&'a str]) -> Vec<&'a str> {
    on_pair(command, VH_GOAL, rest)
}

/// `command` on `pair` with the official template through `provider`, then `rest`.
pub fn official_on<'a>(
    pair: Pair,
    command: &'a str,
    provider: &'a str,
    rest: &[&'a str],
) -> Vec<&'a str> {
    let mut a = on_pair(
        &[command],
        pair,
        &["--template", "official", "--provider", provider],
    );
    a.extend_from_slice(rest);
    a
}

/// [`official_on`] on [`VH_GOAL`].
pub fn official<'a>(command: &'a str, provider: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    official_on(VH_GOAL, command, provider, rest)
}

/// `eaiw args` as the test process runs it (its directory, sessions and cache).
pub fn eaiw(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_eaiw"));
    c.args(args);
    c
}

/// Runs `cmd`, which must succeed; its output.
pub fn succeed(cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert_succeeded(&out, &format!("{cmd:?}"));
    out
}

/// Runs `cmd`, which must succeed; its stdout as JSON.
pub fn succeed_json<T: serde::de::DeserializeOwned>(cmd: &mut Command) -> T {
    serde_json::from_slice(&succeed(cmd).stdout).unwrap()
}

/// Runs `eaiw args` in `dir`, which must succeed; its stdout as JSON.
pub fn json_in(dir: &Path, args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok_in(dir, args)).unwrap()
}

pub fn assert_ok(out: &Output, args: &[&str]) {
    assert_succeeded(out, &format!("eaiw {args:?}"));
}

/// `what` exited 0, or the failure shows its status, stdout and stderr.
fn assert_succeeded(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed ({:?}):\n{}\n{}",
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

/// Asserts that no file under `dir` holds `secret`; how many files it read.
pub fn assert_no_file_holds(dir: &Path, secret: &str) -> usize {
    let mut stack = vec![dir.to_path_buf()];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files += 1;
                let bytes = std::fs::read(&p).unwrap();
                assert!(
                    !bytes.windows(secret.len()).any(|w| w == secret.as_bytes()),
                    "{} holds the key",
                    p.display()
                );
            }
        }
    }
    files
}

/// Polls `done` every 20 ms until it holds; fails naming `what` after `secs` seconds.
pub fn wait_for(what: &str, secs: u64, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "waited for {what}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Kills `child` with SIGKILL and reaps it.
pub fn kill9(child: &mut Child) {
    child.kill().unwrap();
    child.wait().unwrap();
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
