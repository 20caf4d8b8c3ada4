//! The real `eaiw` binary in a real terminal (tmux): it starts on the default
//! pair, takes keys, and quits cleanly, restoring the terminal.

use std::process::Command;
use std::time::{Duration, Instant};

mod cli_common;
mod common;

use cli_common::vh_goal;

struct Tmux {
    socket: String,
}

impl Tmux {
    /// A tmux server of its own (`name` in its socket) running `command` in
    /// a detached `width` × 32 session `eaiw`, with the `new-session`
    /// options `extra` (working directory, environment).
    fn start(name: &str, width: u16, extra: &[&str], command: &str) -> Tmux {
        let tmux = Tmux {
            socket: format!("eaiw-test-{name}-{}", std::process::id()),
        };
        let width = width.to_string();
        let mut args = vec!["new-session", "-d", "-s", "eaiw", "-x", &width, "-y", "32"];
        args.extend(extra);
        args.push(command);
        let out = tmux.cmd(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        tmux
    }

    fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("run tmux")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p", "-t", "eaiw"]).stdout)
            .into_owned()
    }

    /// Waits (generously: the machine may be busy) until the screen shows `text`.
    fn wait_for(&self, text: &str) -> String {
        let start = Instant::now();
        loop {
            let screen = self.screen();
            if screen.contains(text) {
                return screen;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "never saw `{text}`; screen:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            self.cmd(&["send-keys", "-t", "eaiw", k]);
            std::thread::sleep(Duration::from_millis(60));
        }
    }

    fn alive(&self) -> bool {
        self.cmd(&["has-session", "-t", "eaiw"]).status.success()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
    }
}

/// Waits until the session is gone (eaiw quit).
fn wait_quit(tmux: &Tmux) {
    let start = Instant::now();
    while tmux.alive() {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "eaiw did not quit:\n{}",
            tmux.screen()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn an_outputs_file_is_scored_and_editor_saves_reload_the_template() {
    if common::require_tmux().is_none() {
        return;
    }
    eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("templates/virtualhome/goal_interpretation");
    std::fs::create_dir_all(&folder).unwrap();
    let template = folder.join("persistent_actions.md");
    std::fs::copy(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/templates/virtualhome/goal_interpretation/persistent_actions.md"
        ),
        &template,
    )
    .unwrap();
    let outputs = dir.path().join("outputs.json");
    std::fs::write(
        &outputs,
        r#"[{"identifier": "27_2", "llm_output": "{\"node goals\": [{\"name\": \"washing_machine\", \"state\": \"ON\"}], \"edge goals\": [], \"action goals\": []}"}]"#,
    )
    .unwrap();
    // The "editor": appends a line to the file it is given, as a user would.
    let editor = dir.path().join("editor.sh");
    std::fs::write(
        &editor,
        "#!/bin/sh\necho 'Appended in the outside editor.' >> \"$1\"\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&editor, std::fs::Permissions::from_mode(0o755)).unwrap();

    let command = format!(
        "{} tui --replay {}",
        env!("CARGO_BIN_EXE_eaiw"),
        outputs.display()
    );
    let dir_arg = dir.path().display().to_string();
    let editor_env = format!("EDITOR={}", editor.display());
    let tmux = Tmux::start(
        "ed",
        130,
        &["-c", &dir_arg, "-e", &editor_env, "-e", "VISUAL="],
        &command,
    );
    let screen = tmux.wait_for("scored imported");
    assert!(screen.contains("✗  20% scene_1_27_2"), "{screen}");
    tmux.keys(&["3"]);
    tmux.wait_for("Items: 1 matched");

    tmux.keys(&["t"]);
    tmux.wait_for("template: persistent_actions");
    tmux.keys(&["E"]);
    tmux.wait_for("reloaded");
    let text = std::fs::read_to_string(&template).unwrap();
    assert!(
        text.ends_with("Appended in the outside editor.\n"),
        "{text}"
    );
    let screen = tmux.wait_for("instances 342");
    assert!(screen.contains("template: persistent_actions"), "{screen}");
    tmux.keys(&["q"]);
    wait_quit(&tmux);
}

#[test]
fn the_binary_browses_and_quits_in_a_real_terminal() {
    if common::require_tmux().is_none() {
        return;
    }
    eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let tmux = Tmux::start("browse", 120, &[], env!("CARGO_BIN_EXE_eaiw"));

    tmux.wait_for("instances 342");
    tmux.wait_for("virtualhome · goal_interpretation");
    tmux.keys(&[":", "429_1", "Enter"]);
    let screen = tmux.wait_for("jumped to 429_1");
    assert!(
        screen.contains("scene_1_429_1  ·  virtualhome goal_interpretation  ·  Pet cat"),
        "{screen}"
    );

    tmux.keys(&["?"]);
    tmux.wait_for("moving");
    tmux.keys(&["End"]);
    tmux.wait_for("suspend to the shell");
    tmux.keys(&["?", "]"]);
    tmux.wait_for("virtualhome · subgoal_decomposition");

    tmux.keys(&["q"]);
    wait_quit(&tmux);
}

#[test]
fn a_prompts_dir_shows_its_instances_and_pairs_without_a_file_show_the_dev_set() {
    if common::require_tmux().is_none() {
        return;
    }
    eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let dir = tempfile::tempdir().unwrap();
    let file = dir
        .path()
        .join("virtualhome_goal_interpretation_prompts.json");
    cli_common::succeed(
        cli_common::eaiw(&vh_goal(
            &["prompts"],
            &[
                "--template",
                "official",
                "--ids",
                "27_2,417_1,429_1",
                "--out",
            ],
        ))
        .arg(&file),
    );
    // The third entry becomes an evaluation-phase instance of scene 4.
    let mut list: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    list[2]["identifier"] = "scene_4_429_1".into();
    std::fs::write(&file, list.to_string()).unwrap();

    let binary = format!(
        "{} tui --prompts-dir {}",
        env!("CARGO_BIN_EXE_eaiw"),
        dir.path().display()
    );
    let tmux = Tmux::start("prompts", 120, &[], &binary);
    let screen = tmux.wait_for("instances 3 · 1 no ground truth");
    assert!(
        screen.contains("scene_4_429_1  no ground truth"),
        "{screen}"
    );
    tmux.keys(&[":", "scene_4_429_1", "Enter"]);
    tmux.wait_for("No ground truth: scene_4_429_1 is in the prompt file");
    // A pair without a file in the directory: its dev set.
    tmux.keys(&["]"]);
    tmux.wait_for("has no prompt file for virtualhome subgoal_decomposition");
    tmux.wait_for("instances 338");
    tmux.keys(&["["]);
    tmux.wait_for("instances 3 · 1 no ground truth");
    tmux.keys(&["q"]);
    wait_quit(&tmux);
}

/// A line only the third instance's official prompt of VirtualHome goal
/// interpretation has (its request is made to hang).
fn third_prompt_line() -> String {
    use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
    let data = eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let mut app = eaiw::tui::app::App::new(
        std::sync::Arc::new(data),
        eaiw::tui::DEFAULT_PAIR,
        None,
        None,
        eaiw::template::Library::default(),
    )
    .unwrap();
    let prompt = |app: &mut eaiw::tui::app::App| {
        let text = app.detail_text();
        let down = KeyEvent::new(KeyCode::Char('j'), KeyModifiers::NONE);
        eaiw::tui::handle(app, eaiw::tui::AppEvent::Key(down));
        text
    };
    let two = KeyEvent::new(KeyCode::Char('2'), KeyModifiers::NONE);
    eaiw::tui::handle(&mut app, eaiw::tui::AppEvent::Key(two));
    let (a, b, c) = (prompt(&mut app), prompt(&mut app), prompt(&mut app));
    c.lines()
        .find(|l| l.len() > 12 && !a.contains(l) && !b.contains(l))
        .expect("a line of the third prompt alone")
        .trim()
        .to_string()
}

#[test]
fn q_during_a_run_saves_the_session_as_cancelled() {
    if common::require_tmux().is_none() {
        return;
    }
    use eaiw::llm::mock_server::{Behavior, MockServer};
    let server = MockServer::start();
    server.when_prompt_contains(&third_prompt_line(), Behavior::Hang);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("eaiw.toml"),
        cli_common::provider_toml("mock", &server, "concurrency = 4\nmax_retries = 0\n"),
    )
    .unwrap();
    let sessions = dir.path().join("sessions");
    let command = format!("{} tui --provider mock", env!("CARGO_BIN_EXE_eaiw"));
    let dir_arg = dir.path().display().to_string();
    let sessions_env = format!("EAIW_SESSIONS={}", sessions.display());
    let cache_env = format!(
        "EAIW_LLM_CACHE={}",
        dir.path().join("cache.sqlite").display()
    );
    let tmux = Tmux::start(
        "q",
        160,
        &["-c", &dir_arg, "-e", &sessions_env, "-e", &cache_env],
        &command,
    );
    tmux.wait_for("instances 342");
    tmux.keys(&["m", "m", "m", "r"]);
    tmux.wait_for("done 2/3 · in flight 1");
    tmux.keys(&["q"]);
    wait_quit(&tmux);
    let store = eaiw::session::Store::new(&sessions);
    let metas: Vec<_> = store
        .list()
        .unwrap()
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(metas.len(), 1);
    assert_eq!(metas[0].status, eaiw::session::SessionStatus::Cancelled);
    let session = store.load(&metas[0].name).unwrap();
    assert_eq!(session.done().len(), 2);
}
