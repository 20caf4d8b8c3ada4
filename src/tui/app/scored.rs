//! Runs scored off the UI thread from replies already at hand: an imported
//! outputs file, the response cache under a new template, a reopened session.

use super::{App, Connection, Status, unused_name};
use crate::data::Pair;
use crate::task::outputs::OutputEntry;
use crate::template::select::Choice;
use crate::tui::jobs::Outcome;
use crate::tui::scope::{self, Row};
use crate::tui::scores::{Run, Source};
use crate::tui::{metrics, runner};

impl App {
    /// A run scored in the background arrived.
    pub(super) fn apply_scored(
        &mut self,
        run: Result<Run, String>,
        line: Option<Result<String, String>>,
    ) {
        let run = match run {
            Ok(run) => run,
            Err(e) => {
                self.status = Status::Error(format!("scoring {}: {e}", self.pair));
                return;
            }
        };
        if matches!(run.source, Source::Session(_)) && run.pair != self.pair {
            self.switch_pair(run.pair);
        }
        let live = matches!(run.source, Source::Live { .. });
        self.status = match line {
            Some(Ok(l)) => Status::Info(l),
            Some(Err(e)) => Status::Error(e),
            None => {
                let mut line = format!("scored {}", run.label());
                if let Some(note) = metrics::score_note(run.pair, self.scoring.planner) {
                    line.push_str(&format!(" · {note}"));
                }
                Status::Info(line)
            }
        };
        // A save that leaves every prompt as it was scores the same
        // replies again: that is the same run, not a new one.
        match self.runs.iter().rposition(|r| r.pair == run.pair) {
            Some(i) if self.runs[i].same_replies(&run) => self.runs[i] = run,
            _ => self.runs.push(run),
        }
        self.apply_filters();
        if live {
            self.rerender();
        }
    }

    /// Imports an outputs file (the official submission shape) as a run,
    /// scored and saved as a session (an import, as `eaiw eval --session`
    /// saves one) in the background when there is a store.
    pub fn import(&mut self, path: &str) {
        let path = path.trim().to_string();
        let entries = match crate::task::outputs::read_outputs(std::path::Path::new(&path)) {
            Err(e) => {
                self.status = Status::Error(e.to_string());
                return;
            }
            Ok(entries) => entries,
        };
        let task = self.pair.task;
        // The pair's instances only, in the official identifier form.
        let entries: Vec<OutputEntry> = entries
            .into_iter()
            .filter_map(|e| {
                let inst = self.set.get(&e.identifier)?;
                Some(OutputEntry {
                    identifier: inst.id.package_form(task),
                    llm_output: e.llm_output,
                })
            })
            .collect();
        let replies: Vec<(String, String)> = entries
            .iter()
            .filter_map(|e| {
                let id = self.set.get(&e.identifier)?.id.to_string();
                Some((id, e.llm_output.clone()?))
            })
            .collect();
        let score = self.scorer("imported", Source::Replay(path.clone()));
        let planner = self.scoring.planner;
        let save = self.store.clone().map(|store| {
            let name = unused_name(&store, &import_name(self.pair, &path));
            (store, name, self.scoring.clone())
        });
        let (pair, label) = (self.pair, format!("scoring {path}"));
        self.spawn(label, move |_| {
            let mut run = match score(replies) {
                Ok(run) => run,
                Err(e) => {
                    return Outcome::Scored {
                        run: Box::new(Err(e)),
                        line: None,
                    };
                }
            };
            let mut line = format!("scored {}", run.label());
            if let Some(note) = metrics::score_note(pair, planner) {
                line.push_str(&format!(" · {note}"));
            }
            let Some((store, name, scoring)) = save else {
                return Outcome::Scored {
                    run: Box::new(Ok(run)),
                    line: Some(Ok(line)),
                };
            };
            let report = run.report.clone();
            let file = std::path::PathBuf::from(&path);
            let saved = {
                let name = name.clone();
                scoring.with(move |scorer| {
                    let file = crate::session::import::OutputsFile {
                        path: &file,
                        entries: &entries,
                        steps: &[],
                    };
                    crate::session::import::import(&store, scorer, &name, pair, file, &report)
                        .map(|s| s.records.len())
                        .map_err(|e| e.to_string())
                })
            };
            let line = match saved.and_then(|r| r) {
                Ok(n) => {
                    // From now on the run is that session (tabs 4 and 6, W read it).
                    run.source = Source::Session(name.clone());
                    Ok(format!("{line} · saved as session {name} ({n} records)"))
                }
                Err(e) => Err(format!("{line} · saving the import as a session: {e}")),
            };
            Outcome::Scored {
                run: Box::new(Ok(run)),
                line: Some(line),
            }
        });
    }

    /// With a provider and a cache: renders every instance's prompt and
    /// scores the replies the cache holds for them, post-processed as the
    /// template says (as a run would), as a run — all in the background.
    /// `nothing` is the status line when the cache holds none of them.
    pub fn rescore_from_cache(&mut self, nothing: Option<String>) {
        if !matches!(&self.connection, Some(c) if c.cache.is_some()) {
            return;
        }
        let Some(table) = self.prepared() else {
            return;
        };
        let Some(Connection {
            provider,
            cache: Some(cache),
            ..
        }) = &self.connection
        else {
            return;
        };
        let Ok(choice) = self.choice.clone() else {
            return;
        };
        let (provider, cache, set) = (provider.clone(), cache.clone(), self.set.clone());
        let (pair, template) = (self.pair, self.template.clone());
        let scope = self.scope.clone();
        let score = self.scorer(&template, Source::Cache);
        let label = format!(
            "rendering {} prompts of template {template} for cached replies",
            scope::rows(&set, scope.as_ref())
        );
        self.spawn(label, move |cancel| {
            let steps = crate::run::plan::template_postprocess(&choice);
            let mut replies: Vec<(String, String)> = Vec::new();
            for i in 0..scope::rows(&set, scope.as_ref()) {
                if cancel.is_cancelled() {
                    return Outcome::Nothing(None);
                }
                let Some(row) = scope::row(&set, scope.as_ref(), i) else {
                    continue;
                };
                // The request a run makes: keyed by the file's identifier
                // for a prompt file's entries, the package's otherwise.
                let (key, prompt) = match (row, &scope) {
                    (Row::Dev(n, inst), None) => (
                        inst.id.package_form(pair.task),
                        table.vars[n]
                            .as_ref()
                            .ok()
                            .map(|v| choice.render_with(v, inst)),
                    ),
                    (Row::Dev(n, inst), Some(s)) if !matches!(choice, Choice::Challenge) => (
                        s.file.entries[i].identifier.clone(),
                        table.vars[n]
                            .as_ref()
                            .ok()
                            .map(|v| choice.render_with(v, inst)),
                    ),
                    (_, Some(s)) => {
                        let entry = &s.file.entries[i];
                        (
                            entry.identifier.clone(),
                            Some(crate::run::source::entry_prompt(pair, &choice, entry)),
                        )
                    }
                    (Row::PromptOnly(_), None) => continue,
                };
                let Some(Ok(prompt)) = prompt else { continue };
                let request = runner::request(&choice, &key, &prompt);
                if let Some(reply) = runner::cached_reply(provider.as_ref(), &cache, &request) {
                    let scored = crate::postprocess::apply(&steps, pair, &reply).output;
                    replies.push((row.id(pair), scored));
                }
            }
            let n = replies.len();
            if n == 0 {
                return Outcome::Nothing(nothing);
            }
            Outcome::Scored {
                run: Box::new(score(replies)),
                line: Some(Ok(format!(
                    "{n} cached replies for template {template} scored"
                ))),
            }
        });
    }

    /// Loads a saved session as a run (its latest reply per instance,
    /// rescored), in the background.
    pub fn open_session(&mut self, name: &str) {
        let Some(store) = self.store.clone() else {
            return;
        };
        let (data, scoring, name) = (self.data.clone(), self.scoring.clone(), name.to_string());
        self.spawn(format!("loading session {name}"), move |_| {
            let run = store
                .load(&name)
                .map_err(|e| e.to_string())
                .and_then(|session| {
                    let excluded = store
                        .flags(session.meta.pair())
                        .map(|f| f.excluded())
                        .unwrap_or_default();
                    let replies: Vec<(String, String)> = session
                        .latest()
                        .into_iter()
                        .filter_map(|r| {
                            Some((r.identifier.clone(), r.scored_output()?.to_string()))
                        })
                        .collect();
                    Run::score(
                        &data,
                        &scoring,
                        session.meta.pair(),
                        &session.meta.template.name,
                        Source::Session(name.clone()),
                        replies,
                        &excluded,
                    )
                });
            Outcome::Scored {
                run: Box::new(run),
                line: None,
            }
        });
    }
}

/// `<env>_<task>-import-<file stem>-<UTC time>`: the session an import of `path` is saved as.
fn import_name(pair: Pair, path: &str) -> String {
    let stem = crate::session::store::name_part(
        std::path::Path::new(path)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("outputs"),
    );
    format!(
        "{}-import-{stem}-{}",
        pair.file_stem(),
        crate::clock::compact_utc(crate::clock::now_ms())
    )
}
