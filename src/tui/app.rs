//! The TUI's state and how each action changes it. Drawing reads this state
//! and never changes it (scroll offsets computed while drawing live in `Cell`s).

use super::event::AppEvent;

mod export;
mod flags;
mod picker;
mod sweeps;
use super::editor::{self, Editor};
use super::jobs::{Cancel, Outcome};
use super::keys::Action;
use super::prepared::VarsTable;
use super::runner::{self, Running};
use super::scope::{self, PromptSource, Row, Scope};
use super::scores::{self, Run, Source};
use super::scoring::ScoringService;
use super::{inspect, metrics, reply_view, scaffold_view};
use crate::data::describe::render;
use crate::data::{DataError, EaiData, Env, Instance, InstanceSet, Pair, Task};
use crate::llm::{Cache, CacheMode, Provider, ProviderConfig};
use crate::run::{RunEvent, RunOptions, RunPlan};
use crate::session::{Flags, Store};
use crate::task::outputs::OutputEntry;
use crate::task::pairs::scorer_for;
use crate::template::select::{CHALLENGE, Choice, OFFICIAL, names};
use crate::template::watch::Reload;
use crate::template::{Library, Prompt, Template};
pub use picker::SessionPicker;
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use std::cell::{Cell, RefCell};
use std::collections::BTreeSet;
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

/// Which instances the verdict filter keeps (cycled with `v`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VerdictFilter {
    All,
    Failed,
    Passed,
    /// Pass/fail differs between the current run and the baseline.
    Changed,
    /// No reply in the current run.
    Unscored,
}

impl VerdictFilter {
    fn next(self) -> Self {
        match self {
            VerdictFilter::All => VerdictFilter::Failed,
            VerdictFilter::Failed => VerdictFilter::Passed,
            VerdictFilter::Passed => VerdictFilter::Changed,
            VerdictFilter::Changed => VerdictFilter::Unscored,
            VerdictFilter::Unscored => VerdictFilter::All,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            VerdictFilter::All => "all",
            VerdictFilter::Failed => "failed",
            VerdictFilter::Passed => "passed",
            VerdictFilter::Changed => "changed since baseline",
            VerdictFilter::Unscored => "not scored",
        }
    }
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
    pub filter: String,
    /// Rows (of `scope`, else of `set`) that pass the filters.
    pub visible: Vec<usize>,
    /// Position of the selection in `visible`.
    pub cursor: usize,
    pub focus: Focus,
    pub tab: DetailTab,
    pub detail: Option<Detail>,
    pub detail_scroll: usize,
    /// The pair's sweeps as `8` last read them, newest first.
    pub sweeps: Vec<crate::sweep::summary::SweepSummary>,
    /// The arm selected in the sweep tab.
    pub sweep_arm: usize,
    pub input: Option<(InputKind, String)>,
    pub verdict_filter: VerdictFilter,
    pub category_filter: Option<String>,
    /// Rows marked for a run.
    pub marked: BTreeSet<usize>,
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
    /// First visible row of the list, kept by the drawing code.
    pub list_offset: Cell<usize>,
    /// Rows of the list and the detail pane at the last draw (for paging).
    pub list_rows: Cell<usize>,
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
            visible: (0..set.len()).collect(),
            set,
            prompts: None,
            scope: None,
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
            verdict_filter: VerdictFilter::All,
            category_filter: None,
            marked: BTreeSet::new(),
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
            list_offset: Cell::new(0),
            list_rows: Cell::new(20),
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
        self.visible.get(self.cursor).and_then(|&i| self.row(i))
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
        self.cursor = 0;
        self.marked.clear();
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
                } else if !self.filter.is_empty() {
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
                self.verdict_filter = self.verdict_filter.next();
                self.apply_filters();
                self.status = Status::Info(format!(
                    "verdict filter: {} ({} shown)",
                    self.verdict_filter.name(),
                    self.visible.len()
                ));
            }
            Action::CycleCategoryFilter => self.cycle_category(),
            Action::ToggleMark => {
                if let Some(&i) = self.visible.get(self.cursor) {
                    if !self.marked.remove(&i) {
                        self.marked.insert(i);
                    }
                    self.move_by(1);
                }
            }
            Action::MarkAllVisible => {
                if self.visible.iter().all(|i| self.marked.contains(i)) {
                    self.marked.clear();
                } else {
                    self.marked.extend(self.visible.iter().copied());
                }
                self.status = Status::Info(format!("{} marked", self.marked.len()));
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
            Action::StartFilter => self.input = Some((InputKind::Filter, self.filter.clone())),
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
        self.category_filter = match &self.category_filter {
            None => cats.first().cloned(),
            Some(c) => cats
                .iter()
                .position(|x| x == c)
                .and_then(|i| cats.get(i + 1))
                .cloned(),
        };
        self.apply_filters();
        self.status = Status::Info(match &self.category_filter {
            Some(c) => format!("error category: {c} ({} shown)", self.visible.len()),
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

    /// A run scored in the background arrived.
    fn apply_scored(&mut self, run: Result<Run, String>, line: Option<Result<String, String>>) {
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

    /// Runs the marked instances (or the selected one) through the provider,
    /// saved as a session when there is a store.
    fn start_run(&mut self) {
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
        let targets: Vec<usize> = if self.marked.is_empty() {
            self.visible.get(self.cursor).copied().into_iter().collect()
        } else {
            self.marked.iter().copied().collect()
        };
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
                self.cursor = 0;
                self.list_offset.set(0);
                self.marked.clear();
                self.category_filter = None;
                self.set_filter(self.filter.clone());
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
        self.filter = filter;
        self.apply_filters();
    }

    /// Recomputes the visible instances from the three filters, keeping the
    /// selection where it stays visible.
    pub fn apply_filters(&mut self) {
        let keep = self.selected_row().map(|r| r.id(self.pair));
        let needle = self.filter.to_lowercase();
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
                match self.verdict_filter {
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
                let Some(cat) = &self.category_filter else {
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
        self.visible = visible;
        self.cursor = keep
            .and_then(|id| {
                self.visible
                    .iter()
                    .position(|&n| self.row(n).is_some_and(|r| r.id(pair) == id))
            })
            .unwrap_or(0)
            .min(self.visible.len().saturating_sub(1));
        self.refresh_detail();
    }

    fn select_id(&mut self, text: &str) -> bool {
        let target = crate::data::InstanceId::parse(self.pair.env, text).to_string();
        if let Some(pos) = self
            .visible
            .iter()
            .position(|&n| self.row(n).is_some_and(|r| r.id(self.pair) == target))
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

    /// Re-renders the detail of the selected instance (loading its scene graph
    /// for VirtualHome).
    fn refresh_detail(&mut self) {
        self.detail_scroll = 0;
        let Some(&index) = self.visible.get(self.cursor) else {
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
        let names = super::trace_view::Names::of(scene.as_ref().ok().and_then(Option::as_ref));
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
            names: super::trace_view::Names::of(None),
        }
    }

    fn set_detail(&mut self, detail: Option<Detail>) {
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
            DetailTab::Charts => super::charts::lines(&self.charts_view()),
            DetailTab::Sweeps => self.sweep_lines().into_iter().map(Line::from).collect(),
        }
    }

    /// What the charts tab draws.
    pub fn charts_view(&self) -> super::charts::ChartsView<'_> {
        super::charts::ChartsView {
            pair: self.pair,
            runs: &self.runs,
            current: self.current_index(),
            baseline: self.baseline_run().map(|(i, _)| i),
            category: self.category_filter.as_deref(),
        }
    }

    /// The detail pane's text without styles (what tests read).
    pub fn detail_text(&self) -> String {
        super::plain::plain(&self.detail_lines())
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

/// Two spellings of one file (relative as scanned or given, absolute from
/// the watcher or a session).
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
