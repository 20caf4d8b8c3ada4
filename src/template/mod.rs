//! Prompt templates: files with front matter and a body in one of the
//! organizers' two placeholder dialects, compiled with precise errors and
//! rendered per instance; the `official` templates read from the package; the
//! library scan of `templates/`; and a file watcher for live reload.
//!
//! File format (see `templates/README.md`): `templates/<env>/<task>/<name>.md`,
//! front matter (see [`front`]), then the body. A line `<!-- user -->` splits
//! the body into a system part (before) and the user part (after).

pub mod dialect;
pub mod error;
pub mod front;
pub mod library;
pub mod official;
pub mod pysrc;
pub mod recover;
pub mod select;
pub mod variants;
pub mod vars;
pub mod watch;

pub use dialect::{Body, Dialect, Marker, Replace};
pub use error::{ErrorKind, Location, TemplateError};
pub use library::Library;
pub use vars::{VarSpec, Variables, Vars, catalog};

use crate::data::{Env, Pair, Task};
use std::path::Path;

/// The line that separates a system part from the user part of a body.
pub const USER_SPLIT: &str = "<!-- user -->";

/// What a template produces for one instance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    pub system: Option<String>,
    pub user: String,
}

impl Prompt {
    /// The single text of the official prompt-file shape: the system part, a blank line, the user part.
    pub fn joined(&self) -> String {
        match &self.system {
            Some(s) => format!("{s}\n\n{}", self.user),
            None => self.user.clone(),
        }
    }
}

/// The front matter, checked.
#[derive(Debug, Clone)]
pub struct Meta {
    pub name: String,
    pub pair: Pair,
    pub description: String,
    pub parent: Option<String>,
    /// The post-processing steps a run of this template applies by default
    /// (front matter `postprocess: STEP, STEP, ...`).
    pub postprocess: Vec<crate::postprocess::Step>,
    /// The JSON Schema the reply should follow, where the template names one.
    pub response_schema: Option<serde_json::Value>,
    /// The scaffold finishing a run of this template gets by default
    /// (front matter `scaffold: FINISH, FILTER, ...`).
    pub scaffold: Option<crate::scaffold::Settings>,
}

/// A compiled template file.
#[derive(Debug, Clone)]
pub struct Template {
    pub meta: Meta,
    /// The file it was read from (as given).
    pub file: String,
    system: Option<Body>,
    user: Body,
    /// For a variant of a family (`blocks:` in the front matter), the family
    /// and the variant's own text; `None` for a plain template.
    pub variant: Option<variants::VariantOf>,
}

impl Template {
    /// Reads and compiles the template at `path`.
    pub fn load(path: &Path) -> Result<Template, TemplateError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            TemplateError::new(
                Location {
                    file: file.clone(),
                    line: 1,
                    column: 1,
                },
                ErrorKind::Io(e.to_string()),
            )
        })?;
        Template::parse(path, &text)
    }

    /// Compiles `text`, the contents of the file at `path`. A family
    /// (`blocks:` in the front matter) compiles to its variant without
    /// blocks, once every block is checked to compile.
    pub fn parse(path: &Path, text: &str) -> Result<Template, TemplateError> {
        let file = path.display().to_string();
        let fm = front::parse(&file, text)?;
        match variants::declared(&file, text, &fm)? {
            Some(blocks) => {
                Template::family_variant(path, text, &fm, &blocks, &blocks)?;
                Template::family_variant(path, text, &fm, &blocks, &[])
            }
            None => Template::parse_plain(path, text, fm),
        }
    }

    /// The variant of this template's family keeping `on` (block names, any
    /// order); an error for a plain template or an undeclared block.
    pub fn with_blocks(&self, on: &[String]) -> Result<Template, String> {
        let Some(v) = &self.variant else {
            return Err(format!(
                "template `{}` declares no blocks: it has no variants",
                self.meta.name
            ));
        };
        if let Some(b) = on.iter().find(|b| !v.blocks.contains(b)) {
            return Err(format!(
                "template `{}` has no block `{b}`; its blocks: {}",
                v.family,
                v.blocks.join(", ")
            ));
        }
        let ordered: Vec<String> = v
            .blocks
            .iter()
            .filter(|b| on.contains(b))
            .cloned()
            .collect();
        let path = Path::new(&self.file);
        let fm = front::parse(&self.file, &v.source).map_err(|e| e.to_string())?;
        Template::family_variant(path, &v.source, &fm, &v.blocks, &ordered)
            .map_err(|e| e.to_string())
    }

    /// The variant named `name` of this family (`family+block+...`).
    pub fn variant_named(&self, name: &str) -> Option<Template> {
        let v = self.variant.as_ref()?;
        let rest = name.strip_prefix(v.family.as_str())?;
        let on: Vec<String> = match rest {
            "" => Vec::new(),
            r => r
                .strip_prefix(variants::SEPARATOR)?
                .split(variants::SEPARATOR)
                .map(str::to_string)
                .collect(),
        };
        let t = self.with_blocks(&on).ok()?;
        (t.meta.name == name).then_some(t)
    }

    /// Every variant of this family (the template alone when it is plain).
    pub fn variants(&self) -> Vec<Template> {
        match &self.variant {
            None => vec![self.clone()],
            Some(v) => variants::subsets(&v.blocks)
                .iter()
                .filter_map(|on| self.with_blocks(on).ok())
                .collect(),
        }
    }

    /// One variant of the family `text`: resolved, compiled, errors moved
    /// back to the family file's lines.
    fn family_variant(
        path: &Path,
        text: &str,
        fm: &front::FrontMatter,
        blocks: &[String],
        on: &[String],
    ) -> Result<Template, TemplateError> {
        let file = path.display().to_string();
        let family = declared_name(fm, path);
        let name = variants::variant_name(&family, on);
        let resolved = variants::resolve(&file, text, fm, blocks, &name, on)?;
        let inner = front::parse(&file, &resolved.text).map_err(|e| resolved.locate(e))?;
        let mut t =
            Template::parse_plain(path, &resolved.text, inner).map_err(|e| resolved.locate(e))?;
        t.variant = Some(variants::VariantOf {
            family,
            blocks: blocks.to_vec(),
            on: on.to_vec(),
            text: resolved.text,
            source: text.to_string(),
        });
        Ok(t)
    }

    /// Compiles a template without blocks.
    fn parse_plain(
        path: &Path,
        text: &str,
        fm: front::FrontMatter,
    ) -> Result<Template, TemplateError> {
        let file = path.display().to_string();
        let at = |offset| Location::of(&file, text, offset);
        let bad = |key: &str, value: &str, offset: usize, why: String| {
            TemplateError::new(
                at(offset),
                ErrorKind::BadValue {
                    key: key.into(),
                    value: value.into(),
                    why,
                },
            )
        };
        let mut parents = path.ancestors().skip(1).filter_map(|p| p.file_name());
        let task_dir = parents.next().and_then(|s| s.to_str()).map(str::to_string);
        let env_dir = parents.next().and_then(|s| s.to_str()).map(str::to_string);
        // The front matter's value, else the folder's name.
        fn keyed<T: std::str::FromStr<Err: std::fmt::Display>>(
            key: &str,
            given: Option<(&str, usize)>,
            dir: Option<&str>,
            bad: &dyn Fn(&str, &str, usize, String) -> TemplateError,
            missing: impl FnOnce() -> TemplateError,
        ) -> Result<T, TemplateError> {
            match given {
                Some((v, o)) => v.parse::<T>().map_err(|e| bad(key, v, o, e.to_string())),
                None => dir.and_then(|d| d.parse::<T>().ok()).ok_or_else(missing),
            }
        }
        let missing = |key: &str| TemplateError::new(at(0), ErrorKind::MissingKey(key.into()));
        let env: Env = keyed("env", fm.get("env"), env_dir.as_deref(), &bad, || {
            missing("env")
        })?;
        let task: Task = keyed("task", fm.get("task"), task_dir.as_deref(), &bad, || {
            missing("task")
        })?;
        let pair = Pair::new(env, task);
        let name = declared_name(&fm, path);
        if name == "official" {
            let o = fm.get("name").map_or(0, |(_, o)| o);
            return Err(bad(
                "name",
                &name,
                o,
                "`official` is the organizers' template; choose another name".into(),
            ));
        }
        let list = |key: &str| -> Vec<String> {
            fm.get(key)
                .map(|(v, _)| {
                    v.split(',')
                        .map(str::trim)
                        .filter(|s| !s.is_empty())
                        .map(str::to_string)
                        .collect()
                })
                .unwrap_or_default()
        };
        let dialect = match fm.get("dialect") {
            None | Some(("format", _)) => Dialect::Format,
            Some(("markers", _)) => Dialect::Markers {
                markers: list("markers").iter().map(|m| Marker::angle(m)).collect(),
                replace: Replace::SinglePass,
            },
            Some((v, o)) => {
                return Err(bad(
                    "dialect",
                    v,
                    o,
                    "use `format` (Python str.format) or `markers` (`<name>` replacement)".into(),
                ));
            }
        };
        if dialect == Dialect::Format
            && let Some((v, o)) = fm.get("markers")
        {
            return Err(bad(
                "markers",
                v,
                o,
                "markers need `dialect: markers`".into(),
            ));
        }
        let scaffold = match fm.get("scaffold") {
            None => None,
            Some((v, o)) => {
                if pair.task != Task::ActionSequencing {
                    return Err(bad(
                        "scaffold",
                        v,
                        o,
                        "the PDDL scaffold finishes action sequencing only".into(),
                    ));
                }
                Some(
                    crate::scaffold::Settings::parse_list(&list("scaffold"))
                        .map_err(|why| bad("scaffold", v, o, why))?,
                )
            }
        };
        let postprocess = match fm.get("postprocess") {
            None => Vec::new(),
            Some((v, o)) => crate::postprocess::Step::parse_list(&list("postprocess"))
                .map_err(|why| bad("postprocess", v, o, why))?,
        };
        let response_schema = match fm.get("response_schema") {
            None => None,
            Some((v, o)) => {
                let schema_path = path.parent().unwrap_or(Path::new(".")).join(v);
                let text = std::fs::read_to_string(&schema_path).map_err(|e| {
                    TemplateError::new(
                        at(o),
                        ErrorKind::BadSchema {
                            path: schema_path.display().to_string(),
                            why: e.to_string(),
                        },
                    )
                })?;
                Some(serde_json::from_str(&text).map_err(|e| {
                    TemplateError::new(
                        at(o),
                        ErrorKind::BadSchema {
                            path: schema_path.display().to_string(),
                            why: e.to_string(),
                        },
                    )
                })?)
            }
        };
        let known = vars::names(pair);
        let body = &text[fm.body_offset..];
        let split = body
            .match_indices(USER_SPLIT)
            .find(|(i, _)| *i == 0 || body.as_bytes()[i - 1] == b'\n')
            .map(|(i, _)| i);
        let compile = |part: &str, offset: usize| {
            Body::compile(
                part,
                &dialect,
                &dialect::Context {
                    file: &file,
                    file_text: text,
                    body_offset: fm.body_offset + offset,
                    pair: pair.to_string(),
                    known: &known,
                },
            )
        };
        let (system, user) = match split {
            Some(i) => {
                let after = i + USER_SPLIT.len();
                let after = after + usize::from(body[after..].starts_with('\n'));
                let system_text = body[..i].strip_suffix('\n').unwrap_or(&body[..i]);
                (
                    Some(compile(system_text, 0)?),
                    compile(&body[after..], after)?,
                )
            }
            None => (None, compile(body, 0)?),
        };
        Ok(Template {
            meta: Meta {
                name,
                pair,
                description: fm
                    .get("description")
                    .map(|(v, _)| v.to_string())
                    .unwrap_or_default(),
                parent: fm.get("parent").map(|(v, _)| v.to_string()),
                postprocess,
                response_schema,
                scaffold,
            },
            file,
            system,
            user,
            variant: None,
        })
    }

    /// The variables the template uses.
    pub fn variables(&self) -> Vec<&str> {
        let mut v = self
            .system
            .as_ref()
            .map(Body::variables)
            .unwrap_or_default();
        for n in self.user.variables() {
            if !v.contains(&n) {
                v.push(n);
            }
        }
        v
    }

    /// The prompt for one instance (`instance` names it in errors).
    pub fn render(&self, instance: &str, vars: &Vars) -> Result<Prompt, TemplateError> {
        let missing = |name: String| {
            let at = Location {
                file: self.file.clone(),
                line: 1,
                column: 1,
            };
            let instance = instance.to_string();
            match vars.unavailable(&name) {
                Some(why) => TemplateError::new(
                    at,
                    ErrorKind::UnavailableVariable {
                        why: why.to_string(),
                        name,
                        instance,
                    },
                )
                .with_hint(
                    "the instance is known only as a prompt; use a template without this variable",
                ),
                None => TemplateError::new(at, ErrorKind::MissingVariable { name, instance })
                    .with_hint(
                        "this is a bug in the variable computation of the pair; please report it",
                    ),
            }
        };
        Ok(Prompt {
            system: match &self.system {
                Some(b) => Some(b.render(vars).map_err(missing)?),
                None => None,
            },
            user: self.user.render(vars).map_err(missing)?,
        })
    }
}

/// The template's name: the front matter's `name`, else the file's stem.
fn declared_name(fm: &front::FrontMatter, path: &Path) -> String {
    match fm.get("name") {
        Some((v, _)) => v.to_string(),
        None => path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("unnamed")
            .to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(path: &str, text: &str) -> Result<Template, TemplateError> {
        Template::parse(Path::new(path), text)
    }

    #[test]
    fn pair_comes_from_the_path_and_the_body_splits() {
        let t = parse(
            "templates/behavior/goal_interpretation/t2.md",
            "---\ndescription: d\n---\nSYS {task_name}\n<!-- user -->\nUSER {{x}} {instruction}\n",
        )
        .unwrap();
        assert_eq!(t.meta.name, "t2");
        assert_eq!(t.meta.pair.to_string(), "behavior goal_interpretation");
        let mut v = Vars::default();
        v.set("task_name", "T".into());
        v.set("instruction", "I".into());
        let p = t.render("x", &v).unwrap();
        assert_eq!(p.system.as_deref(), Some("SYS T"));
        assert_eq!(p.user, "USER {x} I\n");
        assert_eq!(t.variables(), vec!["task_name", "instruction"]);
    }

    #[test]
    fn errors_point_into_the_file() {
        let e = parse(
            "templates/virtualhome/action_sequencing/a.md",
            "---\nname: a\n---\nline\n  {node_goal}\n",
        )
        .unwrap_err();
        assert_eq!(
            e.at.to_string(),
            "templates/virtualhome/action_sequencing/a.md:5:4"
        );
        assert_eq!(e.hint.as_deref(), Some("did you mean `node_goals`?"));
        let e = parse("x/a.md", "---\nname: a\n---\n").unwrap_err();
        assert_eq!(*e.kind, ErrorKind::MissingKey("env".into()));
        let e = parse(
            "x/a.md",
            "---\nenv: virtualhom\ntask: action_sequencing\n---\n",
        )
        .unwrap_err();
        assert_eq!((e.at.line, e.at.column), (2, 1));
        let e = parse(
            "templates/behavior/goal_interpretation/m.md",
            "---\ndialect: markers\nmarkers: task_name\n---\n<task_name> <instruction>\n",
        )
        .unwrap_err();
        assert_eq!(*e.kind, ErrorKind::UnlistedMarker("instruction".into()));
        assert_eq!((e.at.line, e.at.column), (5, 13));
    }

    #[test]
    fn response_schema_is_read_relative_to_the_template() {
        let dir = tempfile::tempdir().unwrap();
        let t_dir = dir.path().join("behavior").join("goal_interpretation");
        std::fs::create_dir_all(&t_dir).unwrap();
        std::fs::write(t_dir.join("s.json"), r#"{"type": "object"}"#).unwrap();
        std::fs::write(t_dir.join("bad.json"), "{nope").unwrap();
        let path = t_dir.join("t.md");
        let t = parse(
            path.to_str().unwrap(),
            "---\nresponse_schema: s.json\n---\nx\n",
        )
        .unwrap();
        assert_eq!(
            t.meta.response_schema,
            Some(serde_json::json!({"type": "object"}))
        );
        let e = parse(
            path.to_str().unwrap(),
            "---\ndescription: d\nresponse_schema: bad.json\n---\nx\n",
        )
        .unwrap_err();
        assert!(matches!(*e.kind, ErrorKind::BadSchema { .. }));
        assert_eq!(e.at.line, 3);
    }

    #[test]
    fn scaffold_front_matter_sets_the_finishing_path_and_filters() {
        use crate::scaffold::{Filter, Finish};
        let path = "templates/virtualhome/action_sequencing/t.md";
        let t = parse(path, "---\nscaffold: fd:lama-first, drop_plugin\n---\nx\n").unwrap();
        let s = t.meta.scaffold.unwrap();
        assert_eq!(
            s.finish,
            Finish::FastDownward(crate::pddl::fast_downward::Search::LamaFirst)
        );
        assert_eq!(s.filters, vec![Filter::DropPlugin]);
        let e = parse(path, "---\nscaffold: fd:lmcut\n---\nx\n").unwrap_err();
        assert!(
            e.to_string().contains("unknown scaffold finishing path"),
            "{e}"
        );
        let e = parse(path, "---\nscaffold: llm-pddl, drop-all\n---\nx\n").unwrap_err();
        assert!(e.to_string().contains("unknown scaffold filter"), "{e}");
        let other = "templates/virtualhome/goal_interpretation/t.md";
        let e = parse(other, "---\nscaffold: llm-pddl\n---\nx\n").unwrap_err();
        assert!(e.to_string().contains("action sequencing only"), "{e}");
    }
}
