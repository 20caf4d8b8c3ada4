//! The workbench's main flows on the real app in `TestBackend`: import an
//! outputs file and inspect the diff; run marked instances against the
//! loopback test server, see progress, the diff, the metrics and their delta
//! against the earlier run; rescore from the response cache on a template
//! switch; a 10k-line reply scrolls.

mod llm_common;
mod tui_common;

use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::llm::{Cache, CacheMode, CachedProvider, OpenAiCompatible, ProviderConfig};
use eaiw::session::{SessionStatus, Store};
use eaiw::template::Library;
use eaiw::tui::app::{App, Connection, Status};
use eaiw::tui::scores::Source;
use eaiw::tui::{AppEvent, DEFAULT_PAIR, handle};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use serde_json::json;
use std::path::Path;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};
use tui_common::{MINE_FRONT, data, keys, library, mine_template, press, screen};

const WASHER_ON: &str = r#"{"node goals": [{"name": "washing_machine", "state": "ON"}], "edge goals": [], "action goals": []}"#;
const WASHER_FULL: &str = r#"{"node goals": [{"name": "washing_machine", "state": "ON"}, {"name": "washing_machine", "state": "CLOSED"}], "edge goals": [{"from_name": "soap", "relation": "ON", "to_name": "washing_machine"}, {"from_name": "clothes_jacket", "relation": "ON", "to_name": "washing_machine"}], "action goals": []}"#;

/// A reply of `content` costing 120 tokens.
fn completion(content: &str) -> Behavior {
    llm_common::completion(content, 100, 20)
}

/// `dir/outputs.json` answering `scene_1_27_2` with [`WASHER_ON`].
fn washer_outputs(dir: &Path) -> std::path::PathBuf {
    let file = dir.join("outputs.json");
    std::fs::write(
        &file,
        json!([{"identifier": "scene_1_27_2", "llm_output": WASHER_ON}]).to_string(),
    )
    .unwrap();
    file
}

/// The status line is an info line holding `needle`.
fn assert_info(app: &App, needle: &str) {
    assert!(
        matches!(&app.status, Status::Info(m) if m.contains(needle)),
        "{:?}",
        app.status
    );
}

/// The status line is an error holding `needle`.
fn assert_error(app: &App, needle: &str) {
    assert!(
        matches!(&app.status, Status::Error(m) if m.contains(needle)),
        "{:?}",
        app.status
    );
}

/// Keys, each followed by the background work it starts (scoring, loading).
fn settled_keys(app: &mut App, rx: &Receiver<AppEvent>, text: &str) {
    for c in text.chars() {
        live_press(app, rx, KeyCode::Char(c));
    }
}

fn live_press(app: &mut App, rx: &Receiver<AppEvent>, code: KeyCode) {
    press(app, code);
    settle(app, rx);
}

/// Applies events until no background job runs.
fn settle(app: &mut App, rx: &Receiver<AppEvent>) {
    let start = Instant::now();
    while !app.jobs.is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "a job never ended"
        );
        if let Ok(ev) = rx.recv_timeout(Duration::from_millis(100)) {
            handle(app, ev);
        }
    }
}

/// Applies events until the run in progress ends and its replies are scored.
fn finish_run(app: &mut App, rx: &Receiver<AppEvent>) {
    let start = Instant::now();
    while app.progress.is_some() || !app.jobs.is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never ended"
        );
        if let Ok(ev) = rx.recv_timeout(Duration::from_millis(200)) {
            handle(app, ev);
        }
    }
}

#[test]
fn an_imported_outputs_file_is_scored_and_inspected_offline() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("outputs.json");
    let outputs = json!([
        {"identifier": "27_2", "llm_output": WASHER_ON},
        {"identifier": "scene_1_417_1", "llm_output": "I think the washer should be on."},
    ]);
    std::fs::write(&file, outputs.to_string()).unwrap();
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    keys(&mut app, "o");
    keys(&mut app, &file.display().to_string());
    press(&mut app, KeyCode::Enter);
    assert_info(&app, "scored imported");
    let run = app.current_run().unwrap();
    assert_eq!(run.source, Source::Replay(file.display().to_string()));
    assert_eq!(run.report.scored, 2);

    keys(&mut app, "3");
    let text = app.detail_text();
    assert!(text.contains("verdict  scored · not a success"), "{text}");
    assert!(text.contains("  = node"), "a matched node goal:\n{text}");
    assert!(text.contains("  - "), "missing goals listed:\n{text}");
    assert!(
        text.contains("  - edge           soap.1002 ON washing_machine.1001")
            && text.contains("  - node           washing_machine.1001 is CLOSED")
            && !text.contains("to_id"),
        "missing items by name, as matched ones:\n{text}"
    );
    keys(&mut app, ":27_2");
    press(&mut app, KeyCode::Enter);
    insta::assert_snapshot!("import_diff", screen(&app, 120, 32));

    keys(&mut app, "j4");
    assert!(
        app.detail_text()
            .contains("I think the washer should be on.")
    );
    keys(&mut app, "3");
    assert!(
        app.detail_text().contains("format error"),
        "{}",
        app.detail_text()
    );

    keys(&mut app, "v");
    assert_eq!(app.list.visible().len(), 2, "both replies fail");
    keys(&mut app, "vv");
    assert_eq!(
        app.list.visible().len(),
        0,
        "nothing changed: there is no baseline"
    );
    keys(&mut app, "vv");
    assert_eq!(app.list.visible().len(), 342);
    keys(&mut app, "c");
    assert!(app.list.category.is_some() && app.list.visible().len() <= 2);
}

#[test]
fn a_bad_outputs_file_is_reported_in_place() {
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    keys(&mut app, "o/nonexistent/outputs.json");
    press(&mut app, KeyCode::Enter);
    assert_error(&app, "/nonexistent/outputs.json: cannot read");
}

#[test]
fn run_against_the_test_server_then_diff_metrics_delta_and_cache_rescore() {
    let server = MockServer::start();
    server.push(completion(WASHER_ON));
    server.push(completion(WASHER_FULL));
    let dir = tempfile::tempdir().unwrap();
    let conn = mock_connection(&server, dir.path());
    let mut app = App::new(data(), DEFAULT_PAIR, None, Some(conn), library()).unwrap();
    let sessions = dir.path().join("sessions");
    app.store = Some(Store::new(&sessions));
    let (tx, rx) = channel();
    app.start(tx);
    assert!(app.preparing(), "prompts are prepared in the background");
    wait_prepared(&mut app, &rx);
    assert!(app.runs.is_empty(), "an empty cache scores nothing");
    assert!(
        matches!(&app.status, Status::Info(m) if m == "prompts ready · no cached replies for template official"),
        "{:?}",
        app.status
    );

    settled_keys(&mut app, &rx, "r");
    assert!(app.progress.is_some(), "{:?}", app.status);
    finish_run(&mut app, &rx);
    assert!(
        matches!(&app.status, Status::Info(m) if m.starts_with("run done: done 1/1 · in flight 0 · failed 0 · cached 0 · 120 tokens") && m.contains("saved as session virtualhome")),
        "{:?}",
        app.status
    );
    assert_eq!(server.requests(), 1);
    let saved = store_sessions(&sessions);
    assert_eq!(saved.len(), 1, "the run was saved as a session");
    let session = Store::new(&sessions).load(&saved[0]).unwrap();
    assert_eq!(session.meta.status, SessionStatus::Finished);
    assert_eq!(session.records.len(), 1);
    assert_eq!(session.records[0].reply_text(), Some(WASHER_ON));
    settled_keys(&mut app, &rx, "3");
    let first = app.detail_text();
    assert!(first.contains("Items: 1 matched"), "{first}");

    // A second template: another prompt, so another request and reply.
    settled_keys(&mut app, &rx, "t");
    let template = app.template.clone();
    assert_ne!(template, "official");
    settled_keys(&mut app, &rx, "r");
    finish_run(&mut app, &rx);
    assert_eq!(server.requests(), 2);
    let second = app.detail_text();
    assert!(second.contains("Items: 4 matched"), "{second}");
    settled_keys(&mut app, &rx, "5");
    let metrics = app.detail_text();
    assert!(metrics.contains("baseline run 1"), "{metrics}");
    assert!(
        metrics.contains("fixed 0") && metrics.contains("broke 0"),
        "{metrics}"
    );
    assert!(
        metrics.lines().any(|l| l.contains('+') && l.contains('▁')),
        "a rising metric with its sparkline:\n{metrics}"
    );
    settled_keys(&mut app, &rx, "b");
    insta::assert_snapshot!("run_metrics", screen(&app, 120, 36));
    // Pictures: the headline metric per run (baseline and current marked),
    // the error categories against the baseline, the per-instance strip.
    settled_keys(&mut app, &rx, "7");
    let s = screen(&app, 120, 36);
    assert!(
        s.contains("b baseline") && s.contains("error categories"),
        "{s}"
    );
    assert!(
        s.contains("✗✗ scene_1_27_2"),
        "the strip: failed in both runs:\n{s}"
    );
    let charts = app.detail_text();
    assert!(
        charts.contains("all_f1 over the runs: run 1b 33.3 · run 2* 88.9"),
        "{charts}"
    );
    insta::assert_snapshot!("charts", s);
    settled_keys(&mut app, &rx, "c");
    let category = app
        .list
        .category
        .clone()
        .expect("c picks the first category");
    assert!(app.list.visible().len() < app.set.len());
    insta::assert_snapshot!("charts_category", screen(&app, 120, 36));
    assert!(charts.contains(&category), "{charts}");
    settled_keys(&mut app, &rx, "c");
    while app.list.category.is_some() {
        settled_keys(&mut app, &rx, "c");
    }
    settled_keys(&mut app, &rx, "4");
    assert!(
        app.detail_text().contains("Changes since run 1"),
        "{}",
        app.detail_text()
    );

    // Back to the official template: its reply is cached, rescored at once.
    let runs = app.runs.len();
    while app.template != "official" {
        settled_keys(&mut app, &rx, "t");
    }
    assert_eq!(app.runs.len(), runs + 1);
    assert_eq!(app.current_run().unwrap().source, Source::Cache);
    assert_eq!(server.requests(), 2, "nothing sent for a cached prompt");
    settled_keys(&mut app, &rx, "r");
    finish_run(&mut app, &rx);
    assert_eq!(
        server.requests(),
        2,
        "a run of a cached prompt is answered by the cache"
    );
    assert_info(&app, "failed 0 · cached 1");

    // Saved sessions reopen as runs: the first one, compared with the last.
    assert_eq!(store_sessions(&sessions).len(), 3);
    let runs = app.runs.len();
    settled_keys(&mut app, &rx, "S");
    assert!(app.picker.is_some());
    insta::assert_snapshot!("sessions", redact(&screen(&app, 120, 12)));
    settled_keys(&mut app, &rx, "jj");
    live_press(&mut app, &rx, KeyCode::Enter);
    assert!(app.picker.is_none());
    assert_eq!(app.runs.len(), runs + 1);
    let reopened = app.current_run().unwrap();
    assert!(matches!(&reopened.source, Source::Session(n) if *n == store_sessions(&sessions)[0]));
    assert_eq!(
        reopened.replies.values().next().map(String::as_str),
        Some(WASHER_ON)
    );
}

/// The session names in the store, oldest first.
fn store_sessions(dir: &Path) -> Vec<String> {
    Store::new(dir)
        .list()
        .unwrap()
        .into_iter()
        .map(|m| m.unwrap().name)
        .collect()
}

/// Session names carry the UTC time, the status line the elapsed time,
/// editor titles a temporary path: masked for snapshots.
fn redact(screen: &str) -> String {
    let time = regex::Regex::new(r"\d{8}-\d{6}(-\d+)?").unwrap();
    let secs = regex::Regex::new(r"\d+\.\d s").unwrap();
    let tmp = regex::Regex::new(r"/tmp/\.tmp\w+").unwrap();
    let date = regex::Regex::new(r"\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2}").unwrap();
    let s = time.replace_all(screen, "<time>");
    let s = date.replace_all(&s, "<date>");
    let s = secs.replace_all(&s, "<n> s");
    let s = tmp.replace_all(&s, "<tmp>");
    // Column padding follows the longest session name, which gains a `-2`
    // suffix when two sessions start within one second: pad-independent.
    let padding = regex::Regex::new(r" {2,}│").unwrap();
    let s = padding.replace_all(&s, "  │");
    // The name column's width follows the longest name, too.
    let after_time = regex::Regex::new(r"<time> +").unwrap();
    let s = after_time.replace_all(&s, "<time> ");
    let header = regex::Regex::new(r"name +status").unwrap();
    let s = header.replace_all(&s, "name status");
    let trailing = regex::Regex::new(r#"(?m) +"$"#).unwrap();
    trailing.replace_all(&s, "\"").into_owned()
}

#[test]
fn a_run_can_be_cancelled_and_failures_are_reported() {
    let server = MockServer::start();
    server.set_latency(Duration::from_secs(30));
    let config = ProviderConfig::ad_hoc(server.base_url(), "mock", None);
    let live = OpenAiCompatible::new(config.clone()).unwrap();
    let conn = Connection {
        config,
        provider: Arc::new(live),
        cache: None,
    };
    let mut app = App::new(data(), DEFAULT_PAIR, None, Some(conn), library()).unwrap();
    let (tx, rx) = channel();
    app.start(tx);
    assert!(
        !app.preparing(),
        "no cache, nothing to rescore, nothing prepared"
    );
    settled_keys(&mut app, &rx, "mmm");
    assert_eq!(app.list.marked().len(), 3);
    settled_keys(&mut app, &rx, "r");
    let start = Instant::now();
    while app
        .progress
        .as_ref()
        .is_some_and(|p| p.progress.in_flight == 0)
    {
        assert!(start.elapsed() < Duration::from_secs(30), "nothing started");
        if let Ok(ev) = rx.recv_timeout(Duration::from_millis(100)) {
            handle(&mut app, ev);
        }
    }
    let s = screen(&app, 160, 20);
    assert!(s.contains("running: done 0/3 · in flight"), "{s}");
    settled_keys(&mut app, &rx, "x");
    finish_run(&mut app, &rx);
    assert!(
        matches!(&app.status, Status::Info(m) if m.starts_with("run cancelled: done 0/3")),
        "{:?}",
        app.status
    );
    assert!(
        app.runs.is_empty(),
        "a run with no replies adds no scored run"
    );
}

#[test]
fn a_ten_thousand_line_reply_scrolls_to_its_end() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("long.json");
    let reply: String = (0..10_000).map(|n| format!("line {n}\n")).collect();
    std::fs::write(
        &file,
        json!([{"identifier": "27_2", "llm_output": reply}]).to_string(),
    )
    .unwrap();
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    app.import(&file.display().to_string());
    keys(&mut app, "4");
    press(&mut app, KeyCode::Tab);
    screen(&app, 100, 30);
    press(&mut app, KeyCode::End);
    let s = screen(&app, 100, 30);
    assert!(s.contains("line 9999"), "{s}");
    assert!(!s.contains("line 9000 "), "{s}");
}

#[test]
fn the_in_tui_editor_saves_and_the_prompt_rerenders_and_the_official_template_is_read_only() {
    let dir = tempfile::tempdir().unwrap();
    let file = mine_template(dir.path(), "Goal: <task_name>.\n");
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, Library::scan(dir.path())).unwrap();
    keys(&mut app, "i");
    assert!(app.editor.is_none(), "official is not a file");
    assert_error(&app, "read-only");
    keys(&mut app, "t2");
    assert_eq!(app.template, "mine");
    assert!(app.detail_text().contains("Goal: Wash clothes."));
    keys(&mut app, "i");
    assert!(app.editor.is_some());
    let ctrl = |app: &mut App, c: char| {
        handle(
            app,
            AppEvent::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL)),
        )
    };
    ctrl(&mut app, 'f');
    keys(&mut app, "Goal");
    press(&mut app, KeyCode::Enter);
    keys(&mut app, "Our ");
    insta::assert_snapshot!("editor", redact(&screen(&app, 100, 20)));
    ctrl(&mut app, 's');
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        format!("{MINE_FRONT}Our Goal: <task_name>.\n")
    );
    press(&mut app, KeyCode::Esc);
    assert!(app.editor.is_none());
    assert!(
        app.detail_text().contains("Our Goal: Wash clothes."),
        "{}",
        app.detail_text()
    );
}

/// A connection to the loopback test server behind a fresh cache in `dir`.
fn mock_connection(server: &MockServer, dir: &Path) -> Connection {
    let cache = Arc::new(Cache::open(dir.join("cache.sqlite")).unwrap());
    let mut config = ProviderConfig::ad_hoc(server.base_url(), "mock", None);
    config.name = "mock".into();
    let live = OpenAiCompatible::new(config.clone()).unwrap();
    let provider = Arc::new(CachedProvider::new(
        Arc::new(live),
        cache.clone(),
        CacheMode::ReadWrite,
    ));
    Connection {
        config,
        provider,
        cache: Some(cache),
    }
}

/// The app on the default pair with `template` and `conn`, saving sessions
/// under `sessions`, started and with its prompts prepared.
fn live_app(
    template: Option<&str>,
    conn: Connection,
    sessions: &Path,
) -> (App, Receiver<AppEvent>) {
    let mut app = App::new(data(), DEFAULT_PAIR, template, Some(conn), library()).unwrap();
    app.store = Some(Store::new(sessions));
    let (tx, rx) = channel();
    app.start(tx);
    wait_prepared(&mut app, &rx);
    (app, rx)
}

fn wait_prepared(app: &mut App, rx: &Receiver<AppEvent>) {
    let start = Instant::now();
    while app.preparing() || !app.jobs.is_empty() {
        assert!(start.elapsed() < Duration::from_secs(120), "never prepared");
        if let Ok(ev) = rx.recv_timeout(Duration::from_millis(200)) {
            handle(app, ev);
        }
    }
}

fn clear_input(app: &mut App) {
    let n = app.input.as_ref().map_or(0, |(_, t)| t.chars().count());
    for _ in 0..n {
        press(app, KeyCode::Backspace);
    }
}

#[test]
fn flags_exclude_instances_mcnemar_is_shown_the_winner_exports_and_sessions_sort() {
    let server = MockServer::start();
    server.push(completion(WASHER_ON));
    server.push(completion(WASHER_FULL));
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions");
    let (mut app, rx) = live_app(None, mock_connection(&server, dir.path()), &sessions);
    settled_keys(&mut app, &rx, "r");
    finish_run(&mut app, &rx);
    settled_keys(&mut app, &rx, "t");
    let winner = app.template.clone();
    settled_keys(&mut app, &rx, "r");
    finish_run(&mut app, &rx);
    assert_eq!(server.requests(), 2);

    // McNemar over the one paired instance: it failed both times, p = 1.
    settled_keys(&mut app, &rx, "5");
    let metrics = app.detail_text();
    assert!(
        metrics.contains("McNemar exact p = 1.0000 · 0 fixed vs 0 broke among 1 paired"),
        "{metrics}"
    );

    // Flag the instance: a note, excluded, marked in the list, counted again, unflagged.
    let id = app.selected().unwrap().id.to_string();
    settled_keys(&mut app, &rx, "F");
    settled_keys(&mut app, &rx, "the goal names the wrong washer");
    live_press(&mut app, &rx, KeyCode::Enter);
    assert_info(&app, "flagged as an annotation error");
    let flags = Store::new(&sessions).flags(DEFAULT_PAIR).unwrap();
    assert_eq!(
        flags.get(&id).unwrap().note,
        "the goal names the wrong washer"
    );
    assert!(app.excluded().contains(&id));
    assert_eq!(app.current_run().unwrap().excluded, vec![id.clone()]);
    let metrics = app.detail_text();
    assert!(
        metrics.contains("excluded 1 flagged as annotation errors"),
        "{metrics}"
    );
    assert!(
        metrics.contains("among 0 paired (1 flagged excluded)"),
        "{metrics}"
    );
    let s = screen(&app, 120, 20);
    assert!(s.contains(&format!("⚑✗  80% ✗✗ {id}")), "{s}");
    // The ablation table's summaries follow the flags (refreshed on opening).
    settled_keys(&mut app, &rx, "S");
    let rows = &app.picker.as_ref().unwrap().table.rows;
    assert_eq!(rows.len(), 2);
    assert!(
        rows.iter().all(|r| r.excluded == 1),
        "{:?}",
        rows.iter().map(|r| r.excluded).collect::<Vec<_>>()
    );
    live_press(&mut app, &rx, KeyCode::Esc);
    settled_keys(&mut app, &rx, "F");
    assert!(!app.excluded().contains(&id));
    assert!(app.current_run().unwrap().excluded.is_empty());
    assert!(!app.detail_text().contains("excluded 1 flagged"));
    settled_keys(&mut app, &rx, "F");
    assert!(
        Store::new(&sessions)
            .flags(DEFAULT_PAIR)
            .unwrap()
            .flags
            .is_empty()
    );

    // W: the winner's session (a run through the provider) becomes a batch config.
    settled_keys(&mut app, &rx, "W");
    assert_eq!(
        app.input.as_ref().map(|(_, t)| t.as_str()),
        Some("run.toml")
    );
    clear_input(&mut app);
    let out = dir.path().join("winner.toml");
    settled_keys(&mut app, &rx, &out.display().to_string());
    live_press(&mut app, &rx, KeyCode::Enter);
    until(&mut app, &rx, "exported", |a| a.jobs.is_empty());
    assert!(
        matches!(&app.status, Status::Info(m) if m.contains(&format!("(template {winner}, 1 ids) exported")) && m.contains("eaiw batch --config")),
        "{:?}",
        app.status
    );
    let config = eaiw::session::export::BatchConfig::read(&out).unwrap();
    assert_eq!(config.pairs[0].template, winner);
    assert_eq!(config.pairs[0].ids, std::slice::from_ref(&id));
    assert_eq!(config.provider.name, "mock");

    // S: the ablation table, newest first, sorted by another column and reversed.
    settled_keys(&mut app, &rx, "S");
    let p = app.picker.as_ref().unwrap();
    assert_eq!(p.table.rows.len(), 2);
    assert!(
        p.table.rows.iter().all(|r| r.excluded == 0),
        "unflagged again"
    );
    assert_eq!(p.sort_column(), "date");
    assert_eq!(p.table.rows[0].template, winner);
    insta::assert_snapshot!("ablation", redact(&screen(&app, 160, 12)));
    settled_keys(&mut app, &rx, "<");
    assert_eq!(app.picker.as_ref().unwrap().sort_column(), "scored");
    settled_keys(&mut app, &rx, ">>");
    assert_eq!(app.picker.as_ref().unwrap().sort_column(), "name");
    assert!(
        screen(&app, 100, 12).contains("name ▼"),
        "the sort column stays on screen"
    );
    settled_keys(&mut app, &rx, "r");
    let p = app.picker.as_ref().unwrap();
    assert!(!p.descending);
    assert!(p.table.rows[0].name < p.table.rows[1].name);
    let first = p.table.rows[0].name.clone();
    live_press(&mut app, &rx, KeyCode::Enter);
    assert!(matches!(&app.current_run().unwrap().source, Source::Session(n) if *n == first));

    // W exports the reopened session, whatever template is chosen: named
    // before writing, written in the background, with the session's ids.
    let reopened = Store::new(&sessions).load(&first).unwrap().meta;
    settled_keys(&mut app, &rx, "W");
    let s = screen(&app, 200, 20);
    assert!(
        s.contains(&format!("export session {first} as a batch config")),
        "{s}"
    );
    clear_input(&mut app);
    let out = dir.path().join("reopened.toml");
    settled_keys(&mut app, &rx, &out.display().to_string());
    press(&mut app, KeyCode::Enter);
    let s = screen(&app, 200, 20);
    assert!(
        s.contains(&format!("exporting session {first} to")),
        "a spinner while it runs:\n{s}"
    );
    until(&mut app, &rx, "exported", |a| a.jobs.is_empty());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with(&format!("# Batch config exported from session `{first}`")),
        "{text}"
    );
    let config = eaiw::session::export::BatchConfig::read(&out).unwrap();
    assert_eq!(config.pairs[0].template, reopened.template.name);
    assert_eq!(config.pairs[0].ids, reopened.instances);
    assert!(!config.pairs[0].ids.is_empty());

    // Without a session of the template, W plans the template over every instance.
    while app.template != "official" {
        settled_keys(&mut app, &rx, "t");
    }
    assert_eq!(app.current_run().unwrap().source, Source::Cache);
    settled_keys(&mut app, &rx, "W");
    clear_input(&mut app);
    let out = dir.path().join("official.toml");
    settled_keys(&mut app, &rx, &out.display().to_string());
    live_press(&mut app, &rx, KeyCode::Enter);
    until(&mut app, &rx, "exported", |a| a.jobs.is_empty());
    let config = eaiw::session::export::BatchConfig::read(&out).unwrap();
    assert_eq!(config.pairs[0].template, "official");
    assert!(config.pairs[0].ids.is_empty(), "every instance");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with(
            "# Batch config exported from template `official` (every instance; no session)"
        ),
        "{text}"
    );
}

#[test]
fn an_import_is_saved_as_a_session_and_export_needs_a_provider() {
    let dir = tempfile::tempdir().unwrap();
    let file = washer_outputs(dir.path());
    let sessions = dir.path().join("sessions");
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    app.store = Some(Store::new(&sessions));
    app.import(&file.display().to_string());
    assert!(
        matches!(&app.status, Status::Info(m) if m.contains("saved as session virtualhome_goal_interpretation-import-outputs-") && m.contains("(1 records)")),
        "{:?}",
        app.status
    );
    let saved = store_sessions(&sessions);
    assert_eq!(saved.len(), 1);
    let session = Store::new(&sessions).load(&saved[0]).unwrap();
    assert_eq!(session.meta.status, SessionStatus::Finished);
    assert!(
        matches!(&session.meta.source, eaiw::session::Source::Import { file: f } if *f == file.display().to_string())
    );
    assert_eq!(session.records[0].identifier, "scene_1_27_2");
    assert!(
        session.records[0].score.is_some(),
        "scored, not just stored"
    );
    assert_eq!(session.meta.summary.as_ref().unwrap().scored, 1);
    keys(&mut app, "S");
    assert_eq!(app.picker.as_ref().unwrap().table.rows.len(), 1);
    press(&mut app, KeyCode::Esc);

    // Tab 6 reads the saved import; W exports it as `eaiw export` would: refused.
    keys(&mut app, "6");
    assert!(
        !app.detail_text().contains("not a saved session"),
        "{}",
        app.detail_text()
    );
    keys(&mut app, "W");
    press(&mut app, KeyCode::Enter);
    assert_error(&app, "is an import (no provider)");
}

#[test]
fn behavior_simulated_scores_and_the_transition_planner_are_named() {
    use eaiw::data::{Env, Pair, Task};
    let dir = tempfile::tempdir().unwrap();
    for (pair, reply) in [
        (Pair::new(Env::Behavior, Task::ActionSequencing), "[]"),
        (
            Pair::new(Env::VirtualHome, Task::TransitionModeling),
            "nothing",
        ),
    ] {
        let mut app = App::new(data(), pair, None, None, library()).unwrap();
        let id = app.set.at(0).unwrap().id.package_form(pair.task);
        let file = dir.path().join(format!("{}.json", pair.file_stem()));
        std::fs::write(
            &file,
            json!([{"identifier": id, "llm_output": reply}]).to_string(),
        )
        .unwrap();
        app.import(&file.display().to_string());
        let status = match &app.status {
            Status::Info(m) => m.clone(),
            Status::Error(e) => panic!("{e}"),
        };
        keys(&mut app, "5");
        let metrics = app.detail_text();
        // Every metric's value lines up under the header, however long its name.
        let header = metrics
            .lines()
            .find(|l| l.starts_with("official metric"))
            .unwrap();
        let dot = header.find("value").unwrap();
        for line in metrics
            .lines()
            .skip_while(|l| !l.starts_with("official metric"))
            .skip(1)
            .take_while(|l| !l.is_empty())
        {
            assert_eq!(line.chars().nth(dot), Some('.'), "misaligned:\n{metrics}");
        }
        if pair.env == Env::Behavior {
            for text in [&status, &metrics] {
                assert!(
                    text.contains("eaiw's symbolic BEHAVIOR simulator"),
                    "{text}"
                );
            }
        } else {
            let planner = eaiw::pddl::fast_downward::FastDownward::from_env(
                eaiw::data::cache_dir().ok().as_deref(),
            )
            .is_ok();
            assert_eq!(app.planner(), planner);
            assert_eq!(
                metrics.contains("planner success is not computed"),
                !planner,
                "{metrics}"
            );
        }
    }
}

/// Applies events until `done` holds (or fails after a minute).
fn until(app: &mut App, rx: &Receiver<AppEvent>, what: &str, done: impl Fn(&App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(start.elapsed() < Duration::from_secs(60), "never {what}");
        if let Ok(ev) = rx.recv_timeout(Duration::from_millis(100)) {
            handle(app, ev);
        }
    }
}

#[test]
fn quitting_during_a_run_saves_it_cancelled_and_the_session_table_resumes_it() {
    let server = MockServer::start();
    let dir = tempfile::tempdir().unwrap();
    let sessions = dir.path().join("sessions");
    let (mut app, rx) = live_app(None, mock_connection(&server, dir.path()), &sessions);
    settled_keys(&mut app, &rx, "2");
    let mut prompts = Vec::new();
    for _ in 0..3 {
        prompts.push(app.detail_text());
        settled_keys(&mut app, &rx, "j");
    }
    settled_keys(&mut app, &rx, "gg");
    // A line only the third prompt has: that request hangs.
    let third = prompts[2]
        .lines()
        .find(|l| l.len() > 12 && !prompts[0].contains(l) && !prompts[1].contains(l))
        .expect("a line of the third prompt alone")
        .trim()
        .to_string();
    server.when_prompt_contains(&third, Behavior::Hang);
    settled_keys(&mut app, &rx, "mmm");
    settled_keys(&mut app, &rx, "r");
    until(&mut app, &rx, "answered two", |a| {
        a.progress
            .as_ref()
            .is_some_and(|p| p.replies.len() == 2 && p.progress.in_flight == 1)
    });
    settled_keys(&mut app, &rx, "q");
    assert!(!app.quit, "q during a run cancels it first");
    until(&mut app, &rx, "quit", |a| a.quit);
    let name = store_sessions(&sessions).pop().unwrap();
    let session = Store::new(&sessions).load(&name).unwrap();
    assert_eq!(session.meta.status, SessionStatus::Cancelled);
    assert_eq!((session.done().len(), session.meta.instances.len()), (2, 3));

    // Another sitting: the table says cancelled, R asks for the missing one.
    server.clear_rules();
    let (mut app, rx) = live_app(None, mock_connection(&server, dir.path()), &sessions);
    settled_keys(&mut app, &rx, "S");
    let s = screen(&app, 200, 12);
    assert!(s.contains("cancelled"), "{s}");
    let sent = server.requests();
    settled_keys(&mut app, &rx, "R");
    assert!(app.progress.is_some(), "{:?}", app.status);
    finish_run(&mut app, &rx);
    assert_eq!(
        server.requests(),
        sent + 1,
        "only the missing instance is asked"
    );
    let session = Store::new(&sessions).load(&name).unwrap();
    assert_eq!(session.meta.status, SessionStatus::Finished);
    assert_eq!(session.done().len(), 3);
    assert_eq!(app.current_run().unwrap().replies.len(), 3);
}

#[test]
fn the_session_table_names_sessions_hides_empty_ones_and_archives_and_deletes() {
    let dir = tempfile::tempdir().unwrap();
    let file = washer_outputs(dir.path());
    let sessions = dir.path().join("sessions");
    let store = Store::new(&sessions);
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    app.store = Some(Store::new(&sessions));
    app.import(&file.display().to_string());
    app.import(&file.display().to_string());
    let meta = eaiw::session::SessionMeta::new(
        "cancelled-before-any-reply",
        DEFAULT_PAIR,
        eaiw::session::Source::Run,
        eaiw::session::TemplateInfo::imported(),
    );
    let mut w = store.create(meta).unwrap();
    w.update_meta(|m| m.status = SessionStatus::Cancelled)
        .unwrap();
    drop(w);

    keys(&mut app, "S");
    let rows = |app: &App| app.picker.as_ref().unwrap().table.rows.len();
    assert_eq!(rows(&app), 2, "the empty session is hidden");
    let s = redact(&screen(&app, 160, 12));
    assert!(s.contains("1 empty hidden"), "{s}");
    insta::assert_snapshot!("sessions_named", s);
    keys(&mut app, "a");
    assert_eq!(rows(&app), 3);
    assert!(screen(&app, 160, 12).contains("cancelled-before-any-reply"));
    keys(&mut app, "a");
    assert_eq!(rows(&app), 2);

    let first = app.picker.as_ref().unwrap().table.rows[0].name.clone();
    keys(&mut app, "A");
    assert!(
        sessions
            .join(".archive")
            .join(&first)
            .join("meta.json")
            .is_file(),
        "{:?}",
        app.status
    );
    assert!(!store_sessions(&sessions).contains(&first));
    assert_eq!(rows(&app), 1);
    let second = app.picker.as_ref().unwrap().table.rows[0].name.clone();
    keys(&mut app, "D");
    assert!(store.exists(&second), "one D only asks");
    keys(&mut app, "D");
    assert!(!store.exists(&second), "{:?}", app.status);
    assert_eq!(store_sessions(&sessions), ["cancelled-before-any-reply"]);
}

#[test]
fn behavior_steps_read_like_virtualhome_ones_with_their_state_changes() {
    use eaiw::data::{Env, InstanceData, Pair, Task};
    let pair = Pair::new(Env::Behavior, Task::ActionSequencing);
    let mut app = App::new(data(), pair, None, None, library()).unwrap();
    let inst = app.set.at(0).unwrap().clone();
    let InstanceData::BehaviorActionSequencing(a) = &inst.data else {
        panic!("BEHAVIOR action sequencing")
    };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bh.json");
    let reply = serde_json::to_string(&a.human_actions).unwrap();
    std::fs::write(
        &file,
        json!([{"identifier": inst.id.package_form(pair.task), "llm_output": reply}]).to_string(),
    )
    .unwrap();
    app.import(&file.display().to_string());
    keys(&mut app, "3");
    let text = app.detail_text();
    let steps = text.split("Executed steps").nth(1).unwrap_or_default();
    assert!(steps.contains("    0 ") && steps.contains("  ✓"), "{text}");
    assert!(
        !steps.contains("\"execution_success\""),
        "not raw JSON:\n{text}"
    );
    assert!(
        steps.lines().any(|l| l.starts_with("        ")
            && (l.contains(": +") || l.contains("        + ") || l.contains("        - "))),
        "the state changes under the steps:\n{text}"
    );
}

#[test]
fn an_import_scores_in_the_background_while_keys_keep_working() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("outputs.json");
    let set = data().pair(DEFAULT_PAIR).unwrap();
    let all: Vec<serde_json::Value> = set
        .iter()
        .map(|i| json!({"identifier": i.id.to_string(), "llm_output": WASHER_ON}))
        .collect();
    std::fs::write(&file, serde_json::Value::from(all).to_string()).unwrap();
    let mut app = App::new(data(), DEFAULT_PAIR, None, None, library()).unwrap();
    let (tx, rx) = channel();
    app.start(tx);
    app.import(&file.display().to_string());
    assert!(!app.jobs.is_empty(), "scoring is a background job");
    assert!(app.runs.is_empty(), "nothing scored on the UI thread");
    let s = screen(&app, 140, 20);
    assert!(
        s.contains(&format!("scoring {}", file.display())) && s.contains("Esc cancels"),
        "{s}"
    );
    keys(&mut app, "jj");
    assert_eq!(app.list.cursor(), 2, "keys move the list while it scores");
    settle(&mut app, &rx);
    assert_eq!(app.current_run().unwrap().report.scored, set.len());

    // Esc cancels a job: its outcome is dropped.
    app.import(&file.display().to_string());
    press(&mut app, KeyCode::Esc);
    assert!(app.jobs.is_empty());
    std::thread::sleep(Duration::from_millis(200));
    for ev in rx.try_iter() {
        handle(&mut app, ev);
    }
    assert_info(&app, "cancelled 1 background job");
}

/// A prompt file of VirtualHome goal interpretation: the package's prompts
/// of three dev instances, and two prompt-only entries (other scenes, their
/// prompts marked so that every request differs).
fn prompt_file(dir: &Path) -> (std::path::PathBuf, Vec<(String, String)>) {
    let data = data();
    let pair = DEFAULT_PAIR;
    let set = data.pair(pair).unwrap();
    let choice =
        eaiw::template::select::Choice::resolve(&data, &library(), pair, "official").unwrap();
    let vars = eaiw::run::vars::variables(&data, pair).unwrap();
    let mut entries: Vec<(String, String)> = (0..5)
        .map(|i| {
            let inst = set.at(i).unwrap();
            (
                inst.id.to_string(),
                choice.render(&vars, inst).unwrap().user,
            )
        })
        .collect();
    for (n, e) in entries.iter_mut().skip(3).enumerate() {
        let scene = n + 2;
        e.0 = format!("scene_{scene}_{}", e.0.strip_prefix("scene_1_").unwrap());
        e.1 = format!("(scene {scene}) {}", e.1);
    }
    let list: Vec<serde_json::Value> = entries
        .iter()
        .map(|(i, p)| json!({"identifier": i, "llm_prompt": p}))
        .collect();
    let path = dir.join("virtualhome_goal_interpretation_prompts.json");
    std::fs::write(&path, serde_json::to_string_pretty(&list).unwrap()).unwrap();
    (path, entries)
}

#[test]
fn a_prompt_file_lists_its_instances_and_challenge_sends_its_prompts_verbatim() {
    let server = MockServer::start();
    let dir = tempfile::tempdir().unwrap();
    let (file, entries) = prompt_file(dir.path());
    let conn = mock_connection(&server, dir.path());
    let sessions = dir.path().join("sessions");
    let (mut app, rx) = live_app(Some("challenge"), conn, &sessions);
    app.use_prompts(eaiw::tui::scope::PromptSource::File(file.clone()));
    assert_eq!(app.rows(), 5);
    assert!(
        matches!(&app.status, Status::Info(m) if m.ends_with(": 5 instances, 2 without ground truth")),
        "{:?}",
        app.status
    );
    let shown = screen(&app, 140, 30);
    assert!(shown.contains("instances 5 · 2 no ground truth"), "{shown}");
    assert_eq!(shown.matches("no ground truth").count(), 3, "{shown}");
    assert!(
        shown.contains("scene_2_") && shown.contains("scene_3_"),
        "{shown}"
    );

    // The first row, a dev instance: `challenge` shows the file's prompt.
    settled_keys(&mut app, &rx, "2");
    assert!(
        app.detail_text().contains(entries[0].1.trim_end()),
        "{}",
        app.detail_text()
    );

    // A prompt-only instance: no ground truth, and its prompt is the file's.
    keys(&mut app, ":");
    keys(&mut app, &entries[3].0);
    press(&mut app, KeyCode::Enter);
    assert!(app.selected().is_none(), "prompt-only: no dev instance");
    settled_keys(&mut app, &rx, "1");
    assert!(
        app.detail_text().contains("No ground truth"),
        "{}",
        app.detail_text()
    );
    settled_keys(&mut app, &rx, "2");
    assert!(
        app.detail_text().contains(entries[3].1.trim_end()),
        "{}",
        app.detail_text()
    );

    // All five run; each request carries the file's prompt byte for byte.
    settled_keys(&mut app, &rx, "Mr");
    assert!(app.progress.is_some(), "{:?}", app.status);
    finish_run(&mut app, &rx);
    assert_eq!(server.requests(), 5, "{:?}", app.status);
    let mut sent: Vec<String> = server
        .recorded()
        .iter()
        .map(|r| {
            let body: serde_json::Value = serde_json::from_str(&r.body).unwrap();
            body["messages"].as_array().unwrap().last().unwrap()["content"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    let mut want: Vec<String> = entries.iter().map(|(_, p)| p.clone()).collect();
    sent.sort();
    want.sort();
    assert_eq!(sent, want);

    // The session holds all five; the two prompt-only ones unscored.
    let saved = store_sessions(&sessions);
    assert_eq!(saved.len(), 1);
    let session = Store::new(&sessions).load(&saved[0]).unwrap();
    assert_eq!(session.records.len(), 5);
    assert_eq!(
        session
            .records
            .iter()
            .filter(|r| r.no_ground_truth())
            .count(),
        2
    );
    assert_eq!(
        session.meta.prompts.as_deref(),
        Some(file.display().to_string().as_str())
    );
    // The prompt-only reply is in the reply tab; the dev ones are scored.
    settled_keys(&mut app, &rx, "4");
    assert!(
        app.detail_text().contains("echo: (scene 2)"),
        "{}",
        app.detail_text()
    );
    let run = app.current_run().unwrap();
    assert_eq!(run.replies.len(), 5);
    assert_eq!(run.report.instances.len(), 3, "the dev instances scored");
}
