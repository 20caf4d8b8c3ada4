//! The real TUI app drawn into ratatui's `TestBackend`, driven by key events.

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::tui::app::App;
use eaiw::tui::{AppEvent, DEFAULT_PAIR, draw, handle};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use std::sync::{Arc, OnceLock};

fn data() -> Arc<EaiData> {
    static DATA: OnceLock<Arc<EaiData>> = OnceLock::new();
    DATA.get_or_init(|| Arc::new(EaiData::fetch_and_open().expect("the EAI package")))
        .clone()
}

fn app(pair: Pair) -> App {
    App::new(data(), pair, None, None).unwrap()
}

fn keys(app: &mut App, text: &str) {
    for c in text.chars() {
        press(app, KeyCode::Char(c));
    }
}

fn press(app: &mut App, code: KeyCode) {
    handle(app, AppEvent::Key(KeyEvent::new(code, KeyModifiers::NONE)));
}

fn screen(app: &App, width: u16, height: u16) -> Terminal<TestBackend> {
    let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
    terminal.draw(|f| draw::draw(f, app)).unwrap();
    terminal
}

fn text(terminal: &Terminal<TestBackend>) -> String {
    terminal.backend().to_string()
}

#[test]
fn first_frame_opens_on_virtualhome_goal_interpretation() {
    let app = app(DEFAULT_PAIR);
    insta::assert_snapshot!("first_frame", screen(&app, 110, 30).backend());
}

#[test]
fn jumping_to_pet_cat_shows_its_ground_truth() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, ":429_1");
    press(&mut app, KeyCode::Enter);
    assert_eq!(app.selected().unwrap().id.to_string(), "scene_1_429_1");
    press(&mut app, KeyCode::Tab);
    press(&mut app, KeyCode::PageDown);
    insta::assert_snapshot!("pet_cat_truth", screen(&app, 110, 30).backend());
    let screen_text = text(&screen(&app, 110, 30));
    assert!(
        screen_text.contains("character.65 CLOSE cat.1000"),
        "{screen_text}"
    );
}

#[test]
fn an_unknown_jump_target_is_reported_not_fatal() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, ":scene_2_429_1");
    press(&mut app, KeyCode::Enter);
    let s = text(&screen(&app, 140, 20));
    assert!(s.contains("only scene 1 has public ground truth"), "{s}");
    assert_eq!(app.selected().unwrap().id.to_string(), "scene_1_27_2");
}

#[test]
fn the_filter_narrows_the_list_and_escape_clears_it() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "/pet cat");
    press(&mut app, KeyCode::Enter);
    assert!(app.visible.len() < 342 && !app.visible.is_empty());
    assert!(
        app.visible
            .iter()
            .all(|&i| app.set.at(i).unwrap().task_name == "Pet cat")
    );
    let s = text(&screen(&app, 110, 30));
    assert!(
        s.contains(&format!("instances {}/342 · /pet cat", app.visible.len())),
        "{s}"
    );
    press(&mut app, KeyCode::Esc);
    assert_eq!(app.visible.len(), 342);
}

#[test]
fn switching_task_and_environment_reloads_list_and_detail() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, ":27_2");
    press(&mut app, KeyCode::Enter);
    keys(&mut app, "]");
    assert_eq!(
        app.pair,
        Pair::new(Env::VirtualHome, Task::SubgoalDecomposition)
    );
    assert_eq!(
        app.selected().unwrap().id.to_string(),
        "scene_1_27_2",
        "selection kept"
    );
    assert!(app.detail_text().contains("LTL goal (tl_goal)"));
    keys(&mut app, "2");
    assert!(app.detail_text().contains("Task category is Wash clothes"));
    keys(&mut app, "e");
    assert_eq!(
        app.pair,
        Pair::new(Env::Behavior, Task::SubgoalDecomposition)
    );
    assert_eq!(app.set.len(), 100);
    assert!(app.detail_text().contains("Official prompt: user"));
    keys(&mut app, "[[");
    assert_eq!(app.pair.task, Task::TransitionModeling);
}

#[test]
fn the_official_prompt_tab_says_when_the_package_has_none() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "2");
    assert!(app.detail_text().contains("ships no pre-generated prompt"));
}

#[test]
fn help_lists_every_key_and_what_is_not_built() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "?");
    insta::assert_snapshot!("help", screen(&app, 110, 30).backend());
    keys(&mut app, "q");
    assert!(!app.help && !app.quit, "q closes the overlay first");
}

#[test]
fn keys_of_unbuilt_parts_say_so() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "r");
    let s = text(&screen(&app, 140, 20));
    assert!(
        s.contains("running a template") && s.contains("not built yet"),
        "{s}"
    );
}

#[test]
fn a_tiny_terminal_gets_a_message() {
    let app = app(DEFAULT_PAIR);
    insta::assert_snapshot!("too_small", screen(&app, 40, 8).backend());
}

#[test]
fn scrolling_never_leaves_the_list() {
    let mut app = app(Pair::new(Env::Behavior, Task::ActionSequencing));
    for _ in 0..500 {
        press(&mut app, KeyCode::Down);
    }
    assert_eq!(app.cursor, 99);
    press(&mut app, KeyCode::Home);
    assert_eq!(app.cursor, 0);
    press(&mut app, KeyCode::End);
    let last = app.set.at(99).unwrap().task_name.clone();
    let s = text(&screen(&app, 110, 30));
    assert!(
        s.contains(&format!("│{last}")),
        "the last demo is in view:\n{s}"
    );
}
