//! Live reload: watches a template directory (notify with the full debouncer,
//! so saves by rename and bursts of writes become one event per file) and
//! sends a [`Reload`] per changed template file. A file that does not compile
//! is reported with its error and the last version that did, which stays in use.

use super::library::{is_template_file, template_files};
use super::{Template, TemplateError};
use notify_debouncer_full::notify::{self, RecursiveMode};
use notify_debouncer_full::{DebounceEventResult, Debouncer, RecommendedCache, new_debouncer};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Duration;

/// What happened to one template file.
#[derive(Debug, Clone)]
pub enum Reload {
    /// The file was created or changed and compiles.
    Updated(Template),
    /// The file was created or changed and does not compile; `last_good` is
    /// the version to keep using, where there was one.
    Broken {
        path: PathBuf,
        error: TemplateError,
        last_good: Option<Template>,
    },
    /// The file is gone (deleted, or renamed away).
    Removed { path: PathBuf },
    /// The watcher itself reported an error (it keeps running).
    WatchError(String),
}

/// A running watcher; dropping it stops watching.
pub struct TemplateWatcher {
    _debouncer: Debouncer<notify::RecommendedWatcher, RecommendedCache>,
}

/// How long a file must be quiet before it is reloaded.
pub const DEBOUNCE: Duration = Duration::from_millis(200);

impl TemplateWatcher {
    /// Watches `dir` (recursively) and returns the watcher and its event stream.
    pub fn start(dir: &Path) -> Result<(TemplateWatcher, Receiver<Reload>), notify::Error> {
        let (tx, rx) = channel();
        let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
        let mut state = State::seed(&dir, tx);
        let mut debouncer = new_debouncer(DEBOUNCE, None, move |res: DebounceEventResult| {
            state.handle(res)
        })?;
        debouncer.watch(&dir, RecursiveMode::Recursive)?;
        Ok((
            TemplateWatcher {
                _debouncer: debouncer,
            },
            rx,
        ))
    }
}

/// The watcher thread's memory: the last good version of every file.
struct State {
    last_good: HashMap<PathBuf, Template>,
    tx: Sender<Reload>,
}

impl State {
    fn seed(dir: &Path, tx: Sender<Reload>) -> State {
        let last_good = template_files(dir)
            .into_iter()
            .filter_map(|p| Template::load(&p).ok().map(|t| (p, t)))
            .collect();
        State { last_good, tx }
    }

    fn handle(&mut self, res: DebounceEventResult) {
        match res {
            Err(errors) => {
                for e in errors {
                    let _ = self.tx.send(Reload::WatchError(e.to_string()));
                }
            }
            Ok(events) => {
                let mut paths: Vec<PathBuf> = Vec::new();
                for ev in events {
                    for p in &ev.paths {
                        if is_template_file(p) && !paths.contains(p) {
                            paths.push(p.clone());
                        }
                    }
                }
                for p in paths {
                    self.reload(p);
                }
            }
        }
    }

    fn reload(&mut self, path: PathBuf) {
        let event = if !path.exists() {
            self.last_good.remove(&path);
            Reload::Removed { path }
        } else {
            match Template::load(&path) {
                Ok(t) => {
                    self.last_good.insert(path, t.clone());
                    Reload::Updated(t)
                }
                Err(error) => Reload::Broken {
                    last_good: self.last_good.get(&path).cloned(),
                    path,
                    error,
                },
            }
        };
        let _ = self.tx.send(event);
    }
}
