//! What reaches the TUI's event loop: keys and resizes from the input
//! thread, template reloads from the watcher, and what background work
//! reports (runs, prepared prompts, finished jobs). Its own module, so the
//! app and the loop both read it without importing each other.

use super::{jobs, prepared};
use crate::template::watch::Reload;
use ratatui::crossterm::event::KeyEvent;
use std::sync::Arc;

/// What reaches the event loop.
#[derive(Debug)]
pub enum AppEvent {
    Key(KeyEvent),
    Resize,
    /// A template file changed on disk.
    Template(Box<Reload>),
    /// Progress or the end of a background run.
    Run(crate::run::RunEvent),
    /// The template variables of a pair's instances, prepared in the background.
    Vars(Result<Arc<prepared::VarsTable>, String>),
    /// A background job finished.
    Job(jobs::Done),
}
