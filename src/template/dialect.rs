//! The two placeholder dialects of the organizers' templates, compiled once and
//! rendered per instance:
//!
//! - `format`: Python `str.format` with named fields only: `{name}` is a
//!   variable, `{{` and `}}` are literal braces, any other brace is an error.
//! - `markers`: literal replacement of an explicit list of markers (`<name>`).
//!   Text that merely looks like a marker (`<object_name>`) stays as written.
//!   Our templates replace all markers in one left-to-right pass, so a value
//!   is never searched for markers again. The organizers chain `str.replace`
//!   calls, where a later marker is also replaced inside earlier values, and
//!   one of their markers lacks its `>`; [`Replace::Chained`] reproduces that
//!   for the `official` templates.

use super::error::{ErrorKind, Location, TemplateError, closest};
use super::vars::Vars;

/// How placeholders are written in a template body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dialect {
    Format,
    Markers {
        markers: Vec<Marker>,
        replace: Replace,
    },
}

/// One literal marker and the variable it is replaced with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Marker {
    /// The exact text replaced, e.g. `<object_in_scene>`.
    pub text: String,
    pub var: String,
}

impl Marker {
    /// The usual marker `<var>`.
    pub fn angle(var: &str) -> Marker {
        Marker {
            text: format!("<{var}>"),
            var: var.to_string(),
        }
    }
}

/// How markers are replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replace {
    /// One left-to-right pass; values are inserted as they are.
    SinglePass,
    /// `text.replace(m1, v1).replace(m2, v2)…` in list order, exactly as the organizers do.
    Chained,
}

/// A compiled template body.
#[derive(Debug, Clone)]
pub struct Body {
    parts: Parts,
}

#[derive(Debug, Clone)]
enum Parts {
    Segments(Vec<Segment>),
    Chained { text: String, markers: Vec<Marker> },
}

/// One piece of a body in text order: fixed text or a variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    Text(String),
    Var(String),
}

impl Segment {
    /// The variable's name, for a variable.
    pub fn var(&self) -> Option<&str> {
        match self {
            Segment::Var(v) => Some(v),
            Segment::Text(_) => None,
        }
    }
}

/// What compiling needs to know about the surroundings of a body.
pub struct Context<'a> {
    /// The file name for error locations.
    pub file: &'a str,
    /// The whole file text and the byte offset where the body starts in it.
    pub file_text: &'a str,
    pub body_offset: usize,
    /// `env/task` for messages.
    pub pair: String,
    /// The variable names the pair offers.
    pub known: &'a [&'a str],
}

impl Context<'_> {
    fn at(&self, body_pos: usize) -> Location {
        Location::of(self.file, self.file_text, self.body_offset + body_pos)
    }

    fn unknown(&self, name: &str, body_pos: usize) -> TemplateError {
        let err = TemplateError::new(
            self.at(body_pos),
            ErrorKind::UnknownPlaceholder {
                name: name.to_string(),
                pair: self.pair.clone(),
            },
        );
        match closest(name, self.known.iter().copied()) {
            Some(c) => err.with_hint(format!("did you mean `{c}`?")),
            None => err.with_hint(format!(
                "variables of {}: {} (`eaiw templates list` shows them)",
                self.pair,
                self.known.join(", ")
            )),
        }
    }
}

impl Body {
    /// Compiles `text` (the body of a template) in `dialect`.
    pub fn compile(text: &str, dialect: &Dialect, cx: &Context) -> Result<Body, TemplateError> {
        match dialect {
            Dialect::Format => compile_format(text, cx),
            Dialect::Markers {
                markers,
                replace: Replace::Chained,
            } => {
                for m in markers {
                    if !cx.known.contains(&m.var.as_str()) {
                        return Err(cx.unknown(&m.var, 0));
                    }
                }
                Ok(Body {
                    parts: Parts::Chained {
                        text: text.to_string(),
                        markers: markers.clone(),
                    },
                })
            }
            Dialect::Markers {
                markers,
                replace: Replace::SinglePass,
            } => compile_markers(text, markers, cx),
        }
    }

    /// The variables the body uses, in order of first use.
    pub fn variables(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        let names: Vec<&str> = match &self.parts {
            Parts::Segments(s) => s.iter().filter_map(Segment::var).collect(),
            Parts::Chained { markers, .. } => markers.iter().map(|m| m.var.as_str()).collect(),
        };
        for n in names {
            if !out.contains(&n) {
                out.push(n);
            }
        }
        out
    }

    /// The variable values that, filled in, give `rendered`: the inverse of
    /// [`render`](Self::render), matching each fixed text at its next
    /// occurrence. `None` when `rendered` does not have the body's shape.
    pub fn extract(&self, rendered: &str) -> Option<Vec<(String, String)>> {
        extract_segments(&self.segments(), rendered)
    }

    /// Like [`extract`](Self::extract), but only the last line of the text
    /// before the first variable must match (at its last occurrence): the
    /// organizers' prompts and the template versions they ship differ there.
    pub fn extract_after_preamble(&self, rendered: &str) -> Option<Vec<(String, String)>> {
        let mut segments = self.segments();
        let Some(Segment::Text(first)) = segments.first() else {
            return self.extract(rendered);
        };
        let trimmed = first.trim_end_matches('\n');
        let anchor = first[trimmed.rfind('\n').map_or(0, |i| i + 1)..].to_string();
        let start = rendered.rfind(anchor.as_str())?;
        segments[0] = Segment::Text(anchor);
        extract_segments(&segments, &rendered[start..])
    }

    /// The body's pieces in text order (a chained body's markers found left to right).
    pub fn segments(&self) -> Vec<Segment> {
        match &self.parts {
            Parts::Segments(s) => s.clone(),
            Parts::Chained { text, markers } => split_at_markers(text, markers),
        }
    }

    /// The body with `vars` filled in; `Err(name)` names the first variable without a value.
    pub fn render(&self, vars: &Vars) -> Result<String, String> {
        match &self.parts {
            Parts::Segments(segments) => {
                let mut out = String::new();
                for s in segments {
                    match s {
                        Segment::Text(t) => out.push_str(t),
                        Segment::Var(v) => out.push_str(vars.get(v).ok_or_else(|| v.clone())?),
                    }
                }
                Ok(out)
            }
            Parts::Chained { text, markers } => {
                let mut out = text.clone();
                for m in markers {
                    let value = vars.get(&m.var).ok_or_else(|| m.var.clone())?;
                    out = out.replace(&m.text, value);
                }
                Ok(out)
            }
        }
    }
}

/// The values of the variables between the fixed texts of `segments` in `rendered`.
fn extract_segments(segments: &[Segment], rendered: &str) -> Option<Vec<(String, String)>> {
    let mut out = Vec::new();
    let mut rest = rendered;
    let mut pending: Option<String> = None;
    for seg in segments {
        match seg {
            Segment::Text(t) => {
                let at = if pending.is_some() {
                    rest.find(t.as_str())?
                } else if rest.starts_with(t.as_str()) {
                    0
                } else {
                    return None;
                };
                if let Some(var) = pending.take() {
                    out.push((var, rest[..at].to_string()));
                }
                rest = &rest[at + t.len()..];
            }
            Segment::Var(v) => {
                if pending.is_some() {
                    return None;
                }
                pending = Some(v.clone());
            }
        }
    }
    match pending {
        Some(var) => out.push((var, rest.to_string())),
        None if !rest.is_empty() => return None,
        None => {}
    }
    Some(out)
}

/// The segments of a chained-marker text, markers found left to right.
fn split_at_markers(text: &str, markers: &[Marker]) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut literal = String::new();
    let mut i = 0;
    while i < text.len() {
        if let Some(m) = markers.iter().find(|m| text[i..].starts_with(&m.text)) {
            if !literal.is_empty() {
                out.push(Segment::Text(std::mem::take(&mut literal)));
            }
            out.push(Segment::Var(m.var.clone()));
            i += m.text.len();
            continue;
        }
        let ch = text[i..].chars().next().expect("inside the text");
        literal.push(ch);
        i += ch.len_utf8();
    }
    if !literal.is_empty() {
        out.push(Segment::Text(literal));
    }
    out
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

fn compile_format(text: &str, cx: &Context) -> Result<Body, TemplateError> {
    let mut segments = Vec::new();
    let mut literal = String::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' if bytes.get(i + 1) == Some(&b'{') => {
                literal.push('{');
                i += 2;
            }
            b'}' if bytes.get(i + 1) == Some(&b'}') => {
                literal.push('}');
                i += 2;
            }
            b'}' => {
                return Err(
                    TemplateError::new(cx.at(i), ErrorKind::UnbalancedBrace('}'))
                        .with_hint("write `}}` for a literal `}`"),
                );
            }
            b'{' => {
                let close = text[i + 1..].find('}').map(|j| i + 1 + j);
                let open_inside = text[i + 1..close.unwrap_or(text.len())].find('{');
                let Some(close) = close.filter(|_| open_inside.is_none()) else {
                    return Err(TemplateError::new(cx.at(i), ErrorKind::UnclosedPlaceholder)
                        .with_hint(
                            "close the placeholder with `}`, or write `{{` for a literal `{`",
                        ));
                };
                let field = &text[i + 1..close];
                if !is_identifier(field) {
                    return Err(TemplateError::new(
                        cx.at(i),
                        ErrorKind::UnsupportedField(field.to_string()),
                    )
                    .with_hint(
                        "write `{{` and `}}` for literal braces (JSON examples need them)",
                    ));
                }
                if !cx.known.contains(&field) {
                    return Err(cx.unknown(field, i + 1));
                }
                if !literal.is_empty() {
                    segments.push(Segment::Text(std::mem::take(&mut literal)));
                }
                segments.push(Segment::Var(field.to_string()));
                i = close + 1;
            }
            _ => {
                let ch = text[i..].chars().next().expect("inside the text");
                literal.push(ch);
                i += ch.len_utf8();
            }
        }
    }
    if !literal.is_empty() {
        segments.push(Segment::Text(literal));
    }
    Ok(Body {
        parts: Parts::Segments(segments),
    })
}

fn compile_markers(text: &str, markers: &[Marker], cx: &Context) -> Result<Body, TemplateError> {
    for m in markers {
        if !cx.known.contains(&m.var.as_str()) {
            return Err(cx.unknown(&m.var, 0));
        }
    }
    let mut by_length: Vec<&Marker> = markers.iter().collect();
    by_length.sort_by_key(|m| std::cmp::Reverse(m.text.len()));
    let mut used = vec![false; markers.len()];
    let mut segments = Vec::new();
    let mut literal = String::new();
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        if let Some(m) = by_length.iter().find(|m| rest.starts_with(&m.text)) {
            if let Some(k) = markers.iter().position(|x| x == *m) {
                used[k] = true;
            }
            if !literal.is_empty() {
                segments.push(Segment::Text(std::mem::take(&mut literal)));
            }
            segments.push(Segment::Var(m.var.clone()));
            i += m.text.len();
            continue;
        }
        if let Some(inner) = rest.strip_prefix('<')
            && let Some(end) = inner.find('>')
            && cx.known.contains(&&inner[..end])
        {
            return Err(TemplateError::new(
                cx.at(i),
                ErrorKind::UnlistedMarker(inner[..end].to_string()),
            )
            .with_hint(format!(
                "add `{}` to `markers:` in the front matter, or reword the text",
                &inner[..end]
            )));
        }
        let ch = rest.chars().next().expect("inside the text");
        literal.push(ch);
        i += ch.len_utf8();
    }
    if let Some(k) = used.iter().position(|u| !u) {
        return Err(
            TemplateError::new(cx.at(0), ErrorKind::UnusedMarker(markers[k].var.clone()))
                .with_hint("remove it from `markers:` or use it in the body"),
        );
    }
    if !literal.is_empty() {
        segments.push(Segment::Text(literal));
    }
    Ok(Body {
        parts: Parts::Segments(segments),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const KNOWN: &[&str] = &["init_state", "target_state", "object_in_scene", "goal_str"];

    fn cx(text: &str) -> Context<'_> {
        Context {
            file: "t.md",
            file_text: text,
            body_offset: 0,
            pair: "behavior/action_sequencing".into(),
            known: KNOWN,
        }
    }

    fn vars(pairs: &[(&str, &str)]) -> Vars {
        let mut v = Vars::default();
        for (k, val) in pairs {
            v.set(k, val.to_string());
        }
        v
    }

    #[test]
    fn format_fills_fields_and_unescapes_braces() {
        let t = "{{\"a\": 1}} {init_state}|{target_state}";
        let b = Body::compile(t, &Dialect::Format, &cx(t)).unwrap();
        let out = b
            .render(&vars(&[("init_state", "{x}"), ("target_state", "y")]))
            .unwrap();
        assert_eq!(out, "{\"a\": 1} {x}|y");
        assert_eq!(b.variables(), vec!["init_state", "target_state"]);
    }

    #[test]
    fn format_errors_carry_line_column_and_hint() {
        let t = "line one\n  {init_stat}";
        let e = Body::compile(t, &Dialect::Format, &cx(t)).unwrap_err();
        assert_eq!((e.at.line, e.at.column), (2, 4));
        assert_eq!(e.hint.as_deref(), Some("did you mean `init_state`?"));
        for (t, kind) in [
            ("a } b", ErrorKind::UnbalancedBrace('}')),
            ("a { b", ErrorKind::UnclosedPlaceholder),
            ("{a {b}", ErrorKind::UnclosedPlaceholder),
            ("{0}", ErrorKind::UnsupportedField("0".into())),
            ("{x!r}", ErrorKind::UnsupportedField("x!r".into())),
            ("{\"k\": 1}", ErrorKind::UnsupportedField("\"k\": 1".into())),
        ] {
            assert_eq!(
                Body::compile(t, &Dialect::Format, &cx(t)).unwrap_err().kind,
                Box::new(kind),
                "{t}"
            );
        }
    }

    #[test]
    fn chained_markers_reproduce_python_replace_chains() {
        let markers = vec![
            Marker::angle("object_in_scene"),
            Marker {
                text: "<goal_str".into(),
                var: "goal_str".into(),
            },
        ];
        let d = Dialect::Markers {
            markers,
            replace: Replace::Chained,
        };
        let t = "<object_name> <object_in_scene>\n<goal_str>";
        let b = Body::compile(t, &d, &cx(t)).unwrap();
        let out = b
            .render(&vars(&[
                ("object_in_scene", "a <goal_str b"),
                ("goal_str", "G"),
            ]))
            .unwrap();
        // The later marker is replaced inside the earlier value too, and the
        // marker without `>` leaves the `>` of the text behind.
        assert_eq!(out, "<object_name> a G b\nG>");
    }

    #[test]
    fn extract_inverts_render() {
        let t = "A {init_state}\nB {target_state}\nC";
        let b = Body::compile(t, &Dialect::Format, &cx(t)).unwrap();
        let v = vars(&[("init_state", "x\ny"), ("target_state", "z")]);
        let got = b.extract(&b.render(&v).unwrap()).unwrap();
        assert_eq!(
            got,
            vec![
                ("init_state".to_string(), "x\ny".to_string()),
                ("target_state".to_string(), "z".to_string())
            ]
        );
        assert_eq!(b.extract("nope"), None);
    }

    #[test]
    fn single_pass_markers_insert_values_untouched() {
        let d = Dialect::Markers {
            markers: vec![Marker::angle("object_in_scene"), Marker::angle("goal_str")],
            replace: Replace::SinglePass,
        };
        let t = "<object_name> <object_in_scene>\n<goal_str>";
        let b = Body::compile(t, &d, &cx(t)).unwrap();
        let out = b
            .render(&vars(&[
                ("object_in_scene", "a <goal_str> b"),
                ("goal_str", "G"),
            ]))
            .unwrap();
        assert_eq!(out, "<object_name> a <goal_str> b\nG");
        assert_eq!(b.render(&Vars::default()), Err("object_in_scene".into()));
    }

    #[test]
    fn single_pass_markers_catch_unlisted_and_unused_markers() {
        let d = Dialect::Markers {
            markers: vec![Marker::angle("goal_str")],
            replace: Replace::SinglePass,
        };
        let t = "x\n <init_state> <goal_str>";
        let e = Body::compile(t, &d, &cx(t)).unwrap_err();
        assert_eq!(*e.kind, ErrorKind::UnlistedMarker("init_state".into()));
        assert_eq!((e.at.line, e.at.column), (2, 2));
        let t = "no markers here";
        let e = Body::compile(t, &d, &cx(t)).unwrap_err();
        assert_eq!(*e.kind, ErrorKind::UnusedMarker("goal_str".into()));
        let d = Dialect::Markers {
            markers: vec![Marker::angle("goal_sr")],
            replace: Replace::SinglePass,
        };
        let e = Body::compile("<goal_sr>", &d, &cx("<goal_sr>")).unwrap_err();
        assert_eq!(e.hint.as_deref(), Some("did you mean `goal_str`?"));
    }
}
