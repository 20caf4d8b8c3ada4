//! `W`: the current template is the winner; its batch config is written with
//! `session::export::export` from the session of the current run when it has
//! one made by a provider, else from a plan of the template over every
//! instance through the connected provider.

use super::{App, Status};
use crate::llm::CacheMode;
use crate::run::RunPlan;
use crate::session::SessionMeta;
use crate::tui::scores::Source;
use std::path::Path;

impl App {
    /// Exports the winner to the batch config `path` (`run.toml` when empty).
    pub(super) fn export_winner(&mut self, path: &str) {
        let path = match path.trim() {
            "" => "run.toml",
            p => p,
        };
        let meta = match self.winner_meta() {
            Ok(m) => m,
            Err(e) => {
                self.status = Status::Error(format!("exporting the winner: {e}"));
                return;
            }
        };
        let out = Path::new(path);
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("batch");
        match crate::session::export::export(&meta, out, &format!("runs/{stem}")) {
            Ok(written) => {
                let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
                self.status = Status::Info(format!(
                    "winner {} exported to {} · run it with: eaiw batch --config {path}",
                    meta.template.name,
                    files.join(", ")
                ));
            }
            Err(e) => self.status = Status::Error(format!("exporting the winner: {e}")),
        }
    }

    /// What the batch config is made from.
    fn winner_meta(&self) -> Result<SessionMeta, String> {
        let session = self
            .current_run()
            .filter(|r| r.template == self.template)
            .and_then(|r| match &r.source {
                Source::Live {
                    session: Some(n), ..
                }
                | Source::Session(n) => Some(n.clone()),
                _ => None,
            });
        if let (Some(name), Some(store)) = (session, &self.store) {
            let meta = store.load(&name).map_err(|e| e.to_string())?.meta;
            if meta.provider.is_some() {
                return Ok(meta);
            }
        }
        let Some(conn) = &self.connection else {
            return Err(format!(
                "template {} has no run through a provider to re-run with: start eaiw tui --provider NAME, or reopen (S) a session made by a run",
                self.template
            ));
        };
        let choice = self.choice.as_ref().map_err(Clone::clone)?;
        let plan = RunPlan::build(
            &self.data,
            self.pair,
            &self.template,
            choice,
            &conn.config,
            &[],
        )
        .map_err(|e| format!("planning the batch: {e}"))?;
        let mode = conn.cache.as_ref().map(|_| CacheMode::ReadWrite);
        let mut meta = plan.session_meta(&plan.default_session_name(), mode);
        // No instance list: the batch runs every instance of the pair.
        meta.instances.clear();
        Ok(meta)
    }
}
