//! The real TUI app drawn into ratatui's `TestBackend`, driven by key events.

use eaiw::data::{Env, Pair, Task};
use eaiw::template::Library;
use eaiw::tui::app::App;
use eaiw::tui::{AppEvent, DEFAULT_PAIR, handle};
use ratatui::crossterm::event::KeyCode;

mod tui_common;
use tui_common::{MINE_FRONT, data, keys, library, mine_template, press, screen, terminal};

fn app(pair: Pair) -> App {
    App::new(data(), pair, None, None, library()).unwrap()
}

#[test]
fn first_frame_opens_on_virtualhome_goal_interpretation() {
    let app = app(DEFAULT_PAIR);
    insta::assert_snapshot!("first_frame", terminal(&app, 110, 30).backend());
}

#[test]
fn jumping_to_pet_cat_shows_its_ground_truth() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, ":429_1");
    press(&mut app, KeyCode::Enter);
    assert_eq!(app.selected().unwrap().id.to_string(), "scene_1_429_1");
    press(&mut app, KeyCode::Tab);
    press(&mut app, KeyCode::PageDown);
    insta::assert_snapshot!("pet_cat_truth", terminal(&app, 110, 30).backend());
    let screen_text = screen(&app, 110, 30);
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
    let s = screen(&app, 140, 20);
    assert!(s.contains("only scene 1 has public ground truth"), "{s}");
    assert_eq!(app.selected().unwrap().id.to_string(), "scene_1_27_2");
}

#[test]
fn the_filter_narrows_the_list_and_escape_clears_it() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "/pet cat");
    press(&mut app, KeyCode::Enter);
    assert!(app.list.visible().len() < 342 && !app.list.visible().is_empty());
    assert!(
        app.list
            .visible()
            .iter()
            .all(|&i| app.set.at(i).unwrap().task_name == "Pet cat")
    );
    let s = screen(&app, 110, 30);
    assert!(
        s.contains(&format!(
            "instances {}/342 · /pet cat",
            app.list.visible().len()
        )),
        "{s}"
    );
    press(&mut app, KeyCode::Esc);
    assert_eq!(app.list.visible().len(), 342);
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
    let text = app.detail_text();
    assert!(
        text.contains("── system ──") && text.contains("── user ──"),
        "{text}"
    );
    assert!(
        text.contains("Target Task: assembling_gift_baskets"),
        "{text}"
    );
    keys(&mut app, "[[");
    assert_eq!(app.pair.task, Task::TransitionModeling);
}

#[test]
fn the_official_prompt_of_virtualhome_goal_interpretation_is_the_organizers_template_filled() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "2");
    let text = app.detail_text();
    assert!(text.starts_with("Template `official`"), "{text}");
    assert!(text.contains("Goal name: Wash clothes"), "{text}");
}

#[test]
fn t_cycles_through_the_templates_of_the_pair() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "2t");
    assert_ne!(app.template, "official");
    let text = app.detail_text().to_string();
    assert!(
        text.starts_with(&format!("Template `{}`", app.template)),
        "{text}"
    );
    assert!(
        text.contains("Wash clothes"),
        "rendered for the selected instance:\n{text}"
    );
    let s = screen(&app, 120, 30);
    assert!(s.contains(&format!("template: {}", app.template)), "{s}");
    let count = 1 + app.library.for_pair(DEFAULT_PAIR).count();
    for _ in 1..count {
        keys(&mut app, "t");
    }
    assert_eq!(app.template, "official", "wraps around");
}

#[test]
fn saving_a_template_in_an_editor_reloads_it_live_and_a_broken_save_keeps_the_last_good() {
    use eaiw::template::watch::TemplateWatcher;
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let file = mine_template(dir.path(), "First version for <task_name>.\n");
    let (_watcher, reloads) = TemplateWatcher::start(dir.path()).unwrap();
    let mut app = App::new(
        data(),
        DEFAULT_PAIR,
        Some("mine"),
        None,
        Library::scan(dir.path()),
    )
    .unwrap();
    keys(&mut app, "2");
    assert!(
        app.detail_text()
            .contains("First version for Wash clothes.")
    );

    let wait_until = |app: &mut App, what: &str, done: &dyn Fn(&App) -> bool| {
        let start = Instant::now();
        while !done(app) {
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "no reload: {what}"
            );
            if let Ok(r) = reloads.recv_timeout(Duration::from_millis(200)) {
                handle(app, AppEvent::Template(Box::new(r)));
            }
        }
    };
    std::fs::write(
        &file,
        format!("{MINE_FRONT}Second version for <task_name>.\n"),
    )
    .unwrap();
    wait_until(&mut app, "second version", &|a| {
        a.detail_text().contains("Second version for Wash clothes.")
    });

    std::fs::write(&file, format!("{MINE_FRONT}Broken <task_nmae> here.\n")).unwrap();
    wait_until(&mut app, "broken save", &|a| {
        matches!(&a.status, eaiw::tui::app::Status::Error(_))
    });
    let eaiw::tui::app::Status::Error(msg) = &app.status else {
        unreachable!()
    };
    assert!(
        msg.contains("mine.md:7:") && msg.contains("task_name"),
        "{msg}"
    );
    assert!(
        app.detail_text()
            .contains("Second version for Wash clothes."),
        "last good kept"
    );
}

#[test]
fn help_lists_every_key() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "?");
    insta::assert_snapshot!("help", terminal(&app, 110, 30).backend());
    keys(&mut app, "q");
    assert!(!app.help.open && !app.quit, "q closes the overlay first");
}

#[test]
fn help_scrolls_on_a_small_screen_and_lists_the_template_switch() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "?");
    let first = screen(&app, 60, 15);
    assert!(first.contains("moving"), "{first}");
    assert!(
        !first.contains("quit"),
        "the help is longer than 15 rows:\n{first}"
    );
    let mut seen = first;
    for _ in 0..80 {
        press(&mut app, KeyCode::Down);
        seen.push_str(&screen(&app, 60, 15));
    }
    assert!(seen.contains("t  switch to the next template"), "{seen}");
    assert!(seen.contains("q Ctrl-C  quit"), "{seen}");
    let last = screen(&app, 60, 15);
    press(&mut app, KeyCode::Up);
    assert_ne!(
        screen(&app, 60, 15),
        last,
        "Up scrolls back at once from the end"
    );
    insta::assert_snapshot!("help_small_end", last);
}

#[test]
fn offline_export_and_flags_say_what_they_need_and_running_says_how_to_add_a_provider() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, "W");
    let s = screen(&app, 140, 20);
    assert!(
        s.contains("export template official over every instance as a batch config to: run.toml"),
        "{s}"
    );
    press(&mut app, KeyCode::Enter);
    let s = screen(&app, 200, 20);
    assert!(
        s.contains("exporting the winner: template official has no run through a provider"),
        "{s}"
    );
    keys(&mut app, "F");
    let s = screen(&app, 200, 20);
    assert!(
        s.contains("no session store: flags are saved in the store"),
        "{s}"
    );
    keys(&mut app, "r");
    let s = screen(&app, 160, 20);
    assert!(
        s.contains("offline, no provider: add [providers.NAME] to ./eaiw.toml"),
        "{s}"
    );
}

#[test]
fn a_tiny_terminal_gets_a_message() {
    let app = app(DEFAULT_PAIR);
    insta::assert_snapshot!("too_small", terminal(&app, 40, 8).backend());
}

#[test]
fn scrolling_never_leaves_the_list() {
    let mut app = app(Pair::new(Env::Behavior, Task::ActionSequencing));
    for _ in 0..500 {
        press(&mut app, KeyCode::Down);
    }
    assert_eq!(app.list.cursor(), 99);
    press(&mut app, KeyCode::Home);
    assert_eq!(app.list.cursor(), 0);
    press(&mut app, KeyCode::End);
    let last = app.set.at(99).unwrap().task_name.clone();
    let s = screen(&app, 110, 30);
    assert!(
        s.contains(&format!("│{last}")),
        "the last demo is in view:\n{s}"
    );
}

#[test]
fn every_status_message_is_kept_in_the_log_and_wrapping_toggles() {
    let mut app = app(DEFAULT_PAIR);
    keys(&mut app, ":429_1");
    press(&mut app, KeyCode::Enter);
    keys(&mut app, "v");
    keys(&mut app, "vvvv");
    keys(&mut app, "L");
    let log = app.detail_text();
    assert!(log.contains("jumped to 429_1"), "{log}");
    assert!(log.contains("verdict filter: failed"), "{log}");
    assert!(
        log.contains("offline, no provider"),
        "the first message too:\n{log}"
    );
    assert!(screen(&app, 110, 30).contains("L log"));
    keys(&mut app, "L");
    assert!(
        !app.detail_text().contains("jumped to 429_1"),
        "L goes back"
    );

    keys(&mut app, "2");
    let wrapped = screen(&app, 80, 30);
    keys(&mut app, "w");
    let cut = screen(&app, 80, 30);
    assert_ne!(wrapped, cut, "long prompt lines wrap, then are cut");
    keys(&mut app, "w");
    // The same screen again, but for the status line saying so.
    let body = |s: &str| s.lines().take(29).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&screen(&app, 80, 30)), body(&wrapped));
}
