//! `S`: the saved sessions of the pair as an ablation table
//! (`session::ablation::Ablation`: headline metrics, cost, counts), sorted by
//! any column (`<` / `>` pick the column, `r` reverses), Enter reopens the
//! chosen session as a run.

use super::{App, SessionPicker, Status};
use crate::session::SessionMeta;
use crate::session::ablation::Ablation;
use ratatui::crossterm::event::{KeyCode, KeyEvent};

impl App {
    /// Lists the saved sessions of the pair, newest first.
    pub(super) fn open_picker(&mut self) {
        let Some(store) = &self.store else {
            self.status =
                Status::Error("no session store (runs are not saved in this mode)".into());
            return;
        };
        match store.list() {
            Err(e) => self.status = Status::Error(e.to_string()),
            Ok(all) => {
                let metas: Vec<SessionMeta> = all.into_iter().filter_map(Result::ok).collect();
                let table = Ablation::build(self.pair, &metas);
                if table.rows.is_empty() {
                    self.status = Status::Info(format!(
                        "no saved session of {} in {}",
                        self.pair,
                        store.dir().display()
                    ));
                    return;
                }
                let mut picker = SessionPicker {
                    table,
                    cursor: 0,
                    column: 0,
                    descending: true,
                };
                picker.column = picker
                    .columns()
                    .iter()
                    .position(|c| c == "date")
                    .expect("a date column");
                picker.sort();
                self.picker = Some(picker);
            }
        }
    }

    /// A key while the session table is open: move, sort, open (Enter), close (Esc).
    pub fn picker_key(&mut self, key: KeyEvent) {
        let Some(p) = self.picker.as_mut() else {
            return;
        };
        let last = p.table.rows.len().saturating_sub(1);
        let columns = p.columns().len();
        match key.code {
            KeyCode::Up | KeyCode::Char('k') => p.cursor = p.cursor.saturating_sub(1),
            KeyCode::Down | KeyCode::Char('j') => p.cursor = (p.cursor + 1).min(last),
            KeyCode::Char('>') | KeyCode::Right | KeyCode::Char('l') => {
                p.column = (p.column + 1) % columns;
                p.sort();
            }
            KeyCode::Char('<') | KeyCode::Left | KeyCode::Char('h') => {
                p.column = (p.column + columns - 1) % columns;
                p.sort();
            }
            KeyCode::Char('r') => {
                p.descending = !p.descending;
                p.sort();
            }
            KeyCode::Esc | KeyCode::Char('q') => self.picker = None,
            KeyCode::Enter => {
                let name = p.table.rows[p.cursor].name.clone();
                self.picker = None;
                self.open_session(&name);
            }
            _ => {}
        }
    }
}
