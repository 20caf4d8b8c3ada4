//! Template front matter: `---`, one `key: value` per line, `---`.
//!
//! Keys: `name`, `env`, `task`, `description`, `parent`, `dialect`
//! (`format` or `markers`), `markers` (comma-separated variable names, each
//! written `<name>` in the body), `postprocess` (the comma-separated
//! post-processing steps a run applies: `strip_reasoning, extract_json`), `response_schema` (a JSON Schema file, relative to the
//! template), `scaffold` (a scaffold run's finishing path, then its
//! post-filters: `fd:astar-hmax, drop_plugin`), `blocks` (the optional
//! blocks of a template family, see [`super::variants`]). `env` and `task` default to the folders of
//! `templates/<env>/<task>/<name>.md`; `name` defaults to the file stem.

use super::error::{ErrorKind, Location, TemplateError};

/// The raw front matter: `(key, value, byte offset of the line)` in file order.
#[derive(Debug)]
pub struct FrontMatter {
    pub entries: Vec<(String, String, usize)>,
    /// Byte offset of the body (after the closing `---` line).
    pub body_offset: usize,
}

pub const KEYS: &[&str] = &[
    "name",
    "env",
    "task",
    "description",
    "parent",
    "dialect",
    "markers",
    "postprocess",
    "response_schema",
    "scaffold",
    "blocks",
];

/// Splits `text` (the whole file, named `file`) into front matter and body offset.
pub fn parse(file: &str, text: &str) -> Result<FrontMatter, TemplateError> {
    let at = |offset| Location::of(file, text, offset);
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().unwrap_or("");
    if first.trim_end() != "---" {
        return Err(TemplateError::new(at(0), ErrorKind::NoFrontMatter)
            .with_hint("start the file with `---`, then `name: …`, `description: …`, then `---`"));
    }
    let mut offset = first.len();
    let mut entries: Vec<(String, String, usize)> = Vec::new();
    for line in lines {
        let start = offset;
        offset += line.len();
        let content = line.trim_end_matches(['\n', '\r']);
        if content.trim_end() == "---" {
            return Ok(FrontMatter {
                entries,
                body_offset: offset,
            });
        }
        if content.trim().is_empty() || content.trim_start().starts_with('#') {
            continue;
        }
        let Some((key, value)) = content.split_once(':') else {
            return Err(TemplateError::new(
                at(start),
                ErrorKind::BadFrontMatterLine(content.to_string()),
            )
            .with_hint("write `key: value`; the keys are ".to_string() + &KEYS.join(", ")));
        };
        let key = key.trim();
        if !KEYS.contains(&key) {
            let err = TemplateError::new(at(start), ErrorKind::UnknownKey(key.to_string()));
            return Err(match super::error::closest(key, KEYS.iter().copied()) {
                Some(c) => err.with_hint(format!("did you mean `{c}`?")),
                None => err.with_hint(format!("the keys are {}", KEYS.join(", "))),
            });
        }
        if entries.iter().any(|(k, _, _)| k == key) {
            return Err(TemplateError::new(
                at(start),
                ErrorKind::DuplicateKey(key.to_string()),
            ));
        }
        entries.push((key.to_string(), value.trim().to_string(), start));
    }
    Err(
        TemplateError::new(at(text.len()), ErrorKind::UnclosedFrontMatter)
            .with_hint("end the front matter with a line `---`"),
    )
}

impl FrontMatter {
    pub fn get(&self, key: &str) -> Option<(&str, usize)> {
        self.entries
            .iter()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, o)| (v.as_str(), *o))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_values_and_body_offset() {
        let t = "---\nname: a\n# comment\ndescription: x: y\n---\nBODY";
        let fm = parse("t.md", t).unwrap();
        assert_eq!(fm.get("description").map(|(v, _)| v), Some("x: y"));
        assert_eq!(&t[fm.body_offset..], "BODY");
    }

    #[test]
    fn bad_front_matter_is_located() {
        let e = parse("t.md", "---\nname: a\ndescripton: b\n---\n").unwrap_err();
        assert_eq!(*e.kind, ErrorKind::UnknownKey("descripton".into()));
        assert_eq!((e.at.line, e.at.column), (3, 1));
        assert_eq!(e.hint.as_deref(), Some("did you mean `description`?"));
        let e = parse("t.md", "---\nname: a\njunk\n---\n").unwrap_err();
        assert!(matches!(*e.kind, ErrorKind::BadFrontMatterLine(_)));
        let e = parse("t.md", "---\nname: a\n").unwrap_err();
        assert_eq!(*e.kind, ErrorKind::UnclosedFrontMatter);
        let e = parse("t.md", "name: a\n").unwrap_err();
        assert_eq!(*e.kind, ErrorKind::NoFrontMatter);
        let e = parse("t.md", "---\nname: a\nname: b\n---\n").unwrap_err();
        assert_eq!(*e.kind, ErrorKind::DuplicateKey("name".into()));
    }
}
