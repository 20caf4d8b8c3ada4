//! The template library: every `templates/<env>/<task>/<name>.md` under a
//! directory, compiled; broken files are kept as errors beside the good ones.

use super::{Template, TemplateError};
use crate::data::Pair;
use std::path::{Path, PathBuf};

/// The default library directory, relative to the working directory.
pub const DEFAULT_DIR: &str = "templates";

/// The compiled templates of a directory and the files that failed.
#[derive(Debug, Default)]
pub struct Library {
    pub templates: Vec<Template>,
    pub errors: Vec<TemplateError>,
}

/// Whether `path` is a template file (`*.md`, not a README).
pub fn is_template_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "md")
        && !path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.eq_ignore_ascii_case("readme.md"))
}

/// Template files under `dir`, sorted.
pub fn template_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if is_template_file(&p) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

impl Library {
    /// Compiles every template file under `dir` (a missing directory is an empty library).
    pub fn scan(dir: &Path) -> Library {
        Library::from_files(&template_files(dir))
    }

    /// Compiles the given files.
    pub fn from_files(files: &[PathBuf]) -> Library {
        let mut lib = Library::default();
        for f in files {
            match Template::load(f) {
                Ok(t) => lib.templates.push(t),
                Err(e) => lib.errors.push(e),
            }
        }
        lib
    }

    /// The templates of one pair.
    pub fn for_pair(&self, pair: Pair) -> impl Iterator<Item = &Template> {
        self.templates.iter().filter(move |t| t.meta.pair == pair)
    }

    /// The template `name` of `pair`.
    pub fn find(&self, pair: Pair, name: &str) -> Option<&Template> {
        self.for_pair(pair).find(|t| t.meta.name == name)
    }

    /// The variant `name` (`family+block+...`) of a family of `pair`.
    pub fn variant(&self, pair: Pair, name: &str) -> Option<Template> {
        let family = name.split(super::variants::SEPARATOR).next()?;
        self.find(pair, family)?.variant_named(name)
    }
}
