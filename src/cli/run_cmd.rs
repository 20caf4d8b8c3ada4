//! `eaiw run`: a template through a provider on dev instances, one line per
//! finished instance, saved as a session.

use super::prompt_source::{plan, report_run};
use super::runner::{
    Display, SessionRun, choose, ending, failed_ids, provider_config, run_session,
};
use super::{Failure, RunArgs};
use crate::data::{EaiData, Pair};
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
    let run = SessionRun {
        store: &store,
        config: &config,
        mode,
        name: &name,
        excluded: store.flags(pair)?.excluded(),
        resume_finished: false,
        instances: None,
        display: Display::Lines,
        label: &pair.to_string(),
    };
    let ran = run_session(data, plan, run, out)?;
    let session = report_run(out, &ran.summary, &store, &name)?;
    let resume = format!("run the same command with --session {name} to ask only for those");
    ending(&[(ran, session)], &resume)
}
