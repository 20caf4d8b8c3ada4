//! The detail pane: the selected instance rendered (truth, prompt, scene
//! names), and the lines of each tab, memoised for scrolling.

use super::{App, Detail, DetailTab, Status};
use crate::data::describe::render;
use crate::template::Prompt;
use crate::template::select::Choice;
use crate::tui::scope::Row;
use crate::tui::{inspect, metrics, reply_view, scaffold_view};
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use std::sync::Arc;

impl App {
    /// Re-renders the detail of the selected instance (loading its scene graph
    /// for VirtualHome).
    pub(super) fn refresh_detail(&mut self) {
        self.detail_scroll = 0;
        let Some(index) = self.list.selected() else {
            self.set_detail(None);
            return;
        };
        if self.detail.as_ref().is_some_and(|d| d.index == index) {
            return;
        }
        // The prepared variables make the prompt string work; until they
        // are ready (prepared off the loop) it is computed here.
        let table = self.vars.clone().filter(|t| t.pair == self.pair);
        if let (None, Some(tx)) = (&table, self.events.clone()) {
            self.prepare_in_background(tx);
        }
        let (set_index, inst) = match self.row(index).expect("visible rows are in range") {
            Row::Dev(n, inst) => (n, inst),
            Row::PromptOnly(entry) => {
                let detail = self.prompt_only_detail(index, entry);
                self.set_detail(Some(detail));
                return;
            }
        };
        let id = inst.id.to_string();
        let scene = match inst.data.vh_script() {
            Some(s) => self.data.vh_scene(&s.file_id).map(Some),
            None => Ok(None),
        };
        let names = crate::tui::trace_view::Names::of(scene.as_ref().ok().and_then(Option::as_ref));
        let truth = scene
            .map(|scene| {
                let mut text = String::new();
                render(&mut text, self.pair, inst, scene.as_ref());
                text
            })
            .map_err(|e| e.to_string());
        let prepared = table.as_ref().and_then(|t| t.vars[set_index].as_ref().ok());
        let prompt = match (&self.choice, prepared, &self.scope) {
            (Err(e), _, _) => Err(e.clone()),
            // `challenge` sends the file's prompt, dev instance or not.
            (Ok(choice @ Choice::Challenge), _, Some(scope)) => {
                crate::run::source::entry_prompt(self.pair, choice, &scope.file.entries[index])
            }
            (Ok(choice), Some(vars), _) => choice.render_with(vars, inst),
            (Ok(choice), None, _) => crate::run::vars::variables(&self.data, self.pair)
                .map_err(|e| e.to_string())
                .and_then(|vars| choice.render(&vars, inst)),
        }
        .map(|p| prompt_text(&self.template, &p))
        .unwrap_or_else(|e| {
            format!(
                "The template `{}` does not render here:\n\n{e}",
                self.template
            )
        });
        self.set_detail(Some(Detail {
            index,
            id,
            truth,
            prompt,
            names,
        }));
    }

    /// The detail of a prompt-only row: no ground truth, the prompt the
    /// template sends for it.
    fn prompt_only_detail(
        &self,
        index: usize,
        entry: &crate::data::prompt_file::PromptEntry,
    ) -> Detail {
        let id = entry.id(self.pair).to_string();
        let file = self
            .scope
            .as_ref()
            .map(|s| s.file.path.display().to_string())
            .unwrap_or_default();
        let truth = Err(format!(
            "No ground truth: {id} is in the prompt file {file} but not in the package's dev set.\n\nA run sends its prompt and records the reply (tab 4, and the outputs a batch or submit writes); nothing is scored."
        ));
        let prompt = self
            .choice
            .clone()
            .and_then(|choice| crate::run::source::entry_prompt(self.pair, &choice, entry))
            .map(|p| prompt_text(&self.template, &p))
            .unwrap_or_else(|e| {
                format!(
                    "The template `{}` does not render here:\n\n{e}",
                    self.template
                )
            });
        Detail {
            index,
            id,
            truth,
            prompt,
            names: crate::tui::trace_view::Names::of(None),
        }
    }

    pub(super) fn set_detail(&mut self, detail: Option<Detail>) {
        self.detail = detail;
        self.detail_gen += 1;
    }

    /// The lines the detail pane shows for the current tab (built once per
    /// change of what they show).
    pub fn detail_lines(&self) -> Arc<Vec<Line<'static>>> {
        if self.tab == DetailTab::Log {
            return Arc::new(self.log_lines());
        }
        if self.tab == DetailTab::Sweeps {
            return Arc::new(self.sweep_lines().into_iter().map(Line::from).collect());
        }
        let key = (
            self.tab,
            self.detail_gen,
            self.runs.len(),
            self.baseline_run().map(|(i, _)| i),
        );
        if let Some((k, lines)) = &*self.lines_memo.borrow()
            && *k == key
        {
            return lines.clone();
        }
        let lines = Arc::new(self.build_detail_lines());
        *self.lines_memo.borrow_mut() = Some((key, lines.clone()));
        lines
    }

    fn log_lines(&self) -> Vec<Line<'static>> {
        let mut out = vec![Line::styled(
            format!(
                "Messages of this sitting ({}, oldest first; L goes back)",
                self.log.len()
            ),
            Style::new().bold(),
        )];
        for (ms, status) in &self.log {
            let time = crate::clock::format_utc(*ms);
            let clock = time.get(11..).unwrap_or(&time).to_string();
            out.push(match status {
                Status::Info(m) => Line::raw(format!("{clock}  {m}")),
                Status::Error(m) => {
                    Line::styled(format!("{clock}  {m}"), Style::new().fg(Color::Red))
                }
            });
        }
        out
    }

    fn build_detail_lines(&self) -> Vec<Line<'static>> {
        let Some(d) = &self.detail else {
            return vec![Line::raw(
                "No instance matches the filters. Esc clears the text filter, v / c cycle the others.",
            )];
        };
        let text_lines = |t: &str, bold_heads: bool| -> Vec<Line<'static>> {
            t.lines()
                .map(|l| {
                    if bold_heads && !l.is_empty() && !l.starts_with(' ') {
                        Line::styled(l.to_string(), Style::new().bold())
                    } else {
                        Line::raw(l.to_string())
                    }
                })
                .collect()
        };
        let id = d.id.clone();
        let not_run = || {
            vec![Line::styled(
                match self.current_run() {
                    Some(r) => format!("{id} has no reply in the current run ({})", r.label()),
                    None => format!(
                        "Nothing scored yet for {}. {}",
                        self.pair,
                        if self.connection.is_some() {
                            "r runs the selection; o imports an outputs file."
                        } else {
                            "o imports an outputs file; a provider (--provider NAME) runs templates."
                        }
                    ),
                },
                Style::new().fg(Color::DarkGray),
            )]
        };
        match self.tab {
            DetailTab::Truth => match &d.truth {
                Ok(t) => text_lines(t, true),
                Err(e) => text_lines(e, false),
            },
            DetailTab::Prompt => text_lines(&d.prompt, false),
            DetailTab::Diff => match self.current_run().and_then(|r| r.record(&id)) {
                Some(rec) => inspect::diff_lines(rec, &d.names),
                None => not_run(),
            },
            DetailTab::Reply => match self.current_run() {
                Some(run) if run.replies.contains_key(&id) => {
                    let earlier = self.baseline_run().and_then(|(n, b)| {
                        b.replies
                            .get(&id)
                            .map(|r| (format!("run {}", n + 1), r.as_str()))
                    });
                    let mut lines = reply_view::record(self.store.as_ref(), &run.source, &id)
                        .map(|(pair, record)| reply_view::lines(pair, &record))
                        .unwrap_or_default();
                    lines.extend(inspect::reply_lines(
                        &run.replies[&id],
                        earlier.as_ref().map(|(l, r)| (l.as_str(), *r)),
                    ));
                    lines
                }
                _ => not_run(),
            },
            DetailTab::Metrics => metrics::lines(&metrics::MetricsView {
                pair: self.pair,
                runs: &self.runs,
                current: self.current_index(),
                baseline: self.baseline_run(),
                set: &self.set,
                excluded: self.excluded(),
                planner: self.scoring.planner,
            }),
            DetailTab::Scaffold => match self.current_run() {
                Some(r) => scaffold_view::tab_lines(self.store.as_ref(), &r.source, &id),
                None => not_run(),
            },
            DetailTab::Log => self.log_lines(),
            DetailTab::Charts => crate::tui::charts::lines(&self.charts_view()),
            DetailTab::Sweeps => self.sweep_lines().into_iter().map(Line::from).collect(),
        }
    }

    /// What the charts tab draws.
    pub fn charts_view(&self) -> crate::tui::charts::ChartsView<'_> {
        crate::tui::charts::ChartsView {
            pair: self.pair,
            runs: &self.runs,
            current: self.current_index(),
            baseline: self.baseline_run().map(|(i, _)| i),
            category: self.list.category.as_deref(),
        }
    }

    /// The detail pane's text without styles (what tests read).
    pub fn detail_text(&self) -> String {
        crate::tui::plain::plain(&self.detail_lines())
    }
}

/// The prompt as the detail pane shows it: system part, then user part.
fn prompt_text(template: &str, p: &Prompt) -> String {
    let mut out = format!("Template `{template}`\n\n");
    if let Some(system) = &p.system {
        out.push_str("── system ──\n");
        out.push_str(system);
        out.push_str("\n\n");
    }
    out.push_str("── user ──\n");
    out.push_str(&p.user);
    out
}
