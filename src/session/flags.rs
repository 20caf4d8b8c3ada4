//! Annotation flags: an instance a user suspects of an annotation error, with
//! a note, optionally excluded from metrics and comparisons. Flags belong to
//! the instance, not to a run, so they live store-wide, one file per pair:
//! `<sessions dir>/flags/<env>_<task>.json`, written atomically.

use super::error::SessionError;
use super::store::Store;
use crate::data::Pair;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// One flagged instance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Flag {
    pub note: String,
    /// Leave the instance out of metrics and comparisons.
    pub exclude: bool,
    pub flagged_ms: u64,
}

/// The flags of one pair, by challenge-form identifier.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Flags {
    pub flags: BTreeMap<String, Flag>,
}

impl Flags {
    /// The identifiers excluded from metrics.
    pub fn excluded(&self) -> BTreeSet<String> {
        self.flags
            .iter()
            .filter(|(_, f)| f.exclude)
            .map(|(id, _)| id.clone())
            .collect()
    }

    pub fn get(&self, id: &str) -> Option<&Flag> {
        self.flags.get(id)
    }
}

impl Store {
    fn flags_file(&self, pair: Pair) -> PathBuf {
        self.dir()
            .join(super::store::FLAGS_DIR)
            .join(format!("{}.json", pair.file_stem()))
    }

    /// The flags of `pair` (none when the file does not exist).
    pub fn flags(&self, pair: Pair) -> Result<Flags, SessionError> {
        let path = self.flags_file(pair);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text).map_err(|e| SessionError::CorruptFlags {
                path,
                message: format!("line {}, column {}: {e}", e.line(), e.column()),
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Flags::default()),
            Err(e) => Err(SessionError::Io { path, source: e }),
        }
    }

    /// Flags `id` of `pair` with `note` (replacing an earlier flag), or removes
    /// its flag when `flag` is `None`. Returns the flags as saved.
    pub fn set_flag(
        &self,
        pair: Pair,
        id: &str,
        flag: Option<Flag>,
    ) -> Result<Flags, SessionError> {
        let mut flags = self.flags(pair)?;
        match flag {
            Some(f) => {
                flags.flags.insert(id.to_string(), f);
            }
            None => {
                flags.flags.remove(id);
            }
        }
        let path = self.flags_file(pair);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(SessionError::io(dir))?;
        }
        let text = serde_json::to_string_pretty(&flags).expect("flags serialize");
        crate::atomic::write(&path, (text + "\n").as_bytes()).map_err(SessionError::io(&path))?;
        Ok(flags)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};

    #[test]
    fn a_corrupt_flags_file_is_named_and_deleting_it_is_the_remedy() {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::new(dir.path());
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let file = store.flags_file(pair);
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, "{not json").unwrap();
        let e = store.flags(pair).unwrap_err().to_string();
        assert!(e.starts_with(&file.display().to_string()), "{e}");
        assert!(
            e.contains("delete this file") && !e.contains("session directory"),
            "{e}"
        );
        std::fs::remove_file(&file).unwrap();
        assert!(store.flags(pair).unwrap().flags.is_empty());
    }
}
