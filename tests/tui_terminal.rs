//! The real `eaiw` binary in a real terminal (tmux): it starts on the default
//! pair, takes keys, and quits cleanly, restoring the terminal.

use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
}

impl Tmux {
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

#[test]
fn the_binary_browses_and_quits_in_a_real_terminal() {
    if Command::new("tmux").arg("-V").output().is_err() {
        eprintln!("skipped: tmux is not installed (.ci/run installs it)");
        return;
    }
    eaiw::data::EaiData::fetch_and_open().expect("the EAI package");
    let tmux = Tmux {
        socket: format!("eaiw-test-{}", std::process::id()),
    };
    let out = tmux.cmd(&[
        "new-session",
        "-d",
        "-s",
        "eaiw",
        "-x",
        "120",
        "-y",
        "32",
        env!("CARGO_BIN_EXE_eaiw"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    tmux.wait_for("instances 342");
    tmux.wait_for("virtualhome · goal_interpretation");
    tmux.keys(&[":", "429_1", "Enter"]);
    let screen = tmux.wait_for("jumped to 429_1");
    assert!(
        screen.contains("scene_1_429_1  ·  virtualhome goal_interpretation  ·  Pet cat"),
        "{screen}"
    );

    tmux.keys(&["?"]);
    tmux.wait_for("suspend to the shell");
    tmux.keys(&["?", "]"]);
    tmux.wait_for("virtualhome · subgoal_decomposition");

    tmux.keys(&["q"]);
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
