//! `--prompts FILE` / `--prompts-dir DIR` of `run` and `batch`: the
//! instances come from an organizers' prompt file instead of the package's
//! dev set, and the plan is built from it.

use super::Failure;
use crate::data::prompt_file::{self, PromptFile};
use crate::data::{EaiData, Pair};
use crate::llm::ProviderConfig;
use crate::run::RunPlan;
use crate::session::Session;
use crate::template::select::Choice;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Clone, Default, Args)]
pub struct PromptSourceArgs {
    /// Run the instances of this prompt file (`[{"identifier", "llm_prompt"}]`),
    /// identifiers as the file writes them
    #[arg(long, value_name = "FILE", conflicts_with = "prompts_dir")]
    pub prompts: Option<PathBuf>,
    /// A directory of prompt files with the challenge's names
    /// (`<env>_<task>_prompts.json`): each pair's instances come from its file
    #[arg(long, value_name = "DIR")]
    pub prompts_dir: Option<PathBuf>,
}

impl PromptSourceArgs {
    /// `pair`'s prompt file, read; `None` without either flag.
    pub fn file(&self, pair: Pair) -> Result<Option<PromptFile>, Failure> {
        let read = match (&self.prompts, &self.prompts_dir) {
            (Some(f), _) => PromptFile::read(f, pair),
            (None, Some(d)) => PromptFile::read_in_dir(d, pair),
            (None, None) => return Ok(None),
        };
        read.map(Some).map_err(|e| match e {
            prompt_file::PromptFileError::Read { .. } if self.prompts_dir.is_some() => {
                Failure::input(format!(
                    "{e} (--prompts-dir needs the challenge's file names: {})",
                    prompt_file::file_name(pair)
                ))
            }
            _ => Failure::input(e.to_string()),
        })
    }
}

/// The plan of `choice` over `file`'s instances, or the package's dev
/// instances without a file.
pub fn plan(
    data: &EaiData,
    pair: Pair,
    template: &str,
    choice: &Choice,
    provider: &ProviderConfig,
    ids: &[String],
    file: Option<&PromptFile>,
) -> Result<RunPlan, Failure> {
    Ok(match file {
        Some(f) => RunPlan::from_prompt_file(data, pair, template, choice, provider, f, ids)?,
        None => RunPlan::build(data, pair, template, choice, provider, ids)?,
    })
}

/// Prints a finished run's summary lines and, for a prompt file's run, how
/// many replies have no ground truth; returns session `name` as saved.
pub fn report_run(
    out: &mut dyn std::io::Write,
    summary: &crate::run::RunSummary,
    store: &crate::session::Store,
    name: &str,
) -> Result<Session, Failure> {
    for line in super::runner::summary_lines(summary) {
        writeln!(out, "{line}")?;
    }
    let session = store.load(name)?;
    if let Some(line) = no_ground_truth_line(&session) {
        writeln!(out, "{line}")?;
    }
    Ok(session)
}

/// A line saying how many of `session`'s replies have no ground truth, if any.
pub fn no_ground_truth_line(session: &Session) -> Option<String> {
    let n = session
        .latest()
        .into_iter()
        .filter(|r| r.no_ground_truth())
        .count();
    (n > 0).then(|| {
        format!(
            "{n} instance(s) have no ground truth (not in the package's dev set): run and written, not scored"
        )
    })
}
