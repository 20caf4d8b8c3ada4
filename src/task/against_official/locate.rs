//! Finding the official evaluator's result files below a folder by their
//! names: the folder may be the evaluator's `--output-dir` root or any folder
//! below it, and the "model" part of the names is the outputs file's stem.

use super::AgainstError;
use crate::data::{Env, Pair, Task};
use std::path::{Path, PathBuf};

/// One result file the official evaluator writes for a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Summary,
    PerInstance,
}

/// Where the official evaluator writes `role` for `pair` and `model`, as
/// (parent folder name, file name): `None` where it writes no such file.
pub fn expected(pair: Pair, model: &str, role: Role) -> Option<(String, String)> {
    match (pair.env, pair.task, role) {
        (Env::VirtualHome, _, Role::Summary)
        | (Env::Behavior, Task::TransitionModeling, Role::Summary) => {
            Some((model.to_string(), "summary.json".into()))
        }
        (
            Env::VirtualHome,
            Task::ActionSequencing | Task::SubgoalDecomposition,
            Role::PerInstance,
        ) => Some((model.to_string(), "error_info.json".into())),
        (Env::VirtualHome, _, Role::PerInstance) => None,
        (Env::Behavior, Task::GoalInterpretation, Role::Summary) => {
            Some(("summary".into(), format!("{model}_performance_scores.json")))
        }
        (Env::Behavior, Task::GoalInterpretation, Role::PerInstance) => Some((
            "detailed_analyses".into(),
            format!("{model}_detailed_analysis.json"),
        )),
        (Env::Behavior, Task::TransitionModeling, Role::PerInstance) => None,
        (Env::Behavior, _, Role::Summary) => Some(("summary".into(), format!("{model}.json"))),
        (Env::Behavior, _, Role::PerInstance) => Some(("log".into(), format!("{model}.json"))),
    }
}

/// The model name the official evaluator derives from an outputs file:
/// its stem without a trailing `_outputs`.
pub fn model_name(outputs: &Path) -> String {
    let stem = outputs
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    stem.strip_suffix("_outputs").unwrap_or(&stem).to_string()
}

/// The file for `role` under `dir`: the one at `<parent>/<name>` (for the
/// nested layouts also under `<task>/`); if no file has the model's name but
/// exactly one file of that kind exists, that one.
pub fn find(
    dir: &Path,
    pair: Pair,
    model: &str,
    role: Role,
) -> Result<Option<PathBuf>, AgainstError> {
    let Some((parent, name)) = expected(pair, model, role) else {
        return Ok(None);
    };
    let files = walk(dir).map_err(|e| AgainstError::Read {
        file: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let nested = matches!(
        (pair.env, pair.task),
        (Env::VirtualHome, _) | (Env::Behavior, Task::TransitionModeling)
    );
    let task = pair.task.name();
    let parent_is = |p: &Path, want: &str| {
        p.parent()
            .and_then(|d| d.file_name())
            .is_some_and(|n| n == want)
    };
    let in_task = |p: &Path| {
        !nested
            || p.parent()
                .and_then(|d| d.parent())
                .and_then(|d| d.file_name())
                .is_some_and(|n| n == task)
    };
    let exact: Vec<&PathBuf> = files
        .iter()
        .filter(|p| p.file_name().is_some_and(|n| n == name.as_str()))
        .filter(|p| parent_is(p, &parent) && in_task(p))
        .collect();
    let chosen: Vec<&PathBuf> = if exact.is_empty() {
        // Renamed model: any file of the same kind.
        files
            .iter()
            .filter(|p| same_kind(p, pair, &parent, &name, model) && in_task(p))
            .collect()
    } else {
        exact
    };
    match chosen.as_slice() {
        [one] => Ok(Some((*one).clone())),
        [] => Err(AgainstError::Missing {
            dir: dir.to_path_buf(),
            wanted: if nested {
                format!("{task}/{parent}/{name}")
            } else {
                format!("{parent}/{name}")
            },
        }),
        many => Err(AgainstError::Ambiguous {
            dir: dir.to_path_buf(),
            files: many.iter().map(|p| (*p).clone()).collect(),
        }),
    }
}

/// A file named like the official one for another model.
fn same_kind(p: &Path, pair: Pair, parent: &str, name: &str, model: &str) -> bool {
    let Some(file) = p.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return false;
    };
    let dir = p
        .parent()
        .and_then(|d| d.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match (pair.env, pair.task) {
        (Env::VirtualHome, _) | (Env::Behavior, Task::TransitionModeling) => file == name,
        (Env::Behavior, Task::GoalInterpretation) => {
            let suffix = name.strip_prefix(model).unwrap_or(name);
            dir == parent && file.ends_with(suffix)
        }
        (Env::Behavior, _) => dir == parent && file.ends_with(".json"),
    }
}

/// Every file below `dir` (recursively), sorted.
fn walk(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)? {
            let p = e?.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}
