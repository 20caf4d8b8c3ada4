//! Shared set-up of the tests that drive the TUI app in-process: the EAI data
//! and the repository's templates loaded once, key presses, a frame drawn into
//! ratatui's `TestBackend`, and a template folder of one's own.
#![allow(dead_code)]

use eaiw::data::EaiData;
use eaiw::template::Library;
use eaiw::tui::app::App;
use eaiw::tui::{AppEvent, draw, handle};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

/// The EAI package, fetched and opened once per test binary.
pub fn data() -> Arc<EaiData> {
    static DATA: OnceLock<Arc<EaiData>> = OnceLock::new();
    DATA.get_or_init(|| Arc::new(EaiData::fetch_and_open().expect("the EAI package")))
        .clone()
}

/// The repository's `templates/`.
pub fn library() -> Library {
    Library::scan(&Path::new(env!("CARGO_MANIFEST_DIR")).join("templates"))
}

/// Presses each character of `text` in turn.
pub fn keys(app: &mut App, text: &str) {
    for c in text.chars() {
        press(app, KeyCode::Char(c));
    }
}

pub fn press(app: &mut App, code: KeyCode) {
    handle(app, AppEvent::Key(KeyEvent::new(code, KeyModifiers::NONE)));
}

/// One frame of `app` drawn at `width` × `height`.
pub fn terminal(app: &App, width: u16, height: u16) -> Terminal<TestBackend> {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal.draw(|f| draw::draw(f, app)).unwrap();
    terminal
}

/// The text of one frame of `app`.
pub fn screen(app: &App, width: u16, height: u16) -> String {
    terminal(app, width, height).backend().to_string()
}

/// Writes the markers-dialect template `mine` for VirtualHome goal
/// interpretation under `root` (a template folder), its body `body`; returns
/// the file's path.
pub fn mine_template(root: &Path, body: &str) -> PathBuf {
    let folder = root.join("virtualhome/goal_interpretation");
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join("mine.md");
    std::fs::write(&file, format!("{MINE_FRONT}{body}")).unwrap();
    file
}

/// The front matter `mine_template` writes.
pub const MINE_FRONT: &str =
    "---\nname: mine\ndescription: a test template\ndialect: markers\nmarkers: task_name\n---\n";
