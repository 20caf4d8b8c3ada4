//! Tab 8: the sweeps of the current pair (`eaiw sweep`). `8` reads the
//! store's sweep state files, summarises each from its arms' sessions (the
//! table `eaiw sweep --summary` prints), and shows the newest one drawn by
//! `tui::sweep_view`; the detail pane's scroll keys select an arm, whose
//! fixed and broken instances are listed.

use super::{App, DetailTab, Status};
use crate::data::Pair;
use crate::session::Store;
use crate::sweep::state;
use crate::sweep::summary::{self, SweepSummary};
use std::collections::BTreeSet;
use std::path::Path;

/// The sweeps of `pair` in `store`, the most recently written state first.
pub fn load(
    store: &Store,
    pair: Pair,
    excluded: &BTreeSet<String>,
) -> Result<Vec<SweepSummary>, String> {
    let dir = store.dir().join(".sweeps");
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", dir.display())),
    };
    let mut files: Vec<(std::time::SystemTime, std::path::PathBuf)> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| (modified(&p), p))
        .collect();
    files.sort_by_key(|f| std::cmp::Reverse(f.0));
    let mut out = Vec::new();
    for (_, path) in files {
        let Some(st) = state::load(&path)? else {
            continue;
        };
        if st.spec.pair() != pair {
            continue;
        }
        out.push(summary::load(store, &st, excluded).map_err(|e| e.to_string())?);
    }
    Ok(out)
}

fn modified(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p)
        .and_then(|m| m.modified())
        .unwrap_or(std::time::UNIX_EPOCH)
}

impl App {
    /// `8`: loads the pair's sweeps and opens their tab.
    pub(super) fn show_sweeps(&mut self) {
        let Some(store) = self.store.clone() else {
            self.status = Status::Error(
                "no session store: sweeps live in the store (start eaiw tui, which uses ./sessions or $EAIW_SESSIONS)".into(),
            );
            return;
        };
        match load(&store, self.pair, &self.excluded()) {
            Ok(sweeps) => {
                self.status = Status::Info(match sweeps.first() {
                    Some(s) => format!(
                        "sweep {}, the newest of the pair's {}: ↑/↓ in the detail pane select an arm",
                        s.name,
                        sweeps.len()
                    ),
                    None => format!(
                        "no sweep of {} in {}: `eaiw sweep` runs one",
                        self.pair,
                        store.dir().display()
                    ),
                });
                self.sweeps = sweeps;
                self.sweep_arm = 0;
            }
            Err(e) => self.status = Status::Error(format!("reading the sweeps: {e}")),
        }
        self.set_tab(DetailTab::Sweeps);
    }

    /// Moves the selected arm of the shown sweep by `delta`.
    pub(super) fn move_sweep_arm(&mut self, delta: isize) {
        let arms = self.sweeps.first().map_or(0, |s| s.arms.len());
        if arms > 0 {
            self.sweep_arm = (self.sweep_arm as isize)
                .saturating_add(delta)
                .clamp(0, arms as isize - 1) as usize;
        }
    }

    /// The sweep tab as text (what tests read; the tab itself draws bars).
    pub(super) fn sweep_lines(&self) -> Vec<String> {
        let Some(s) = self.sweeps.first() else {
            return vec![format!(
                "No sweep of {} in the session store. `eaiw sweep` runs one (README, \"Sweeps\").",
                self.pair
            )];
        };
        let mut out = vec![format!(
            "sweep {}: {} arms, look {} of {}, winner {}",
            s.name,
            s.arms.len(),
            s.looks_done,
            s.looks,
            s.winner.as_deref().unwrap_or("-")
        )];
        for (i, r) in s.arms.iter().enumerate() {
            out.push(format!(
                "{} {}  {:.1} %  [{:.1}, {:.1}]  {}/{}",
                if i == self.sweep_arm { ">" } else { " " },
                r.arm,
                100.0 * r.rate,
                100.0 * r.ci_low,
                100.0 * r.ci_high,
                r.passed,
                r.scored
            ));
        }
        out
    }
}
