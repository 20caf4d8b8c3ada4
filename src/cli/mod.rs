//! The `eaiw` command line (clap): each command is a few lines over the library.
//! The contract (names, flags, JSON shapes, exit codes) is `docs/CLI.md`.

mod against;
mod batch;
mod cache_cmd;
mod data_cmd;
mod doctor;
mod eval;
mod export;
mod format;
mod instances;
mod prompt_source;
mod prompts;
mod run_cmd;
mod runner;
mod scaffold_opts;
mod sessions;
mod show;
mod submit;
mod sweep;
mod templates_cmd;

use crate::data::{DataError, Env, Task};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// The EAI workbench: prompt engineering on the Embodied Agent Interface benchmark.
#[derive(Debug, Parser)]
#[command(name = "eaiw", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The interactive workbench (the default command).
    Tui(TuiArgs),
    /// The pinned EAI package: fetch it, or show where it is.
    #[command(subcommand)]
    Data(DataCommand),
    /// List the dev instances of a pair.
    Instances(InstancesArgs),
    /// One instance: its inputs and ground truth.
    Show(ShowArgs),
    /// List or check prompt templates.
    #[command(subcommand)]
    Templates(TemplatesCommand),
    /// Render a template for instances into the official prompt-file shape.
    Prompts(PromptsArgs),
    /// Score an outputs file in the official submission shape.
    Eval(EvalArgs),
    /// Run a template through a provider on dev instances, as a session.
    Run(RunArgs),
    /// A headless batch run writing official submission files.
    Batch(BatchArgs),
    /// Saved sessions: list, show, compare.
    #[command(subcommand)]
    Sessions(SessionsCommand),
    /// Write a session's template, provider and instance set as a batch config.
    Export(ExportArgs),
    /// An ablation: template variants × provider settings, priced before
    /// sending, run in batches with worse arms stopped early; resumable.
    Sweep(SweepArgs),
    /// All 8 pairs of a batch config over the evaluation-phase prompt files:
    /// the leaderboard's outputs files and zip, checked before they are written.
    Submit(SubmitArgs),
    /// The LLM response cache: what it holds, or clear it.
    #[command(subcommand)]
    Cache(CacheCommand),
    /// What is installed and found: data, derived caches, Fast Downward,
    /// the official evaluator, tmux, Python (versions and paths).
    Doctor {
        /// Print JSON instead of the readable layout.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
pub enum CacheCommand {
    /// The cache file, its size and its replies per endpoint and model.
    Stats {
        /// Print JSON instead of the readable layout.
        #[arg(long)]
        json: bool,
    },
    /// Delete every cached reply (the next run asks the providers again).
    Clear,
}

/// `--env` and `--task`, shared by the commands that work on one pair.
#[derive(Debug, Clone, Args)]
pub struct PairArgs {
    /// virtualhome or behavior
    #[arg(long)]
    pub env: Env,
    /// goal_interpretation, subgoal_decomposition, action_sequencing or transition_modeling
    #[arg(long)]
    pub task: Task,
}

#[derive(Debug, Default, Args)]
pub struct TuiArgs {
    #[arg(long)]
    pub env: Option<Env>,
    #[arg(long)]
    pub task: Option<Task>,
    #[arg(long)]
    pub template: Option<String>,
    #[arg(long)]
    pub provider: Option<String>,
    /// An outputs file (`[{"identifier", "llm_output"}]`) to score at start.
    #[arg(long)]
    pub replay: Option<std::path::PathBuf>,
    /// A prompt file (`[{"identifier", "llm_prompt"}]`) of the starting pair:
    /// the list shows its instances, those outside the dev set as "no ground truth".
    #[arg(long, conflicts_with = "prompts_dir")]
    pub prompts: Option<std::path::PathBuf>,
    /// A directory of the challenge's `<env>_<task>_prompts.json` files: each
    /// pair with a file shows its instances.
    #[arg(long)]
    pub prompts_dir: Option<std::path::PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Fetch and verify the pinned eai-eval wheel, and install the pinned Fast
    /// Downward releases, into the cache (no-op when there).
    Fetch {
        /// Hash the cached wheel again (it is trusted by size and time otherwise); a damaged one is downloaded anew
        #[arg(long)]
        verify: bool,
    },
    /// Print where the cached wheel is (or would be).
    Path,
}

#[derive(Debug, Args)]
pub struct InstancesArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ShowArgs {
    /// The identifier (`scene_1_429_1` or `429_1` for VirtualHome, a demo name for BEHAVIOR).
    pub id: String,
    #[command(flatten)]
    pub pair: PairArgs,
    /// Print JSON instead of the readable layout.
    #[arg(long)]
    pub json: bool,
    /// Also print the organizers' prompt for the instance.
    #[arg(long)]
    pub prompt: bool,
}

#[derive(Debug, Subcommand)]
pub enum TemplatesCommand {
    /// List the templates of the library.
    List,
    /// Check templates for render errors.
    Check { paths: Vec<PathBuf> },
    /// The variants of a template family (`blocks:`), one stable name each.
    Variants {
        /// The family's name
        name: String,
        /// Only the family of this environment
        #[arg(long)]
        env: Option<Env>,
        /// Only the family of this task
        #[arg(long)]
        task: Option<Task>,
        /// Print JSON instead of the readable layout
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Args)]
pub struct PromptsArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    /// `official`, or a template of templates/<env>/<task>/
    #[arg(long)]
    pub template: String,
    /// Only these instances (comma-separated; `scene_1_429_1` or `429_1`)
    #[arg(long, value_delimiter = ',')]
    pub ids: Vec<String>,
    /// Write the prompt file here (atomically) instead of stdout
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    /// An outputs file in the official submission shape `[{"identifier", "llm_output"}]`
    #[arg(long)]
    pub outputs: PathBuf,
    /// Print the report as JSON (docs/CLI.md)
    #[arg(long)]
    pub json: bool,
    /// Also save the scored file as a session of this name (an import)
    #[arg(long)]
    pub session: Option<String>,
    /// Post-process each `llm_output` before scoring, in order (comma-separated:
    /// strip_reasoning, extract_json, repair_json, canonical_actions, drop_plugin,
    /// drop_navigation)
    #[arg(long, value_name = "STEP,...", value_delimiter = ',')]
    pub postprocess: Vec<String>,
    #[command(flatten)]
    pub store: StoreArgs,
    /// Transition modeling without Fast Downward: the logic-form metrics only
    /// (the planner success rates are null)
    #[arg(long)]
    pub no_planner: bool,
    /// Every planner verdict from Fast Downward itself: no verdict proved by
    /// validating the gold plan or by the delete relaxation
    #[arg(long, conflicts_with = "no_planner")]
    pub no_shortcuts: bool,

    /// Compare with the official evaluator's output folder for this file
    /// instead of printing the report; exit 1 on any disagreement
    #[arg(long, value_name = "DIR")]
    pub against_official: Option<PathBuf>,
}

/// Where sessions live.
#[derive(Debug, Clone, Default, Args)]
pub struct StoreArgs {
    /// The sessions directory (default `$EAIW_SESSIONS`, else `./sessions`)
    #[arg(long)]
    pub sessions_dir: Option<PathBuf>,
}

/// How a run uses the LLM response cache.
#[derive(Debug, Clone, Default, Args)]
pub struct CacheArgs {
    /// Neither read nor write the response cache
    #[arg(long, conflicts_with = "refresh_cache")]
    pub no_cache: bool,
    /// Always ask the provider, and replace the cached replies
    #[arg(long)]
    pub refresh_cache: bool,
}

/// The provider: a named one, or an unnamed one given on the command line.
#[derive(Debug, Default, Args)]
pub struct ProviderArgs {
    /// A provider named in ./eaiw.toml or the user config
    #[arg(long, conflicts_with_all = ["base_url", "model"])]
    pub provider: Option<String>,
    /// An unnamed OpenAI-compatible endpoint, up to and including /v1
    #[arg(long, requires = "model")]
    pub base_url: Option<String>,
    /// The model of --base-url
    #[arg(long, requires = "base_url")]
    pub model: Option<String>,
    /// The environment variable holding the API key (never the key itself)
    #[arg(long)]
    pub api_key_env: Option<String>,
    #[command(flatten)]
    pub overrides: ProviderOverrides,
}

/// How the provider's table is overridden for one command.
#[derive(Debug, Clone, Default, Args)]
pub struct ProviderOverrides {
    /// Requests in flight at once (overrides the provider's `concurrency`)
    #[arg(long)]
    pub concurrency: Option<usize>,
    /// Seconds per request attempt, send to end of body (overrides the provider's `timeout_secs`; default 600)
    #[arg(long, value_name = "SECS", value_parser = parse_timeout)]
    pub timeout: Option<std::time::Duration>,
    /// Send the requests through the provider's batch API (as `mode = "batch"` in its table)
    #[arg(long)]
    pub provider_batch: bool,
    /// Stream the replies (server-sent events, as `stream = true` in its table): an idle
    /// timeout (`stream_idle_secs`, default 60) instead of `--timeout`
    #[arg(long)]
    pub stream: bool,
}

/// `--postprocess` of a run: the steps between a reply and its score.
#[derive(Debug, Clone, Default, Args)]
pub struct PostprocessArgs {
    /// Post-processing before scoring, in order (comma-separated: strip_reasoning,
    /// extract_json, repair_json, canonical_actions, drop_plugin, drop_navigation;
    /// `none`); default: the template's `postprocess:`
    #[arg(long, value_name = "STEP,...", value_delimiter = ',')]
    pub postprocess: Option<Vec<String>>,
}

/// `--env` and `--task` where a config file may give the pair instead.
#[derive(Debug, Clone, Default, Args)]
pub struct OptionalPairArgs {
    /// virtualhome or behavior
    #[arg(long)]
    pub env: Option<Env>,
    /// goal_interpretation, subgoal_decomposition, action_sequencing or transition_modeling
    #[arg(long)]
    pub task: Option<Task>,
}

/// `--timeout`: a positive number of seconds.
fn parse_timeout(s: &str) -> Result<std::time::Duration, String> {
    s.parse::<f64>()
        .ok()
        .and_then(|secs| std::time::Duration::try_from_secs_f64(secs).ok())
        .filter(|d| !d.is_zero())
        .ok_or_else(|| format!("`{s}` is not a positive number of seconds"))
}

/// What `run` and `batch` take besides the pair, template, provider and
/// session: which instances, where their prompts come from, the steps
/// between a reply and its score, the cache and the store.
#[derive(Debug, Clone, Default, Args)]
pub struct RunShared {
    #[command(flatten)]
    pub select: SelectArgs,
    #[command(flatten)]
    pub prompts: prompt_source::PromptSourceArgs,
    #[command(flatten)]
    pub postprocess: PostprocessArgs,
    #[command(flatten)]
    pub scaffold: scaffold_opts::ScaffoldArgs,
    #[command(flatten)]
    pub cache: CacheArgs,
    #[command(flatten)]
    pub store: StoreArgs,
}

/// `--ids` / `--failed-from` of `run` and `batch`: which instances a run takes.
#[derive(Debug, Clone, Default, Args)]
pub struct SelectArgs {
    /// Only these instances (comma-separated); with `batch --config`, narrows
    /// its one pair
    #[arg(long, value_delimiter = ',', conflicts_with = "failed_from")]
    pub ids: Vec<String>,
    /// Only the instances that did not succeed in this session (with
    /// `batch --config`: its pair)
    #[arg(long)]
    pub failed_from: Option<String>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub pair: PairArgs,
    /// `official`, or a template of templates/<env>/<task>/
    #[arg(long)]
    pub template: String,
    #[command(flatten)]
    pub provider: ProviderArgs,
    /// The session's name (default `<env>_<task>-<template>-<UTC time>`)
    #[arg(long)]
    pub session: Option<String>,
    #[command(flatten)]
    pub shared: RunShared,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A sweep spec (TOML, docs/CLI.md); the same command resumes it
    #[arg(long, conflicts_with_all = ["name", "env", "task", "template", "variants"])]
    pub config: Option<PathBuf>,
    /// The sweep's name: its state file and its arms' sessions (without --config)
    #[arg(long)]
    pub name: Option<String>,
    #[command(flatten)]
    pub pair: OptionalPairArgs,
    /// A template family: each of its variants is an arm's template
    #[arg(long)]
    pub template: Option<String>,
    /// Templates or variants, each an arm's template (comma-separated)
    #[arg(long, value_delimiter = ',')]
    pub variants: Vec<String>,
    /// A provider setting of the grid, `name:key=value,...` (temperature, top_p,
    /// reasoning_effort, max_tokens, seed, thinking_budget, thinking_level); repeatable
    #[arg(long = "setting", value_name = "NAME:K=V,...")]
    pub settings: Vec<String>,
    /// The baseline arm (`variant@setting`); default the first
    #[arg(long)]
    pub baseline: Option<String>,
    /// Only these instances (comma-separated)
    #[arg(long, value_delimiter = ',')]
    pub ids: Vec<String>,
    /// The first N instances of the shuffled order
    #[arg(long)]
    pub limit: Option<usize>,
    /// The seed of the instance order
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Instances per look
    #[arg(long, default_value_t = 20)]
    pub batch: usize,
    /// The chance of stopping an arm that is no worse than the baseline, at most
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// How alpha is spent over the looks: bonferroni, pocock, obrien-fleming
    #[arg(long)]
    pub rule: Option<String>,
    /// Also stop arms that are clearly better
    #[arg(long)]
    pub stop_better: bool,
    /// How prompt tokens are estimated: chars/N (default chars/4) or words
    #[arg(long)]
    pub tokenizer: Option<String>,
    /// Reply tokens assumed per request where no cached reply tells
    #[arg(long, default_value_t = 400)]
    pub output_tokens: u64,
    #[command(flatten)]
    pub provider: ProviderArgs,
    /// Send without asking
    #[arg(long)]
    pub yes: bool,
    /// Print the summary as JSON (with the estimate and its check)
    #[arg(long)]
    pub json: bool,
    /// Print the summary of an existing sweep; send nothing
    #[arg(long)]
    pub summary: bool,
    #[command(flatten)]
    pub cache: CacheArgs,
    #[command(flatten)]
    pub store: StoreArgs,
}

#[derive(Debug, Args)]
pub struct BatchArgs {
    /// A batch config (what `eaiw export` writes); resumes an interrupted batch
    /// (without it: --env, --task and --template)
    #[arg(long, conflicts_with_all = ["env", "task", "template"])]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub pair: OptionalPairArgs,
    /// `official`, or a template of templates/<env>/<task>/ (without --config)
    #[arg(long)]
    pub template: Option<String>,
    #[command(flatten)]
    pub provider: ProviderArgs,
    /// The output directory (`<env>_<task>_outputs.json`, `<env>_<task>_metrics.json`)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The session to write and resume (default derived from template, provider and instances)
    #[arg(long, conflicts_with = "config")]
    pub session: Option<String>,
    #[command(flatten)]
    pub shared: RunShared,
}

#[derive(Debug, Subcommand)]
pub enum SessionsCommand {
    /// Every session; with --env and --task, the ablation table of that pair
    List {
        #[arg(long, requires = "task")]
        env: Option<Env>,
        #[arg(long, requires = "env")]
        task: Option<Task>,
        /// Sort by this column (a metric path such as `all_f1`, or name, template, model, date, cost, scored, succeeded)
        #[arg(long)]
        sort: Option<String>,
        /// Sort ascending (default: descending for --sort)
        #[arg(long)]
        asc: bool,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// One session: what ran, its metrics and each instance
    Show {
        name: String,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Cancel the session's pending provider batch jobs (a rerun asks again for what they did not answer)
    CancelJobs {
        name: String,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Metric deltas, fixed and broken instances, and the exact McNemar test
    Compare {
        a: String,
        b: String,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Flag an instance as a suspected annotation error
    Flag {
        id: String,
        #[command(flatten)]
        pair: PairArgs,
        /// Why it is suspect
        #[arg(long)]
        note: String,
        /// Leave it out of metrics and comparisons
        #[arg(long)]
        exclude: bool,
        #[command(flatten)]
        store: StoreArgs,
    },
    /// Remove an instance's flag
    Unflag {
        id: String,
        #[command(flatten)]
        pair: PairArgs,
        #[command(flatten)]
        store: StoreArgs,
    },
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The session to export
    pub session: String,
    /// The batch config to write (TOML); the template copy goes beside it
    #[arg(long)]
    pub out: PathBuf,
    /// The output directory the config's batch writes to (default `runs/<session>`)
    #[arg(long)]
    pub batch_out: Option<String>,
    #[command(flatten)]
    pub store: StoreArgs,
}

#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The batch config: one [[pair]] for each of the 8 pairs, one provider
    /// (what `eaiw export` writes, with the other pairs added)
    #[arg(long)]
    pub config: PathBuf,
    /// The evaluation-phase prompt files, named `<env>_<task>_prompts.json`
    #[arg(long)]
    pub prompts_dir: PathBuf,
    /// Where the 8 outputs files and the zip go (the pairs' runs in `runs/` below it)
    #[arg(long)]
    pub out: PathBuf,
    /// Write the package form the local official evaluator reads (the dev
    /// instances only, package identifiers) instead of the leaderboard's; no zip
    #[arg(long)]
    pub package_form: bool,
    #[command(flatten)]
    pub overrides: ProviderOverrides,
    #[command(flatten)]
    pub cache: CacheArgs,
    #[command(flatten)]
    pub store: StoreArgs,
}

/// A failed command: the message for stderr and the exit status (`docs/CLI.md`).
#[derive(Debug)]
pub struct Failure {
    pub message: String,
    pub code: i32,
}

impl Failure {
    /// A usage or input error (exit 2).
    pub fn input(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 2,
        }
    }

    /// Stop without a message or an error status (stdout was closed by its reader).
    pub fn quiet() -> Self {
        Failure {
            message: String::new(),
            code: 0,
        }
    }

    /// A run that ended with planned instances without a reply (exit 3).
    pub fn incomplete(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 3,
        }
    }

    /// A run stopped by a signal: 128 + its number (130 SIGINT, 143 SIGTERM).
    pub fn interrupted(signal: i32, message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 128 + signal,
        }
    }

    /// Anything else (exit 1).
    pub fn other(message: impl Into<String>) -> Self {
        Failure {
            message: message.into(),
            code: 1,
        }
    }
}

impl From<crate::session::SessionError> for Failure {
    fn from(e: crate::session::SessionError) -> Self {
        use crate::session::SessionError as E;
        match e {
            E::Io { .. } => Failure::other(e.to_string()),
            _ => Failure::input(e.to_string()),
        }
    }
}

impl From<crate::run::RunError> for Failure {
    fn from(e: crate::run::RunError) -> Self {
        match e {
            crate::run::RunError::Data(d) => d.into(),
            other => Failure::input(other.to_string()),
        }
    }
}

impl From<DataError> for Failure {
    fn from(e: DataError) -> Self {
        match e {
            DataError::UnknownInstance { .. } => Failure::input(e.to_string()),
            _ => Failure::other(e.to_string()),
        }
    }
}

impl From<std::io::Error> for Failure {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            // The reader went away (`eaiw instances ... | head`): not an error.
            return Failure::quiet();
        }
        Failure::other(format!("writing output: {e}"))
    }
}

impl From<serde_json::Error> for Failure {
    fn from(e: serde_json::Error) -> Self {
        match e.io_error_kind() {
            Some(kind) => std::io::Error::from(kind).into(),
            None => Failure::other(e.to_string()),
        }
    }
}

fn tui(args: &TuiArgs) -> Result<(), Failure> {
    use crate::tui::scope::PromptSource;
    let prompts = match (&args.prompts, &args.prompts_dir) {
        (Some(f), _) => Some(PromptSource::File(f.clone())),
        (None, Some(d)) => Some(PromptSource::Dir(d.clone())),
        (None, None) => None,
    };
    crate::tui::run(crate::tui::Start {
        env: args.env,
        task: args.task,
        template: args.template.as_deref(),
        provider: args.provider.as_deref(),
        replay: args.replay.as_deref(),
        prompts,
    })
    .map_err(|e| Failure::other(e.to_string()))
}

/// Runs one parsed command line.
pub fn run(cli: Cli) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match cli.command {
        None => tui(&TuiArgs::default()),
        Some(Command::Tui(args)) => tui(&args),
        Some(Command::Data(DataCommand::Fetch { verify })) => data_cmd::fetch(verify),
        Some(Command::Data(DataCommand::Path)) => data_cmd::path(&mut out),
        Some(Command::Instances(args)) => instances::run(&args, &mut out),
        Some(Command::Show(args)) => show::run(&args, &mut out),
        Some(Command::Templates(cmd)) => templates_cmd::run(&cmd, &mut out),
        Some(Command::Prompts(args)) => prompts::run(&args, &mut out),
        Some(Command::Eval(args)) => eval::run(&args, &mut out),
        Some(Command::Run(args)) => run_cmd::run(&args, &mut out),
        Some(Command::Batch(args)) => batch::run(&args, &mut out),
        Some(Command::Sessions(cmd)) => sessions::run(&cmd, &mut out),
        Some(Command::Export(args)) => export::run(&args, &mut out),
        Some(Command::Sweep(args)) => sweep::run(&args, &mut out),
        Some(Command::Submit(args)) => submit::run(&args, &mut out),
        Some(Command::Cache(CacheCommand::Stats { json })) => cache_cmd::stats(json, &mut out),
        Some(Command::Cache(CacheCommand::Clear)) => cache_cmd::clear(&mut out),
        Some(Command::Doctor { json }) => doctor::run(json, &mut out),
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        // clap's own check: every `conflicts_with` / `requires` names an
        // argument, no flag is defined twice (the flattened groups included).
        Cli::command().debug_assert();
    }
}
