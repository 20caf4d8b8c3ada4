//! A run's instances from a prompt file (`data::prompt_file`): every entry
//! is planned under the file's identifier; the instances the package knows
//! keep their ground truth and package data, the others are prompt-only
//! (run and written, scored as "no ground truth"). Each one's prompt under
//! the template: `challenge` is the file's prompt verbatim; `official` the
//! package's prompt, or the file's for a prompt-only instance; our templates
//! render from package data, or — prompt-only — from the variables
//! `template::recover` reads back from the file's prompt.

use super::error::RunError;
use super::plan::{RunPlan, template_info};
use crate::data::prompt_file::{PromptEntry, PromptFile};
use crate::data::{EaiData, Pair};
use crate::digest::sha256_hex;
use crate::llm::ProviderConfig;
use crate::session::TemplateInfo;
use crate::template::select::{CHALLENGE, Choice};
use crate::template::{Prompt, recover};
use std::collections::HashSet;

impl RunPlan {
    /// Plans `file`'s entries (only those named in `ids`, when it is not
    /// empty) of `pair` under `choice`. Rendering failures become
    /// [`RenderFailure`]s, not errors; an id of `ids` the file lacks is an error.
    pub fn from_prompt_file(
        data: &EaiData,
        pair: Pair,
        template_name: &str,
        choice: &Choice,
        provider: &ProviderConfig,
        file: &PromptFile,
        ids: &[String],
    ) -> Result<RunPlan, RunError> {
        let set = data.pair(pair)?;
        let entries = chosen(pair, file, ids)?;
        let template = match choice {
            Choice::Challenge => challenge_info(file),
            _ => template_info(template_name, choice)?,
        };
        let vars = super::vars::variables(data, pair)?;
        if matches!(choice, Choice::Library(_))
            && entries.iter().any(|e| set.get(&e.identifier).is_none())
        {
            learn_version(pair, file);
        }
        let rendered = entries.into_iter().map(|entry| {
            let identifier = entry.id(pair).to_string();
            let prompt = match (choice, set.get(&entry.identifier)) {
                (Choice::Challenge, _) | (_, None) => entry_prompt(pair, choice, entry),
                (_, Some(inst)) => choice.render(&vars, inst),
            };
            (identifier, entry.identifier.clone(), prompt)
        });
        Ok(RunPlan::assemble(
            pair,
            template,
            choice,
            provider,
            rendered,
            Some(file.path.display().to_string()),
        ))
    }
}

/// The prompt of `entry` under `choice` without package data: `challenge`
/// and `official` send the file's prompt verbatim; our templates render
/// from the variables `template::recover` reads back from it. (A dev
/// instance under `official` or our templates renders from package data
/// instead: [`RunPlan::from_prompt_file`].)
pub fn entry_prompt(pair: Pair, choice: &Choice, entry: &PromptEntry) -> Result<Prompt, String> {
    match choice {
        Choice::Challenge | Choice::Official(_) => Ok(verbatim(entry)),
        Choice::Library(t) => recover::variables(pair, &entry.identifier, &entry.prompt)
            .map_err(|e| e.to_string())
            .and_then(|v| {
                t.render(&entry.id(pair).to_string(), &v)
                    .map_err(|e| e.to_string())
            }),
    }
}

/// Teaches `template::recover` the file's prompt version from its entries
/// the package knows (the evaluation-phase files hold the dev instances). A
/// file it cannot learn from is still read with the versions already known;
/// an entry that none of them reads then fails with its own named error.
pub fn learn_version(pair: Pair, file: &PromptFile) {
    let prompts: Vec<(String, String)> = file
        .entries
        .iter()
        .map(|e| (e.identifier.clone(), e.prompt.clone()))
        .collect();
    let _ = recover::learn_prompts(pair, &file.path.display().to_string(), &prompts);
}

/// The entries of `file` that `ids` names (all of them for none), in file order.
fn chosen<'a>(
    pair: Pair,
    file: &'a PromptFile,
    ids: &[String],
) -> Result<Vec<&'a PromptEntry>, RunError> {
    if ids.is_empty() {
        return Ok(file.entries.iter().collect());
    }
    let in_file: HashSet<_> = file.entries.iter().map(|e| e.id(pair)).collect();
    let wanted: HashSet<_> = ids
        .iter()
        .map(|i| crate::data::InstanceId::parse(pair.env, i))
        .collect();
    if let Some(absent) = ids
        .iter()
        .find(|i| !in_file.contains(&crate::data::InstanceId::parse(pair.env, i)))
    {
        return Err(RunError::Template {
            message: format!("{}: no entry for instance `{absent}`", file.path.display()),
        });
    }
    Ok(file
        .entries
        .iter()
        .filter(|e| wanted.contains(&e.id(pair)))
        .collect())
}

/// The file's prompt as the one user message.
fn verbatim(entry: &PromptEntry) -> Prompt {
    Prompt {
        system: None,
        user: entry.prompt.clone(),
    }
}

/// The session's record of the `challenge` template: the prompt file and its hash.
fn challenge_info(file: &PromptFile) -> TemplateInfo {
    TemplateInfo {
        name: CHALLENGE.to_string(),
        sha256: sha256_hex(format!("{CHALLENGE} {}", file.sha256).as_bytes()),
        text: None,
        file: Some(file.path.display().to_string()),
        postprocess: Vec::new(),
    }
}
