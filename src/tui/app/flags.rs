//! Annotation flags in the TUI: `F` flags the selected instance as a
//! suspected annotation error with a note (excluded from the metrics), a
//! second `F` keeps the flag but counts the instance again, a third removes
//! the flag. Flags live in the session store, per pair, shared with
//! `eaiw sessions flag`; every run of the pair is rescored without them, in
//! the background.

use super::{App, InputKind, Status};
use crate::clock::now_ms;
use crate::session::{Flag, Flags};
use crate::tui::jobs::Outcome;
use crate::tui::scores::Run;
use std::collections::BTreeSet;

impl App {
    /// The flags of the current pair (none without a store).
    pub fn flags(&self) -> Flags {
        if let Some((pair, flags)) = &*self.flags_memo.borrow()
            && *pair == self.pair
        {
            return flags.clone();
        }
        let flags = match &self.store {
            None => Flags::default(),
            // An unreadable flags file shows as no flags; saving a flag reports it.
            Some(store) => store.flags(self.pair).unwrap_or_default(),
        };
        *self.flags_memo.borrow_mut() = Some((self.pair, flags.clone()));
        flags
    }

    /// The instances of the pair that the metrics leave out.
    pub fn excluded(&self) -> BTreeSet<String> {
        self.flags().excluded()
    }

    /// `F`: asks for a note (unflagged), counts the instance again (flagged
    /// and excluded), or removes the flag (flagged and counted).
    pub(super) fn flag_selected(&mut self) {
        if self.store.is_none() {
            self.status = Status::Error(
                "no session store: flags are saved in the store (start eaiw tui, which uses ./sessions or $EAIW_SESSIONS)".into(),
            );
            return;
        }
        let Some(id) = self.selected().map(|i| i.id.to_string()) else {
            self.status = Status::Info("no instance selected".into());
            return;
        };
        match self.flags().get(&id).cloned() {
            None => self.input = Some((InputKind::Flag, String::new())),
            Some(f) if f.exclude => {
                let note = f.note.clone();
                self.save_flag(
                    &id,
                    Some(Flag {
                        exclude: false,
                        ..f
                    }),
                    format!(
                        "{id} stays flagged ({note}) but counts in the metrics again · F unflags"
                    ),
                );
            }
            Some(_) => self.save_flag(&id, None, format!("{id} unflagged")),
        }
    }

    /// The note of a new flag was typed: flags the selected instance, excluded.
    pub(super) fn flag_with_note(&mut self, note: &str) {
        let Some(id) = self.selected().map(|i| i.id.to_string()) else {
            return;
        };
        let note = note.trim();
        if note.is_empty() {
            self.status = Status::Error(
                "a flag needs a note saying what looks wrong; F again to retry".into(),
            );
            return;
        }
        let flag = Flag {
            note: note.to_string(),
            exclude: true,
            flagged_ms: now_ms(),
        };
        self.save_flag(
            &id,
            Some(flag),
            format!("{id} flagged as an annotation error and excluded from the metrics · F counts it again"),
        );
    }

    fn save_flag(&mut self, id: &str, flag: Option<Flag>, done: String) {
        let Some(store) = &self.store else {
            return;
        };
        match store.set_flag(self.pair, id, flag) {
            Err(e) => self.status = Status::Error(format!("saving the flag: {e}")),
            Ok(flags) => {
                let excluded = flags.excluded();
                *self.flags_memo.borrow_mut() = Some((self.pair, flags));
                self.status = Status::Info(done.clone());
                self.set_detail(None);
                self.refresh_detail();
                // The pair's runs are rescored without the excluded in the background.
                let runs: Vec<(usize, Run)> = self
                    .runs
                    .iter()
                    .enumerate()
                    .filter(|(_, r)| r.pair == self.pair)
                    .map(|(i, r)| (i, r.clone()))
                    .collect();
                let (data, scoring) = (self.data.clone(), self.scoring.clone());
                let label = format!("rescoring {} run(s) without the flagged", runs.len());
                self.spawn(label, move |_| {
                    let mut rescored = Vec::with_capacity(runs.len());
                    for (i, mut run) in runs {
                        if let Err(e) = run.exclude(&data, &scoring, &excluded) {
                            return Outcome::Rescored {
                                runs: rescored,
                                line: Err(format!("rescoring without flagged instances: {e}")),
                            };
                        }
                        rescored.push((i, run));
                    }
                    Outcome::Rescored {
                        runs: rescored,
                        line: Ok(done),
                    }
                });
            }
        }
    }
}
