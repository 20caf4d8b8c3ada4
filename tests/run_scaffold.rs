//! A scaffold run end to end against the loopback server: the model's replies
//! are scaffold JSON (the gold program written as a PDDL plan in the draft's
//! names), each reply is finished by the PDDL scaffold before scoring, the
//! session records hold the `ScaffoldResult`, the score and the session's
//! outputs are those of the converted EAI output, and the session meta and
//! its exported batch config carry the finishing path and filters. The Fast
//! Downward path runs when `target/fd/0.5.2` (or `EAIW_FAST_DOWNWARD`) is there.

mod cli_common;
mod common;
mod data_common;
mod llm_common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::mock_server::MockServer;
use eaiw::llm::{OpenAiCompatible, Provider};
use eaiw::pddl::fast_downward::{FastDownward, Search};
use eaiw::run::{RunEvent, RunOptions, RunPlan, start};
use eaiw::scaffold::{Filter, Finish, Settings};
use eaiw::session::export::{BatchConfig, export};
use eaiw::session::{SessionRecord, Store};
use eaiw::task::outputs::OutputEntry;
use eaiw::task::record::Verdict;
use eaiw::task::scorer::Scorer;
use eaiw::task::vh_action_sequencing::AsInstance;
use eaiw::template::Library;
use eaiw::template::select::Choice;
use std::path::PathBuf;
use std::sync::Arc;

const PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::ActionSequencing,
};

/// `EAIW_FAST_DOWNWARD`, else Fast Downward 24.06 under `target/fd`
/// (`None`: neither, a skip outside strict mode).
fn fd() -> Option<FastDownward> {
    if let Ok(fd) = FastDownward::from_env(eaiw::data::cache_dir().ok().as_deref()) {
        return Some(fd);
    }
    Some(FastDownward::new(common::require_fd("0.5.2")?, None, None))
}

/// The gold program of `id` as a PDDL plan in the draft's object names.
fn gold_plan(data: &EaiData, id: &str) -> Vec<String> {
    let set = data.pair(PAIR).unwrap();
    let script = set.find(id).unwrap().data.vh_script().unwrap();
    data_common::pddl_plan(&script.program)
}

/// Runs the scaffold template on `n` instances finished with `settings`;
/// the server answers each with `reply(identifier)` (concurrency 1: in plan order).
async fn run(
    data: &Arc<EaiData>,
    store: &Store,
    settings: Settings,
    planner: Option<FastDownward>,
    n: usize,
    reply: impl Fn(&str) -> String,
) -> Vec<SessionRecord> {
    let server = MockServer::start();
    let lib = Library::scan(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("templates"));
    let choice = Choice::resolve(data, &lib, PAIR, "pddl_scaffold").unwrap();
    // Instances the official evaluator scores (its gold program passes).
    let ids: Vec<String> = data
        .pair(PAIR)
        .unwrap()
        .iter()
        .filter(|i| {
            AsInstance::new(i, &data_common::scene_of(data, i))
                .unwrap()
                .gold_test_passed
        })
        .take(n)
        .map(|i| i.id.to_string())
        .collect();
    let mut config = llm_common::config(&server);
    config.limits.concurrency = 1;
    let plan = RunPlan::build(data, PAIR, "pddl_scaffold", &choice, &config, &ids)
        .unwrap()
        .with_scaffold(Some(settings.clone()))
        .unwrap();
    assert!(
        plan.render_failures.is_empty(),
        "{:?}",
        plan.render_failures
    );
    for item in &plan.items {
        server.push(llm_common::completion(&reply(&item.identifier), 10, 5));
    }
    let name = settings.finish.name().replace(':', "-");
    let writer = store.create(plan.session_meta(&name, None)).unwrap();
    let provider: Arc<dyn Provider> = Arc::new(OpenAiCompatible::new(config).unwrap());
    let mut handle = start(
        Arc::clone(data),
        plan,
        provider,
        RunOptions {
            session: Some(writer),
            planner,
            ..RunOptions::default()
        },
    );
    while let Some(e) = handle.events.recv().await {
        if let RunEvent::Warning(w) = e {
            panic!("warning: {w}");
        }
    }
    let summary = handle.task.await.unwrap();
    assert!(summary.summary.is_some());
    let session = store.load(&name).unwrap();
    assert_eq!(session.meta.scaffold.as_ref(), Some(&settings));
    // The session's outputs (what batch writes) are the converted EAI outputs.
    let outputs = session.outputs();
    assert_eq!(outputs.len(), n);
    for (o, r) in outputs.iter().zip(&session.records) {
        assert_eq!(
            o.llm_output.as_deref(),
            Some(r.scaffold.as_ref().unwrap().output.as_str())
        );
    }
    session.records
}

/// The record's score is the official score of its scaffold output.
fn assert_scored_output(data: &EaiData, r: &SessionRecord) {
    let s = r
        .scaffold
        .as_ref()
        .expect("a scaffold result in the record");
    let entry = OutputEntry {
        identifier: r.output_id.clone(),
        llm_output: Some(s.output.clone()),
    };
    let report = Scorer::new(data, None).score(PAIR, &[entry]).unwrap();
    assert_eq!(
        r.score.as_ref(),
        report.instances.first(),
        "{}",
        r.identifier
    );
    assert_ne!(r.reply_text(), Some(s.output.as_str()));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn llm_pddl_run_scores_the_converted_plan_and_records_the_scaffold() {
    let data = Arc::new(EaiData::fetch_and_open().unwrap());
    let dir = tempfile::tempdir().unwrap();
    let store = Store::new(dir.path().join("sessions"));
    let settings = Settings::new(Finish::LlmPddl, vec![Filter::DropPlugin]);
    let records = run(&data, &store, settings.clone(), None, 3, |id| {
        serde_json::json!({"action_plan": gold_plan(&data, id)}).to_string()
    })
    .await;
    assert_eq!(records.len(), 3);
    for r in &records {
        let s = r.scaffold.as_ref().unwrap();
        assert_eq!(s.finish, Finish::LlmPddl);
        assert_eq!(s.filters, vec![Filter::DropPlugin]);
        assert_eq!(s.filtered.len(), 1);
        assert_eq!(s.model_plan, gold_plan(&data, &r.identifier));
        assert!(!s.actions.is_empty(), "{}: {:?}", r.identifier, s.converted);
        assert!(s.output.starts_with("{\""), "{}", s.output);
        assert_scored_output(&data, r);
        assert_ne!(r.score.as_ref().unwrap().verdict, Verdict::Excluded);
    }
    // The session summary scores the converted outputs too.
    let meta = store.load("llm-pddl").unwrap().meta;
    let summary = meta.summary.clone().unwrap();
    let succeeded = records.iter().filter(|r| r.success()).count();
    println!("llm-pddl gold plans: {succeeded} of 3 succeed; summary {summary:?}");
    assert_eq!(summary.scored, 3);
    assert_eq!(summary.succeeded, succeeded);
    assert!(succeeded > 0, "no gold plan succeeded: {records:#?}");
    // The ablation table tells scaffold runs apart by their finishing.
    let table = eaiw::session::ablation::Ablation::build(PAIR, std::slice::from_ref(&meta));
    assert_eq!(
        table.rows[0].template_label(),
        "pddl_scaffold [llm-pddl + drop_plugin]"
    );
    // A record written with a scaffold result reads back from JSON the same.
    let line = serde_json::to_string(&records[0]).unwrap();
    let back: SessionRecord = serde_json::from_str(&line).unwrap();
    assert_eq!(back, records[0]);

    // The TUI's scaffold tab reads the record back from the session.
    let tab = eaiw::tui::scaffold_view::tab_lines(
        Some(&store),
        &eaiw::tui::scores::Source::Session("llm-pddl".into()),
        &records[0].identifier,
    );
    let tab: Vec<String> = tab.iter().map(|l| l.to_string()).collect();
    assert!(
        tab[0].contains("finish llm-pddl · filters drop_plugin"),
        "{tab:?}"
    );
    assert!(
        tab.iter()
            .any(|l| l.contains("── converted EAI actions ──"))
    );

    // export → batch config carries the settings; reading it gives them back.
    let session = store.load("llm-pddl").unwrap();
    let out = dir.path().join("run.toml");
    export(&session.meta, &out, "runs/x").unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("finish = \"llm-pddl\""), "{text}");
    assert!(text.contains("drop_plugin"), "{text}");
    let config = BatchConfig::read(&out).unwrap();
    assert_eq!(config.pairs[0].scaffold.as_ref(), Some(&settings));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fast_downward_run_plans_the_corrected_files_and_scores_its_plan() {
    let Some(planner) = fd() else {
        return;
    };
    let data = Arc::new(EaiData::fetch_and_open().unwrap());
    let dir = tempfile::tempdir().unwrap();
    let store = Store::new(dir.path().join("sessions"));
    let settings = Settings::new(Finish::FastDownward(Search::LamaFirst), vec![]);
    // No corrections and no plan: Fast Downward plans the drafts.
    let records = run(&data, &store, settings, Some(planner), 2, |_| "{}".into()).await;
    let mut planned = 0;
    for r in &records {
        let s = r.scaffold.as_ref().unwrap();
        let run = s.planner.as_ref().expect("a planner run");
        assert_eq!(run.search, Search::LamaFirst);
        assert_eq!(s.corrected_domain, s.draft_domain);
        if let Ok(plan) = &run.result {
            planned += 1;
            assert_eq!(s.plan, plan.steps);
            assert!(
                s.validation.as_ref().unwrap().valid(),
                "{:#?}",
                s.validation
            );
        }
        println!(
            "{}: planner {:?}, verdict {:?}",
            r.identifier,
            run.result.as_ref().map(|p| p.steps.len()),
            r.score.as_ref().map(|s| s.verdict)
        );
        assert_scored_output(&data, r);
    }
    assert!(planned > 0, "Fast Downward planned none of the drafts");
}

/// The real binary: `batch --scaffold-finish` writes the converted outputs and
/// records the settings; `export` → `batch --config` applies them again.
#[test]
fn batch_flags_and_export_config_carry_the_scaffold_settings() {
    let data = EaiData::fetch_and_open().unwrap();
    let server = MockServer::start();
    let work = cli_common::Work::mock(
        &server,
        "concurrency = 1\nmax_retries = 2\nretry_base_ms = 5\nretry_max_secs = 1\ntimeout_secs = 20\n",
    );
    let w = work.path();
    let tdir = w.join("templates/virtualhome/action_sequencing");
    std::fs::create_dir_all(&tdir).unwrap();
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("templates/virtualhome/action_sequencing/pddl_scaffold.md"),
        tdir.join("pddl_scaffold.md"),
    )
    .unwrap();
    let ids = ["scene_1_11_1", "scene_1_120_1"];
    for id in ids {
        let reply = serde_json::json!({"action_plan": gold_plan(&data, id)}).to_string();
        server.push(llm_common::completion(&reply, 10, 5));
    }
    let eaiw = |args: &[&str]| {
        work.ok(args);
    };
    let ids = ids.join(",");
    #[rustfmt::skip]
    eaiw(&["batch", "--env", "virtualhome", "--task", "action_sequencing", "--template", "pddl_scaffold",
        "--provider", "mock", "--ids", &ids, "--out", "out1", "--session", "s1",
        "--scaffold-finish", "llm-pddl", "--scaffold-filter", "drop_plugin"]);
    let store = Store::new(w.join("sessions"));
    let s1 = store.load("s1").unwrap();
    let want = Settings::new(Finish::LlmPddl, vec![Filter::DropPlugin]);
    assert_eq!(s1.meta.scaffold.as_ref(), Some(&want));
    let outputs = |dir: &str| -> serde_json::Value {
        let f = w
            .join(dir)
            .join("virtualhome_action_sequencing_outputs.json");
        serde_json::from_str(&std::fs::read_to_string(f).unwrap()).unwrap()
    };
    let first = outputs("out1");
    for (o, r) in first.as_array().unwrap().iter().zip(&s1.records) {
        assert_eq!(
            o["llm_output"].as_str(),
            Some(r.scaffold.as_ref().unwrap().output.as_str())
        );
    }
    eaiw(&["export", "s1", "--out", "run.toml", "--batch-out", "out2"]);
    // The cache answers the same prompts: no second round of requests.
    eaiw(&["batch", "--config", "run.toml"]);
    assert_eq!(outputs("out2"), first);
    let second: Vec<_> = store
        .list()
        .unwrap()
        .into_iter()
        .filter_map(Result::ok)
        .filter(|m| m.name != "s1")
        .collect();
    assert_eq!(second.len(), 1);
    assert_eq!(second[0].scaffold.as_ref(), Some(&want));
    assert_eq!(server.requests(), 2);
}
