//! The official submission file `[{"identifier", "llm_output"}, ...]`, read
//! leniently (extra keys ignored) with errors that name the file and entry.

use crate::data::bounded::{BoundedReadError, read_text};
use serde_json::Value;
use std::path::Path;

/// One entry of an outputs file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputEntry {
    pub identifier: String,
    /// `None` when `llm_output` is not a string (the official code raises on it).
    pub llm_output: Option<String>,
}

#[derive(Debug, thiserror::Error)]
pub enum OutputsError {
    #[error("{path}: cannot read: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not JSON at line {line}, column {column}: {message}")]
    Json {
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error(
        "{path}: larger than eaiw's limit of {} MiB for an outputs file",
        super::limits::MAX_OUTPUTS_BYTES >> 20
    )]
    TooLarge { path: String },
    #[error("{path}: {message} (expected a list of {{\"identifier\", \"llm_output\"}} objects)")]
    Shape { path: String, message: String },
}

/// Reads an outputs file, refusing one over
/// [`MAX_OUTPUTS_BYTES`](super::limits::MAX_OUTPUTS_BYTES) without reading past it.
pub fn read_outputs(path: &Path) -> Result<Vec<OutputEntry>, OutputsError> {
    let shown = path.display().to_string();
    let text = read_text(path, super::limits::MAX_OUTPUTS_BYTES).map_err(|e| match e {
        BoundedReadError::TooLarge => OutputsError::TooLarge {
            path: shown.clone(),
        },
        BoundedReadError::Io(source) => OutputsError::Read {
            path: shown.clone(),
            source,
        },
    })?;
    parse_outputs(&text, &shown)
}

/// Parses the text of an outputs file; `path` is only used in errors.
pub fn parse_outputs(text: &str, path: &str) -> Result<Vec<OutputEntry>, OutputsError> {
    let v: Value = serde_json::from_str(text).map_err(|e| OutputsError::Json {
        path: path.to_string(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let shape = |message: String| OutputsError::Shape {
        path: path.to_string(),
        message,
    };
    let list = v
        .as_array()
        .ok_or_else(|| shape("the top level is not a list".into()))?;
    list.iter()
        .enumerate()
        .map(|(i, e)| {
            let obj = e
                .as_object()
                .ok_or_else(|| shape(format!("entry {i} is not an object")))?;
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
