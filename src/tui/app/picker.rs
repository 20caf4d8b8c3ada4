//! `S`: the saved sessions of the pair as an ablation table
//! (`session::ablation::Ablation`: headline metrics, cost, counts), sorted by
//! any column (`<` / `>` pick the column, `r` reverses), Enter reopens the
//! chosen session as a run. Summaries computed under other flags are
//! refreshed first, as `eaiw sessions` does.

use super::{App, SessionPicker, Status};
use crate::session::ablation::Ablation;
use crate::session::summary::refresh;
use crate::session::{SessionError, SessionMeta, SessionStatus};
use ratatui::crossterm::event::{KeyCode, KeyEvent};

impl App {
    /// Lists the saved sessions of the pair, newest first, their summaries
    /// first brought up to date with the flags (on the scoring thread).
    pub(super) fn open_picker(&mut self) {
        let Some(store) = self.store.clone() else {
            self.status =
                Status::Error("no session store (runs are not saved in this mode)".into());
            return;
        };
        let (pair, excluded) = (self.pair, self.excluded());
        let listed = self.scoring.with(move |scorer| {
            let metas: Vec<SessionMeta> = store
                .list()?
                .into_iter()
                .filter_map(Result::ok)
                .filter(|m| m.pair() == pair)
                .collect();
            let mut refreshed = Vec::with_capacity(metas.len());
            for meta in metas {
                // A session being written is left as it is.
                if meta.status != SessionStatus::Running
                    && let Ok(mut session) = store.load(&meta.name)
                {
                    refresh(&store, scorer, &mut session, &excluded)?;
                    refreshed.push(session.meta);
                } else {
                    refreshed.push(meta);
                }
            }
            Ok::<_, SessionError>((store.dir().display().to_string(), refreshed))
        });
        let (dir, metas) = match listed {
            Ok(Ok(found)) => found,
            Ok(Err(e)) => {
                self.status = Status::Error(format!("reading the sessions: {e}"));
                return;
            }
            Err(e) => {
                self.status = Status::Error(e);
                return;
            }
        };
        let table = Ablation::build(self.pair, &metas);
        if table.rows.is_empty() {
            self.status = Status::Info(format!("no saved session of {} in {dir}", self.pair));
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
