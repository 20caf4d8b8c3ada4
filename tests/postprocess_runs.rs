//! Post-processing end to end: the real `eaiw` binary against the loopback
//! server. A reply with a `<think>` block, a code fence and trailing commas
//! scores as its cleaned JSON would in a `run` session (steps recorded, raw
//! reply kept) and in a `batch` outputs file; with post-processing off it
//! scores as the official parse scores the raw text (a format error);
//! `eval --postprocess` on the raw outputs gives the batch's metrics; a
//! template's `postprocess:` front matter is applied and exported; the TUI's
//! reply tab shows reasoning, raw reply, each step and the scored text.

mod cli_common;
mod llm_common;
use cli_common::{official, ok_in as eaiw, vh_goal};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::postprocess::Step;
use eaiw::session::Store;
use eaiw::task::outputs::OutputEntry;
use eaiw::task::record::Report;
use eaiw::task::record::Verdict;
use eaiw::task::scorer::Scorer;
use eaiw::template::Library;
use eaiw::tui::app::{App, DetailTab};
use serde_json::Value;

const PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

const STEPS: &str = "strip_reasoning,extract_json,repair_json";

const CLEAN: &str = r#"{"node goals": [{"name": "washing_machine", "state": "ON"}], "edge goals": [{"from_name": "soap", "relation": "ON", "to_name": "washing_machine"}], "action goals": []}"#;

/// What a reasoning model sends back: its thinking (with braces), prose, a
/// fence, trailing commas.
const MESSY: &str = "<think>\nThe soap goes {in} the machine, and it must be [ON].\n</think>\n\nHere are the goals:\n```json\n{\"node goals\": [{\"name\": \"washing_machine\", \"state\": \"ON\"},],\n \"edge goals\": [{\"from_name\": \"soap\", \"relation\": \"ON\", \"to_name\": \"washing_machine\"},],\n \"action goals\": [],}\n```\nLet me know if you need more.";

fn completion(content: &str) -> Behavior {
    let mut body = llm_common::completion_json(content, 10, 50);
    body["choices"][0]["message"]["reasoning_content"] = "hidden reasoning".into();
    body["usage"]["completion_tokens_details"] = serde_json::json!({"reasoning_tokens": 30});
    Behavior::Body(body.to_string())
}

/// The official report of `text` as the reply of each instance, by output id.
fn report(data: &EaiData, ids: &[String], text: &str) -> Report {
    let entries: Vec<OutputEntry> = ids
        .iter()
        .map(|id| OutputEntry {
            identifier: id.clone(),
            llm_output: Some(text.to_string()),
        })
        .collect();
    Scorer::new(data, None).score(PAIR, &entries).unwrap()
}

/// The official parse and score of `text` for each instance, by output id.
fn scores(data: &EaiData, ids: &[String], text: &str) -> Vec<Value> {
    report(data, ids, text)
        .instances
        .iter()
        .map(|r| serde_json::to_value(r).unwrap())
        .collect()
}

fn metrics(data: &EaiData, ids: &[String], text: &str) -> Value {
    report(data, ids, text).metrics
}

#[test]
fn a_messy_reply_scores_as_its_clean_json_when_post_processed_and_as_raw_text_when_not() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let set = data.pair(PAIR).unwrap();
    let insts: Vec<_> = set.iter().take(2).collect();
    let ids: Vec<String> = insts.iter().map(|i| i.id.to_string()).collect();
    let output_ids: Vec<String> = insts.iter().map(|i| i.id.package_form(PAIR.task)).collect();
    let clean_scores = scores(&data, &output_ids, CLEAN);
    let raw_scores = scores(&data, &output_ids, MESSY);
    assert!(
        raw_scores
            .iter()
            .all(|s| s["verdict"] == serde_json::json!(Verdict::FormatError)),
        "{raw_scores:?}"
    );
    assert_ne!(clean_scores, raw_scores);

    let server = MockServer::start();
    let work = cli_common::Work::mock(&server, "concurrency = 1\nmax_retries = 0\n");
    let dir = work.path();
    let id_list = ids.join(",");
    let run = |session: &str, extra: &[&str]| {
        for _ in 0..ids.len() {
            server.push(completion(MESSY));
        }
        let args = official(
            "run",
            "mock",
            &["--no-cache", "--ids", &id_list, "--session", session],
        );
        eaiw(dir, &[args.as_slice(), extra].concat());
    };
    let store = Store::new(dir.join("sessions"));

    // run, post-processed: the cleaned JSON's score, the raw reply and each step kept.
    run("pp", &["--postprocess", STEPS]);
    let s = store.load("pp").unwrap();
    let steps = vec![Step::StripReasoning, Step::ExtractJson, Step::RepairJson];
    assert_eq!(s.meta.postprocess, steps);
    assert_eq!(s.records.len(), 2);
    for (r, want) in s.records.iter().zip(&clean_scores) {
        assert_eq!(
            &serde_json::to_value(r.score.as_ref().unwrap()).unwrap(),
            want
        );
        let reply = r.reply.as_ref().unwrap();
        assert_eq!(reply.text, MESSY, "the raw reply is kept");
        assert_eq!(reply.reasoning.as_deref(), Some("hidden reasoning"));
        assert_eq!(reply.usage.reasoning_tokens, Some(30));
        let p = r.postprocess.as_ref().unwrap();
        let recorded: Vec<Step> = p.steps.iter().map(|s| s.step).collect();
        assert_eq!(recorded, steps);
        assert!(p.steps.iter().all(|s| s.change.is_some()), "{p:?}");
        let scored: Value = serde_json::from_str(r.scored_output().unwrap()).unwrap();
        assert_eq!(scored, serde_json::from_str::<Value>(CLEAN).unwrap());
    }
    assert_eq!(s.meta.usage.reasoning_tokens, 60);

    // The TUI's reply tab of the reopened session: reasoning, raw → each step → scored.
    let mut app = App::new(
        std::sync::Arc::new(EaiData::fetch_and_open().unwrap()),
        PAIR,
        None,
        None,
        Library::default(),
    )
    .unwrap();
    app.store = Some(Store::new(dir.join("sessions")));
    app.open_session("pp");
    assert_eq!(app.selected().unwrap().id.to_string(), ids[0]);
    app.tab = DetailTab::Reply;
    let tab = app.detail_text();
    let order = [
        "Reasoning (returned apart from the answer, never scored, 30 tokens)",
        "hidden reasoning",
        "Raw reply",
        "→ strip_reasoning: removed a <think> block",
        "→ extract_json: took the code fence's body",
        "→ repair_json: removed 3 trailing comma(s)",
        "Scored reply (llm_output)",
    ];
    let at: Vec<usize> = order
        .iter()
        .map(|s| tab.find(s).unwrap_or_else(|| panic!("no `{s}` in:\n{tab}")))
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{tab}");

    let show = eaiw(dir, &["sessions", "show", "pp"]);
    assert!(
        show.contains("post-processing: strip_reasoning, extract_json, repair_json")
            && show.contains("(60 reasoning)"),
        "{show}"
    );

    // run, no post-processing: scored as the official parse scores the raw text.
    run("off", &[]);
    let s = store.load("off").unwrap();
    assert!(s.meta.postprocess.is_empty());
    for (r, want) in s.records.iter().zip(&raw_scores) {
        assert_eq!(
            &serde_json::to_value(r.score.as_ref().unwrap()).unwrap(),
            want
        );
        assert!(r.postprocess.is_none());
        assert_eq!(r.scored_output(), Some(MESSY));
    }

    let list = eaiw(dir, &vh_goal(&["sessions", "list"], &[]));
    let label = |name: &str| {
        list.lines()
            .find(|l| l.starts_with(&format!("{name}\t")))
            .unwrap_or_else(|| panic!("no {name} in {list}"))
            .to_string()
    };
    assert!(
        label("pp").contains("official {strip_reasoning, extract_json, repair_json}"),
        "{list}"
    );
    assert!(!label("off").contains('{'), "{list}");

    // batch: the outputs file holds the cleaned JSON, the metrics are the clean ones.
    for _ in 0..ids.len() {
        server.push(completion(MESSY));
    }
    eaiw(
        dir,
        &official(
            "batch",
            "mock",
            &[
                "--no-cache",
                "--ids",
                &id_list,
                "--out",
                "out",
                "--postprocess",
                STEPS,
            ],
        ),
    );
    let outputs: Vec<Value> = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/virtualhome_goal_interpretation_outputs.json"))
            .unwrap(),
    )
    .unwrap();
    assert_eq!(outputs.len(), 2);
    for o in &outputs {
        let text = o["llm_output"].as_str().unwrap();
        assert!(!text.contains("hidden reasoning") && !text.contains("<think>"));
        assert_eq!(
            serde_json::from_str::<Value>(text).unwrap(),
            serde_json::from_str::<Value>(CLEAN).unwrap()
        );
    }
    let batch_metrics: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/virtualhome_goal_interpretation_metrics.json"))
            .unwrap(),
    )
    .unwrap();
    let clean_metrics = metrics(&data, &output_ids, CLEAN);
    assert_eq!(batch_metrics["summary"]["metrics"], clean_metrics);

    // eval on the raw replies: the raw score, and with --postprocess the batch's.
    let raw: Vec<Value> = output_ids
        .iter()
        .map(|id| serde_json::json!({"identifier": id, "llm_output": MESSY}))
        .collect();
    std::fs::write(dir.join("raw.json"), serde_json::to_string(&raw).unwrap()).unwrap();
    let eval = |extra: &[&str]| -> Value {
        let args = vh_goal(&["eval"], &["--outputs", "raw.json", "--json"]);
        serde_json::from_str(&eaiw(dir, &[args.as_slice(), extra].concat())).unwrap()
    };
    assert_eq!(eval(&[])["metrics"], metrics(&data, &output_ids, MESSY));
    assert_eq!(eval(&["--postprocess", STEPS])["metrics"], clean_metrics);
}

#[test]
fn a_template_names_its_steps_and_the_export_pins_them() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let id = data
        .pair(PAIR)
        .unwrap()
        .iter()
        .next()
        .unwrap()
        .id
        .to_string();
    let server = MockServer::start();
    let work = cli_common::Work::mock(&server, "max_retries = 0\n");
    let dir = work.path();
    let tdir = dir.join("templates/virtualhome/goal_interpretation");
    std::fs::create_dir_all(&tdir).unwrap();
    std::fs::write(
        tdir.join("pp.md"),
        "---\ndescription: goals as JSON\npostprocess: strip_reasoning, extract_json, repair_json\n---\nList the goals as JSON.\n",
    )
    .unwrap();
    server.push(completion(MESSY));
    eaiw(
        dir,
        &vh_goal(
            &["run"],
            &[
                "--template",
                "pp",
                "--provider",
                "mock",
                "--no-cache",
                "--ids",
                &id,
                "--session",
                "t",
            ],
        ),
    );
    let s = Store::new(dir.join("sessions")).load("t").unwrap();
    let steps = vec![Step::StripReasoning, Step::ExtractJson, Step::RepairJson];
    assert_eq!(s.meta.postprocess, steps);
    assert!(s.records[0].postprocess.is_some());
    eaiw(dir, &["export", "t", "--out", "t.toml"]);
    let config = eaiw::session::export::BatchConfig::read(&dir.join("t.toml")).unwrap();
    assert_eq!(config.pairs[0].postprocess, Some(steps));

    // An unknown step in the front matter is named with its place.
    std::fs::write(
        tdir.join("pp.md"),
        "---\ndescription: d\npostprocess: strip_reasoning, strip\n---\nx\n",
    )
    .unwrap();
    let out = work
        .cmd(&vh_goal(
            &["run"],
            &["--template", "pp", "--provider", "mock", "--ids", &id],
        ))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("pp.md:3") && err.contains("`strip`"), "{err}");
}
