//! What `run` and `batch` share: the provider from the command line or a
//! config, the response cache in the chosen mode, the template choice, and
//! driving a run to its end on a tokio runtime while showing its progress
//! (an indicatif bar, or one line per finished instance).

use super::{CacheArgs, Failure, PostprocessArgs, ProviderArgs, ProviderOverrides};
use crate::data::{EaiData, Pair};
use crate::llm::{Cache, CacheMode, Config, Provider, ProviderConfig};
use crate::pddl::fast_downward::FastDownward;
use crate::run::{RunEvent, RunOptions, RunPlan, RunSummary, start};
use crate::session::{Session, SessionMeta, SessionRecord, SessionStatus, SessionWriter, Store};
use crate::task::pairs::scorer_for;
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
    args.overrides.apply(&mut p);
    Ok(p)
}

impl ProviderOverrides {
    /// The overrides of `--concurrency`, `--timeout`, `--stream` and `--provider-batch`.
    pub fn apply(&self, p: &mut ProviderConfig) {
        if self.stream {
            p.stream = true;
        }
        if self.provider_batch {
            p.mode = crate::llm::batch_api::Mode::Batch;
        }
        if let Some(n) = self.concurrency {
            p.limits.concurrency = n.max(1);
        }
        if let Some(t) = self.timeout {
            p.timeout = t;
        }
    }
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

/// The batch API for session `name` when the provider is in batch mode
/// (`mode = "batch"`, `--provider-batch`); its jobs go to the session's
/// `batch_jobs.json`. Call it once the session exists.
pub fn batch_api(
    config: &ProviderConfig,
    mode: CacheMode,
    store: &Store,
    name: &str,
) -> Result<Option<Arc<crate::llm::batch_api::BatchApiRun>>, Failure> {
    if config.mode != crate::llm::batch_api::Mode::Batch {
        return Ok(None);
    }
    let cache = match mode {
        CacheMode::Off => None,
        _ => Some(Arc::new(
            Cache::open_default().map_err(|e| Failure::other(e.to_string()))?,
        )),
    };
    let ledger = crate::llm::batch_api::Ledger::path(&store.session_dir(name));
    crate::llm::batch_api::BatchApiRun::new(config.clone(), cache, mode, ledger)
        .map(|b| Some(Arc::new(b)))
        .map_err(|e| Failure::input(e.to_string()))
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
    if !scorer_for(pair).uses_planner() {
        return Ok(None);
    }
    FastDownward::provision(
        crate::data::cache_dir().ok().as_deref(),
        super::data_cmd::announce_install,
    )
    .map(Some)
    .map_err(|e| Failure::other(e.to_string()))
}

impl PostprocessArgs {
    /// The steps `--postprocess` names (`None` without the flag: the template's default).
    pub fn steps(&self) -> Result<Option<Vec<crate::postprocess::Step>>, Failure> {
        self.postprocess
            .as_ref()
            .map(|items| {
                crate::postprocess::Step::parse_list(items)
                    .map_err(|e| Failure::input(format!("--postprocess: {e}")))
            })
            .transpose()
    }
}

/// The planner transition modeling needs when one is already there (no install).
pub fn installed_planner(pair: Pair) -> Option<FastDownward> {
    scorer_for(pair)
        .uses_planner()
        .then(|| FastDownward::from_env(crate::data::cache_dir().ok().as_deref()).ok())
        .flatten()
}

/// The planner a run needs: transition modeling's scoring, or a scaffold
/// run that finishes with Fast Downward.
pub fn planner_for(
    pair: Pair,
    scaffold: Option<&crate::scaffold::Settings>,
) -> Result<Option<FastDownward>, Failure> {
    match scaffold.map(|s| s.finish) {
        Some(crate::scaffold::Finish::FastDownward(_)) => FastDownward::provision(
            crate::data::cache_dir().ok().as_deref(),
            super::data_cmd::announce_install,
        )
        .map(Some)
        .map_err(|e| Failure::other(format!("--scaffold-finish fd: {e}"))),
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

/// A run that reached its end, and the signal that stopped it, if one did.
pub struct Executed {
    pub summary: RunSummary,
    /// `(number, name)`: (2, "SIGINT") or (15, "SIGTERM").
    pub signal: Option<(i32, &'static str)>,
}

/// Where and how a CLI run of a plan goes: its session, provider and display.
pub struct SessionRun<'a> {
    pub store: &'a Store,
    pub config: &'a ProviderConfig,
    pub mode: CacheMode,
    pub name: &'a str,
    /// Flagged instances scored apart.
    pub excluded: std::collections::BTreeSet<String>,
    /// Take up a finished session of that name too (batch and sweep do; run refuses).
    pub resume_finished: bool,
    /// The session's planned instances, when they differ from what is left to ask.
    pub instances: Option<Vec<String>>,
    pub display: Display,
    pub label: &'a str,
}

/// Runs `plan` into its session: everything that can fail at start (the
/// planner, the provider, the session, the batch API) is checked before a
/// request goes out, then [`execute`].
pub fn run_session(
    data: Arc<EaiData>,
    mut plan: RunPlan,
    run: SessionRun<'_>,
    out: &mut impl std::io::Write,
) -> Result<Executed, Failure> {
    let planner = planner_for(plan.pair, plan.scaffold.as_ref())?;
    let provider = connect(run.config.clone(), run.mode)?;
    let mut writer = open_session(
        run.store,
        &mut plan,
        run.name,
        run.mode,
        run.resume_finished,
        out,
    )?;
    if let Some(instances) = run.instances {
        writer.update_meta(|m| m.instances = instances)?;
    }
    let options = RunOptions {
        session: Some(writer),
        planner,
        excluded: run.excluded,
        cache_mode: Some(run.mode),
        batch_api: batch_api(run.config, run.mode, run.store, run.name)?,
    };
    execute(data, plan, provider, options, run.display, run.label)
}

/// Runs `plan` to its end on a new runtime, showing progress on stderr.
/// Ctrl-C (SIGINT) or SIGTERM cancels it: requests in flight are dropped,
/// finished ones saved, the session marked cancelled.
pub fn execute(
    data: Arc<EaiData>,
    plan: RunPlan,
    provider: Arc<dyn Provider>,
    options: RunOptions,
    display: Display,
    label: &str,
) -> Result<Executed, Failure> {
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
        let signal = Arc::new(std::sync::Mutex::new(None));
        let caught = Arc::clone(&signal);
        tokio::spawn(async move {
            if let Some(sig) = stop_signal().await {
                eprintln!("\n{}: stopping; finished instances are saved", sig.1);
                *caught.lock().expect("signal lock") = Some(sig);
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
                            "{} in flight, {} failed, {} cached, {} tok{}, ${:.4}{}",
                            p.in_flight,
                            p.failed,
                            p.cached,
                            p.usage.prompt_tokens + p.usage.completion_tokens,
                            if p.streamed_chunks > 0 {
                                format!(" (+{} streaming)", p.streamed_chunks)
                            } else {
                                String::new()
                            },
                            p.usage.cost_usd,
                            p.jobs.as_ref().map_or(String::new(), jobs_text)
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
                        eprintln!("  {}", super::format::record_line(&r));
                    }
                }
                RunEvent::Warning(w) => say(bar.as_ref(), &format!("warning: {w}")),
                RunEvent::Finished(s) => summary = Some(*s),
            }
        }
        if let Some(b) = &bar {
            b.finish();
        }
        let summary = summary.ok_or_else(|| Failure::other("the run ended without a summary"))?;
        let signal = *signal.lock().expect("signal lock");
        Ok(Executed { summary, signal })
    })
}

/// The batch jobs part of a progress line: `; 2 job(s) (in_progress ×2) 120/342 done, 0 failed`.
pub fn jobs_text(j: &crate::llm::batch::JobsProgress) -> String {
    if j.pending == 0 {
        return String::new();
    }
    format!(
        "; {} job(s) ({}) {}/{} done, {} failed",
        j.pending, j.statuses, j.completed, j.total, j.failed
    )
}

/// The first SIGINT or SIGTERM (`None` if neither can be listened for).
async fn stop_signal() -> Option<(i32, &'static str)> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let mut term = signal(SignalKind::terminate()).ok()?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r.ok().map(|_| (2, "SIGINT")),
            _ = term.recv() => Some((15, "SIGTERM")),
        }
    }
    #[cfg(not(unix))]
    {
        tokio::signal::ctrl_c().await.ok().map(|_| (2, "SIGINT"))
    }
}

/// The writer of session `name`: a new one, or — when it exists and is
/// not `Finished` (or `resume_finished`) — the same run resumed, asking only
/// for the instances without a reply. A live writer elsewhere is refused.
pub fn open_session(
    store: &Store,
    plan: &mut RunPlan,
    name: &str,
    mode: CacheMode,
    resume_finished: bool,
    out: &mut impl std::io::Write,
) -> Result<SessionWriter, Failure> {
    if !store.exists(name) {
        return Ok(store.create(plan.session_meta(name, Some(mode)))?);
    }
    let (writer, session) = store.reopen(name)?;
    if session.meta.status == SessionStatus::Finished && !resume_finished {
        return Err(crate::session::SessionError::Exists {
            name: name.to_string(),
            dir: store.dir().to_path_buf(),
        }
        .into());
    }
    check_same(&session.meta, plan, name)?;
    let before = plan.len();
    plan.skip(&session.done());
    writeln!(
        out,
        "{}: resuming session {name} ({}): {} of {before} instances already have a reply",
        plan.pair,
        session.meta.status.shown(false),
        before - plan.len()
    )?;
    Ok(writer)
}

/// A resumed session must be the same run: template text, endpoint, model.
fn check_same(meta: &SessionMeta, plan: &RunPlan, name: &str) -> Result<(), Failure> {
    let same_provider = meta
        .provider
        .as_ref()
        .is_some_and(|p| p.base_url == plan.provider.base_url && p.model == plan.provider.model);
    if meta.template.sha256 != plan.template.sha256 || !same_provider || meta.pair() != plan.pair {
        return Err(Failure::input(format!(
            "session {name} exists but ran another template, pair or provider; name a new one with --session (or `session =` in the config)"
        )));
    }
    if meta.scaffold != plan.scaffold {
        return Err(Failure::input(format!(
            "session {name} exists but finished its replies another way (scaffold {} there, {} now); name a new one with --session (or `session =` in the config)",
            meta.scaffold
                .as_ref()
                .map_or("none".into(), |s| s.describe()),
            plan.scaffold
                .as_ref()
                .map_or("none".into(), |s| s.describe()),
        )));
    }
    if meta.postprocess != plan.postprocess {
        return Err(Failure::input(format!(
            "session {name} exists but post-processed its replies another way ({} there, {} now); name a new one with --session (or `session =` in the config)",
            crate::postprocess::describe(&meta.postprocess),
            crate::postprocess::describe(&plan.postprocess),
        )));
    }
    Ok(())
}

/// The instances whose latest record in session `name` did not succeed
/// (`--failed-from`); an error when the session is of another pair.
pub fn failed_ids(store: &Store, name: &str, pair: Pair) -> Result<Vec<String>, Failure> {
    let s = store.load(name)?;
    if s.meta.pair() != pair {
        return Err(Failure::input(format!(
            "--failed-from {name}: that session is {}, not {pair}",
            s.meta.pair()
        )));
    }
    Ok(s.latest()
        .into_iter()
        .filter(|r| !r.success())
        .map(|r| r.identifier.clone())
        .collect())
}

/// The planned instances of `session` without a reply, in plan order.
pub fn missing(session: &Session) -> Vec<String> {
    let done = session.done();
    session
        .meta
        .instances
        .iter()
        .filter(|id| !done.contains(*id))
        .cloned()
        .collect()
}

/// What really happened to the `missing` instances, in one line: the signal
/// that stopped the run, records that could not be saved, and the errors of
/// the latest records grouped (most frequent first).
pub fn missing_reasons(session: &Session, missing: &[String], ran: &Executed) -> String {
    let latest: std::collections::HashMap<&str, &SessionRecord> = session
        .latest()
        .into_iter()
        .map(|r| (r.identifier.as_str(), r))
        .collect();
    let mut groups: Vec<(String, usize)> = Vec::new();
    for id in missing {
        let why = match latest.get(id.as_str()).and_then(|r| r.error.as_deref()) {
            Some(e) => e.chars().take(120).collect(),
            None => match (&ran.summary.unsaved, ran.signal) {
                (Some((_, e)), _) => format!("reply not saved ({e})"),
                (None, Some((_, sig))) => format!("not answered before {sig}"),
                (None, None) => "no record".to_string(),
            },
        };
        match groups.iter_mut().find(|(w, _)| *w == why) {
            Some(g) => g.1 += 1,
            None => groups.push((why, 1)),
        }
    }
    groups.sort_by_key(|g| std::cmp::Reverse(g.1));
    let shown: Vec<String> = groups
        .iter()
        .take(3)
        .map(|(w, n)| format!("{n} × {w}"))
        .collect();
    let more = groups.len().saturating_sub(3);
    format!(
        "{}{}",
        shown.join("; "),
        if more > 0 {
            format!("; {more} other reason(s)")
        } else {
            String::new()
        }
    )
}

/// How a `run` or `batch` exits after its runs (each with its session as it
/// ended): `Ok` when every planned instance has a reply; 128 + the signal
/// when one stopped it; 3 when instances are missing. The message is one
/// line ending with `resume`, how to ask again for what is missing.
pub fn ending(ran: &[(Executed, Session)], resume: &str) -> Result<(), Failure> {
    let planned: usize = ran.iter().map(|(_, s)| s.meta.instances.len()).sum();
    let mut parts = Vec::new();
    let mut total = 0;
    for (e, s) in ran {
        let m = missing(s);
        if !m.is_empty() {
            total += m.len();
            parts.push(format!("{}: {}", s.meta.name, missing_reasons(s, &m, e)));
        }
    }
    let signal = ran.iter().find_map(|(e, _)| e.signal);
    let unsaved = ran.iter().find_map(|(e, _)| e.summary.unsaved.clone());
    if total == 0 && signal.is_none() {
        return Ok(());
    }
    let head = match (signal, &unsaved) {
        (Some((_, sig)), _) => format!("interrupted by {sig}: "),
        (None, Some((n, _))) => format!("{n} record(s) could not be saved: "),
        (None, None) => "incomplete: ".to_string(),
    };
    let detail = if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join("; "))
    };
    let message = format!("{head}{total} of {planned} instance(s) have no reply{detail}; {resume}");
    Err(match signal {
        Some((n, _)) => Failure::interrupted(n, message),
        None => Failure::incomplete(message),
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
        "{} done ({} failed, {} cached), {} succeeded; tokens {} in / {} out ({} reasoning); cost ${:.4}{}{}; {:.1}s{}",
        p.done,
        p.failed,
        p.cached,
        p.succeeded,
        p.usage.prompt_tokens,
        p.usage.completion_tokens,
        p.usage.reasoning_tokens,
        p.usage.cost_usd,
        if p.jobs.is_some() {
            " at the batch price"
        } else {
            ""
        },
        if p.usage.unpriced > 0 {
            format!(" (+{} unpriced)", p.usage.unpriced)
        } else {
            String::new()
        },
        p.elapsed.as_secs_f64(),
        if s.cancelled { "; cancelled" } else { "" },
    )];
    if let Some(sum) = &s.summary {
        out.extend(super::format::summary_text(sum));
    }
    if let Some(name) = &s.session {
        out.push(format!("session: {name}"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Pair, Task};
    use crate::session::{Source, TemplateInfo};

    fn failed(id: &str, error: &str) -> SessionRecord {
        SessionRecord::failed(id.into(), id.into(), error.into(), 1)
    }

    fn ran(unsaved: Option<(usize, String)>, signal: Option<(i32, &'static str)>) -> Executed {
        Executed {
            summary: RunSummary {
                cancelled: signal.is_some(),
                progress: Default::default(),
                summary: None,
                session: None,
                unsaved,
            },
            signal,
        }
    }

    fn session() -> Session {
        let mut meta = SessionMeta::new(
            "s",
            Pair::new(Env::VirtualHome, Task::GoalInterpretation),
            Source::Run,
            TemplateInfo::imported(),
        );
        meta.instances = ["a", "b", "c"].map(String::from).to_vec();
        Session {
            meta,
            records: vec![failed("a", "HTTP 500"), failed("b", "HTTP 500")],
            truncated_line: None,
        }
    }

    #[test]
    fn the_end_of_a_run_says_what_happened_to_each_missing_instance() {
        let full_disk = Some((1, "No space left on device (os error 28)".to_string()));
        let e = ending(&[(ran(full_disk, None), session())], "resume").unwrap_err();
        assert_eq!(e.code, 3);
        assert_eq!(
            e.message,
            "1 record(s) could not be saved: 3 of 3 instance(s) have no reply (s: 2 × HTTP 500; 1 × reply not saved (No space left on device (os error 28))); resume"
        );
        let e = ending(&[(ran(None, Some((2, "SIGINT"))), session())], "resume").unwrap_err();
        assert_eq!(e.code, 130);
        assert!(
            e.message.starts_with("interrupted by SIGINT: 3 of 3")
                && e.message.contains("1 × not answered before SIGINT"),
            "{}",
            e.message
        );
        let mut done = session();
        done.meta.instances.clear();
        assert!(ending(&[(ran(None, None), done)], "resume").is_ok());
    }
}
