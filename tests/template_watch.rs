//! Live reload: create, modify (valid and broken), save by rename, delete.
//! Waits for events with generous timeouts; no timing is asserted.

use eaiw::template::watch::{Reload, TemplateWatcher};
use std::path::Path;
use std::sync::mpsc::Receiver;
use std::time::Duration;

const GOOD: &str = "---\ndescription: first\n---\nHello {task_name}\n";

/// The next event about `name`, skipping others (editors' temp files, repeats).
fn next_for(rx: &Receiver<Reload>, name: &str) -> Reload {
    loop {
        let ev = rx
            .recv_timeout(Duration::from_secs(30))
            .unwrap_or_else(|_| panic!("no reload event for {name} within 30 s"));
        let path = match &ev {
            Reload::Updated(t) => t.file.clone(),
            Reload::Broken { path, .. } | Reload::Removed { path } => path.display().to_string(),
            Reload::WatchError(e) => panic!("watcher error: {e}"),
        };
        if Path::new(&path).file_name().and_then(|n| n.to_str()) == Some(name) {
            return ev;
        }
    }
}

#[test]
fn create_modify_break_rename_and_delete_are_reported() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("behavior").join("goal_interpretation");
    std::fs::create_dir_all(&dir).unwrap();
    let (_watcher, rx) = TemplateWatcher::start(root.path()).unwrap();
    let file = dir.join("t.md");

    std::fs::write(&file, GOOD).unwrap();
    match next_for(&rx, "t.md") {
        Reload::Updated(t) => assert_eq!(t.meta.description, "first"),
        other => panic!("expected Updated, got {other:?}"),
    }

    std::fs::write(&file, "---\ndescription: broken\n---\nHello {task_nme}\n").unwrap();
    match next_for(&rx, "t.md") {
        Reload::Broken {
            error, last_good, ..
        } => {
            assert_eq!((error.at.line, error.at.column), (4, 8));
            assert_eq!(error.hint.as_deref(), Some("did you mean `task_name`?"));
            assert_eq!(last_good.unwrap().meta.description, "first");
        }
        other => panic!("expected Broken, got {other:?}"),
    }

    // Save by rename, as many editors do.
    let tmp = dir.join(".t.md.tmp");
    std::fs::write(&tmp, GOOD.replace("first", "renamed")).unwrap();
    std::fs::rename(&tmp, &file).unwrap();
    match next_for(&rx, "t.md") {
        Reload::Updated(t) => assert_eq!(t.meta.description, "renamed"),
        other => panic!("expected Updated after rename, got {other:?}"),
    }

    let moved = dir.join("u.md");
    std::fs::rename(&file, &moved).unwrap();
    let mut saw_removed = false;
    let mut saw_new = false;
    while !(saw_removed && saw_new) {
        let ev = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("rename events");
        match ev {
            Reload::Removed { path } if path.ends_with("t.md") => saw_removed = true,
            Reload::Updated(t) if t.file.ends_with("u.md") => saw_new = true,
            _ => {}
        }
    }

    std::fs::remove_file(&moved).unwrap();
    assert!(matches!(next_for(&rx, "u.md"), Reload::Removed { .. }));
}
