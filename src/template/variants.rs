//! Template families: one file whose front matter names optional blocks
//! (`blocks: example, patching`) and whose body marks each with a line
//! `<!-- block example -->` before it and `<!-- end example -->` after it
//! describes one template per subset of its blocks.
//!
//! A variant is the file with the chosen blocks' lines kept, the other
//! blocks' lines and every mark line dropped, `blocks:` removed and `name:`
//! set to the variant's stable name: the family's name, then `+block` for
//! each chosen block in front-matter order (`relevance+example+patching`;
//! the family's own name is the variant without blocks). A `markers:` list
//! keeps only the markers the variant's body still has. The variant's text
//! is a complete template file of its own, so a session records it and
//! `eaiw export` pins it like any other. Errors point into the family file:
//! every line of a variant comes from one line of it.

use super::error::{ErrorKind, Location, TemplateError, closest};
use super::front::FrontMatter;

/// Between the family's name and each chosen block in a variant's name.
pub const SEPARATOR: char = '+';

/// The most blocks a family declares (2^6 = 64 variants).
pub const MAX_BLOCKS: usize = 6;

/// What a template compiled from a family knows of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VariantOf {
    /// The family's name (its `name:` or file stem).
    pub family: String,
    /// The declared blocks, in front-matter order.
    pub blocks: Vec<String>,
    /// The blocks this variant keeps, in that order.
    pub on: Vec<String>,
    /// The variant as a template file of its own.
    pub text: String,
    /// The family file's text.
    pub source: String,
}

/// A variant's text and, per line of it, the 1-based line of the family file it comes from.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub text: String,
    pub lines: Vec<usize>,
}

impl Resolved {
    /// `e` with its line moved back into the family file.
    pub fn locate(&self, mut e: TemplateError) -> TemplateError {
        if let Some(l) = e.at.line.checked_sub(1).and_then(|i| self.lines.get(i)) {
            e.at.line = *l;
        }
        e
    }
}

/// The stable name of the variant of `family` keeping `on` (in declared order).
pub fn variant_name(family: &str, on: &[String]) -> String {
    let mut name = family.to_string();
    for b in on {
        name.push(SEPARATOR);
        name.push_str(b);
    }
    name
}

/// Every subset of `blocks`, each in declared order: the empty one first,
/// then by the number of blocks, then in declared order.
pub fn subsets(blocks: &[String]) -> Vec<Vec<String>> {
    let mut masks: Vec<u32> = (0..1u32 << blocks.len()).collect();
    masks.sort_by_key(|m| {
        let bits: Vec<usize> = (0..blocks.len()).filter(|i| m & (1 << i) != 0).collect();
        (bits.len(), bits)
    });
    masks
        .into_iter()
        .map(|m| {
            (0..blocks.len())
                .filter(|i| m & (1 << i) != 0)
                .map(|i| blocks[i].clone())
                .collect()
        })
        .collect()
}

/// The blocks a family's front matter declares (`None`: not a family).
pub fn declared(
    file: &str,
    text: &str,
    fm: &FrontMatter,
) -> Result<Option<Vec<String>>, TemplateError> {
    let Some((value, offset)) = fm.get("blocks") else {
        return Ok(None);
    };
    let bad = |why: String| {
        TemplateError::new(
            Location::of(file, text, offset),
            ErrorKind::BadValue {
                key: "blocks".into(),
                value: value.into(),
                why,
            },
        )
    };
    let mut blocks: Vec<String> = Vec::new();
    for b in value.split(',').map(str::trim).filter(|b| !b.is_empty()) {
        if !b.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(bad(format!(
                "block `{b}`: a block name is letters, digits and `_`"
            )));
        }
        if blocks.iter().any(|x| x == b) {
            return Err(bad(format!("block `{b}` is named twice")));
        }
        blocks.push(b.to_string());
    }
    if blocks.is_empty() {
        return Err(bad("name at least one block".into()));
    }
    if blocks.len() > MAX_BLOCKS {
        return Err(bad(format!(
            "{} blocks; a family has at most {MAX_BLOCKS} ({} variants)",
            blocks.len(),
            1 << MAX_BLOCKS
        )));
    }
    Ok(Some(blocks))
}

/// A mark line: `Some((true, name))` opens block `name`, `Some((false, name))` ends it.
fn mark(line: &str) -> Option<(bool, &str)> {
    let inner = line
        .trim()
        .strip_prefix("<!--")?
        .strip_suffix("-->")?
        .trim();
    let (word, name) = inner.split_once(char::is_whitespace)?;
    let open = match word {
        "block" => true,
        "end" => false,
        _ => return None,
    };
    Some((open, name.trim()))
}

/// The variant of the family `text` (file `file`, front matter `fm`,
/// declared `blocks`) named `name` that keeps the blocks `on`.
pub fn resolve(
    file: &str,
    text: &str,
    fm: &FrontMatter,
    blocks: &[String],
    name: &str,
    on: &[String],
) -> Result<Resolved, TemplateError> {
    let name_line = fm.get("name").map(|(_, o)| o);
    let blocks_line = fm.get("blocks").map(|(_, o)| o);
    let markers_line = fm.get("markers").map(|(_, o)| o);
    let mut body_lines: Vec<(usize, &str)> = Vec::new();
    let mut head: Vec<(usize, usize, &str)> = Vec::new();
    let mut open: Option<(&str, usize)> = None;
    let mut used: Vec<&str> = Vec::new();
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let start = offset;
        offset += line.len();
        if start < fm.body_offset {
            head.push((i + 1, start, line));
            continue;
        }
        let at = || Location::of(file, text, start);
        let bad = |why: String, hint: String| {
            TemplateError::new(
                at(),
                ErrorKind::BadValue {
                    key: "blocks".into(),
                    value: line.trim().into(),
                    why,
                },
            )
            .with_hint(hint)
        };
        match mark(line) {
            Some((true, b)) => {
                if !blocks.iter().any(|x| x == b) {
                    let hint = match closest(b, blocks.iter().map(String::as_str)) {
                        Some(c) => format!("did you mean `{c}`?"),
                        None => format!("the front matter declares: {}", blocks.join(", ")),
                    };
                    return Err(bad(
                        format!("block `{b}` is not declared in `blocks:`"),
                        hint,
                    ));
                }
                if let Some((o, _)) = open {
                    return Err(bad(
                        format!("block `{b}` opens inside block `{o}`"),
                        format!("end `{o}` first with `<!-- end {o} -->`; blocks do not nest"),
                    ));
                }
                open = Some((b, i + 1));
                used.push(b);
            }
            Some((false, b)) => match open {
                Some((o, _)) if o == b => open = None,
                Some((o, _)) => {
                    return Err(bad(
                        format!("`end {b}` inside block `{o}`"),
                        format!("end it with `<!-- end {o} -->`"),
                    ));
                }
                None => {
                    return Err(bad(
                        format!("`end {b}` without `<!-- block {b} -->` before it"),
                        "open the block before ending it".into(),
                    ));
                }
            },
            None => {
                if open.is_none_or(|(o, _)| on.iter().any(|x| x == o)) {
                    body_lines.push((i + 1, line));
                }
            }
        }
    }
    if let Some((o, line)) = open {
        return Err(TemplateError::new(
            Location {
                file: file.to_string(),
                line,
                column: 1,
            },
            ErrorKind::BadValue {
                key: "blocks".into(),
                value: format!("<!-- block {o} -->"),
                why: format!("block `{o}` is never ended"),
            },
        )
        .with_hint(format!("add a line `<!-- end {o} -->` after the block")));
    }
    if let Some(b) = blocks.iter().find(|b| !used.contains(&b.as_str())) {
        let o = blocks_line.unwrap_or(0);
        return Err(TemplateError::new(
            Location::of(file, text, o),
            ErrorKind::BadValue {
                key: "blocks".into(),
                value: b.clone(),
                why: format!("block `{b}` is declared but never marked in the body"),
            },
        )
        .with_hint(format!(
            "put its lines between `<!-- block {b} -->` and `<!-- end {b} -->`"
        )));
    }
    let body: String = body_lines.iter().map(|(_, l)| *l).collect();
    let mut out = Resolved {
        text: String::new(),
        lines: Vec::new(),
    };
    let mut push = |line_no: usize, line: &str| {
        out.text.push_str(line);
        out.lines.push(line_no);
    };
    for (line_no, start, line) in head {
        let named_here = match name_line {
            Some(o) => o == start,
            None => blocks_line == Some(start),
        };
        if named_here {
            push(line_no, &format!("name: {name}\n"));
        } else if blocks_line == Some(start) {
            continue;
        } else if markers_line == Some(start) {
            let (value, _) = fm.get("markers").unwrap_or(("", 0));
            let kept: Vec<&str> = value
                .split(',')
                .map(str::trim)
                .filter(|m| !m.is_empty() && body.contains(&format!("<{m}>")))
                .collect();
            push(line_no, &format!("markers: {}\n", kept.join(", ")));
        } else {
            push(line_no, line);
        }
    }
    for (line_no, line) in body_lines {
        push(line_no, line);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::template::Template;
    use std::path::Path;

    const FAMILY: &str = "---\ndescription: d\nblocks: example, rules\ndialect: markers\nmarkers: task_name, instruction\n---\nIntro\n<!-- block example -->\nExample for <task_name>\n<!-- end example -->\n<!-- block rules -->\nRule one\n<!-- end rules -->\nTask <instruction>\n";

    fn path() -> &'static Path {
        Path::new("templates/virtualhome/goal_interpretation/fam.md")
    }

    #[test]
    fn names_are_stable_and_every_subset_is_listed() {
        let blocks = vec!["example".to_string(), "rules".to_string()];
        let names: Vec<String> = subsets(&blocks)
            .iter()
            .map(|on| variant_name("fam", on))
            .collect();
        assert_eq!(
            names,
            ["fam", "fam+example", "fam+rules", "fam+example+rules"]
        );
    }

    #[test]
    fn a_variant_keeps_its_blocks_and_drops_the_rest() {
        let t = Template::parse(path(), FAMILY).unwrap();
        let v = t.variant.as_ref().unwrap();
        assert_eq!(t.meta.name, "fam");
        assert_eq!(v.blocks, ["example", "rules"]);
        assert_eq!(
            v.text,
            "---\ndescription: d\nname: fam\ndialect: markers\nmarkers: instruction\n---\nIntro\nTask <instruction>\n"
        );
        let e = t.with_blocks(&["example".into()]).unwrap();
        assert_eq!(e.meta.name, "fam+example");
        let mut vars = crate::template::Vars::default();
        vars.set("task_name", "T".into());
        vars.set("instruction", "I".into());
        assert_eq!(
            e.render("x", &vars).unwrap().user,
            "Intro\nExample for T\nTask I\n"
        );
        // A variant's text compiles on its own, as an exported copy does.
        let again = Template::parse(path(), &e.variant.as_ref().unwrap().text).unwrap();
        assert_eq!(again.meta.name, "fam+example");
        assert_eq!(
            again.render("x", &vars).unwrap(),
            e.render("x", &vars).unwrap()
        );
        assert!(t.with_blocks(&["nope".into()]).is_err());
    }

    #[test]
    fn errors_in_a_block_point_into_the_family_file() {
        let text = FAMILY.replace("Rule one", "Rule <goal_str>");
        let e = Template::parse(path(), &text).unwrap_err();
        assert_eq!(e.at.line, 12, "{e}");
        let e = Template::parse(path(), &FAMILY.replace("<!-- end rules -->\n", "")).unwrap_err();
        assert!(e.to_string().contains("never ended"), "{e}");
        let e = Template::parse(path(), &FAMILY.replace("block rules", "block rule")).unwrap_err();
        assert!(e.to_string().contains("did you mean `rules`"), "{e}");
        let e = Template::parse(
            path(),
            &FAMILY.replace("example, rules", "example, rules, extra"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("never marked"), "{e}");
        let nested = FAMILY.replace("<!-- end example -->\n", "");
        let e = Template::parse(path(), &nested).unwrap_err();
        assert!(e.to_string().contains("do not nest"), "{e}");
    }
}
