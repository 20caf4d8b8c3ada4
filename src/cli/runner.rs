//! What `run` and `batch` share: the provider from the command line or a
//! config, the response cache in the chosen mode, the template choice, and
//! driving a run to its end on a tokio runtime while showing its progress
//! (an indicatif bar, or one line per finished instance).

use super::{CacheArgs, Failure, ProviderArgs};
use crate::data::{EaiData, Pair, Task};
use crate::llm::{Cache, CacheMode, Config, Provider, ProviderConfig};
use crate::pddl::fast_downward::FastDownward;
use crate::run::{RunEvent, RunOptions, RunPlan, RunSummary, start};
use crate::session::SessionRecord;
use crate::template::select::{Choice, OFFICIAL};
use crate::template::{Library, library::DEFAULT_DIR};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::sync::Arc;

/// The provider a command line names (`--provider`, or `--base-url` + `--model`).
pub fn provider_config(args: &ProviderArgs) -> Result<ProviderConfig, Failure> {
    let config = Config::load_default().map_err(|e| Failure::input(e.to_string()))?;
    let mut p = config
        .resolve(
            args.provider.as_deref(),
            args.base_url.as_deref(),
            args.model.as_deref(),
            args.api_key_env.as_deref(),
        )
        .map_err(|e| Failure::input(e.to_string()))?;
    if let Some(n) = args.concurrency {
        p.limits.concurrency = n.max(1);
    }
    Ok(p)
}

impl CacheArgs {
    pub fn mode(&self) -> CacheMode {
        if self.no_cache {
            CacheMode::Off
        } else if self.refresh_cache {
            CacheMode::Refresh
        } else {
            CacheMode::ReadWrite
        }
    }
}

/// The cache mode a batch config names.
pub fn parse_cache_mode(name: Option<&str>) -> Result<CacheMode, Failure> {
    match name {
        None | Some("read_write") => Ok(CacheMode::ReadWrite),
        Some("refresh") => Ok(CacheMode::Refresh),
        Some("off") => Ok(CacheMode::Off),
        Some(other) => Err(Failure::input(format!(
            "cache mode `{other}`: use read_write, refresh or off"
        ))),
    }
}

/// The live provider behind the response cache in `mode`.
pub fn connect(config: ProviderConfig, mode: CacheMode) -> Result<Arc<dyn Provider>, Failure> {
    let cache = match mode {
        CacheMode::Off => None,
        _ => Some(Arc::new(
            Cache::open_default().map_err(|e| Failure::other(e.to_string()))?,
        )),
    };
    crate::llm::connect(config, cache, mode).map_err(|e| Failure::input(e.to_string()))
}

/// `name` for `pair`: `official` or a template of `templates/`.
pub fn choose(data: &EaiData, pair: Pair, name: &str) -> Result<Choice, Failure> {
    let lib = Library::scan(Path::new(DEFAULT_DIR));
    Choice::resolve(data, &lib, pair, name).map_err(|e| {
        if name == OFFICIAL {
            Failure::other(e)
        } else {
            Failure::input(e)
        }
    })
}

/// The planner transition modeling needs; `None` for the other tasks. The
/// first use installs the pinned Fast Downward into the eaiw cache.
pub fn planner(pair: Pair) -> Result<Option<FastDownward>, Failure> {
    match pair.task {
        Task::TransitionModeling => FastDownward::provision(super::data_cmd::announce_install)
            .map(Some)
            .map_err(|e| Failure::other(e.to_string())),
        _ => Ok(None),
    }
}

/// The steps `--postprocess` names (`None` without the flag: the template's default).
pub fn postprocess_steps(
    arg: Option<&Vec<String>>,
) -> Result<Option<Vec<crate::postprocess::Step>>, Failure> {
    arg.map(|items| {
        crate::postprocess::Step::parse_list(items)
            .map_err(|e| Failure::input(format!("--postprocess: {e}")))
    })
    .transpose()
}

/// The planner transition modeling needs when one is already there (no install).
pub fn installed_planner(pair: Pair) -> Option<FastDownward> {
    (pair.task == Task::TransitionModeling)
        .then(|| FastDownward::from_env().ok())
        .flatten()
}

/// The planner a run needs: transition modeling's scoring, or a scaffold
/// run that finishes with Fast Downward.
pub fn planner_for(
    pair: Pair,
    scaffold: Option<&crate::scaffold::Settings>,
) -> Result<Option<FastDownward>, Failure> {
    match scaffold.map(|s| s.finish) {
        Some(crate::scaffold::Finish::FastDownward(_)) => {
            FastDownward::provision(super::data_cmd::announce_install)
                .map(Some)
                .map_err(|e| Failure::other(format!("--scaffold-finish fd: {e}")))
        }
        _ => planner(pair),
    }
}

/// How a run shows its progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Display {
    /// An indicatif bar on stderr (batch).
    Bar,
    /// One line per finished instance on stderr (run).
    Lines,
}

/// Runs `plan` to its end on a new runtime, showing progress on stderr.
/// Ctrl-C cancels it: requests in flight are dropped, finished ones saved.
pub fn execute(
    data: Arc<EaiData>,
    plan: RunPlan,
    provider: Arc<dyn Provider>,
    options: RunOptions,
    display: Display,
    label: &str,
) -> Result<RunSummary, Failure> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Failure::other(format!("starting the async runtime: {e}")))?;
    rt.block_on(async move {
        let mut handle = start(data, plan, provider, options);
        let bar = match display {
            Display::Bar => {
                let b = ProgressBar::new(0);
                b.set_style(
                    ProgressStyle::with_template(
                        "{prefix} [{bar:30}] {pos}/{len} {msg} {elapsed_precise}",
                    )
                    .expect("progress template")
                    .progress_chars("=> "),
                );
                b.set_prefix(label.to_string());
                Some(b)
            }
            Display::Lines => None,
        };
        let mut summary = None;
        let cancel = handle.cancel_token();
        tokio::spawn(async move {
            if tokio::signal::ctrl_c().await.is_ok() {
                eprintln!("\ninterrupted: stopping; finished instances are saved");
                cancel.cancel();
            }
        });
        while let Some(ev) = handle.events.recv().await {
            match ev {
                RunEvent::Planned { total, .. } => {
                    if let Some(b) = &bar {
                        b.set_length(total as u64);
                    } else {
                        eprintln!("{label}: {total} instances");
                    }
                }
                RunEvent::Progress(p) => {
                    if let Some(b) = &bar {
                        b.set_position(p.done as u64);
                        b.set_message(format!(
                            "{} in flight, {} failed, {} cached, {} tok, ${:.4}",
                            p.in_flight,
                            p.failed,
                            p.cached,
                            p.usage.prompt_tokens + p.usage.completion_tokens,
                            p.usage.cost_usd
                        ));
                    }
                }
                RunEvent::Retrying { identifier, notice } => {
                    let line = format!(
                        "retrying {identifier} in {:.1}s (attempt {}): {}",
                        notice.wait.as_secs_f64(),
                        notice.attempt,
                        notice.reason
                    );
                    say(bar.as_ref(), &line);
                }
                RunEvent::Record(r) => {
                    if bar.is_none() {
                        eprintln!("  {}", record_line(&r));
                    }
                }
                RunEvent::Warning(w) => say(bar.as_ref(), &format!("warning: {w}")),
                RunEvent::Finished(s) => summary = Some(*s),
            }
        }
        if let Some(b) = &bar {
            b.finish();
        }
        summary.ok_or_else(|| Failure::other("the run ended without a summary"))
    })
}

/// A line on stderr above the bar (a hidden bar — stderr is no terminal —
/// prints nothing, so the line goes to stderr directly).
fn say(bar: Option<&ProgressBar>, line: &str) {
    match bar {
        Some(b) if !b.is_hidden() => b.println(line),
        _ => eprintln!("  {line}"),
    }
}

/// One finished instance as a line: identifier, outcome, verdict and errors.
pub fn record_line(r: &SessionRecord) -> String {
    match (&r.error, &r.score, &r.score_error) {
        (Some(e), _, _) => format!("{}  error  {e}", r.identifier),
        (None, Some(s), _) => {
            let cached = if r.reply.as_ref().is_some_and(|x| x.cached) {
                " (cached)"
            } else {
                ""
            };
            format!(
                "{}  {}  {:?}{}{cached}",
                r.identifier,
                if s.success { "pass" } else { "fail" },
                s.verdict,
                if s.errors.is_empty() {
                    String::new()
                } else {
                    format!("  {}", s.errors.join(", "))
                }
            )
        }
        (None, None, Some(e)) => format!("{}  unscored  {e}", r.identifier),
        (None, None, None) => format!("{}  unscored", r.identifier),
    }
}

impl super::StoreArgs {
    /// The session store these flags name.
    pub fn store(&self) -> crate::session::Store {
        crate::session::Store::at(self.sessions_dir.as_deref())
    }
}

/// The summary lines of a finished run: counts, tokens, cost, the headline
/// metric (and the same without flagged instances when any are excluded).
pub fn summary_lines(s: &RunSummary) -> Vec<String> {
    let p = &s.progress;
    let mut out = vec![format!(
        "{} done ({} failed, {} cached), {} succeeded; tokens {} in / {} out ({} reasoning); cost ${:.4}{}; {:.1}s{}",
        p.done,
        p.failed,
        p.cached,
        p.succeeded,
        p.usage.prompt_tokens,
        p.usage.completion_tokens,
        p.usage.reasoning_tokens,
        p.usage.cost_usd,
        if p.usage.unpriced > 0 {
            format!(" (+{} unpriced)", p.usage.unpriced)
        } else {
            String::new()
        },
        p.elapsed.as_secs_f64(),
        if s.cancelled { "; cancelled" } else { "" },
    )];
    if let Some(sum) = &s.summary {
        out.extend(super::sessions::summary_text(sum));
    }
    if let Some(name) = &s.session {
        out.push(format!("session: {name}"));
    }
    out
}
