//! Time to the TUI's first frame (open the cached data, load the default pair,
//! render the selected instance, draw), to redraw after a key, and from a
//! template save to the redrawn screen with all 342 VirtualHome goal
//! interpretation prompts re-rendered and their cached replies rescored; and
//! the key-to-redraw latency while a background job runs — scoring 342
//! imported replies, and scoring a transition-modeling import with the Fast
//! Downward planner (when one is found) — whose maximum over every key is
//! printed (the bar: under 100 ms). Replies come from `../shared/peer-outputs`
//! (`$EAIW_SHARED_DIR` instead), else a short one for every instance.
//! Run: `cargo bench --bench tui_frame`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::EaiData;
use eaiw::llm::{
    Cache, CacheMode, CachedProvider, OpenAiCompatible, Provider, ProviderConfig, Reply,
};
use eaiw::template::select::Choice;
use eaiw::template::{Library, Variables};
use eaiw::tui::app::{App, Connection};
use eaiw::tui::keys::Action;
use eaiw::tui::scores::Source;
use eaiw::tui::{DEFAULT_PAIR, draw, runner};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

/// The template the save benchmark edits (a copy in a temporary library).
const TEMPLATE: &str = "templates/virtualhome/goal_interpretation/persistent_actions.md";

/// `../shared/peer-outputs/v2/<stem>_outputs.json` (or under `$EAIW_SHARED_DIR`).
fn peer_outputs(stem: &str) -> std::path::PathBuf {
    let root = match std::env::var_os("EAIW_SHARED_DIR") {
        Some(d) if !d.is_empty() => std::path::PathBuf::from(d),
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared"),
    };
    root.join(format!("peer-outputs/v2/{stem}_outputs.json"))
}

/// Real replies where the shared peer outputs are present, else one valid reply for all.
fn replies() -> HashMap<String, String> {
    let file = peer_outputs("virtualhome_goal_interpretation");
    match eaiw::task::outputs::read_outputs(&file) {
        Ok(entries) => entries
            .into_iter()
            .filter_map(|e| Some((e.identifier, e.llm_output?)))
            .collect(),
        Err(_) => {
            eprintln!(
                "note: ../shared/peer-outputs absent; every cached reply is the same short one"
            );
            HashMap::new()
        }
    }
}

fn reply(text: String) -> Reply {
    Reply {
        text,
        reasoning: None,
        usage: Default::default(),
        cost_usd: None,
        latency: Duration::ZERO,
        cached: false,
        raw_body: String::new(),
        finish_reason: None,
        model: None,
        attempts: 1,
    }
}

/// An app on the copied template whose 342 prompts all have a cached reply.
fn app_with_cached_replies(data: Arc<EaiData>, dir: &Path) -> (App, std::path::PathBuf) {
    let folder = dir.join("virtualhome/goal_interpretation");
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join("persistent_actions.md");
    std::fs::copy(TEMPLATE, &file).unwrap();
    let library = Library::scan(dir);
    let cache = Arc::new(Cache::open(dir.join("cache.sqlite")).unwrap());
    // Never contacted: every prompt is answered by the cache.
    let config = ProviderConfig::ad_hoc("http://127.0.0.1:9/v1", "bench", None);
    let live = OpenAiCompatible::new(config.clone()).unwrap();
    let choice = Choice::resolve(&data, &library, DEFAULT_PAIR, "persistent_actions").unwrap();
    let vars = Variables::new(&data, DEFAULT_PAIR).unwrap();
    let known = replies();
    let fallback = r#"{"node goals": [{"name": "washing_machine", "state": "ON"}], "edge goals": [], "action goals": []}"#;
    for inst in data.pair(DEFAULT_PAIR).unwrap().iter() {
        let id = inst.id.to_string();
        let prompt = choice.render(&vars, inst).unwrap();
        let request = runner::request(&choice, &inst.id.package_form(DEFAULT_PAIR.task), &prompt);
        let material = live.cache_material(&request).unwrap();
        let text = known
            .get(&id)
            .cloned()
            .unwrap_or_else(|| fallback.to_string());
        cache
            .put(&Cache::key(&material), &material, &reply(text))
            .unwrap();
    }
    let provider = Arc::new(CachedProvider::new(
        Arc::new(live),
        cache.clone(),
        CacheMode::ReadWrite,
    ));
    let conn = Connection {
        config,
        provider,
        cache: Some(cache),
    };
    let app = App::new(
        data,
        DEFAULT_PAIR,
        Some("persistent_actions"),
        Some(conn),
        library,
    )
    .unwrap();
    (app, file)
}

fn frames(c: &mut Criterion) {
    EaiData::fetch_and_open().expect("the EAI package");
    let mut group = c.benchmark_group("tui");
    group.sample_size(20);
    group.bench_function("first frame (open data + load pair + draw)", |b| {
        b.iter(|| {
            let data = Arc::new(EaiData::open_cached().unwrap());
            let app = App::new(
                data,
                DEFAULT_PAIR,
                None,
                None,
                Library::scan(Path::new("templates")),
            )
            .unwrap();
            let mut terminal = Terminal::new(TestBackend::new(160, 48)).unwrap();
            terminal.draw(|f| draw::draw(f, &app)).unwrap();
        })
    });
    let data = Arc::new(EaiData::open_cached().unwrap());
    let mut app = App::new(
        data,
        DEFAULT_PAIR,
        None,
        None,
        Library::scan(Path::new("templates")),
    )
    .unwrap();
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).unwrap();
    group.bench_function("move selection + redraw", |b| {
        b.iter(|| {
            app.update(Action::Down);
            if app.list.cursor() + 1 == app.list.visible().len() {
                app.update(Action::Top);
            }
            terminal.draw(|f| draw::draw(f, &app)).unwrap();
        })
    });

    let dir = tempfile::tempdir().unwrap();
    let (mut app, file) =
        app_with_cached_replies(Arc::new(EaiData::open_cached().unwrap()), dir.path());
    app.update(Action::ShowMetrics);
    // The first save also prepares the variables (once per pair, off the loop in the TUI).
    app.reload_file(&file);
    let run = app.current_run().expect("the cached replies were scored");
    assert_eq!(run.source, Source::Cache);
    assert_eq!(run.replies.len(), 342, "every prompt hit the cache");
    group.bench_function(
        "template save -> re-render + rescore + redraw (342 VH GI, cached replies)",
        |b| {
            b.iter(|| {
                app.reload_file(&file);
                terminal.draw(|f| draw::draw(f, &app)).unwrap();
            })
        },
    );
    group.finish();
}

/// Keys and redraws while background jobs (each an import of `file`,
/// scored off the UI thread) run one after another; the time of each
/// key + redraw, measured only while a job is in flight.
fn latency_during_jobs(pair: eaiw::data::Pair, file: &Path, keys: usize) -> Vec<Duration> {
    use eaiw::tui::{AppEvent, handle};
    use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
    let data = Arc::new(EaiData::open_cached().unwrap());
    let mut app = App::new(data, pair, None, None, Library::default()).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    app.start(tx);
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).unwrap();
    let mut times = Vec::with_capacity(keys);
    let mut jobs = 0;
    while times.len() < keys {
        if app.jobs.is_empty() {
            app.import(&file.display().to_string());
            jobs += 1;
            assert!(!app.jobs.is_empty(), "the import scores in the background");
        }
        for ev in rx.try_iter() {
            handle(&mut app, ev);
        }
        if app.jobs.is_empty() {
            continue;
        }
        let key = KeyEvent::new(
            if times.len() % 40 < 20 {
                KeyCode::Down
            } else {
                KeyCode::Up
            },
            KeyModifiers::NONE,
        );
        let t0 = std::time::Instant::now();
        handle(&mut app, AppEvent::Key(key));
        terminal.draw(|f| draw::draw(f, &app)).unwrap();
        times.push(t0.elapsed());
        std::thread::sleep(Duration::from_millis(5));
    }
    eprintln!("  ({jobs} jobs started)");
    times
}

fn report(what: &str, mut times: Vec<Duration>) {
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1000.0;
    eprintln!(
        "key-to-redraw during {what}: {} keys · median {:.2} ms · p99 {:.2} ms · max {:.2} ms (bar: < 100 ms)",
        times.len(),
        ms(times[times.len() / 2]),
        ms(times[times.len() * 99 / 100]),
        ms(*times.last().unwrap()),
    );
}

/// An outputs file of `pair`: the shared peer outputs, else `reply` for every instance.
fn outputs_file(dir: &Path, pair: eaiw::data::Pair, reply: &str) -> std::path::PathBuf {
    let peer = peer_outputs(&pair.file_stem());
    if peer.is_file() {
        return peer;
    }
    eprintln!("note: {} absent; every reply is the same", peer.display());
    let data = EaiData::open_cached().unwrap();
    let entries: Vec<serde_json::Value> = data
        .pair(pair)
        .unwrap()
        .iter()
        .map(|i| serde_json::json!({"identifier": i.id.package_form(pair.task), "llm_output": reply}))
        .collect();
    let file = dir.join(format!("{}.json", pair.file_stem()));
    std::fs::write(&file, serde_json::Value::from(entries).to_string()).unwrap();
    file
}

fn latency(c: &mut Criterion) {
    use eaiw::data::{Env, Pair, Task};
    EaiData::fetch_and_open().expect("the EAI package");
    let dir = tempfile::tempdir().unwrap();
    let gi = outputs_file(
        dir.path(),
        DEFAULT_PAIR,
        r#"{"node goals": [{"name": "washing_machine", "state": "ON"}], "edge goals": [], "action goals": []}"#,
    );
    report(
        "a scoring job (342 VH goal interpretation replies)",
        latency_during_jobs(DEFAULT_PAIR, &gi, 600),
    );
    let tm = Pair::new(Env::VirtualHome, Task::TransitionModeling);
    if eaiw::pddl::fast_downward::FastDownward::from_env(eaiw::data::cache_dir().ok().as_deref())
        .is_ok()
    {
        let file = outputs_file(dir.path(), tm, "(:action walk_towards)");
        report(
            "a planner job (VH transition modeling, Fast Downward)",
            latency_during_jobs(tm, &file, 300),
        );
    } else {
        eprintln!(
            "note: no Fast Downward (EAIW_FAST_DOWNWARD, or eaiw data fetch): the planner job is not measured"
        );
    }
    let mut group = c.benchmark_group("tui");
    group.sample_size(20);
    let data = Arc::new(EaiData::open_cached().unwrap());
    let mut app = App::new(data, DEFAULT_PAIR, None, None, Library::default()).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    app.start(tx);
    let mut terminal = Terminal::new(TestBackend::new(160, 48)).unwrap();
    group.bench_function("key + redraw while a scoring job runs", |b| {
        b.iter(|| {
            for ev in rx.try_iter() {
                eaiw::tui::handle(&mut app, ev);
            }
            if app.jobs.is_empty() {
                app.import(&gi.display().to_string());
            }
            app.update(Action::Down);
            terminal.draw(|f| draw::draw(f, &app)).unwrap();
        })
    });
    group.finish();
}

criterion_group!(benches, frames, latency);
criterion_main!(benches);
