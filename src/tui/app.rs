//! The TUI's state and how each action changes it. Drawing reads this state
//! and never changes it (scroll offsets computed while drawing live in `Cell`s).

use super::keys::Action;
use crate::data::describe::render;
use crate::data::{DataError, EaiData, Env, Instance, InstanceSet, Pair, Task};
use crate::template::select::{Choice, OFFICIAL, names};
use crate::template::watch::Reload;
use crate::template::{Library, Prompt, Variables};
use std::cell::Cell;
use std::sync::Arc;

/// Which pane receives movement keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Focus {
    List,
    Detail,
}

/// What the detail pane shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetailTab {
    Truth,
    Prompt,
}

/// A one-line input that is open at the bottom of the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    Filter,
    Jump,
}

/// A message in the status line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Status {
    Info(String),
    Error(String),
}

/// The rendered detail of the selected instance.
#[derive(Debug, Clone)]
pub struct Detail {
    pub index: usize,
    pub truth: Result<String, String>,
    /// The chosen template rendered for the instance, or why it does not render.
    pub prompt: String,
}

/// The whole state of the workbench screen.
pub struct App {
    data: Arc<EaiData>,
    pub pair: Pair,
    pub set: Arc<InstanceSet>,
    /// The compiled templates of `templates/`, kept current by the watcher.
    pub library: Library,
    /// The chosen template's name, and the template itself or why it is unusable.
    pub template: String,
    choice: Result<Choice, String>,
    pub filter: String,
    /// Indices into `set` of the instances that pass the filter.
    pub visible: Vec<usize>,
    /// Position of the selection in `visible`.
    pub cursor: usize,
    pub focus: Focus,
    pub tab: DetailTab,
    pub detail: Option<Detail>,
    pub detail_scroll: usize,
    pub input: Option<(InputKind, String)>,
    pub help: bool,
    pub status: Status,
    pub quit: bool,
    pub suspend_requested: bool,
    /// First visible row of the list, kept by the drawing code.
    pub list_offset: Cell<usize>,
    /// Rows of the list and the detail pane at the last draw (for paging).
    pub list_rows: Cell<usize>,
    pub detail_rows: Cell<usize>,
}

impl App {
    /// Opens the workbench on `pair` with `template` (default `official`) of
    /// `library`. Running through a provider is not built in the TUI yet: the
    /// status line says so.
    pub fn new(
        data: Arc<EaiData>,
        pair: Pair,
        template: Option<&str>,
        provider: Option<&str>,
        library: Library,
    ) -> Result<App, DataError> {
        let set = data.pair(pair)?;
        let mut status = Status::Info(
            "running templates from the TUI is not built yet (issue #8) · t: next template · ? for help"
                .to_string(),
        );
        if let Some(p) = provider {
            status = Status::Error(format!(
                "provider `{p}`: running from the TUI is not built yet (issue #8); browsing only"
            ));
        }
        let template = template.unwrap_or(OFFICIAL).to_string();
        let choice = Choice::resolve(&data, &library, pair, &template);
        if let Err(e) = &choice {
            status = Status::Error(e.clone());
        }
        let mut app = App {
            data,
            pair,
            visible: (0..set.len()).collect(),
            set,
            library,
            template,
            choice,
            filter: String::new(),
            cursor: 0,
            focus: Focus::List,
            tab: DetailTab::Truth,
            detail: None,
            detail_scroll: 0,
            input: None,
            help: false,
            status,
            quit: false,
            suspend_requested: false,
            list_offset: Cell::new(0),
            list_rows: Cell::new(20),
            detail_rows: Cell::new(20),
        };
        app.refresh_detail();
        Ok(app)
    }

    /// The selected instance, if the filter leaves any.
    pub fn selected(&self) -> Option<&Instance> {
        self.visible.get(self.cursor).and_then(|&i| self.set.at(i))
    }

    /// Applies one action.
    pub fn update(&mut self, action: Action) {
        if self.input.is_some() {
            self.update_input(action);
            return;
        }
        if self.help {
            if matches!(action, Action::ToggleHelp | Action::Escape | Action::Quit) {
                self.help = false;
            }
            return;
        }
        match action {
            Action::Quit => self.quit = true,
            Action::Suspend => self.suspend_requested = true,
            Action::ToggleHelp => self.help = true,
            Action::Escape => {
                if !self.filter.is_empty() {
                    self.set_filter(String::new());
                }
            }
            Action::Up => self.move_by(-1),
            Action::Down => self.move_by(1),
            Action::PageUp => self.move_by(-(self.page() as isize)),
            Action::PageDown => self.move_by(self.page() as isize),
            Action::Top => self.move_by(isize::MIN / 2),
            Action::Bottom => self.move_by(isize::MAX / 2),
            Action::SwitchFocus => {
                self.focus = match self.focus {
                    Focus::List => Focus::Detail,
                    Focus::Detail => Focus::List,
                }
            }
            Action::ShowTruth => self.set_tab(DetailTab::Truth),
            Action::ShowPrompt => self.set_tab(DetailTab::Prompt),
            Action::NextTask => self.step_task(1),
            Action::PrevTask => self.step_task(Task::ALL.len() - 1),
            Action::NextTemplate => self.next_template(),
            Action::SwitchEnv => {
                let env = match self.pair.env {
                    Env::VirtualHome => Env::Behavior,
                    Env::Behavior => Env::VirtualHome,
                };
                self.switch_pair(Pair::new(env, self.pair.task));
            }
            Action::StartFilter => self.input = Some((InputKind::Filter, self.filter.clone())),
            Action::StartJump => self.input = Some((InputKind::Jump, String::new())),
            Action::NotBuilt(what) => {
                self.status = Status::Error(format!("{what}: not built yet"));
            }
            Action::InputChar(_) | Action::InputBackspace | Action::InputSubmit => {}
        }
    }

    fn update_input(&mut self, action: Action) {
        let Some((kind, mut text)) = self.input.take() else {
            return;
        };
        match action {
            Action::Quit => self.quit = true,
            Action::Escape => {
                if kind == InputKind::Filter {
                    self.set_filter(String::new());
                }
            }
            Action::InputChar(c) => {
                text.push(c);
                if kind == InputKind::Filter {
                    self.set_filter(text.clone());
                }
                self.input = Some((kind, text));
            }
            Action::InputBackspace => {
                text.pop();
                if kind == InputKind::Filter {
                    self.set_filter(text.clone());
                }
                self.input = Some((kind, text));
            }
            Action::InputSubmit => match kind {
                InputKind::Filter => self.set_filter(text),
                InputKind::Jump => self.jump(&text),
            },
            _ => self.input = Some((kind, text)),
        }
    }

    fn page(&self) -> usize {
        match self.focus {
            Focus::List => self.list_rows.get().max(1),
            Focus::Detail => self.detail_rows.get().max(1),
        }
    }

    fn move_by(&mut self, delta: isize) {
        match self.focus {
            Focus::List => {
                if self.visible.is_empty() {
                    return;
                }
                let last = self.visible.len() as isize - 1;
                let next = (self.cursor as isize).saturating_add(delta).clamp(0, last) as usize;
                if next != self.cursor {
                    self.cursor = next;
                    self.refresh_detail();
                }
            }
            Focus::Detail => {
                let lines = self.detail_text().lines().count();
                let max = lines.saturating_sub(self.detail_rows.get().max(1));
                self.detail_scroll = (self.detail_scroll as isize)
                    .saturating_add(delta)
                    .clamp(0, max as isize) as usize;
            }
        }
    }

    fn set_tab(&mut self, tab: DetailTab) {
        self.tab = tab;
        self.detail_scroll = 0;
    }

    fn step_task(&mut self, by: usize) {
        let i = Task::ALL
            .iter()
            .position(|&t| t == self.pair.task)
            .unwrap_or(0);
        let task = Task::ALL[(i + by) % Task::ALL.len()];
        self.switch_pair(Pair::new(self.pair.env, task));
    }

    fn next_template(&mut self) {
        let all = names(&self.library, self.pair);
        let i = all
            .iter()
            .position(|n| *n == self.template)
            .map_or(0, |i| (i + 1) % all.len());
        self.select_template(&all[i]);
    }

    /// Uses the template `name` of the current pair from now on.
    pub fn select_template(&mut self, name: &str) {
        self.template = name.to_string();
        self.choice = Choice::resolve(&self.data, &self.library, self.pair, name);
        self.status = match &self.choice {
            Ok(_) => Status::Info(format!("template {name}")),
            Err(e) => Status::Error(e.clone()),
        };
        self.rerender();
    }

    /// A template file changed on disk: update the library, keep the last good
    /// version of a broken file, and re-render.
    pub fn apply_reload(&mut self, reload: Reload) {
        match reload {
            Reload::Updated(t) => {
                let same = |file: &str| same_file(file, &t.file);
                self.library.errors.retain(|e| !same(&e.at.file));
                self.library.templates.retain(|old| !same(&old.file));
                let name = t.meta.name.clone();
                let ours = t.meta.pair == self.pair && name == self.template;
                self.status = Status::Info(format!("reloaded {}", t.file));
                self.library.templates.push(t);
                self.library.templates.sort_by(|a, b| a.file.cmp(&b.file));
                if ours {
                    self.choice = Choice::resolve(&self.data, &self.library, self.pair, &name);
                }
            }
            Reload::Broken { error, .. } => {
                // The library still holds the last good version of the file.
                self.status = Status::Error(format!("{error} (still using the last good version)"));
            }
            Reload::Removed { path } => {
                let file = path.display().to_string();
                self.library
                    .templates
                    .retain(|t| !same_file(&t.file, &file));
                self.status = Status::Info(format!("{file} was removed"));
                if self.library.find(self.pair, &self.template).is_none()
                    && self.template != OFFICIAL
                {
                    self.template = OFFICIAL.to_string();
                    self.choice = Choice::resolve(&self.data, &self.library, self.pair, OFFICIAL);
                }
            }
            Reload::WatchError(e) => self.status = Status::Error(format!("template watcher: {e}")),
        }
        self.rerender();
    }

    fn rerender(&mut self) {
        self.detail = None;
        let scroll = self.detail_scroll;
        self.refresh_detail();
        self.detail_scroll = scroll;
    }

    /// Shows another pair, keeping the selected instance when it exists there.
    pub fn switch_pair(&mut self, pair: Pair) {
        let keep = self.selected().map(|i| i.id.to_string());
        match self.data.pair(pair) {
            Ok(set) => {
                self.pair = pair;
                self.set = set;
                self.detail = None;
                if self.library.find(pair, &self.template).is_none() {
                    self.template = OFFICIAL.to_string();
                }
                self.choice = Choice::resolve(&self.data, &self.library, pair, &self.template);
                self.cursor = 0;
                self.list_offset.set(0);
                self.set_filter(self.filter.clone());
                if let Some(id) = keep.filter(|_| pair.env == self.pair.env) {
                    self.select_id(&id);
                }
                self.status = Status::Info(format!("{} instances of {pair}", self.set.len()));
            }
            Err(e) => self.status = Status::Error(e.to_string()),
        }
    }

    /// Keeps only the instances whose identifier, task name or instruction
    /// contains `filter` (case-insensitive).
    fn set_filter(&mut self, filter: String) {
        let keep = self.selected().map(|i| i.id.clone());
        let needle = filter.to_lowercase();
        self.visible = self
            .set
            .iter()
            .enumerate()
            .filter(|(_, i)| {
                needle.is_empty()
                    || i.id.to_string().to_lowercase().contains(&needle)
                    || i.task_name.to_lowercase().contains(&needle)
                    || i.instruction.to_lowercase().contains(&needle)
            })
            .map(|(n, _)| n)
            .collect();
        self.filter = filter;
        self.cursor = keep
            .and_then(|id| {
                self.visible
                    .iter()
                    .position(|&n| self.set.at(n).is_some_and(|i| i.id == id))
            })
            .unwrap_or(0);
        self.refresh_detail();
    }

    fn select_id(&mut self, text: &str) -> bool {
        let Some(target) = self.set.get(text).map(|i| i.id.clone()) else {
            return false;
        };
        if let Some(pos) = self
            .visible
            .iter()
            .position(|&n| self.set.at(n).is_some_and(|i| i.id == target))
        {
            self.cursor = pos;
            self.refresh_detail();
            return true;
        }
        false
    }

    fn jump(&mut self, text: &str) {
        let text = text.trim();
        if text.is_empty() {
            return;
        }
        if self.set.get(text).is_some() && !self.select_id(text) {
            self.set_filter(String::new());
        }
        if self.select_id(text) {
            self.focus = Focus::List;
            self.status = Status::Info(format!("jumped to {text}"));
        } else if let Err(e) = self.set.find(text) {
            self.status = Status::Error(e.to_string());
        }
    }

    /// Re-renders the detail of the selected instance (loading its scene graph
    /// for VirtualHome).
    fn refresh_detail(&mut self) {
        self.detail_scroll = 0;
        let Some(&index) = self.visible.get(self.cursor) else {
            self.detail = None;
            return;
        };
        if self.detail.as_ref().is_some_and(|d| d.index == index) {
            return;
        }
        let inst = self.set.at(index).expect("visible indices are in range");
        let truth = (|| {
            let scene = match inst.data.vh_script() {
                Some(s) => Some(self.data.vh_scene(&s.file_id)?),
                None => None,
            };
            let mut text = String::new();
            render(&mut text, self.pair, inst, scene.as_ref());
            Ok::<_, DataError>(text)
        })()
        .map_err(|e| e.to_string());
        let prompt = match &self.choice {
            Err(e) => Err(e.clone()),
            Ok(choice) => Variables::new(&self.data, self.pair)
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
        self.detail = Some(Detail {
            index,
            truth,
            prompt,
        });
    }

    /// The text the detail pane shows for the current tab.
    pub fn detail_text(&self) -> &str {
        match &self.detail {
            None => "No instance matches the filter. Esc clears it.",
            Some(d) => match self.tab {
                DetailTab::Truth => match &d.truth {
                    Ok(t) => t,
                    Err(e) => e,
                },
                DetailTab::Prompt => &d.prompt,
            },
        }
    }
}

/// Two spellings of one template file (relative as scanned, absolute from the watcher).
fn same_file(a: &str, b: &str) -> bool {
    let canon = |p: &str| std::fs::canonicalize(p).unwrap_or_else(|_| p.into());
    a == b || canon(a) == canon(b)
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
