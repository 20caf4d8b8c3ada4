//! The ratatui front end: state and updates (`app`), keys (`keys`), drawing
//! (`draw`), and here the terminal lifecycle and the event loop. The loop is
//! generic over the ratatui `Backend`, so tests draw the real app into
//! `TestBackend`; input arrives on one channel, and only the last frame of a
//! burst of events is drawn.

pub mod app;
pub mod draw;
pub mod keys;

use crate::data::{self, DataError, EaiData, Env, Pair, Task};
use crate::template::Library;
use crate::template::library::DEFAULT_DIR;
use crate::template::watch::{Reload, TemplateWatcher};
use app::App;
use ratatui::Terminal;
use ratatui::backend::Backend;
use ratatui::crossterm::event::{self, Event, KeyEvent, KeyEventKind};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};

/// What reaches the event loop.
#[derive(Debug)]
pub enum AppEvent {
    Key(KeyEvent),
    Resize,
    /// A template file changed on disk.
    Template(Box<Reload>),
}

/// Why the TUI could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum TuiError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("terminal: {0}")]
    Terminal(#[from] std::io::Error),
}

/// Where `eaiw` opens when nothing else is asked for.
pub const DEFAULT_PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

/// Starts the workbench in the terminal. A missing dataset is fetched first,
/// with pip's progress on the plain terminal. Templates come from
/// `templates/` under the working directory, watched for live reload.
pub fn run(
    env: Option<Env>,
    task: Option<Task>,
    template: Option<&str>,
    provider: Option<&str>,
) -> Result<(), TuiError> {
    let data = Arc::new(open_or_fetch()?);
    let pair = Pair::new(
        env.unwrap_or(DEFAULT_PAIR.env),
        task.unwrap_or(DEFAULT_PAIR.task),
    );
    let dir = std::path::Path::new(DEFAULT_DIR);
    let mut app = App::new(data, pair, template, provider, Library::scan(dir))?;
    let (tx, rx) = channel();
    let _watcher = dir
        .is_dir()
        .then(|| watch_templates(dir, tx.clone()))
        .flatten();
    spawn_input(tx);
    let mut terminal = ratatui::init();
    let result = event_loop(&mut terminal, &mut app, &rx, suspend);
    ratatui::restore();
    result.map_err(TuiError::from)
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

/// Reads terminal events on a thread of its own and forwards them.
fn spawn_input(tx: Sender<AppEvent>) {
    std::thread::spawn(move || {
        loop {
            let ev = match event::read() {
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

/// Draws, waits for events, applies them, until the app quits. `on_suspend`
/// hands the terminal back to the shell (Ctrl-Z) and takes it again.
pub fn event_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    events: &Receiver<AppEvent>,
    mut on_suspend: impl FnMut(&mut Terminal<B>) -> std::io::Result<()>,
) -> std::io::Result<()>
where
    std::io::Error: From<B::Error>,
{
    loop {
        terminal.draw(|f| draw::draw(f, app))?;
        let Ok(first) = events.recv() else {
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
            on_suspend(terminal)?;
        }
    }
}

/// Applies one event to the app.
pub fn handle(app: &mut App, ev: AppEvent) {
    let key = match ev {
        AppEvent::Key(key) => key,
        AppEvent::Template(reload) => return app.apply_reload(*reload),
        AppEvent::Resize => return,
    };
    let action = if app.input.is_some() {
        keys::input(key)
    } else {
        keys::normal(key)
    };
    if let Some(action) = action {
        app.update(action);
    }
}

#[cfg(unix)]
fn suspend<B: Backend>(terminal: &mut Terminal<B>) -> std::io::Result<()>
where
    std::io::Error: From<B::Error>,
{
    ratatui::restore();
    // SAFETY: raising SIGTSTP on our own process is how a job stops itself.
    unsafe {
        libc::raise(libc::SIGTSTP);
    }
    let _ = ratatui::init();
    terminal.clear()?;
    Ok(())
}

#[cfg(not(unix))]
fn suspend<B: Backend>(_terminal: &mut Terminal<B>) -> std::io::Result<()> {
    Ok(())
}
