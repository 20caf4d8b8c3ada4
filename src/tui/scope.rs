//! The instances the list shows: the pair's dev set, or the entries of a
//! prompt file (`eaiw tui --prompts FILE` / `--prompts-dir DIR`) in file
//! order — those the package knows with their ground truth, the others
//! prompt-only, run and shown as "no ground truth". The list's indices are
//! rows of the scope, not of the dev set.

use crate::data::prompt_file::{PromptEntry, PromptFile, file_name};
use crate::data::{Instance, InstanceSet, Pair};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where the prompt files come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PromptSource {
    /// One file, for the pair the TUI starts on.
    File(PathBuf),
    /// A directory of the challenge's `<env>_<task>_prompts.json` files:
    /// each pair's file, where there is one.
    Dir(PathBuf),
}

impl PromptSource {
    /// The prompt file of `pair`, if the source has one.
    pub fn file_for(&self, pair: Pair, start: Pair) -> Option<PathBuf> {
        match self {
            PromptSource::File(f) => (pair == start).then(|| f.clone()),
            PromptSource::Dir(d) => Some(d.join(file_name(pair))).filter(|f| f.is_file()),
        }
    }
}

/// A prompt file's entries, each with its dev instance when there is one.
#[derive(Debug, Clone)]
pub struct Scope {
    pub file: Arc<PromptFile>,
    /// Per entry, in file order: its index in the pair's set, or `None`.
    pub rows: Vec<Option<usize>>,
}

/// One row of the list.
#[derive(Debug, Clone, Copy)]
pub enum Row<'a> {
    /// A dev instance (its index in the set).
    Dev(usize, &'a Instance),
    /// An entry of the prompt file the package does not know.
    PromptOnly(&'a PromptEntry),
}

impl Row<'_> {
    /// The canonical identifier (challenge form for VirtualHome).
    pub fn id(&self, pair: Pair) -> String {
        match self {
            Row::Dev(_, inst) => inst.id.to_string(),
            Row::PromptOnly(entry) => entry.id(pair).to_string(),
        }
    }
}

impl Scope {
    /// Reads `path` for `pair` and finds each entry's dev instance.
    pub fn read(path: &Path, set: &InstanceSet) -> Result<Scope, String> {
        let file = PromptFile::read(path, set.pair).map_err(|e| e.to_string())?;
        let rows = file
            .entries
            .iter()
            .map(|e| set.position(&e.identifier))
            .collect();
        Ok(Scope {
            file: Arc::new(file),
            rows,
        })
    }

    /// How many entries have no ground truth.
    pub fn prompt_only(&self) -> usize {
        self.rows.iter().filter(|r| r.is_none()).count()
    }
}

/// The rows the list shows: the scope's, or every instance of `set`.
pub fn row<'a>(set: &'a InstanceSet, scope: Option<&'a Scope>, i: usize) -> Option<Row<'a>> {
    match scope {
        None => set.at(i).map(|inst| Row::Dev(i, inst)),
        Some(s) => match *s.rows.get(i)? {
            Some(n) => set.at(n).map(|inst| Row::Dev(n, inst)),
            None => Some(Row::PromptOnly(&s.file.entries[i])),
        },
    }
}

/// How many rows the list has.
pub fn rows(set: &InstanceSet, scope: Option<&Scope>) -> usize {
    scope.map_or(set.len(), |s| s.rows.len())
}
