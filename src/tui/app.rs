//! The TUI's state and how each action changes it. Drawing reads this state
//! and never changes it (scroll offsets computed while drawing live in `Cell`s).

use super::event::AppEvent;

mod detail;
mod export;
mod flags;
mod picker;
mod runs;
mod scored;
mod sweeps;
use super::editor::{self, Editor};
use super::jobs::{Cancel, Outcome};
use super::keys::Action;
use super::list::InstanceList;
pub use super::list::VerdictFilter;
use super::prepared::VarsTable;
use super::runner::Running;
use super::scope::{self, PromptSource, Row, Scope};
use super::scores::{self, Run, Source};
use super::scoring::ScoringService;
use crate::data::{DataError, EaiData, Env, Instance, InstanceSet, Pair, Task};
use crate::llm::{Cache, Provider, ProviderConfig};
use crate::session::{Flags, Store};
use crate::template::select::{CHALLENGE, Choice, OFFICIAL, names};
use crate::template::watch::Reload;
use crate::template::{Library, Template};
pub use picker::SessionPicker;
use ratatui::text::Line;
use std::cell::{Cell, RefCell};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::mpsc::Sender;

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
    /// The predicate-level diff of the current run's record.
    Diff,
    /// The raw reply, and what changed against the baseline run.
    Reply,
    /// The official summary metrics of the current run against the baseline.
    Metrics,
    /// A scaffold run's files, plan, Fast Downward verdict and conversion.
    Scaffold,
    /// Every status message of this sitting, oldest first (`L`).
    Log,
    /// The headline metric over the runs and the error categories, as bar charts.
    Charts,
    /// The pair's sweeps: arms as bars with intervals, fixed / broken (`8`).
    Sweeps,
}

/// The provider runs go through, with the response cache in front.
pub struct Connection {
    /// What sessions record about the provider.
    pub config: ProviderConfig,
    pub provider: Arc<dyn Provider>,
    pub cache: Option<Arc<Cache>>,
}

/// A one-line input that is open at the bottom of the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputKind {
    Filter,
    Jump,
    /// The path of an outputs file to import and score.
    Import,
    /// The path of the batch config the winner is exported to.
    Export,
    /// The note of a flag on the selected instance.
    Flag,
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
    /// Its row in the list.
    pub index: usize,
    /// Its canonical identifier.
    pub id: String,
    pub truth: Result<String, String>,
    /// The chosen template rendered for the instance, or why it does not render.
    pub prompt: String,
    /// Its scene's objects by identifier (VirtualHome), for the diff tab.
    pub names: super::trace_view::Names,
}

/// How many status messages the log (`L`) keeps.
pub const LOG_LIMIT: usize = 1000;

/// What the status line says when no provider is configured.
pub const NO_PROVIDER: &str = "offline, no provider: add [providers.NAME] to ./eaiw.toml, start eaiw tui --provider NAME · o imports outputs";

/// The whole state of the workbench screen.
pub struct App {
    data: Arc<EaiData>,
    pub pair: Pair,
    pub set: Arc<InstanceSet>,
    /// Where prompt files come from (`--prompts` / `--prompts-dir`), with
    /// the pair the TUI started on (a single file is that pair's).
    prompts: Option<(PromptSource, Pair)>,
    /// The current pair's prompt file, when the source has one: the list
    /// shows its entries instead of the dev set.
    pub scope: Option<Scope>,
    /// The compiled templates of `templates/`, kept current by the watcher.
    pub library: Library,
    /// The chosen template's name, and the template itself or why it is unusable.
    pub template: String,
    choice: Result<Choice, String>,
    /// The instance list (rows of `scope`, else of `set`): filters,
    /// selection, marks.
    pub list: InstanceList,
    pub focus: Focus,
    pub tab: DetailTab,
    pub detail: Option<Detail>,
    pub detail_scroll: usize,
    /// The pair's sweeps as `8` last read them, newest first.
    pub sweeps: Vec<crate::sweep::summary::SweepSummary>,
    /// The arm selected in the sweep tab.
    pub sweep_arm: usize,
    pub input: Option<(InputKind, String)>,
    /// Every scored run of this sitting, oldest first.
    pub runs: Vec<Run>,
    /// Index into `runs` of the run compared against (the one before the
    /// current run of the pair unless chosen with `b`).
    pub baseline: Option<usize>,
    pub connection: Option<Connection>,
    pub progress: Option<Running>,
    /// The replies of the session a run resumes, carried into its scored run.
    carried: Option<Vec<(String, String)>>,
    /// Where every run is saved as a session (`None`: runs are not saved).
    pub store: Option<Store>,
    pub picker: Option<SessionPicker>,
    /// The annotation flags of the pair, read from the store when first needed.
    flags_memo: RefCell<Option<(Pair, Flags)>>,
    /// The scorer, whose caches last as long as the app.
    scoring: ScoringService,
    /// Background jobs (export, …) and their spinner.
    pub jobs: super::jobs::Jobs,
    /// The async runtime runs go on, started with the first run.
    runtime: Option<tokio::runtime::Runtime>,
    /// Where background work sends its events (set by the event loop's owner).
    pub events: Option<Sender<AppEvent>>,
    pub editor: Option<Editor>,
    /// The prepared template variables of the last pair prepared.
    vars: Option<Arc<VarsTable>>,
    /// The pair whose variables are being prepared in the background.
    vars_pending: Option<Pair>,
    /// A template file to open in `$EDITOR` (the event loop suspends the screen).
    pub external_edit: Option<PathBuf>,
    /// Whether long lines of the detail pane wrap (`w`).
    pub wrap: bool,
    /// Every status message of this sitting with its UTC time, oldest first
    /// (kept by the event handling; the last [`LOG_LIMIT`]).
    pub log: std::collections::VecDeque<(u64, Status)>,
    /// The tab to go back to when the log (`L`) closes.
    log_back: DetailTab,
    /// The `?` overlay (a component: its own state, keys and drawing).
    pub help: super::help::Help,
    pub status: Status,
    pub quit: bool,
    /// Quit asked for while a run went on: the run is cancelled, and the
    /// app quits once it has saved what finished and marked its session.
    pub quitting: bool,
    pub suspend_requested: bool,
    /// Rows of the detail pane at the last draw (for paging).
    pub detail_rows: Cell<usize>,
    /// Bumped whenever `detail` changes; part of the key of `lines_memo`.
    detail_gen: u64,
    /// The detail pane's lines for the last key they were built for, so
    /// scrolling a 10k-line reply does not rebuild them on every key.
    lines_memo: RefCell<Option<(MemoKey, Arc<Vec<Line<'static>>>)>>,
}

/// What the detail pane's lines depend on besides `detail` itself.
type MemoKey = (DetailTab, u64, usize, Option<usize>);

impl App {
    /// Opens the workbench on `pair` with `template` (default `official`) of
    /// `library`, running through `connection` when there is one.
    pub fn new(
        data: Arc<EaiData>,
        pair: Pair,
        template: Option<&str>,
        connection: Option<Connection>,
        library: Library,
    ) -> Result<App, DataError> {
        let set = data.pair(pair)?;
        let mut status = Status::Info(match &connection {
            Some(c) => format!(
                "provider {} · r runs the selection · ? for help",
                c.provider.name()
            ),
            None => NO_PROVIDER.to_string(),
        });
        let template = template.unwrap_or(OFFICIAL).to_string();
        let choice = Choice::resolve(&data, &library, pair, &template);
        if let Err(e) = &choice {
            status = Status::Error(e.clone());
        }
        let scoring = ScoringService::start(data.clone());
        let mut app = App {
            data,
            pair,
            list: InstanceList::new(set.len()),
            set,
            prompts: None,
            scope: None,
            library,
            template,
            choice,
            focus: Focus::List,
            tab: DetailTab::Truth,
            detail: None,
            detail_scroll: 0,
            input: None,
            runs: Vec::new(),
            baseline: None,
            connection,
            progress: None,
            carried: None,
            store: None,
            sweeps: Vec::new(),
            sweep_arm: 0,
            picker: None,
            flags_memo: RefCell::new(None),
            runtime: None,
            jobs: Default::default(),
            scoring,
            events: None,
            editor: None,
            vars: None,
            vars_pending: None,
            external_edit: None,
            wrap: true,
            log: Default::default(),
            log_back: DetailTab::Truth,
            help: Default::default(),
            status,
            quit: false,
            quitting: false,
            suspend_requested: false,
            detail_rows: Cell::new(20),
            detail_gen: 0,
            lines_memo: RefCell::new(None),
        };
        app.refresh_detail();
        app.log_status();
        Ok(app)
    }

    /// Connects the app to its event channel: background work (prompt
    /// preparation, runs) reports there. With a provider and a cache, the
    /// cached replies of the template are scored once the prompts are ready.
    pub fn start(&mut self, events: Sender<AppEvent>) {
        self.events = Some(events);
        self.rescore_from_cache(None);
    }

    /// The prepared variables of the pair, or `None` while they are being
    /// prepared in the background (computed here when there is no event channel).
    fn prepared(&mut self) -> Option<Arc<VarsTable>> {
        if let Some(t) = self.vars.as_ref().filter(|t| t.pair == self.pair) {
            return Some(t.clone());
        }
        let Some(tx) = self.events.clone() else {
            return match VarsTable::compute(&self.data, self.pair) {
                Ok(t) => {
                    let t = Arc::new(t);
                    self.vars = Some(t.clone());
                    Some(t)
                }
                Err(e) => {
                    self.status = Status::Error(format!("preparing prompts: {e}"));
                    None
                }
            };
        };
        self.prepare_in_background(tx);
        self.status = Status::Info(format!(
            "preparing the prompts of {} instances…",
            self.set.len()
        ));
        None
    }

    /// Starts preparing the pair's variables off the loop (once per pair).
    fn prepare_in_background(&mut self, tx: Sender<AppEvent>) {
        if self.vars_pending != Some(self.pair) {
            self.vars_pending = Some(self.pair);
            let data = self.data.clone();
            let pair = self.pair;
            std::thread::spawn(move || {
                let table = VarsTable::compute(&data, pair).map(Arc::new);
                let _ = tx.send(AppEvent::Vars(table));
            });
        }
    }

    /// Whether transition modeling's planner success is scored.
    pub fn planner(&self) -> bool {
        self.scoring.planner
    }

    /// True while the prompts of a pair are being prepared in the background.
    pub fn preparing(&self) -> bool {
        self.vars_pending.is_some()
    }

    /// Prepared variables arrived from the background.
    pub fn apply_vars(&mut self, table: Result<Arc<VarsTable>, String>) {
        match table {
            Ok(t) => {
                if self.vars_pending == Some(t.pair) {
                    self.vars_pending = None;
                }
                self.vars = Some(t);
                // Only a cache has replies to rescore; otherwise the table
                // just makes rendering the selected prompt cheap.
                if matches!(&self.connection, Some(c) if c.cache.is_some()) {
                    self.status = Status::Info("prompts ready".into());
                    let nothing = format!(
                        "prompts ready · no cached replies for template {}",
                        self.template
                    );
                    self.rescore_from_cache(Some(nothing));
                }
            }
            Err(e) => {
                self.vars_pending = None;
                self.status = Status::Error(format!("preparing prompts: {e}"));
            }
        }
    }

    /// A background job reported back (dropped when it was cancelled).
    pub fn apply_job(&mut self, done: super::jobs::Done) {
        if let Some(outcome) = self.jobs.finish(done) {
            self.apply_outcome(outcome);
        }
    }

    fn apply_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Exported(Ok(line)) => self.status = Status::Info(line),
            Outcome::Exported(Err(e)) => self.status = Status::Error(e),
            Outcome::Scored { run, line } => self.apply_scored(*run, line),
            Outcome::Nothing(Some(line)) => self.status = Status::Info(line),
            Outcome::Nothing(None) => {}
            Outcome::Sessions(listed) => self.show_sessions(listed),
            Outcome::Rescored { runs, line } => {
                for (i, run) in runs {
                    // Unless the run was replaced meanwhile.
                    if self.runs.get(i).is_some_and(|r| r.same_replies(&run)) {
                        self.runs[i] = run;
                    }
                }
                self.status = match line {
                    Ok(l) => Status::Info(l),
                    Err(e) => Status::Error(e),
                };
                self.lines_memo.replace(None);
                self.apply_filters();
            }
        }
    }

    /// Adds the status line to the log when it changed since the last entry.
    pub fn log_status(&mut self) {
        if self.log.back().is_some_and(|(_, s)| *s == self.status) {
            return;
        }
        if self.log.len() == LOG_LIMIT {
            self.log.pop_front();
        }
        self.log
            .push_back((crate::clock::now_ms(), self.status.clone()));
    }

    /// The selected dev instance, if the filter leaves any and it is not
    /// prompt-only.
    pub fn selected(&self) -> Option<&Instance> {
        match self.selected_row()? {
            Row::Dev(_, inst) => Some(inst),
            Row::PromptOnly(_) => None,
        }
    }

    /// The selected row, if the filter leaves any.
    pub fn selected_row(&self) -> Option<Row<'_>> {
        self.list.selected().and_then(|i| self.row(i))
    }

    /// Row `i` of the list.
    pub fn row(&self, i: usize) -> Option<Row<'_>> {
        scope::row(&self.set, self.scope.as_ref(), i)
    }

    /// How many rows the list has before the filters.
    pub fn rows(&self) -> usize {
        scope::rows(&self.set, self.scope.as_ref())
    }

    /// Shows the entries of `source`'s prompt files from now on (the file
    /// of the current pair, for a single file).
    pub fn use_prompts(&mut self, source: PromptSource) {
        self.prompts = Some((source, self.pair));
        self.load_scope();
        self.list.reset();
        // Rows are the file's now: the detail is built anew for the first.
        self.set_detail(None);
        self.apply_filters();
    }

    /// Reads the current pair's prompt file, when the source has one.
    fn load_scope(&mut self) {
        self.scope = None;
        let Some((source, start)) = &self.prompts else {
            return;
        };
        let Some(path) = source.file_for(self.pair, *start) else {
            self.status = Status::Info(match source {
                PromptSource::File(f) => format!(
                    "{} is the prompt file of {start}: showing the dev instances of {}",
                    f.display(),
                    self.pair
                ),
                PromptSource::Dir(d) => format!(
                    "{} has no prompt file for {}: showing its dev instances",
                    d.display(),
                    self.pair
                ),
            });
            return;
        };
        match Scope::read(&path, &self.set) {
            Ok(scope) => {
                // Whatever the template now: a later switch to one of ours
                // renders prompt-only rows from the file's version.
                if scope.prompt_only() > 0 {
                    crate::run::source::learn_version(self.pair, &scope.file);
                }
                self.status = Status::Info(format!(
                    "{}: {} instances, {} without ground truth",
                    path.display(),
                    scope.rows.len(),
                    scope.prompt_only()
                ));
                self.scope = Some(scope);
            }
            Err(e) => self.status = Status::Error(e),
        }
    }

    /// Applies one action.
    pub fn update(&mut self, action: Action) {
        if self.input.is_some() {
            self.update_input(action);
            return;
        }
        if self.help.open {
            self.help.handle(&action, self.detail_rows.get());
            return;
        }
        match action {
            Action::Quit => self.request_quit(),
            Action::Suspend => self.suspend_requested = true,
            Action::ToggleHelp => self.help.open = true,
            Action::Escape => {
                let n = self.jobs.cancel_all();
                if n > 0 {
                    self.status = Status::Info(format!("cancelled {n} background job(s)"));
                } else if !self.list.filter.is_empty() {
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
            Action::ShowDiff => self.set_tab(DetailTab::Diff),
            Action::ShowReply => self.set_tab(DetailTab::Reply),
            Action::ShowMetrics => self.set_tab(DetailTab::Metrics),
            Action::ShowScaffold => self.set_tab(DetailTab::Scaffold),
            Action::ShowCharts => self.set_tab(DetailTab::Charts),
            Action::ShowSweeps => self.show_sweeps(),
            Action::ToggleWrap => {
                self.wrap = !self.wrap;
                self.status = Status::Info(format!(
                    "long lines {}",
                    if self.wrap {
                        "wrap"
                    } else {
                        "are cut at the edge (w wraps)"
                    }
                ));
            }
            Action::MessageLog => {
                if self.tab == DetailTab::Log {
                    self.set_tab(self.log_back);
                } else {
                    self.log_back = self.tab;
                    self.set_tab(DetailTab::Log);
                }
            }
            Action::CycleVerdictFilter => {
                self.list.verdict = self.list.verdict.next();
                self.apply_filters();
                self.status = Status::Info(format!(
                    "verdict filter: {} ({} shown)",
                    self.list.verdict.name(),
                    self.list.visible().len()
                ));
            }
            Action::CycleCategoryFilter => self.cycle_category(),
            Action::ToggleMark => {
                if self.list.toggle_mark() {
                    self.move_by(1);
                }
            }
            Action::MarkAllVisible => {
                let n = self.list.toggle_all_visible();
                self.status = Status::Info(format!("{n} marked"));
            }
            Action::Run => self.start_run(),
            Action::Sessions => self.open_picker(),
            Action::Cancel => match &self.progress {
                Some(p) => {
                    p.cancel();
                    self.status = Status::Info("cancelling the run…".into());
                }
                None => self.status = Status::Info("no run in progress".into()),
            },
            Action::CycleBaseline => self.cycle_baseline(),
            Action::StartImport => self.input = Some((InputKind::Import, String::new())),
            Action::EditTemplate => self.open_editor(),
            Action::EditExternal => match self.template_file() {
                Ok(f) => self.external_edit = Some(f),
                Err(e) => self.status = Status::Error(e),
            },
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
            Action::StartFilter => self.input = Some((InputKind::Filter, self.list.filter.clone())),
            Action::StartJump => self.input = Some((InputKind::Jump, String::new())),
            Action::Export => self.input = Some((InputKind::Export, "run.toml".into())),
            Action::Flag => self.flag_selected(),
            Action::InputChar(_) | Action::InputBackspace | Action::InputSubmit => {}
        }
    }

    /// `q` / Ctrl-C: quits, except during a run, which is cancelled first so
    /// its session is saved as cancelled (the quit follows its end); asked
    /// again, quits at once.
    fn request_quit(&mut self) {
        match &self.progress {
            Some(p) if !self.quitting => {
                p.cancel();
                self.quitting = true;
                self.status = Status::Info(
                    "cancelling the run before quitting: what finished is saved (q again quits now)"
                        .into(),
                );
            }
            _ => self.quit = true,
        }
    }

    /// The file of the chosen template, or why it cannot be edited.
    pub fn template_file(&self) -> Result<PathBuf, String> {
        match self.library.find(self.pair, &self.template) {
            Some(t) => Ok(PathBuf::from(&t.file)),
            None => Err(format!(
                "`{}` is the organizers' prompt and read-only: t picks a library template (templates/{}/{}/*.md), or copy one there",
                self.template,
                self.pair.env.name(),
                self.pair.task.name()
            )),
        }
    }

    fn open_editor(&mut self) {
        match self.template_file().and_then(|f| Editor::open(&f)) {
            Ok(ed) => self.editor = Some(ed),
            Err(e) => self.status = Status::Error(e),
        }
    }

    /// A key for the open editor.
    pub fn editor_key(&mut self, key: ratatui::crossterm::event::KeyEvent) {
        let Some(ed) = self.editor.as_mut() else {
            return;
        };
        match ed.key(key) {
            editor::Outcome::Stay => {}
            editor::Outcome::Close => self.editor = None,
            editor::Outcome::SaveFailed(e) => self.status = Status::Error(e),
            editor::Outcome::Saved => {
                let path = ed.path.clone();
                self.reload_file(&path);
            }
        }
    }

    /// Reads a template file again after a save from the TUI (the watcher,
    /// where there is one, reports the same change once more; harmless).
    pub fn reload_file(&mut self, path: &std::path::Path) {
        let reload = match Template::load(path) {
            Ok(t) => Reload::Updated(t),
            Err(error) => Reload::Broken {
                path: path.to_path_buf(),
                error,
                last_good: None,
            },
        };
        self.apply_reload(reload);
    }

    fn cycle_category(&mut self) {
        let cats = self.current_run().map(Run::categories).unwrap_or_default();
        self.list.category = match &self.list.category {
            None => cats.first().cloned(),
            Some(c) => cats
                .iter()
                .position(|x| x == c)
                .and_then(|i| cats.get(i + 1))
                .cloned(),
        };
        self.apply_filters();
        self.status = Status::Info(match &self.list.category {
            Some(c) => format!("error category: {c} ({} shown)", self.list.visible().len()),
            None if cats.is_empty() => "no error categories: nothing scored yet".into(),
            None => "error category filter off".into(),
        });
    }

    fn cycle_baseline(&mut self) {
        let current = self.current_index();
        let earlier: Vec<usize> = (0..self.runs.len())
            .filter(|&i| Some(i) != current && self.runs[i].pair == self.pair)
            .collect();
        if earlier.is_empty() {
            self.status = Status::Info("no earlier run of this pair to compare with".into());
            return;
        }
        let next = match self
            .baseline
            .and_then(|b| earlier.iter().position(|&i| i == b))
        {
            Some(p) => earlier[(p + 1) % earlier.len()],
            None => *earlier.last().expect("not empty"),
        };
        self.baseline = Some(next);
        self.status = Status::Info(format!(
            "baseline: run {} ({})",
            next + 1,
            self.runs[next].label()
        ));
        self.apply_filters();
    }

    /// Index into `runs` of the latest run of the current pair.
    pub fn current_index(&self) -> Option<usize> {
        self.runs.iter().rposition(|r| r.pair == self.pair)
    }

    pub fn current_run(&self) -> Option<&Run> {
        self.current_index().map(|i| &self.runs[i])
    }

    /// The run compared against: the chosen baseline, else the run of the
    /// pair before the current one.
    pub fn baseline_run(&self) -> Option<(usize, &Run)> {
        let current = self.current_index()?;
        let chosen = self
            .baseline
            .filter(|&b| b != current && self.runs.get(b).is_some_and(|r| r.pair == self.pair));
        let i = chosen.or_else(|| {
            self.runs[..current]
                .iter()
                .rposition(|r| r.pair == self.pair)
        })?;
        Some((i, &self.runs[i]))
    }

    /// What scoring needs, as a function to run off the UI thread.
    fn scorer(
        &self,
        template: &str,
        source: Source,
    ) -> impl FnOnce(Vec<(String, String)>) -> Result<Run, String> + Send + 'static {
        let (data, scoring, pair) = (self.data.clone(), self.scoring.clone(), self.pair);
        let (template, excluded) = (template.to_string(), self.flags().excluded());
        move |replies| Run::score(&data, &scoring, pair, &template, source, replies, &excluded)
    }

    /// Starts a background job; without an event channel it runs here.
    fn spawn(&mut self, label: String, work: impl FnOnce(&Cancel) -> Outcome + Send + 'static) {
        if let Some(outcome) = self
            .jobs
            .spawn(self.events.as_ref(), AppEvent::Job, label, work)
        {
            self.apply_outcome(outcome);
        }
    }

    fn update_input(&mut self, action: Action) {
        let Some((kind, mut text)) = self.input.take() else {
            return;
        };
        match action {
            Action::Quit => self.request_quit(),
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
                InputKind::Import => self.import(&text),
                InputKind::Export => self.export_winner(&text),
                InputKind::Flag => self.flag_with_note(&text),
            },
            _ => self.input = Some((kind, text)),
        }
    }

    fn page(&self) -> usize {
        match self.focus {
            Focus::List => self.list.page(),
            Focus::Detail => self.detail_rows.get().max(1),
        }
    }

    fn move_by(&mut self, delta: isize) {
        match self.focus {
            Focus::List => {
                if self.list.move_by(delta) {
                    self.refresh_detail();
                }
            }
            Focus::Detail if self.tab == DetailTab::Sweeps => self.move_sweep_arm(delta),
            Focus::Detail => {
                let lines = self.detail_lines().len();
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
        self.retemplate();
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
        self.retemplate();
    }

    /// Re-renders the selection and rescores the cached replies of the
    /// template as it is now (a template save or switch).
    fn retemplate(&mut self) {
        self.rescore_from_cache(None);
        self.rerender();
    }

    fn rerender(&mut self) {
        self.set_detail(None);
        let scroll = self.detail_scroll;
        self.refresh_detail();
        self.detail_scroll = scroll;
    }

    /// Shows another pair, keeping the selected instance when it exists there.
    pub fn switch_pair(&mut self, pair: Pair) {
        let keep = self.selected_row().map(|r| r.id(self.pair));
        match self.data.pair(pair) {
            Ok(set) => {
                self.pair = pair;
                self.set = set;
                self.set_detail(None);
                if self.library.find(pair, &self.template).is_none() && self.template != CHALLENGE {
                    self.template = OFFICIAL.to_string();
                }
                self.choice = Choice::resolve(&self.data, &self.library, pair, &self.template);
                self.load_scope();
                self.list.reset();
                self.list.category = None;
                self.apply_filters();
                if let Some(id) = keep.filter(|_| pair.env == self.pair.env) {
                    self.select_id(&id);
                }
                if self.prompts.is_none() {
                    self.status = Status::Info(format!("{} instances of {pair}", self.set.len()));
                }
            }
            Err(e) => self.status = Status::Error(e.to_string()),
        }
    }

    /// Keeps only the instances whose identifier, task name or instruction
    /// contains `filter` (case-insensitive) and that pass the verdict and
    /// error category filters.
    fn set_filter(&mut self, filter: String) {
        self.list.filter = filter;
        self.apply_filters();
    }

    /// Recomputes the visible instances from the three filters, keeping the
    /// selection where it stays visible.
    pub fn apply_filters(&mut self) {
        let keep = self.selected_row().map(|r| r.id(self.pair));
        let needle = self.list.filter.to_lowercase();
        let current = self.current_run();
        let baseline = self.baseline_run().map(|(_, r)| r);
        let pair = self.pair;
        let visible: Vec<usize> = (0..self.rows())
            .filter_map(|n| Some((n, self.row(n)?)))
            .filter(|(_, row)| {
                needle.is_empty()
                    || row.id(pair).to_lowercase().contains(&needle)
                    || matches!(row, Row::Dev(_, i) if i.task_name.to_lowercase().contains(&needle)
                        || i.instruction.to_lowercase().contains(&needle))
            })
            .filter(|(_, row)| {
                let id = row.id(pair);
                let now = current.and_then(|r| scores::passed(r, &id));
                match self.list.verdict {
                    VerdictFilter::All => true,
                    VerdictFilter::Failed => now == Some(false),
                    VerdictFilter::Passed => now == Some(true),
                    VerdictFilter::Unscored => now.is_none(),
                    VerdictFilter::Changed => {
                        baseline.is_some_and(|b| now.is_some() && now != scores::passed(b, &id))
                    }
                }
            })
            .filter(|(_, row)| {
                let Some(cat) = &self.list.category else {
                    return true;
                };
                current
                    .and_then(|r| r.record(&row.id(pair)))
                    .is_some_and(|r| {
                        r.errors.contains(cat)
                            || r.items.iter().any(|d| d.category.as_ref() == Some(cat))
                    })
            })
            .map(|(n, _)| n)
            .collect();
        let (set, rows) = (&self.set, self.scope.as_ref());
        self.list.show(visible, |n| {
            keep.as_ref()
                .is_some_and(|id| scope::row(set, rows, n).is_some_and(|r| r.id(pair) == *id))
        });
        self.refresh_detail();
    }

    fn select_id(&mut self, text: &str) -> bool {
        let target = crate::data::InstanceId::parse(self.pair.env, text).to_string();
        let (set, rows, pair) = (&self.set, self.scope.as_ref(), self.pair);
        let found = self
            .list
            .select(|n| scope::row(set, rows, n).is_some_and(|r| r.id(pair) == target));
        if found {
            self.refresh_detail();
        }
        found
    }

    fn jump(&mut self, text: &str) {
        let text = text.trim();
        if text.is_empty() {
            return;
        }
        if !self.select_id(text) {
            self.set_filter(String::new());
        }
        if self.select_id(text) {
            self.focus = Focus::List;
            self.status = Status::Info(format!("jumped to {text}"));
        } else if let Some(scope) = &self.scope {
            self.status = Status::Error(format!(
                "{}: no entry for instance `{text}`",
                scope.file.path.display()
            ));
        } else if let Err(e) = self.set.find(text) {
            self.status = Status::Error(e.to_string());
        }
    }
}

/// `base`, or `base-2`, `base-3`, … : the first name the store does not hold.
fn unused_name(store: &Store, base: &str) -> String {
    (1..)
        .map(|n| {
            if n == 1 {
                base.to_string()
            } else {
                format!("{base}-{n}")
            }
        })
        .find(|n| !store.exists(n))
        .expect("an unused name")
}

/// Two spellings of one file (relative as scanned or given, absolute from
/// the watcher or a session).
fn same_file(a: &str, b: &str) -> bool {
    let canon = |p: &str| std::fs::canonicalize(p).unwrap_or_else(|_| p.into());
    a == b || canon(a) == canon(b)
}
