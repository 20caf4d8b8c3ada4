//! The run pipeline against the real loopback server: render → provider →
//! score → session, streamed as events; a resume asks only for what is
//! missing; a cancelled run keeps and saves what finished.

mod data_common;
mod llm_common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::Provider;
use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::run::{RunEvent, RunOptions, RunPlan, RunSummary, start};
use eaiw::session::{SessionStatus, SessionWriter, Store};
use eaiw::template::Library;
use eaiw::template::select::Choice;
use std::sync::Arc;
use std::time::Duration;

const PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

fn data() -> Arc<EaiData> {
    Arc::new(EaiData::fetch_and_open().expect("EAI data"))
}

fn plan(data: &EaiData, server: &MockServer, n: usize, concurrency: usize) -> RunPlan {
    let choice = Choice::resolve(data, &Library::default(), PAIR, "official").unwrap();
    let ids = data_common::first_ids(data, PAIR, n);
    let mut config = llm_common::config(server);
    config.limits.concurrency = concurrency;
    RunPlan::build(data, PAIR, "official", &choice, &config, &ids).unwrap()
}

fn provider(server: &MockServer, concurrency: usize) -> Arc<dyn Provider> {
    let mut config = llm_common::config(server);
    config.limits.concurrency = concurrency;
    llm_common::provider(config)
}

/// Runs `plan` at concurrency 1 into the session `writer` and drains it.
async fn run_into(
    data: &Arc<EaiData>,
    plan: RunPlan,
    server: &MockServer,
    writer: SessionWriter,
    cancel_after: Option<usize>,
) -> (Vec<RunEvent>, RunSummary) {
    let handle = start(
        Arc::clone(data),
        plan,
        provider(server, 1),
        RunOptions {
            session: Some(writer),
            ..RunOptions::default()
        },
    );
    drain(handle, cancel_after).await
}

/// Drains a run's events; returns them and the summary.
async fn drain(
    mut handle: eaiw::run::RunHandle,
    cancel_after: Option<usize>,
) -> (Vec<RunEvent>, RunSummary) {
    let mut events = Vec::new();
    let mut records = 0;
    while let Some(e) = handle.events.recv().await {
        if matches!(e, RunEvent::Record(_)) {
            records += 1;
            if Some(records) == cancel_after {
                handle.cancel();
            }
        }
        events.push(e);
    }
    let summary = handle.task.await.unwrap();
    (events, summary)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_streams_scored_records_into_a_session_and_a_resume_asks_only_for_the_rest() {
    let data = data();
    let server = MockServer::start();
    // Concurrency 1: the first request is the one that gets the 400 (not retried).
    server.push(Behavior::status(400));
    let dir = tempfile::tempdir().unwrap();
    let store = Store::new(dir.path());
    let plan = plan(&data, &server, 4, 1);
    let ids = plan.instance_ids();
    let writer = store.create(plan.session_meta("first", None)).unwrap();
    let (events, summary) = run_into(&data, plan, &server, writer, None).await;
    assert!(matches!(
        events.first(),
        Some(RunEvent::Planned { total: 4, .. })
    ));
    assert!(matches!(events.last(), Some(RunEvent::Finished(_))));
    let records: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            RunEvent::Record(r) => Some(r),
            _ => None,
        })
        .collect();
    assert_eq!(records.len(), 4);
    assert!(
        records[0].error.as_deref().unwrap().contains("400"),
        "{:?}",
        records[0].error
    );
    for r in &records[1..] {
        let score = r.score.as_ref().expect("scored");
        // The echo server's reply is not the official JSON: a format error, scored as such.
        assert_eq!(score.verdict, eaiw::task::record::Verdict::FormatError);
        assert!(r.reply_text().unwrap().starts_with("echo: "));
        assert_eq!(r.prompt_sha256.as_ref().unwrap().len(), 64);
    }
    assert_eq!((summary.progress.done, summary.progress.failed), (4, 1));
    assert!(!summary.cancelled);
    assert!(summary.summary.as_ref().unwrap().metrics.is_object());

    let session = store.load("first").unwrap();
    assert_eq!(session.records.len(), 4);
    // One of the four planned instances has no reply.
    assert_eq!(session.meta.status, SessionStatus::Partial);
    assert_eq!(session.meta.instances, ids);
    assert_eq!(session.meta.template.name, "official");
    assert_eq!(session.meta.provider.as_ref().unwrap().model, "mock-model");
    assert_eq!(session.meta.usage.succeeded, 3);
    assert_eq!(session.outputs().len(), 3);

    // Resume: only the failed instance is asked again.
    let before = server.requests();
    let (writer, session) = store.reopen("first").unwrap();
    let mut plan = plan_again(&data, &server);
    plan.skip(&session.done());
    assert_eq!(plan.len(), 1);
    let (_, summary) = run_into(&data, plan, &server, writer, None).await;
    assert_eq!(server.requests() - before, 1);
    let session = store.load("first").unwrap();
    assert_eq!(
        session.records.len(),
        5,
        "the failed attempt stays on record"
    );
    assert_eq!(session.latest().len(), 4);
    assert_eq!(
        session.outputs().len(),
        4,
        "every instance has its reply, once"
    );
    assert_eq!(session.meta.usage.succeeded, 4);
    assert_eq!(session.meta.status, SessionStatus::Finished);
    assert_eq!(summary.summary.unwrap().scored, 4);
}

fn plan_again(data: &EaiData, server: &MockServer) -> RunPlan {
    plan(data, server, 4, 1)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancelled_run_saves_what_finished() {
    let data = data();
    let server = MockServer::start();
    server.set_latency(Duration::from_millis(100));
    let dir = tempfile::tempdir().unwrap();
    let store = Store::new(dir.path());
    let plan = plan(&data, &server, 20, 1);
    let writer = store.create(plan.session_meta("cut", None)).unwrap();
    let (_, summary) = run_into(&data, plan, &server, writer, Some(2)).await;
    assert!(summary.cancelled);
    let session = store.load("cut").unwrap();
    assert_eq!(session.meta.status, SessionStatus::Cancelled);
    assert!(
        (2..20).contains(&session.records.len()),
        "{}",
        session.records.len()
    );
    assert_eq!(session.records.len(), summary.progress.done);
}

#[test]
fn a_plan_from_prompts_rendered_elsewhere_matches_a_built_plan() {
    let data = data();
    let server = MockServer::start();
    let built = plan(&data, &server, 3, 1);
    let choice = Choice::resolve(&data, &Library::default(), PAIR, "official").unwrap();
    let vars = eaiw::run::vars::variables(&data, PAIR).unwrap();
    let set = data.pair(PAIR).unwrap();
    let prompts = set
        .iter()
        .take(3)
        .map(|i| (i, choice.render(&vars, i)))
        .collect();
    let config = llm_common::config(&server);
    let from = RunPlan::from_prompts(PAIR, "official", &choice, &config, prompts).unwrap();
    let hashes = |p: &RunPlan| {
        p.items
            .iter()
            .map(|i| {
                (
                    i.identifier.clone(),
                    i.output_id.clone(),
                    i.prompt_sha256.clone(),
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(hashes(&built), hashes(&from));
    assert_eq!(built.items[0].request, from.items[0].request);
}
