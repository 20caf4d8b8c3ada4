//! Time to the TUI's first frame (open the cached data, load the default pair,
//! render the selected instance, draw) and to redraw after a key.
//! Run: `cargo bench --bench tui_frame`.

use criterion::{Criterion, criterion_group, criterion_main};
use eaiw::data::EaiData;
use eaiw::template::Library;
use eaiw::tui::app::App;
use eaiw::tui::keys::Action;
use eaiw::tui::{DEFAULT_PAIR, draw};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use std::path::Path;
use std::sync::Arc;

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
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
