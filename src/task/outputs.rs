//! The official submission file `[{"identifier", "llm_output"}, ...]`, read
//! leniently (extra keys ignored) with errors that name the file and entry.

use crate::data::list_file::{ListFileError, ListKind};
use serde_json::Value;
use std::path::Path;

/// One entry of an outputs file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputEntry {
    pub identifier: String,
    /// `None` when `llm_output` is not a string (the official code raises on it).
    pub llm_output: Option<String>,
}

/// Why an outputs file could not be read.
pub type OutputsError = ListFileError;

/// Outputs files.
const OUTPUTS_FILE: ListKind = ListKind {
    what: "an outputs file",
    key: "llm_output",
    limit: super::limits::MAX_OUTPUTS_BYTES,
};

/// Reads an outputs file, refusing one over
/// [`MAX_OUTPUTS_BYTES`](super::limits::MAX_OUTPUTS_BYTES) without reading past it.
pub fn read_outputs(path: &Path) -> Result<Vec<OutputEntry>, OutputsError> {
    let shown = path.display().to_string();
    let text = OUTPUTS_FILE.read(path)?;
    parse_outputs(&text, &shown)
}

/// Parses the text of an outputs file; `path` is only used in errors.
pub fn parse_outputs(text: &str, path: &str) -> Result<Vec<OutputEntry>, OutputsError> {
    let shape = |message: String| OUTPUTS_FILE.shape(path, message);
    OUTPUTS_FILE
        .objects(text, path)?
        .into_iter()
        .enumerate()
        .map(|(i, obj)| {
            let identifier = match obj.get("identifier") {
                Some(Value::String(s)) => s.clone(),
                Some(other) => other.to_string(),
                None => return Err(shape(format!("entry {i} has no \"identifier\""))),
            };
            let llm_output = match obj.get("llm_output") {
                Some(Value::String(s)) => Some(s.clone()),
                Some(_) => None,
                None => {
                    return Err(shape(format!(
                        "entry {i} ({identifier}) has no \"llm_output\""
                    )));
                }
            };
            Ok(OutputEntry {
                identifier,
                llm_output,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_entries_and_names_bad_ones() {
        let e = parse_outputs(
            r#"[{"identifier": "27_2", "llm_output": "x", "extra": 1}]"#,
            "f.json",
        )
        .unwrap();
        assert_eq!(e[0].identifier, "27_2");
        let err = parse_outputs(r#"[{"identifier": "27_2"}]"#, "f.json").unwrap_err();
        assert!(err.to_string().contains("entry 0 (27_2)"), "{err}");
        let err = parse_outputs("[1,", "f.json").unwrap_err();
        assert!(
            err.to_string().starts_with("f.json: not JSON at line 1"),
            "{err}"
        );
    }
}
