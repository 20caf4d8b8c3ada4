//! End to end with a real small model: Gemma 3 270M (Q4_K_M GGUF) served by
//! node-llama-cpp behind eaiw's thin chat-completions shim
//! (`tools/real-model/serve.mjs`) on loopback, one thread. The real `eaiw`
//! binary runs VirtualHome goal interpretation (`eaiw run`, streamed) and
//! action sequencing (`eaiw batch`, not streamed) on two instances each,
//! with JSON-schema constrained output so the base model answers valid
//! JSON; the replies must be recorded, post-processed, scored and cached (a
//! rerun of both sends nothing). The measured speed is printed.
//!
//! `.ci/run` installs the model and the runtime under `target/real-model`;
//! without them the test fails in strict mode (`EAIW_STRICT=1`).

mod common;

mod cli_common;
mod data_common;
use cli_common::{official_on, ok_in as eaiw};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::session::{Session, Store};
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const GI: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};
const AS: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::ActionSequencing,
};
const STEPS: &str = "strip_reasoning,extract_json,repair_json";

/// The shim with the model loaded; killed when dropped.
struct Shim {
    child: Child,
    port: u16,
}

impl Shim {
    fn start(modules: &Path, gguf: &Path) -> Shim {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/real-model/serve.mjs");
        let mut child = Command::new("node")
            .arg(script)
            .arg(modules)
            .arg(gguf)
            .arg("1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("start node");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = rx.recv_timeout(Duration::from_secs(90)).unwrap_or_default();
        let port = serde_json::from_str::<Value>(&line)
            .ok()
            .and_then(|v| v["port"].as_u64())
            .and_then(|p| u16::try_from(p).ok());
        let Some(port) = port else {
            let _ = child.kill();
            panic!("the model server did not start (it printed {line:?})");
        };
        Shim { child, port }
    }

    fn base_url(&self) -> String {
        format!("http://127.0.0.1:{}/v1", self.port)
    }

    /// `GET /stats`: requests answered, tokens, milliseconds.
    fn stats(&self) -> Value {
        let mut s = std::net::TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.write_all(b"GET /stats HTTP/1.1\r\nhost: 127.0.0.1\r\nconnection: close\r\n\r\n")
            .unwrap();
        let mut text = String::new();
        s.read_to_string(&mut text).unwrap();
        let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
        serde_json::from_str(body).unwrap_or_else(|e| panic!("stats {text:?}: {e}"))
    }
}

impl Drop for Shim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A bounded string: the grammar keeps the base model's answers short.
fn name() -> Value {
    json!({"type": "string", "minLength": 1, "maxLength": 24})
}

/// Goal interpretation: node, edge and action goals in the official keys.
fn goals_schema() -> Value {
    let states = [
        "CLOSED",
        "OPEN",
        "ON",
        "OFF",
        "SITTING",
        "DIRTY",
        "CLEAN",
        "LYING",
        "PLUGGED_IN",
        "PLUGGED_OUT",
    ];
    let relations = [
        "ON", "INSIDE", "BETWEEN", "CLOSE", "FACING", "HOLDS_RH", "HOLDS_LH",
    ];
    json!({
        "type": "object",
        "properties": {
            "node goals": {"type": "array", "minItems": 1, "maxItems": 2, "items": {
                "type": "object",
                "properties": {"name": name(), "state": {"enum": states}},
                "required": ["name", "state"]}},
            "edge goals": {"type": "array", "maxItems": 1, "items": {
                "type": "object",
                "properties": {"from_name": name(), "relation": {"enum": relations}, "to_name": name()},
                "required": ["from_name", "relation", "to_name"]}},
            "action goals": {"type": "array", "maxItems": 0, "items": {
                "type": "object", "properties": {"action": name()}, "required": ["action"]}}
        },
        "required": ["node goals", "edge goals", "action goals"]
    })
}

/// Action sequencing: a two-step plan in the official dictionary form.
fn plan_schema() -> Value {
    let args = json!({"type": "array", "minItems": 1, "maxItems": 1, "items": name()});
    json!({
        "type": "object",
        "properties": {"WALK": args, "SWITCHON": args},
        "required": ["WALK", "SWITCHON"]
    })
}

fn provider_table(base_url: &str, schema: Value, stream: bool) -> toml::Value {
    let v = json!({
        "base_url": base_url,
        "model": "gemma-3-270m",
        "concurrency": 1,
        "max_tokens": 128,
        "temperature": 0.0,
        "seed": 0,
        "max_retries": 1,
        "timeout_secs": 300,
        "stream": stream,
        "stream_idle_secs": 120,
        "response_format": {"type": "json_schema", "json_schema": {"name": "answer", "schema": schema}},
    });
    toml::Value::try_from(v).unwrap()
}

/// Every record of `s` holds a live reply of the model, post-processed
/// into JSON and scored; `cached` says whether the cache answered it.
fn check_session(s: &Session, n: usize, cached: bool) {
    assert_eq!(s.records.len(), n, "{}", s.meta.name);
    for r in &s.records {
        let reply = r.reply.as_ref().unwrap_or_else(|| panic!("{r:?}"));
        assert_eq!(reply.cached, cached, "{}", r.identifier);
        assert!(reply.usage.completion_tokens.unwrap_or(0) > 0, "{reply:?}");
        assert_eq!(reply.model.as_deref(), Some("gemma-3-270m-q4_k_m.gguf"));
        let p = r.postprocess.as_ref().expect("post-processed");
        assert_eq!(p.steps.len(), 3);
        let scored: Value = serde_json::from_str(r.scored_output().unwrap())
            .unwrap_or_else(|e| panic!("{}: not JSON ({e}): {}", r.identifier, reply.text));
        assert!(scored.is_object(), "{scored}");
        assert!(
            r.score.is_some(),
            "{}: not scored: {:?}",
            r.identifier,
            r.score_error
        );
    }
}

#[test]
fn a_real_model_answers_run_and_batch_and_the_rerun_is_cached() {
    let Some((modules, gguf)) = common::require_real_model() else {
        return;
    };
    let started = Instant::now();
    let data = EaiData::fetch_and_open().expect("EAI data");
    let ids = |pair: Pair| data_common::first_ids(&data, pair, 2).join(",");
    let (gi_ids, as_ids) = (ids(GI), ids(AS));
    let shim = Shim::start(&modules, &gguf);
    let loaded = started.elapsed();
    let work = tempfile::tempdir().unwrap();
    let dir = work.path();
    let mut providers = toml::Table::new();
    providers.insert(
        "gemma_gi".into(),
        provider_table(&shim.base_url(), goals_schema(), true),
    );
    providers.insert(
        "gemma_as".into(),
        provider_table(&shim.base_url(), plan_schema(), false),
    );
    let mut file = toml::Table::new();
    file.insert("providers".into(), toml::Value::Table(providers));
    std::fs::write(dir.join("eaiw.toml"), toml::to_string(&file).unwrap()).unwrap();
    let store = Store::new(dir.join("sessions"));
    let run = |session: &str| {
        eaiw(
            dir,
            &official_on(
                GI,
                "run",
                "gemma_gi",
                &[
                    "--ids",
                    &gi_ids,
                    "--postprocess",
                    STEPS,
                    "--session",
                    session,
                ],
            ),
        )
    };
    let batch = |session: &str, out: &str| {
        eaiw(
            dir,
            &official_on(
                AS,
                "batch",
                "gemma_as",
                &[
                    "--ids",
                    &as_ids,
                    "--postprocess",
                    STEPS,
                    "--session",
                    session,
                    "--out",
                    out,
                ],
            ),
        )
    };

    run("gi");
    check_session(&store.load("gi").unwrap(), 2, false);
    assert_eq!(shim.stats()["requests"], 2);
    batch("as", "out");
    let s = store.load("as").unwrap();
    check_session(&s, 2, false);
    assert_eq!(shim.stats()["requests"], 4);
    let outputs: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/virtualhome_action_sequencing_outputs.json"))
            .unwrap(),
    )
    .unwrap();
    let outputs = outputs.as_array().unwrap();
    assert_eq!(outputs.len(), 2);
    for o in outputs {
        let text = o["llm_output"].as_str().unwrap();
        let plan: Value = serde_json::from_str(text).unwrap();
        assert!(
            plan["WALK"].is_array() && plan["SWITCHON"].is_array(),
            "{text}"
        );
    }
    assert!(
        dir.join("out/virtualhome_action_sequencing_metrics.json")
            .is_file()
    );
    let live = shim.stats();

    // The rerun of both, in new sessions, is answered from the cache.
    run("gi_again");
    batch("as_again", "out_again");
    assert_eq!(shim.stats()["requests"], 4, "the rerun sent nothing");
    check_session(&store.load("gi_again").unwrap(), 2, true);
    check_session(&store.load("as_again").unwrap(), 2, true);

    let f = |k: &str| live[k].as_f64().unwrap_or(0.0);
    let _ = writeln!(
        std::io::stderr(),
        "real model: load {:.1}s; 4 requests: prompts {} tokens at {:.0} tok/s, replies {} tokens at {:.1} tok/s; test wall {:.1}s",
        loaded.as_secs_f64(),
        f("prompt_tokens"),
        f("prompt_tokens") / (f("prompt_ms") / 1000.0),
        f("completion_tokens"),
        f("completion_tokens") / (f("generation_ms") / 1000.0),
        started.elapsed().as_secs_f64()
    );
}
