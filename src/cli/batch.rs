//! `eaiw batch`: headless runs writing `DIR/<env>_<task>_outputs.json` in the
//! official submission shape, `DIR/<env>_<task>_metrics.json` (our metrics)
//! and a session per pair. Resumable: the session is named after what runs
//! (or by the config), and a restart — after a crash or `kill -9` — asks only
//! for the instances without a reply; the outputs file is written from the
//! session's latest reply per instance, so nothing is lost or duplicated.

use super::prompt_source::{plan, report_run};
use super::runner::{
    Display, Executed, SessionRun, choose, ending, failed_ids, parse_cache_mode, provider_config,
    run_session,
};
use super::{BatchArgs, Failure};
use crate::data::prompt_file::PromptFile;
use crate::data::{EaiData, Pair};
use crate::digest::sha256_hex;
use crate::llm::{CacheMode, ProviderConfig};
use crate::postprocess::Step;
use crate::run::RunPlan;
use crate::session::export::{BatchConfig, PairJob};
use crate::session::{Session, Store};
use crate::template::Template;
use crate::template::select::Choice;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One pair to run, resolved.
struct Job {
    pair: Pair,
    template: String,
    choice: Choice,
    ids: Vec<String>,
    session: Option<String>,
    /// Scaffold settings that override the template's default.
    scaffold: Option<crate::scaffold::Settings>,
    /// Post-processing steps that override the template's default.
    postprocess: Option<Vec<Step>>,
    /// The prompt file the instances come from (`None`: the package's dev set).
    prompts: Option<PromptFile>,
    /// `--failed-from`'s session: part of the default session name, so the
    /// retry is a session of its own (and a rerun of it resumes it).
    retry_of: Option<String>,
}

pub fn run(args: &BatchArgs, out: &mut impl Write) -> Result<(), Failure> {
    let (_, ran) = run_pairs(args, Instances::AsGiven, out)?;
    ending(
        &ran,
        "run the same command again to ask only for those (the sessions resume)",
    )
}

/// Which instances each pair of a batch runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Instances {
    /// The `--ids` or the config's `ids` (none: all of the source).
    AsGiven,
    /// Every instance of the source, whatever the config's `ids` say (`submit`).
    All,
}

/// The data, and each pair's run with its session as it ended.
pub(super) type Ran = (Arc<EaiData>, Vec<(Executed, Session)>);

/// Runs every pair the arguments name, each resuming its session; stops
/// after a pair that a signal stopped.
pub(super) fn run_pairs(
    args: &BatchArgs,
    instances: Instances,
    out: &mut impl Write,
) -> Result<Ran, Failure> {
    let data = Arc::new(EaiData::fetch_and_open()?);
    let store = args.shared.store.store();
    let (config, mode, dir, mut jobs) = match &args.config {
        Some(path) => from_config(&data, path, args)?,
        None => from_flags(&data, args)?,
    };
    if instances == Instances::All {
        jobs.iter_mut().for_each(|j| j.ids.clear());
    } else if let Some(line) = narrow(&data, &store, args, &mut jobs)? {
        writeln!(out, "{line}")?;
        return Ok((data, Vec::new()));
    }
    std::fs::create_dir_all(&dir)
        .map_err(|e| Failure::other(format!("creating {}: {e}", dir.display())))?;
    let mut ran = Vec::new();
    for job in jobs {
        let one = run_job(&data, &store, &config, mode, &dir, job, out)?;
        let stop = one.0.signal.is_some();
        ran.push(one);
        if stop {
            break;
        }
    }
    Ok((data, ran))
}

/// `--failed-from SESSION` (the pair of that session, only the instances
/// whose latest reply did not succeed there) or, with `--config`, `--ids`
/// (its one pair): the jobs narrowed, each to a session of its own (the
/// config's `session =` is the whole run's). Ids outside a config's own
/// `ids` are refused. `Some(line)` when nothing is left to run.
fn narrow(
    data: &EaiData,
    store: &Store,
    args: &BatchArgs,
    jobs: &mut Vec<Job>,
) -> Result<Option<String>, Failure> {
    let config = args
        .config
        .as_ref()
        .map_or("the flags".to_string(), |p| p.display().to_string());
    let wanted = match &args.shared.select.failed_from {
        Some(name) => {
            let pair = store.load(name)?.meta.pair();
            jobs.retain(|j| j.pair == pair);
            if jobs.is_empty() {
                return Err(Failure::input(format!(
                    "--failed-from {name}: that session is {pair}, which {config} does not run"
                )));
            }
            let failed = failed_ids(store, name, pair)?;
            if failed.is_empty() {
                return Ok(Some(format!(
                    "every instance of session {name} succeeded: nothing to run"
                )));
            }
            failed
        }
        None if args.shared.select.ids.is_empty() || args.config.is_none() => return Ok(None),
        None if jobs.len() != 1 => {
            return Err(Failure::input(format!(
                "--ids narrows a config of one pair; {config} has {}: keep one [[pair]], or use --failed-from SESSION",
                jobs.len()
            )));
        }
        None => args.shared.select.ids.clone(),
    };
    for job in jobs.iter_mut() {
        if !job.ids.is_empty() && job.prompts.is_none() {
            let set = data.pair(job.pair)?;
            let canon = |id: &str| set.get(id).map(|i| i.id.to_string());
            let allowed: std::collections::HashSet<String> =
                job.ids.iter().filter_map(|i| canon(i)).collect();
            let outside: Vec<&str> = wanted
                .iter()
                .filter(|i| canon(i).is_none_or(|c| !allowed.contains(&c)))
                .map(String::as_str)
                .collect();
            if !outside.is_empty() {
                return Err(Failure::input(format!(
                    "{} {} not among the ids the {} [[pair]] of {config} runs",
                    outside.join(", "),
                    if outside.len() == 1 { "is" } else { "are" },
                    job.pair,
                )));
            }
        }
        job.ids = wanted.clone();
        job.session = None;
        job.retry_of = args.shared.select.failed_from.clone();
    }
    Ok(None)
}

type Resolved = (ProviderConfig, CacheMode, PathBuf, Vec<Job>);

fn from_flags(data: &EaiData, args: &BatchArgs) -> Result<Resolved, Failure> {
    let (Some(env), Some(task), Some(template)) =
        (args.pair.env, args.pair.task, args.template.as_ref())
    else {
        return Err(Failure::input(
            "batch needs --config FILE.toml, or --env, --task, --template, a provider and --out",
        ));
    };
    let dir = args
        .out
        .clone()
        .ok_or_else(|| Failure::input("batch needs --out DIR (where the outputs file goes)"))?;
    let pair = Pair::new(env, task);
    let choice = choose(data, pair, template)?;
    let job = Job {
        pair,
        template: template.clone(),
        choice,
        ids: args.shared.select.ids.clone(),
        session: args.session.clone(),
        scaffold: args.shared.scaffold.settings(env)?,
        postprocess: args.shared.postprocess.steps()?,
        prompts: args.shared.prompts.file(pair)?,
        retry_of: None,
    };
    Ok((
        provider_config(&args.provider)?,
        args.shared.cache.mode(),
        dir,
        vec![job],
    ))
}

fn from_config(data: &EaiData, path: &Path, args: &BatchArgs) -> Result<Resolved, Failure> {
    let config = BatchConfig::read(path)?;
    let dir = match (&args.out, &config.out) {
        (Some(d), _) => d.clone(),
        (None, Some(d)) => PathBuf::from(d),
        (None, None) => {
            return Err(Failure::input(format!(
                "{}: no `out` directory; add out = \"DIR\" or pass --out",
                path.display()
            )));
        }
    };
    let mode = if args.shared.cache.no_cache || args.shared.cache.refresh_cache {
        args.shared.cache.mode()
    } else {
        parse_cache_mode(config.cache.as_deref())?
    };
    let mut provider = config.provider.to_config();
    crate::llm::config::check_base_url(&provider.base_url).map_err(|m| {
        Failure::input(format!(
            "{}: `provider.base_url` `{}`: {m}",
            path.display(),
            provider.base_url
        ))
    })?;
    args.provider.overrides.apply(&mut provider);
    if args.shared.prompts.prompts.is_some() && config.pairs.len() > 1 {
        return Err(Failure::input(format!(
            "{}: --prompts FILE names one pair's instances and the config has {} pairs; use --prompts-dir DIR",
            path.display(),
            config.pairs.len()
        )));
    }
    let mut jobs = Vec::new();
    for job in &config.pairs {
        let mut resolved = resolve_job(data, path, &config, job)?;
        resolved.prompts = match args.shared.prompts.file(job.pair())? {
            Some(file) => Some(file),
            None => job
                .prompts
                .as_ref()
                .map(|p| PromptFile::read(Path::new(p), job.pair()))
                .transpose()
                .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?,
        };
        if let Some(s) = args.shared.scaffold.settings(job.env)? {
            resolved.scaffold = Some(s);
        }
        if let Some(steps) = args.shared.postprocess.steps()? {
            resolved.postprocess = Some(steps);
        }
        jobs.push(resolved);
    }
    Ok((provider, mode, dir, jobs))
}

fn resolve_job(
    data: &EaiData,
    path: &Path,
    config: &BatchConfig,
    job: &PairJob,
) -> Result<Job, Failure> {
    let pair = job.pair();
    let choice = match config.template_text(path, job)? {
        None => choose(data, pair, &job.template)?,
        Some((file, text)) => {
            let t = Template::parse(&file, &text).map_err(|e| Failure::input(e.to_string()))?;
            if t.meta.pair != pair {
                return Err(Failure::input(format!(
                    "{}: the template is for {}, the config's [[pair]] is {pair}",
                    file.display(),
                    t.meta.pair
                )));
            }
            Choice::Library(Box::new(t))
        }
    };
    Ok(Job {
        pair,
        template: job.template.clone(),
        choice,
        ids: job.ids.clone(),
        session: job.session.clone(),
        scaffold: job.scaffold.clone(),
        postprocess: job.postprocess.clone(),
        prompts: None,
        retry_of: None,
    })
}

/// The session a batch writes when none is named: the same template text,
/// endpoint, model and instance set (and, from a prompt file, the same
/// prompts) give the same name, so a rerun resumes.
fn default_name(plan: &RunPlan, dir: &Path, retry_of: Option<&str>) -> String {
    let mut key = format!(
        "{}\n{}\n{}\n{}\n{}",
        plan.template.sha256,
        plan.provider.base_url,
        plan.provider.model,
        plan.instance_ids().join(","),
        dir.display()
    );
    if let Some(s) = &plan.scaffold {
        key.push_str(&format!("\nscaffold {}", s.describe()));
    }
    if plan.prompts.is_some() {
        // Instances from a prompt file: its prompts (not only the template's
        // text) decide what is sent, so another file is another session.
        for item in &plan.items {
            key.push_str(&format!("\nprompt {}", item.prompt_sha256));
        }
    }
    if let Some(name) = retry_of {
        key.push_str(&format!("\nfailed from {name}"));
    }
    if !plan.postprocess.is_empty() {
        key.push_str(&format!(
            "\npostprocess {}",
            crate::postprocess::describe(&plan.postprocess)
        ));
    }
    let template = crate::session::store::name_part(&plan.template.name);
    format!(
        "batch-{}-{template}-{}",
        plan.pair.file_stem(),
        &sha256_hex(key.as_bytes())[..10]
    )
}

/// Runs one pair (resuming its session) and writes its files; returns the
/// run and the session as it ended.
fn run_job(
    data: &Arc<EaiData>,
    store: &Store,
    config: &ProviderConfig,
    mode: CacheMode,
    dir: &Path,
    job: Job,
    out: &mut impl Write,
) -> Result<(Executed, Session), Failure> {
    let mut plan = plan(
        data,
        job.pair,
        &job.template,
        &job.choice,
        config,
        &job.ids,
        job.prompts.as_ref(),
    )?;
    if job.scaffold.is_some() {
        plan = plan.with_scaffold(job.scaffold.clone())?;
    }
    if let Some(steps) = job.postprocess {
        plan = plan.with_postprocess(steps);
    }
    let name = job
        .session
        .clone()
        .unwrap_or_else(|| default_name(&plan, dir, job.retry_of.as_deref()));
    let run = SessionRun {
        store,
        config,
        mode,
        name: &name,
        excluded: store.flags(job.pair)?.excluded(),
        resume_finished: true,
        instances: None,
        display: Display::Bar,
        label: &job.pair.to_string(),
    };
    let ran = run_session(Arc::clone(data), plan, run, out)?;
    let session = report_run(out, &ran.summary, store, &name)?;
    let outputs: Vec<serde_json::Value> = session
        .outputs()
        .into_iter()
        .map(|e| serde_json::json!({"identifier": e.identifier, "llm_output": e.llm_output}))
        .collect();
    let stem = job.pair.file_stem();
    let outputs_file = dir.join(format!("{stem}_outputs.json"));
    let text = serde_json::to_string_pretty(&outputs).map_err(|e| Failure::other(e.to_string()))?;
    crate::atomic::write(&outputs_file, (text + "\n").as_bytes())
        .map_err(|e| Failure::other(format!("writing {}: {e}", outputs_file.display())))?;
    let metrics_file = dir.join(format!("{stem}_metrics.json"));
    let metrics = serde_json::json!({
        "session": name,
        "summary": session.meta.summary,
        "usage": session.meta.usage,
    });
    let text = serde_json::to_string_pretty(&metrics).map_err(|e| Failure::other(e.to_string()))?;
    crate::atomic::write(&metrics_file, (text + "\n").as_bytes())
        .map_err(|e| Failure::other(format!("writing {}: {e}", metrics_file.display())))?;
    writeln!(
        out,
        "wrote {} ({} replies) and {}",
        outputs_file.display(),
        outputs.len(),
        metrics_file.display()
    )?;
    Ok((ran, session))
}
