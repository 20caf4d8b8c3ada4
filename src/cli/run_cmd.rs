//! `eaiw run`: a template through a provider on dev instances, one line per
//! finished instance, saved as a session.

use super::prompt_source::{plan, report_run};
use super::runner::{
    Display, batch_api, choose, connect, ending, execute, failed_ids, open_session, planner_for,
    provider_config,
};
use super::{Failure, RunArgs};
use crate::data::{EaiData, Pair};
use crate::run::RunOptions;
use std::io::Write;
use std::sync::Arc;

pub fn run(args: &RunArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    let store = args.shared.store.store();
    let ids = match &args.shared.select.failed_from {
        Some(name) => {
            let failed = failed_ids(&store, name, pair)?;
            if failed.is_empty() {
                writeln!(
                    out,
                    "every instance of session {name} succeeded: nothing to run"
                )?;
                return Ok(());
            }
            failed
        }
        None => args.shared.select.ids.clone(),
    };
    let config = provider_config(&args.provider)?;
    let data = Arc::new(EaiData::fetch_and_open()?);
    let choice = choose(&data, pair, &args.template)?;
    let file = args.shared.prompts.file(pair)?;
    let mut plan = plan(
        &data,
        pair,
        &args.template,
        &choice,
        &config,
        &ids,
        file.as_ref(),
    )?;
    if let Some(s) = args.shared.scaffold.settings(pair.env)? {
        plan = plan.with_scaffold(Some(s))?;
    }
    if let Some(steps) = args.shared.postprocess.steps()? {
        plan = plan.with_postprocess(steps);
    }
    let mode = args.shared.cache.mode();
    let name = args
        .session
        .clone()
        .unwrap_or_else(|| plan.default_session_name());
    // Everything that can fail at start is checked before the session exists.
    let planner = planner_for(pair, plan.scaffold.as_ref())?;
    let excluded = store.flags(pair)?.excluded();
    let provider = connect(config.clone(), mode)?;
    let writer = open_session(&store, &mut plan, &name, mode, false, out)?;
    let options = RunOptions {
        session: Some(writer),
        planner,
        excluded,
        cache_mode: Some(mode),
        batch_api: batch_api(&config, mode, &store, &name)?,
    };
    let ran = execute(
        data,
        plan,
        provider,
        options,
        Display::Lines,
        &pair.to_string(),
    )?;
    let session = report_run(out, &ran.summary, &store, &name)?;
    let resume = format!("run the same command with --session {name} to ask only for those");
    ending(&[(ran, session)], &resume)
}
