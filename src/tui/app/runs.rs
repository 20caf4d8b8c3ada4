//! Runs through the provider: starting one on the marked instances, resuming
//! a saved session, and folding its events into the app.

use super::{App, NO_PROVIDER, Status, same_file, unused_name};
use crate::llm::CacheMode;
use crate::run::{RunEvent, RunOptions, RunPlan};
use crate::task::pairs::scorer_for;
use crate::template::select::Choice;
use crate::tui::event::AppEvent;
use crate::tui::jobs::Outcome;
use crate::tui::runner;
use crate::tui::scores::Source;

impl App {
    /// Runs the marked instances (or the selected one) through the provider,
    /// saved as a session when there is a store.
    pub(super) fn start_run(&mut self) {
        if self.progress.is_some() {
            self.status = Status::Info("a run is in progress (x cancels it)".into());
            return;
        }
        let Some(conn) = &self.connection else {
            self.status = Status::Error(NO_PROVIDER.to_string());
            return;
        };
        if self.events.is_none() {
            self.status = Status::Error("runs need the event loop (internal)".into());
            return;
        }
        let choice = match &self.choice {
            Ok(c) => c,
            Err(e) => {
                self.status = Status::Error(e.clone());
                return;
            }
        };
        let targets = self.list.targets();
        let ids: Vec<String> = targets
            .into_iter()
            .filter_map(|i| self.row(i).map(|r| r.id(self.pair)))
            .collect();
        if ids.is_empty() {
            self.status = Status::Info("nothing to run: no instance is shown".into());
            return;
        }
        let planned = match &self.scope {
            Some(scope) => RunPlan::from_prompt_file(
                &self.data,
                self.pair,
                &self.template,
                choice,
                &conn.config,
                &scope.file,
                &ids,
            ),
            None => RunPlan::build(
                &self.data,
                self.pair,
                &self.template,
                choice,
                &conn.config,
                &ids,
            ),
        };
        let plan = match planned {
            Ok(p) => p,
            Err(e) => {
                self.status = Status::Error(format!("planning the run: {e}"));
                return;
            }
        };
        let mode = conn.cache.as_ref().map(|_| CacheMode::ReadWrite);
        let session = match &self.store {
            None => None,
            Some(store) => {
                let name = unused_name(store, &plan.default_session_name());
                match store.create(plan.session_meta(&name, mode)) {
                    Ok(w) => Some(w),
                    Err(e) => {
                        self.status = Status::Error(format!("saving the session: {e}"));
                        return;
                    }
                }
            }
        };
        self.launch(plan, session);
    }

    /// Starts `plan` through the connection, writing `session` when there is one.
    fn launch(&mut self, plan: RunPlan, session: Option<crate::session::SessionWriter>) {
        let (Some(conn), Some(tx)) = (&self.connection, self.events.clone()) else {
            return;
        };
        let mode = conn.cache.as_ref().map(|_| CacheMode::ReadWrite);
        if self.runtime.is_none() {
            match tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
            {
                Ok(rt) => self.runtime = Some(rt),
                Err(e) => {
                    self.status = Status::Error(format!("cannot start the async runtime: {e}"));
                    return;
                }
            }
        }
        let scaffold_fd = plan
            .scaffold
            .as_ref()
            .is_some_and(|s| matches!(s.finish, crate::scaffold::Finish::FastDownward(_)));
        let planner = ((scorer_for(self.pair).uses_planner() && self.scoring.planner)
            || scaffold_fd)
            .then(|| {
                crate::pddl::fast_downward::FastDownward::from_env(
                    crate::data::cache_dir().ok().as_deref(),
                )
                .ok()
            })
            .flatten();
        let options = RunOptions {
            session,
            cache_mode: mode,
            planner,
            excluded: self.excluded(),
            batch_api: None,
        };
        let running = runner::start(
            self.runtime.as_ref().expect("started above"),
            self.data.clone(),
            plan,
            conn.provider.clone(),
            options,
            tx,
            AppEvent::Run,
        );
        self.status = Status::Info(running.line());
        self.progress = Some(running);
    }

    /// Resumes saved session `name` (a run that was cancelled, or ended
    /// partial or failed): the same template, provider and finishing, asking
    /// only for the planned instances without a reply, into the same session.
    pub fn resume_session(&mut self, name: &str) {
        if let Err(e) = self.try_resume(name) {
            self.status = Status::Error(format!("resuming {name}: {e}"));
        }
    }

    fn try_resume(&mut self, name: &str) -> Result<(), String> {
        if self.progress.is_some() {
            return Err("a run is in progress (x cancels it)".into());
        }
        let store = self.store.clone().ok_or("no session store")?;
        let meta = store.load(name).map_err(|e| e.to_string())?.meta;
        let Some(config) = self.connection.as_ref().map(|c| c.config.clone()) else {
            return Err(format!(
                "{NO_PROVIDER}; or eaiw run --session {name} with the same template"
            ));
        };
        if meta.status == crate::session::SessionStatus::Finished {
            return Err("it finished: every planned instance has a reply".into());
        }
        let shown = self.scope.as_ref().filter(|s| {
            meta.prompts
                .as_deref()
                .is_some_and(|f| same_file(f, &s.file.path.display().to_string()))
        });
        if let Some(file) = &meta.prompts
            && !(meta.pair() == self.pair && shown.is_some())
        {
            return Err(format!(
                "its instances come from the prompt file {file}: start eaiw tui --prompts {file} on its pair, or eaiw batch (or run) --session {name} --prompts {file}"
            ));
        }
        let same = meta
            .provider
            .as_ref()
            .is_some_and(|p| p.base_url == config.base_url && p.model == config.model);
        if !same {
            return Err(format!(
                "it ran through {}, this TUI runs {} ({}): start eaiw tui --provider with that endpoint and model, or eaiw run --session {name}",
                meta.provider
                    .as_ref()
                    .map_or("no provider".into(), |p| format!(
                        "{} ({})",
                        p.model, p.base_url
                    )),
                config.model,
                config.base_url,
            ));
        }
        let pair = meta.pair();
        if pair != self.pair {
            self.switch_pair(pair);
        }
        let template = meta.template.name.clone();
        let choice = Choice::resolve(&self.data, &self.library, pair, &template)?;
        let planned = match (&meta.prompts, &self.scope) {
            (Some(_), Some(scope)) => RunPlan::from_prompt_file(
                &self.data,
                pair,
                &template,
                &choice,
                &config,
                &scope.file,
                &meta.instances,
            ),
            _ => RunPlan::build(
                &self.data,
                pair,
                &template,
                &choice,
                &config,
                &meta.instances,
            ),
        };
        let plan = planned
            .map_err(|e| e.to_string())?
            .with_scaffold(meta.scaffold.clone())
            .map_err(|e| e.to_string())?
            .with_postprocess(meta.postprocess.clone());
        if plan.template.sha256 != meta.template.sha256 {
            return Err(format!(
                "template {template} changed since the session ran; the session keeps the old text (eaiw export {name} pins it)"
            ));
        }
        let (writer, session) = store.reopen(name).map_err(|e| e.to_string())?;
        let mut plan = plan;
        plan.skip(&session.done());
        if plan.is_empty() {
            return Err("every planned instance already has a reply".into());
        }
        if self.template != template {
            self.select_template(&template);
        }
        // Its earlier replies join the resumed ones in the scored run.
        self.carried = Some(
            session
                .latest()
                .into_iter()
                .filter_map(|r| Some((r.identifier.clone(), r.scored_output()?.to_string())))
                .collect(),
        );
        self.launch(plan, Some(writer));
        Ok(())
    }

    /// An event of the run in progress.
    pub fn apply_run(&mut self, event: RunEvent) {
        let Some(running) = self.progress.as_mut() else {
            return;
        };
        let Some(summary) = running.apply(event) else {
            self.status = Status::Info(running.line());
            return;
        };
        let running = self.progress.take().expect("checked above");
        if self.quitting {
            self.quit = true;
        }
        // The new run carries the replies of the session it resumed, else
        // of the template's earlier run of this pair, so its metrics cover
        // everything answered so far.
        let mut replies: std::collections::HashMap<String, String> = match self.carried.take() {
            Some(carried) => carried.into_iter().collect(),
            None => self
                .runs
                .iter()
                .rev()
                .find(|r| r.pair == self.pair && r.template == self.template)
                .map(|r| r.replies.clone())
                .unwrap_or_default(),
        };
        let fresh = running.replies.len();
        replies.extend(running.replies);
        let mut replies: Vec<(String, String)> = replies.into_iter().collect();
        replies.sort();
        let source = Source::Live {
            provider: self
                .connection
                .as_ref()
                .map(|c| c.provider.name().to_string())
                .unwrap_or_default(),
            session: summary.session.clone(),
        };
        let what = if summary.cancelled {
            "run cancelled"
        } else {
            "run done"
        };
        let mut line = runner::line(what, running.planned, &summary.progress);
        if let Some(name) = &summary.session {
            line.push_str(&format!(" · saved as session {name}"));
            if summary.cancelled {
                line.push_str(" (cancelled: S, then R on it resumes it)");
            }
        }
        let line = match running.failures.first().or(running.warnings.first()) {
            Some(f) => Err(format!("{line} · {f}")),
            None => Ok(line),
        };
        if fresh == 0 {
            self.status = match line {
                Ok(l) => Status::Info(l),
                Err(e) => Status::Error(e),
            };
            self.rerender();
            return;
        }
        let score = self.scorer(&self.template.clone(), source);
        let label = format!("scoring the run's {} replies", replies.len());
        self.spawn(label, move |_| Outcome::Scored {
            run: Box::new(score(replies)),
            line: Some(line),
        });
    }
}
