//! `eaiw submit`: a leaderboard submission in one command. Every pair of one
//! batch config (all 8) runs over its evaluation-phase prompt file through
//! the batch machinery (one resumable session per pair under `OUT/runs/`,
//! the response cache, the session's post-processing); then each pair's
//! outputs are checked (every identifier answered exactly once, no empty
//! output, counts per scene) and, only when all pass, the 8
//! `<env>_<task>_outputs.json` and `submission.zip` are written to `OUT`.

use super::batch::{Instances, run_pairs};
use super::prompt_source::PromptSourceArgs;
use super::runner::ending;
use super::{BatchArgs, Failure, OptionalPairArgs, ProviderArgs, RunShared, SubmitArgs};
use crate::data::Pair;
use crate::session::export::BatchConfig;
use crate::session::submission::{self, Form};
use std::io::Write;

/// The zip the leaderboard takes, in `OUT`.
pub const ZIP_NAME: &str = "submission.zip";

pub fn run(args: &SubmitArgs, out: &mut impl Write) -> Result<(), Failure> {
    every_pair_once(&BatchConfig::read(&args.config)?, &args.config)?;
    let prompts = PromptSourceArgs {
        prompts: None,
        prompts_dir: Some(args.prompts_dir.clone()),
    };
    let batch = BatchArgs {
        config: Some(args.config.clone()),
        pair: OptionalPairArgs::default(),
        template: None,
        provider: ProviderArgs {
            overrides: args.overrides.clone(),
            ..ProviderArgs::default()
        },
        out: Some(args.out.join("runs")),
        session: None,
        shared: RunShared {
            prompts: prompts.clone(),
            cache: args.cache.clone(),
            store: args.store.clone(),
            ..RunShared::default()
        },
    };
    let (data, ran) = run_pairs(&batch, Instances::All, out)?;
    if ran.iter().any(|(e, _)| e.signal.is_some()) {
        return ending(&ran, "run the same command again to ask only for those");
    }
    let form = if args.package_form {
        Form::Package
    } else {
        Form::Leaderboard
    };
    let mut built = Vec::new();
    for (_, session) in &ran {
        let pair = session.meta.pair();
        let file = prompts
            .file(pair)?
            .ok_or_else(|| Failure::other("submit: no prompt file"))?;
        let known = data.pair(pair)?;
        built.push(submission::build(pair, &file, session, &known, form));
    }
    writeln!(out, "submission check ({}):", form_name(form))?;
    for s in &built {
        for line in s.check.lines(s.pair) {
            writeln!(out, "  {line}")?;
        }
    }
    let missing: usize = built.iter().map(|s| s.check.missing.len()).sum();
    let empty: usize = built.iter().map(|s| s.check.empty.len()).sum();
    let duplicated: usize = built.iter().map(|s| s.check.duplicates.len()).sum();
    if missing + empty + duplicated > 0 {
        return Err(Failure::incomplete(format!(
            "submission not written: {missing} identifier(s) without a reply, {empty} empty output(s), {duplicated} written more than once (the report above names them); run the same command again to ask only for the missing (the sessions resume)"
        )));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::other(format!("creating {}: {e}", args.out.display())))?;
    let mut files = Vec::new();
    for s in &built {
        let path = args.out.join(s.file_name());
        let text = s.json();
        crate::atomic::write(&path, text.as_bytes())
            .map_err(|e| Failure::other(format!("writing {}: {e}", path.display())))?;
        writeln!(
            out,
            "wrote {} ({} outputs)",
            path.display(),
            s.entries.len()
        )?;
        files.push((s.file_name(), text));
    }
    if form == Form::Leaderboard {
        let zip = args.out.join(ZIP_NAME);
        submission::write_zip(&zip, &files)
            .map_err(|e| Failure::other(format!("writing {}: {e}", zip.display())))?;
        writeln!(
            out,
            "wrote {} (the 8 files at its root): upload it to the leaderboard",
            zip.display()
        )?;
    }
    Ok(())
}

fn form_name(form: Form) -> &'static str {
    match form {
        Form::Leaderboard => "leaderboard form",
        Form::Package => "package form, dev instances only",
    }
}

/// A submission needs each of the 8 pairs exactly once in the config.
fn every_pair_once(config: &BatchConfig, path: &std::path::Path) -> Result<(), Failure> {
    let count = |p: Pair| config.pairs.iter().filter(|j| j.pair() == p).count();
    let absent: Vec<String> = Pair::all()
        .filter(|p| count(*p) == 0)
        .map(|p| p.file_stem())
        .collect();
    let twice: Vec<String> = Pair::all()
        .filter(|p| count(*p) > 1)
        .map(|p| p.file_stem())
        .collect();
    if absent.is_empty() && twice.is_empty() {
        return Ok(());
    }
    let mut why = Vec::new();
    if !absent.is_empty() {
        why.push(format!("no [[pair]] for {}", absent.join(", ")));
    }
    if !twice.is_empty() {
        why.push(format!("more than one [[pair]] for {}", twice.join(", ")));
    }
    Err(Failure::input(format!(
        "{}: a submission runs each of the 8 pairs once: {}",
        path.display(),
        why.join("; ")
    )))
}
