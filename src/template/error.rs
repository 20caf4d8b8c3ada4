//! Template errors: every one names the file, line and column and says what to do.

use std::fmt;

/// Where in a template file something went wrong (1-based line and column, in characters).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub file: String,
    pub line: usize,
    pub column: usize,
}

impl Location {
    /// The location of byte `offset` of `text`, a file named `file`.
    pub fn of(file: &str, text: &str, offset: usize) -> Location {
        let before = &text[..offset.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Location {
            file: file.to_string(),
            line,
            column: before[line_start..].chars().count() + 1,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// What is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ErrorKind {
    #[error("cannot read the file: {0}")]
    Io(String),
    #[error(
        "no front matter: a template starts with a `---` line, `key: value` lines and a closing `---`"
    )]
    NoFrontMatter,
    #[error("the front matter is not closed by a `---` line")]
    UnclosedFrontMatter,
    #[error("front matter line `{0}` is not `key: value`")]
    BadFrontMatterLine(String),
    #[error("unknown front matter key `{0}`")]
    UnknownKey(String),
    #[error("front matter key `{0}` is given twice")]
    DuplicateKey(String),
    #[error("`{key}: {value}` is not valid: {why}")]
    BadValue {
        key: String,
        value: String,
        why: String,
    },
    #[error("the front matter lacks `{0}` (and the path does not imply it)")]
    MissingKey(String),
    #[error("unknown placeholder `{name}` for {pair}")]
    UnknownPlaceholder { name: String, pair: String },
    #[error("single `{0}` in the text: write `{0}{0}` for a literal brace")]
    UnbalancedBrace(char),
    #[error("`{{` is not closed by `}}`")]
    UnclosedPlaceholder,
    #[error(
        "`{{{0}}}` is not a plain variable name (no positions, attributes, conversions or format specs)"
    )]
    UnsupportedField(String),
    #[error("marker `<{0}>` is listed in `markers:` but never occurs in the body")]
    UnusedMarker(String),
    #[error("`<{0}>` looks like a placeholder but is not listed in `markers:`")]
    UnlistedMarker(String),
    #[error("variable `{name}` has no value for instance {instance}")]
    MissingVariable { name: String, instance: String },
    #[error("variable `{name}` is not available for instance {instance}: {why}")]
    UnavailableVariable {
        name: String,
        instance: String,
        why: String,
    },
    #[error("the response schema {path} cannot be used: {why}")]
    BadSchema { path: String, why: String },
}

/// A template error with its place and, where there is one, a suggestion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TemplateError {
    pub at: Location,
    /// Boxed: errors travel in `Result`s on hot paths and should stay small.
    pub kind: Box<ErrorKind>,
    pub hint: Option<String>,
}

impl TemplateError {
    pub fn new(at: Location, kind: ErrorKind) -> Self {
        TemplateError {
            at,
            kind: Box::new(kind),
            hint: None,
        }
    }

    pub fn with_hint(mut self, hint: impl Into<String>) -> Self {
        self.hint = Some(hint.into());
        self
    }
}

impl fmt::Display for TemplateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.kind)?;
        if let Some(h) = &self.hint {
            write!(f, "\n  {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for TemplateError {}

/// The candidate closest to `name` (edit distance at most a third of its length, at least 2).
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locations_count_lines_and_characters() {
        let text = "ab\ncé{x";
        let at = Location::of("t.md", text, text.find('{').unwrap());
        assert_eq!((at.line, at.column), (2, 3));
        assert_eq!(at.to_string(), "t.md:2:3");
    }

    #[test]
    fn closest_name_is_suggested_only_when_near() {
        let names = ["object_in_scene", "goal_str", "task_name"];
        assert_eq!(closest("objects_in_scene", names), Some("object_in_scene"));
        assert_eq!(closest("goal_sr", names), Some("goal_str"));
        assert_eq!(closest("zzz", names), None);
    }
}
