//! `S`: the saved sessions of the pair as an ablation table
//! (`session::ablation::Ablation`: name, status, provider/model, template,
//! cost, counts, headline metrics), sorted by any column (`<` / `>` pick the
//! column, `r` reverses). Sessions without a scored reply are hidden until
//! `a` shows them. Enter reopens the chosen session as a run, `R` resumes a
//! stopped one, `A` archives it (`sessions/.archive/`), `D` twice deletes
//! it. Summaries computed under other flags are refreshed first, as
//! `eaiw sessions` does. The table is a component: it owns its rows,
//! cursor and sort, handles its keys (`SessionPicker::handle_key`) and
//! hands back what needs the app ([`Asked`]); `tui::picker` draws it.

use super::{App, Status};
use crate::session::ablation::{Ablation, AblationRow, FIXED_COLUMNS};
use crate::session::summary::refresh;
use crate::session::{SessionError, SessionMeta, SessionStatus};
use crate::tui::jobs::Outcome;
use ratatui::crossterm::event::{KeyCode, KeyEvent};

/// The saved sessions of the pair as an ablation table, open for choosing
/// one (`S`), sorted by one of its columns.
pub struct SessionPicker {
    /// The rows shown (without the empty sessions unless `show_empty`).
    pub table: Ablation,
    /// Every row, shown or not.
    all: Vec<AblationRow>,
    pub show_empty: bool,
    pub cursor: usize,
    /// Index into `columns()` of the sort column.
    pub column: usize,
    pub descending: bool,
    /// The session a first `D` asked to delete (a second `D` deletes it).
    pub confirm_delete: Option<String>,
    /// The `running` sessions a live process writes (the others were interrupted).
    pub held: std::collections::HashSet<String>,
}

/// What a key in the table asks of the app.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Asked {
    Stay,
    Close,
    /// Reopen the session as a run.
    Open(String),
    Resume(String),
    Archive(String),
    /// The first `D`: say that a second one deletes.
    ConfirmDelete(String),
    Delete(String),
}

/// A session with no scored reply (a run cancelled before any answer).
fn empty(row: &AblationRow) -> bool {
    row.scored == 0 && row.status != SessionStatus::Running
}

impl SessionPicker {
    fn new(table: Ablation, held: std::collections::HashSet<String>) -> SessionPicker {
        let mut p = SessionPicker {
            held,
            all: table.rows.clone(),
            table,
            show_empty: false,
            cursor: 0,
            column: 0,
            descending: true,
            confirm_delete: None,
        };
        p.column = p
            .columns()
            .iter()
            .position(|c| c == "date")
            .expect("a date column");
        p.filter();
        p
    }

    /// How many sessions are hidden because nothing of them was scored.
    pub fn hidden(&self) -> usize {
        if self.show_empty {
            0
        } else {
            self.all.iter().filter(|r| empty(r)).count()
        }
    }

    fn filter(&mut self) {
        self.table.rows = self
            .all
            .iter()
            .filter(|r| self.show_empty || !empty(r))
            .cloned()
            .collect();
        self.sort();
    }

    /// Every column of the table in display order (what `<` / `>` step
    /// through): name, status, model (with the provider), template, cost,
    /// successes, the headline metric (`session::compare::headline`) and
    /// the other metrics, then the number scored and the date.
    pub fn columns(&self) -> Vec<String> {
        let probe: serde_json::Map<String, serde_json::Value> = self
            .table
            .columns
            .iter()
            .map(|c| (c.clone(), serde_json::Value::from(0.0)))
            .collect();
        let headline = crate::session::compare::headline(&probe.into()).map(|(k, _)| k);
        let metrics = headline
            .iter()
            .chain(
                self.table
                    .columns
                    .iter()
                    .filter(|c| Some(*c) != headline.as_ref()),
            )
            .cloned();
        let fixed = |c: &str| {
            debug_assert!(FIXED_COLUMNS.contains(&c));
            c.to_string()
        };
        ["name", "status", "model", "template", "cost", "succeeded"]
            .into_iter()
            .map(fixed)
            .chain(metrics)
            .chain(["scored", "date"].into_iter().map(fixed))
            .collect()
    }

    /// The name of the sort column.
    pub fn sort_column(&self) -> String {
        self.columns().swap_remove(self.column)
    }

    fn sort(&mut self) {
        let column = self.sort_column();
        self.table
            .sort_by(&column, self.descending)
            .expect("sorting by one of the table's own columns");
        self.cursor = self.cursor.min(self.table.rows.len().saturating_sub(1));
    }

    /// The session under the cursor.
    pub fn selected(&self) -> Option<&AblationRow> {
        self.table.rows.get(self.cursor)
    }

    /// A key: moving, sorting and the empty-session toggle change the
    /// table itself; what needs the store or the app is handed back.
    pub fn handle_key(&mut self, key: KeyEvent) -> Asked {
        let last = self.table.rows.len().saturating_sub(1);
        let columns = self.columns().len();
        let confirm = self.confirm_delete.take();
        let selected = self.selected().map(|r| r.name.clone());
        match key.code {
            KeyCode::Up | KeyCode::Char('k') => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Down | KeyCode::Char('j') => self.cursor = (self.cursor + 1).min(last),
            KeyCode::Char('>') | KeyCode::Right | KeyCode::Char('l') => {
                self.column = (self.column + 1) % columns;
                self.sort();
            }
            KeyCode::Char('<') | KeyCode::Left | KeyCode::Char('h') => {
                self.column = (self.column + columns - 1) % columns;
                self.sort();
            }
            KeyCode::Char('r') => {
                self.descending = !self.descending;
                self.sort();
            }
            KeyCode::Char('a') => {
                self.show_empty = !self.show_empty;
                self.filter();
            }
            KeyCode::Esc | KeyCode::Char('q') => return Asked::Close,
            KeyCode::Enter => return selected.map_or(Asked::Stay, Asked::Open),
            KeyCode::Char('R') => return selected.map_or(Asked::Stay, Asked::Resume),
            KeyCode::Char('A') => return selected.map_or(Asked::Stay, Asked::Archive),
            KeyCode::Char('D') => match selected {
                Some(name) if confirm.as_deref() == Some(name.as_str()) => {
                    return Asked::Delete(name);
                }
                Some(name) => {
                    self.confirm_delete = Some(name.clone());
                    return Asked::ConfirmDelete(name);
                }
                None => {}
            },
            _ => {}
        }
        Asked::Stay
    }

    /// Takes session `name` out of the table (archived or deleted).
    fn drop_row(&mut self, name: &str) {
        self.all.retain(|r| r.name != name);
        self.filter();
    }
}

impl App {
    /// Lists the saved sessions of the pair, newest first, their summaries
    /// first brought up to date with the flags (in the background, on the
    /// scoring thread).
    pub(super) fn open_picker(&mut self) {
        let Some(store) = self.store.clone() else {
            self.status =
                Status::Error("no session store (runs are not saved in this mode)".into());
            return;
        };
        let (pair, excluded, scoring) = (self.pair, self.excluded(), self.scoring.clone());
        self.spawn(format!("reading the sessions of {pair}"), move |_| {
            let listed = scoring.with(move |scorer| {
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
            Outcome::Sessions(match listed {
                Ok(Ok(found)) => Ok(found),
                Ok(Err(e)) => Err(format!("reading the sessions: {e}")),
                Err(e) => Err(e),
            })
        });
    }

    /// The sessions arrived: the table opens on them.
    pub(super) fn show_sessions(&mut self, listed: Result<(String, Vec<SessionMeta>), String>) {
        let (dir, metas) = match listed {
            Ok(found) => found,
            Err(e) => {
                self.status = Status::Error(e);
                return;
            }
        };
        let pair = metas.first().map_or(self.pair, SessionMeta::pair);
        let table = Ablation::build(pair, &metas);
        if table.rows.is_empty() {
            self.status = Status::Info(format!("no saved session of {} in {dir}", self.pair));
            return;
        }
        let held = match &self.store {
            Some(store) => table
                .rows
                .iter()
                .filter(|r| r.status == SessionStatus::Running && store.held(&r.name))
                .map(|r| r.name.clone())
                .collect(),
            None => Default::default(),
        };
        self.picker = Some(SessionPicker::new(table, held));
    }

    /// A key while the session table is open: move, sort, show the empty
    /// sessions, open (Enter), resume (`R`), archive (`A`), delete (`D`
    /// twice), close (Esc).
    pub fn picker_key(&mut self, key: KeyEvent) {
        let Some(p) = self.picker.as_mut() else {
            return;
        };
        match p.handle_key(key) {
            Asked::Stay => {}
            Asked::Close => self.picker = None,
            Asked::Open(name) => {
                self.picker = None;
                self.open_session(&name);
            }
            Asked::Resume(name) => {
                self.picker = None;
                self.resume_session(&name);
            }
            Asked::Archive(name) => self.archive_session(&name),
            Asked::ConfirmDelete(name) => {
                self.status = Status::Info(format!(
                    "D again deletes session {name} and its replies (A archives it instead)"
                ));
            }
            Asked::Delete(name) => self.delete_session(&name),
        }
    }

    fn archive_session(&mut self, name: &str) {
        let Some(store) = &self.store else {
            return;
        };
        match store.archive(name) {
            Ok(to) => {
                self.status = Status::Info(format!("session {name} archived to {}", to.display()));
                if let Some(p) = self.picker.as_mut() {
                    p.drop_row(name);
                }
            }
            Err(e) => self.status = Status::Error(format!("archiving {name}: {e}")),
        }
    }

    fn delete_session(&mut self, name: &str) {
        let Some(store) = &self.store else {
            return;
        };
        match store.delete(name) {
            Ok(()) => {
                self.status = Status::Info(format!("session {name} deleted"));
                if let Some(p) = self.picker.as_mut() {
                    p.drop_row(name);
                }
            }
            Err(e) => self.status = Status::Error(format!("deleting {name}: {e}")),
        }
    }
}
