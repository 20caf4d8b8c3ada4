//! Time to the TUI's first frame (open the cached data, load the default pair,
//! render the selected instance, draw), to redraw after a key, and from a
//! template save to the redrawn screen with all 342 VirtualHome goal
//! interpretation prompts re-rendered and their cached replies rescored.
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

/// Real replies where the shared peer outputs are present, else one valid reply for all.
fn replies() -> HashMap<String, String> {
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/peer-outputs/v2/virtualhome_goal_interpretation_outputs.json");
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
            if app.cursor + 1 == app.visible.len() {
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

criterion_group!(benches, frames);
criterion_main!(benches);
