//! The organizers' prompt files `[{"identifier", "llm_prompt"}]` (the
//! starter kit's, the leaderboard's evaluation phase, `eaiw prompts`
//! output) as an instance source: read with errors naming the file and
//! entry, identifiers checked (none empty, none twice in any accepted form),
//! and the challenge's file names `<env>_<task>_prompts.json`.

use super::ids::InstanceId;
use super::list_file::{ListFileError, ListKind};
use super::pair::Pair;
use crate::digest::sha256_hex;
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The largest prompt file read (64 MiB; the starter kit's largest is 3.8 MB).
pub const MAX_PROMPTS_BYTES: u64 = 64 * 1024 * 1024;

/// One entry of a prompt file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PromptEntry {
    /// As the file writes it (`27_2`, `scene_2_27_2`, a demo name).
    pub identifier: String,
    /// The prompt, verbatim.
    pub prompt: String,
}

impl PromptEntry {
    /// The instance it names (challenge form for VirtualHome).
    pub fn id(&self, pair: Pair) -> InstanceId {
        InstanceId::parse(pair.env, &self.identifier)
    }
}

/// A prompt file read for one pair.
#[derive(Debug, Clone)]
pub struct PromptFile {
    pub path: PathBuf,
    /// SHA-256 (hex) of the file's bytes.
    pub sha256: String,
    pub entries: Vec<PromptEntry>,
}

/// Why a prompt file could not be read.
pub type PromptFileError = ListFileError;

/// Prompt files.
const PROMPT_FILE: ListKind = ListKind {
    what: "a prompt file",
    key: "llm_prompt",
    limit: MAX_PROMPTS_BYTES,
};

/// The challenge's name of `pair`'s prompt file.
pub fn file_name(pair: Pair) -> String {
    format!("{}_prompts.json", pair.file_stem())
}

impl PromptFile {
    /// Reads the prompt file at `path` for `pair`.
    pub fn read(path: &Path, pair: Pair) -> Result<PromptFile, PromptFileError> {
        let shown = path.display().to_string();
        let text = PROMPT_FILE.read(path)?;
        let sha256 = sha256_hex(text.as_bytes());
        Ok(PromptFile {
            path: path.to_path_buf(),
            sha256,
            entries: parse(&text, &shown, pair)?,
        })
    }

    /// `pair`'s file in a directory of the challenge's file names.
    pub fn read_in_dir(dir: &Path, pair: Pair) -> Result<PromptFile, PromptFileError> {
        PromptFile::read(&dir.join(file_name(pair)), pair)
    }
}

/// Parses a prompt file's text; `path` is only used in errors.
pub fn parse(text: &str, path: &str, pair: Pair) -> Result<Vec<PromptEntry>, PromptFileError> {
    let list = PROMPT_FILE.objects(text, path)?;
    let shape = |message: String| PROMPT_FILE.shape(path, message);
    let mut seen: HashMap<InstanceId, (usize, String)> = HashMap::new();
    let mut entries = Vec::with_capacity(list.len());
    for (i, obj) in list.iter().enumerate() {
        let identifier = match obj.get("identifier") {
            Some(Value::String(s)) if !s.trim().is_empty() => s.clone(),
            Some(Value::String(_)) => {
                return Err(shape(format!("entry {i} has an empty \"identifier\"")));
            }
            Some(_) => return Err(shape(format!("entry {i}: \"identifier\" is not a string"))),
            None => return Err(shape(format!("entry {i} has no \"identifier\""))),
        };
        let prompt = match obj.get("llm_prompt") {
            Some(Value::String(s)) => s.clone(),
            Some(_) => {
                return Err(shape(format!(
                    "entry {i} ({identifier}): \"llm_prompt\" is not a string"
                )));
            }
            None => {
                return Err(shape(format!(
                    "entry {i} ({identifier}) has no \"llm_prompt\""
                )));
            }
        };
        let entry = PromptEntry { identifier, prompt };
        if let Some((j, first)) = seen.insert(entry.id(pair), (i, entry.identifier.clone())) {
            return Err(shape(format!(
                "entry {i} ({}) names the same instance as entry {j} ({first})",
                entry.identifier
            )));
        }
        entries.push(entry);
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};

    const VH: Pair = Pair {
        env: Env::VirtualHome,
        task: Task::GoalInterpretation,
    };

    #[test]
    fn reads_entries_and_names_bad_ones() {
        let e = parse(
            r#"[{"identifier": "27_2", "llm_prompt": "p"}, {"identifier": "scene_2_27_2", "llm_prompt": ""}]"#,
            "f.json",
            VH,
        )
        .unwrap();
        assert_eq!(e[1].id(VH).to_string(), "scene_2_27_2");
        assert_eq!(e[0].id(VH).to_string(), "scene_1_27_2");
        let dup = r#"[{"identifier": "27_2", "llm_prompt": "p"}, {"identifier": "scene_1_27_2", "llm_prompt": "q"}]"#;
        let err = parse(dup, "f.json", VH).unwrap_err().to_string();
        assert!(
            err.contains("entry 1 (scene_1_27_2) names the same instance as entry 0 (27_2)"),
            "{err}"
        );
        for (text, want) in [
            (
                r#"[{"identifier": "a"}]"#,
                "entry 0 (a) has no \"llm_prompt\"",
            ),
            (
                r#"[{"identifier": " ", "llm_prompt": "p"}]"#,
                "entry 0 has an empty",
            ),
            (r#"{"identifier": "a"}"#, "the top level is not a list"),
            ("[1,", "f.json: not JSON at line 1"),
        ] {
            let err = parse(text, "f.json", VH).unwrap_err().to_string();
            assert!(err.contains(want), "{err}");
        }
    }
}
