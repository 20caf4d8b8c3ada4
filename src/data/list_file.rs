//! The organizers' JSON list files, `[{"identifier", KEY, …}, …]` (outputs
//! files with `llm_output`, prompt files with `llm_prompt`): the text read
//! within a size bound, parsed into its objects, and errors that name the
//! file with the line and column, or the entry.

use super::bounded::{BoundedReadError, read_text};
use serde_json::{Map, Value};
use std::path::Path;

/// One kind of list file.
#[derive(Debug, Clone, Copy)]
pub struct ListKind {
    /// How errors name the kind ("an outputs file").
    pub what: &'static str,
    /// The key every entry holds besides `identifier`.
    pub key: &'static str,
    /// The largest file read, in bytes.
    pub limit: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum ListFileError {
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
    #[error("{path}: larger than eaiw's limit of {limit_mib} MiB for {what}")]
    TooLarge {
        path: String,
        what: &'static str,
        limit_mib: u64,
    },
    #[error("{path}: {message} (expected a list of {{\"identifier\", \"{key}\"}} objects)")]
    Shape {
        path: String,
        message: String,
        key: &'static str,
    },
}

impl ListKind {
    /// The text of the file at `path`, refused past the bound unread.
    pub fn read(&self, path: &Path) -> Result<String, ListFileError> {
        let shown = path.display().to_string();
        read_text(path, self.limit).map_err(|e| match e {
            BoundedReadError::TooLarge => ListFileError::TooLarge {
                path: shown,
                what: self.what,
                limit_mib: self.limit >> 20,
            },
            BoundedReadError::Io(source) => ListFileError::Read {
                path: shown,
                source,
            },
        })
    }

    /// The entries of a list file's `text`, each an object; `path` is only
    /// used in errors.
    pub fn objects(
        &self,
        text: &str,
        path: &str,
    ) -> Result<Vec<Map<String, Value>>, ListFileError> {
        let v: Value = serde_json::from_str(text).map_err(|e| ListFileError::Json {
            path: path.to_string(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let Value::Array(list) = v else {
            return Err(self.shape(path, "the top level is not a list".into()));
        };
        list.into_iter()
            .enumerate()
            .map(|(i, e)| match e {
                Value::Object(obj) => Ok(obj),
                _ => Err(self.shape(path, format!("entry {i} is not an object"))),
            })
            .collect()
    }

    /// The error for an entry (or the list) of the wrong shape.
    pub fn shape(&self, path: &str, message: String) -> ListFileError {
        ListFileError::Shape {
            path: path.to_string(),
            message,
            key: self.key,
        }
    }
}
