//! `W`: what the user is looking at becomes a batch config, written in the
//! background by `session::export`: the session of the current run (a
//! reopened one, a run, a saved import) exactly as `eaiw export` writes it
//! (its template, provider and instance ids), else the current template
//! planned over every instance through the connected provider. The input
//! line names which of the two it is before anything is written.

use super::{App, Status};
use crate::llm::CacheMode;
use crate::run::RunPlan;
use crate::session::export::export_from;
use crate::tui::event::AppEvent;
use crate::tui::jobs::Outcome;
use std::path::PathBuf;

impl App {
    /// The session the current run is saved as, if any.
    fn looked_at(&self) -> Option<String> {
        self.current_run()
            .and_then(|r| r.source.session())
            .map(str::to_string)
    }

    /// What `W` exports, for its input line.
    pub fn export_subject(&self) -> String {
        match self.looked_at() {
            Some(name) => format!("session {name}"),
            None => format!("template {} over every instance", self.template),
        }
    }

    /// Exports what the user looks at to the batch config `path`
    /// (`run.toml` when empty), in the background.
    pub(super) fn export_winner(&mut self, path: &str) {
        let out = PathBuf::from(match path.trim() {
            "" => "run.toml",
            p => p,
        });
        let stem = out
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("batch")
            .to_string();
        let label = format!("exporting {} to {}", self.export_subject(), out.display());
        let work: Box<dyn FnOnce() -> Result<String, String> + Send> = match self.looked_at() {
            Some(name) => {
                let Some(store) = self.store.clone() else {
                    self.status = Status::Error("exporting: no session store".into());
                    return;
                };
                Box::new(move || {
                    let meta = store.load(&name).map_err(|e| e.to_string())?.meta;
                    let origin = format!("session `{name}`");
                    write(&meta, &out, &stem, &origin)
                })
            }
            None => {
                let Some(conn) = &self.connection else {
                    self.status = Status::Error(format!(
                        "exporting the winner: template {} has no run through a provider to re-run with: start eaiw tui --provider NAME, or reopen (S) a session made by a run",
                        self.template
                    ));
                    return;
                };
                let choice = match &self.choice {
                    Ok(c) => c.clone(),
                    Err(e) => {
                        self.status = Status::Error(format!("exporting the winner: {e}"));
                        return;
                    }
                };
                let (data, pair, template) = (self.data.clone(), self.pair, self.template.clone());
                let (config, mode) = (
                    conn.config.clone(),
                    conn.cache.as_ref().map(|_| CacheMode::ReadWrite),
                );
                Box::new(move || {
                    let plan = RunPlan::build(&data, pair, &template, &choice, &config, &[])
                        .map_err(|e| format!("planning the batch: {e}"))?;
                    let mut meta = plan.session_meta(&template, mode);
                    // No instance list: the batch runs every instance of the pair.
                    meta.instances.clear();
                    let origin = format!("template `{template}` (every instance; no session)");
                    write(&meta, &out, &stem, &origin)
                })
            }
        };
        let done = self
            .jobs
            .spawn(self.events.as_ref(), AppEvent::Job, label, move |_| {
                Outcome::Exported(work())
            });
        if let Some(outcome) = done {
            self.apply_outcome(outcome);
        }
    }
}

/// Writes the config for `meta` to `out`; the status line's text.
fn write(
    meta: &crate::session::SessionMeta,
    out: &std::path::Path,
    stem: &str,
    origin: &str,
) -> Result<String, String> {
    let written = export_from(meta, out, &format!("runs/{stem}"), origin)
        .map_err(|e| format!("exporting {origin}: {e}"))?;
    let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    Ok(format!(
        "{origin} (template {}, {}) exported to {} · run it with: eaiw batch --config {}",
        meta.template.name,
        match meta.instances.len() {
            0 => "every instance".to_string(),
            n => format!("{n} ids"),
        },
        files.join(", "),
        out.display()
    ))
}
