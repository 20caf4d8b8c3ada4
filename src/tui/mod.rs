//! The ratatui front end: state and updates (`app`), keys (`keys`), drawing
//! (`draw`), the template editor (`editor`), scored runs (`scores`) and their
//! views (`inspect`, `reply_view`, `metrics`), background runs (`runner`), and here the
//! terminal lifecycle and the event loop. The loop is generic over the ratatui
//! `Backend`, so tests draw the real app into `TestBackend`; input and
//! background work arrive on one channel, and only the last frame of a burst
//! of events is drawn.

pub mod app;
pub mod charts;
pub mod draw;
pub mod editor;
pub mod event;
pub mod help;
pub mod inspect;
pub mod jobs;
pub mod keys;
pub mod list;
pub mod metrics;
pub mod picker;
pub mod plain;
pub mod prepared;
pub mod reply_view;
pub mod runner;
pub mod scaffold_view;
pub mod scope;
pub mod scores;
pub mod scoring;
pub mod sweep_view;
pub mod trace_view;

use crate::data::{self, DataError, EaiData, Env, Pair, Task};
use crate::llm::{Cache, CacheMode, Config, LlmError, connect};
use crate::template::Library;
use crate::template::library::DEFAULT_DIR;
use crate::template::watch::TemplateWatcher;
use app::{App, Connection};
pub use event::AppEvent;
use ratatui::Terminal;
use ratatui::backend::Backend;
use ratatui::crossterm::event::{self as term, Event, KeyEventKind};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Duration;

/// What the event loop hands the real terminal's owner to do outside the screen.
pub enum Outside<'a> {
    /// Ctrl-Z: stop the process until the shell resumes it.
    Suspend,
    /// Edit this file in `$EDITOR`.
    Edit(&'a Path),
}

/// Why the TUI could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("terminal: {0}")]
    Terminal(#[from] std::io::Error),
    #[error(transparent)]
    Provider(#[from] LlmError),
    #[error(transparent)]
    Config(#[from] crate::llm::ConfigError),
}

/// Where `eaiw` opens when nothing else is asked for.
pub const DEFAULT_PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

/// What the workbench opens on (`eaiw tui`'s arguments).
#[derive(Debug, Default)]
pub struct Start<'a> {
    pub env: Option<Env>,
    pub task: Option<Task>,
    /// The template (default `official`).
    pub template: Option<&'a str>,
    /// A provider of the config files: runs go through it and the response cache.
    pub provider: Option<&'a str>,
    /// An outputs file to score at start.
    pub replay: Option<&'a Path>,
    /// Prompt files whose instances the list shows.
    pub prompts: Option<scope::PromptSource>,
}

/// Starts the workbench in the terminal. A missing dataset is fetched first,
/// with pip's progress on the plain terminal. Templates come from
/// `templates/` under the working directory, watched for live reload.
pub fn run(start: Start<'_>) -> Result<(), TuiError> {
    let data = Arc::new(open_or_fetch()?);
    let pair = Pair::new(
        start.env.unwrap_or(DEFAULT_PAIR.env),
        start.task.unwrap_or(DEFAULT_PAIR.task),
    );
    let connection = match start.provider {
        Some(name) => Some(connection(name)?),
        None => None,
    };
    let dir = Path::new(DEFAULT_DIR);
    let mut app = App::new(data, pair, start.template, connection, Library::scan(dir))?;
    app.store = Some(crate::session::Store::at(None));
    if let Some(source) = start.prompts {
        app.use_prompts(source);
    }
    if let Some(file) = start.replay {
        app.import(&file.display().to_string());
    }
    let (tx, rx) = channel();
    app.start(tx.clone());
    let _watcher = dir
        .is_dir()
        .then(|| watch_templates(dir, tx.clone()))
        .flatten();
    spawn_input(tx);
    // ratatui::init restores the terminal on panic (any thread) before the report.
    let mut terminal = ratatui::init();
    let result = event_loop(&mut terminal, &mut app, &rx, outside);
    ratatui::restore();
    if let Some(p) = &app.progress {
        p.cancel();
        // Quitting mid-run: let the run save what finished and mark its
        // session cancelled before the process ends (bounded).
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while let Some(left) = deadline.checked_duration_since(std::time::Instant::now()) {
            match rx.recv_timeout(left) {
                Ok(AppEvent::Run(crate::run::RunEvent::Finished(_))) | Err(_) => break,
                Ok(_) => {}
            }
        }
    }
    result.map_err(TuiError::from)
}

/// The provider `name` of the config files, behind the default response cache
/// (runs without a cache when it cannot be opened).
fn connection(name: &str) -> Result<Connection, TuiError> {
    let config = Config::load_default()?.resolve(Some(name), None, None, None)?;
    let cache = Cache::open_default().ok().map(Arc::new);
    let provider = connect(config.clone(), cache.clone(), CacheMode::ReadWrite)?;
    Ok(Connection {
        config,
        provider,
        cache,
    })
}

fn open_or_fetch() -> Result<EaiData, DataError> {
    match EaiData::open_cached() {
        Err(DataError::NotFetched { path }) => {
            eprintln!(
                "eaiw: first run, fetching the EAI data (eai-eval {}) into {}",
                data::EAI_EVAL_VERSION,
                path.display()
            );
            EaiData::fetch_and_open()
        }
        other => other,
    }
}

/// Forwards template reloads into the event channel; `None` (and no live
/// reload) when the directory cannot be watched.
fn watch_templates(dir: &std::path::Path, tx: Sender<AppEvent>) -> Option<TemplateWatcher> {
    let (watcher, reloads) = TemplateWatcher::start(dir).ok()?;
    std::thread::spawn(move || {
        for r in reloads {
            if tx.send(AppEvent::Template(Box::new(r))).is_err() {
                break;
            }
        }
    });
    Some(watcher)
}

/// While set, the input thread leaves the terminal alone (an outside editor owns it).
static INPUT_PAUSED: AtomicBool = AtomicBool::new(false);

/// Reads terminal events on a thread of its own and forwards them; it polls,
/// so it can stand aside while `$EDITOR` runs.
fn spawn_input(tx: Sender<AppEvent>) {
    std::thread::spawn(move || {
        loop {
            if INPUT_PAUSED.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            match term::poll(Duration::from_millis(50)) {
                Ok(true) => {}
                Ok(false) => continue,
                Err(_) => break,
            }
            let ev = match term::read() {
                Ok(Event::Key(k)) if k.kind != KeyEventKind::Release => AppEvent::Key(k),
                Ok(Event::Resize(..)) => AppEvent::Resize,
                Ok(_) => continue,
                Err(_) => break,
            };
            if tx.send(ev).is_err() {
                break;
            }
        }
    });
}

/// Draws, waits for events, applies them, until the app quits. `on_outside`
/// hands the terminal to the shell (Ctrl-Z) or to `$EDITOR` and takes it back.
pub fn event_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    events: &Receiver<AppEvent>,
    mut on_outside: impl FnMut(&mut Terminal<B>, Outside) -> std::io::Result<()>,
) -> std::io::Result<()>
where
    std::io::Error: From<B::Error>,
{
    loop {
        terminal.draw(|f| draw::draw(f, app))?;
        // While a job runs the screen is redrawn ten times a second (its spinner).
        let first = if app.jobs.is_empty() {
            events.recv().map_err(|_| ())
        } else {
            match events.recv_timeout(Duration::from_millis(100)) {
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
                other => other.map_err(|_| ()),
            }
        };
        let Ok(first) = first else {
            return Ok(());
        };
        for ev in std::iter::once(first).chain(events.try_iter()) {
            handle(app, ev);
        }
        if app.quit {
            return Ok(());
        }
        if app.suspend_requested {
            app.suspend_requested = false;
            on_outside(terminal, Outside::Suspend)?;
        }
        if let Some(file) = app.external_edit.take() {
            match on_outside(terminal, Outside::Edit(&file)) {
                Ok(()) => app.reload_file(&file),
                Err(e) => {
                    app.status = app::Status::Error(format!(
                        "$EDITOR on {}: {e} (set EDITOR, or use i to edit here)",
                        file.display()
                    ))
                }
            }
        }
    }
}

/// Applies one event to the app; the status line it leaves goes to the log.
pub fn handle(app: &mut App, ev: AppEvent) {
    apply(app, ev);
    app.log_status();
}

fn apply(app: &mut App, ev: AppEvent) {
    let key = match ev {
        AppEvent::Key(key) => key,
        AppEvent::Template(reload) => return app.apply_reload(*reload),
        AppEvent::Run(msg) => return app.apply_run(msg),
        AppEvent::Vars(table) => return app.apply_vars(table),
        AppEvent::Job(done) => return app.apply_job(done),
        AppEvent::Resize => return,
    };
    if app.editor.is_some() {
        return app.editor_key(key);
    }
    if app.picker.is_some() {
        return app.picker_key(key);
    }
    let action = if app.input.is_some() {
        keys::input(key)
    } else {
        keys::normal(key)
    };
    if let Some(action) = action {
        app.update(action);
    }
}

/// The real terminal's side of [`Outside`].
fn outside<B: Backend>(terminal: &mut Terminal<B>, what: Outside) -> std::io::Result<()>
where
    std::io::Error: From<B::Error>,
{
    INPUT_PAUSED.store(true, Ordering::SeqCst);
    // Let the input thread finish its current poll before the terminal changes hands.
    std::thread::sleep(Duration::from_millis(80));
    ratatui::restore();
    let result = match what {
        Outside::Suspend => {
            stop_self();
            Ok(())
        }
        Outside::Edit(file) => edit_outside(file),
    };
    let _ = ratatui::init();
    terminal.clear()?;
    INPUT_PAUSED.store(false, Ordering::SeqCst);
    result
}

/// Runs `$VISUAL` / `$EDITOR` (default `vi`) on `file` and waits for it.
fn edit_outside(file: &Path) -> std::io::Result<()> {
    let set = |name: &str| std::env::var(name).ok().filter(|v| !v.trim().is_empty());
    let editor = set("VISUAL")
        .or_else(|| set("EDITOR"))
        .unwrap_or_else(|| "vi".to_string());
    // The variable may carry arguments (`code --wait`).
    let mut parts = editor.split_whitespace();
    let program = parts.next().unwrap_or("vi");
    let status = std::process::Command::new(program)
        .args(parts)
        .arg(PathBuf::from(file))
        .status()?;
    if status.success() {
        Ok(())
    } else {
        Err(std::io::Error::other(format!(
            "`{editor}` exited with {status}"
        )))
    }
}

#[cfg(unix)]
fn stop_self() {
    // SAFETY: raising SIGTSTP on our own process is how a job stops itself.
    unsafe {
        libc::raise(libc::SIGTSTP);
    }
}

#[cfg(not(unix))]
fn stop_self() {}
