//! `extract_json` and `repair_json`, and the JSON writer the post-processing
//! steps share.
//!
//! `extract_json` takes the first code fence holding a JSON value, then the
//! outermost balanced `{…}` / `[…]` in it (brackets inside strings, single-
//! or double-quoted, do not count): the one value that reads as JSON or as a
//! Python literal (a truncated tail from the first unclosed bracket to the
//! end when that is longer), else that tail. No value that reads (script
//! lines `[WALK] <sink> (1)`), several that read, or a value right after a
//! quoted key (VirtualHome's `"WALK": […], "FIND": […]` pairs, which the
//! official pattern reads): the text is left as it is.
//!
//! `repair_json` leaves valid JSON as it is, except that `' [ ] { }` inside
//! strings are written as `\u0027` … escapes: the official parsers turn every
//! `'` into `"` (`"don't"` would break the JSON) and cut at the first `]` or
//! brace-free `{…}`, while `json.loads` and Python read the escapes back as the
//! same characters. Otherwise it removes trailing commas (outside strings),
//! and failing that reads the text with the Python literal parser
//! (`py::literal`: single quotes, `True`/`False`/`None`, tuples, comments) and
//! writes the value as JSON, duplicate keys and order kept. Never a text
//! replacement over the whole reply.

use super::Change;
use crate::py::PyVal;
use crate::py::literal::eval_literal;
use serde_json::Value;

/// Where one character of a left-to-right scan of JSON text stands with
/// respect to `"…"` strings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Place {
    /// Outside every string, not a quote.
    Outside,
    /// A string's opening or closing `"`.
    Quote,
    /// Inside a string: a `\` or the character it escapes.
    Escape,
    /// Inside a string, any other character.
    Content,
}

/// The `"…"` string state of a scan, fed one character at a time.
#[derive(Debug, Default)]
pub(super) struct Strings {
    inside: bool,
    escaped: bool,
}

impl Strings {
    /// Where `c`, the next character, stands.
    pub(super) fn feed(&mut self, c: char) -> Place {
        if !self.inside {
            self.inside = c == '"';
            return if self.inside {
                Place::Quote
            } else {
                Place::Outside
            };
        }
        match (self.escaped, c) {
            (true, _) => {
                self.escaped = false;
                Place::Escape
            }
            (false, '\\') => {
                self.escaped = true;
                Place::Escape
            }
            (false, '"') => {
                self.inside = false;
                Place::Quote
            }
            _ => Place::Content,
        }
    }

    /// Whether the scan ended inside a string.
    pub(super) fn open(&self) -> bool {
        self.inside
    }
}

/// The end (exclusive byte offset) of the balanced value opening at `start`
/// (a `{` or `[`), or `None` when it is not closed. Quotes of both kinds open
/// strings; a mismatched closing bracket ends the search.
fn balanced_end(text: &str, start: usize) -> Option<usize> {
    let mut stack = Vec::new();
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for (i, c) in text[start..].char_indices() {
        if let Some(q) = quote {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, c) if c == q => quote = None,
                _ => {}
            }
            continue;
        }
        match c {
            '"' | '\'' => quote = Some(c),
            '{' => stack.push('}'),
            '[' => stack.push(']'),
            '}' | ']' => {
                if stack.pop() != Some(c) {
                    return None;
                }
                if stack.is_empty() {
                    return Some(start + i + 1);
                }
            }
            _ => {}
        }
    }
    None
}

/// Whether `text` reads as JSON (trailing commas allowed) or as a Python literal.
fn reads(text: &str) -> bool {
    serde_json::from_str::<Value>(text).is_ok()
        || serde_json::from_str::<Value>(&strip_trailing_commas(text).0).is_ok()
        || eval_literal(text).is_ok()
}

/// The body of the first ``` fence that holds a `{` or `[` (to the end when unclosed).
fn fence_body(text: &str) -> Option<(usize, usize)> {
    let mut from = 0;
    while let Some(i) = text[from..].find("```") {
        let open = from + i + 3;
        let body_start = match text[open..].find('\n') {
            Some(n)
                if text[open..open + n]
                    .trim()
                    .chars()
                    .all(char::is_alphanumeric) =>
            {
                open + n + 1
            }
            _ => open,
        };
        let body_end = text[body_start..]
            .find("```")
            .map_or(text.len(), |j| body_start + j);
        if text[body_start..body_end].contains(['{', '[']) {
            return Some((body_start, body_end));
        }
        from = (body_end + 3).min(text.len());
        if body_end == text.len() {
            break;
        }
    }
    None
}

/// The span of the JSON value in `text[lo..hi]` (see the module doc); `None`
/// when the region holds no value that reads and no truncated one, several
/// that read, or the value is that of a quoted key outside it (`"WALK": […], "FIND": […]` pairs: not one value in prose).
fn value_span(text: &str, lo: usize, hi: usize) -> Option<(usize, usize)> {
    let region = &text[..hi];
    let mut balanced: Vec<(usize, usize)> = Vec::new();
    let mut tail = None;
    let mut at = lo;
    while let Some(i) = region[at..].find(['{', '[']) {
        let start = at + i;
        match balanced_end(region, start) {
            Some(end) => {
                balanced.push((start, end));
                at = end;
            }
            None => {
                tail = Some((start, hi));
                break;
            }
        }
    }
    let len = |(a, b): (usize, usize)| b - a;
    let readable: Vec<(usize, usize)> = balanced
        .iter()
        .copied()
        .filter(|&(a, b)| reads(&text[a..b]))
        .collect();
    let span = match (readable.as_slice(), tail) {
        ([one], Some(t)) if len(t) > len(*one) => t,
        ([one], _) => *one,
        ([], Some(t)) => t,
        _ => return None,
    };
    let before = text[lo..span.0].trim_end();
    let keyed = before
        .strip_suffix(':')
        .is_some_and(|k| k.trim_end().ends_with(['"', '\'']));
    (!keyed).then_some(span)
}

pub fn extract_json(text: &str) -> Change {
    let (lo, hi, fenced) = match fence_body(text) {
        Some((a, b)) => (a, b, true),
        None => (0, text.len(), false),
    };
    let Some((a, b)) = value_span(text, lo, hi) else {
        return Change::none(text);
    };
    let before = text[..a].trim().len();
    let after = text[b..].trim().len();
    if before == 0 && after == 0 {
        return Change::none(text);
    }
    let mut notes = Vec::new();
    if fenced {
        notes.push("took the code fence's body".to_string());
    }
    notes.push(format!(
        "dropped {before} characters before and {after} after the JSON value"
    ));
    if balanced_end(text, a) != Some(b) {
        notes.push("the value is not closed (kept to the end)".into());
    }
    Change::to(text[a..b].to_string(), notes.join("; "))
}

/// Removes each `,` followed (after whitespace) by `}` or `]`, outside strings.
fn strip_trailing_commas(text: &str) -> (String, usize) {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let (mut strings, mut removed) = (Strings::default(), 0);
    for (i, &c) in chars.iter().enumerate() {
        if strings.feed(c) == Place::Outside && c == ',' {
            let next = chars[i + 1..].iter().find(|c| !c.is_whitespace());
            if matches!(next, Some('}' | ']')) {
                removed += 1;
                continue;
            }
        }
        out.push(c);
    }
    (out, removed)
}

/// The characters written as `\uXXXX` inside strings (see the module doc).
const ESCAPED: [char; 5] = ['\'', '[', ']', '{', '}'];

/// `valid` (a valid JSON text) with [`ESCAPED`] characters inside strings
/// written as escapes, and how many were.
fn escape_in_strings(valid: &str) -> (String, usize) {
    let mut out = String::with_capacity(valid.len());
    let (mut strings, mut count) = (Strings::default(), 0);
    for c in valid.chars() {
        if strings.feed(c) == Place::Content && ESCAPED.contains(&c) {
            out.push_str(&format!("\\u{:04x}", c as u32));
            count += 1;
            continue;
        }
        out.push(c);
    }
    (out, count)
}

/// A JSON string literal of `s`, with [`ESCAPED`] characters as escapes.
pub fn write_str(s: &str, out: &mut String) {
    let quoted = serde_json::to_string(s).expect("a string serializes");
    out.push_str(&escape_in_strings(&quoted).0);
}

/// `v` as JSON (`json.dumps` separators; tuples and sets as arrays, bytes and
/// non-string keys as strings, NaN and infinities as `null`).
pub fn write_json(v: &PyVal, out: &mut String) {
    let seq = |items: &[PyVal], out: &mut String| {
        out.push('[');
        for (i, x) in items.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            write_json(x, out);
        }
        out.push(']');
    };
    match v {
        PyVal::None => out.push_str("null"),
        PyVal::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        PyVal::Int(i) => out.push_str(&i.to_string()),
        PyVal::Float(f) if f.is_finite() => {
            out.push_str(&serde_json::to_string(f).expect("a finite float serializes"))
        }
        PyVal::Float(_) => out.push_str("null"),
        PyVal::Str(s) => write_str(s, out),
        PyVal::Bytes(b) => write_str(&String::from_utf8_lossy(b), out),
        PyVal::List(items) | PyVal::Tuple(items) | PyVal::Set(items) => seq(items, out),
        PyVal::Dict(items) => {
            out.push('{');
            for (i, (k, x)) in items.iter().enumerate() {
                if i > 0 {
                    out.push_str(", ");
                }
                write_str(&k.to_py_str(), out);
                out.push_str(": ");
                write_json(x, out);
            }
            out.push('}');
        }
    }
}

/// `text` read as a value: a Python literal (duplicate keys kept), else JSON
/// (whose `true` / `false` / `null` Python does not read), trailing commas allowed.
pub fn read_value(text: &str) -> Option<PyVal> {
    let text = text.trim();
    eval_literal(text)
        .ok()
        .or_else(|| {
            serde_json::from_str::<Value>(text)
                .ok()
                .map(|v| PyVal::from_json(&v))
        })
        .or_else(|| {
            serde_json::from_str::<Value>(&strip_trailing_commas(text).0)
                .ok()
                .map(|v| PyVal::from_json(&v))
        })
}

pub fn repair_json(text: &str) -> Change {
    let trimmed = text.trim();
    let escaped = |valid: &str, mut notes: Vec<String>, changed: bool| {
        let (out, n) = escape_in_strings(valid);
        if n > 0 {
            notes.push(format!(
                "{n} of ' [ ] {{ }} inside strings written as \\u escapes (the official parsers break on them)"
            ));
        }
        if notes.is_empty() && !changed {
            Change::none(text)
        } else {
            Change::to(out, notes.join("; "))
        }
    };
    if serde_json::from_str::<Value>(trimmed).is_ok() {
        return escaped(text, Vec::new(), false);
    }
    let (stripped, removed) = strip_trailing_commas(trimmed);
    if removed > 0 && serde_json::from_str::<Value>(&stripped).is_ok() {
        return escaped(
            &stripped,
            vec![format!("removed {removed} trailing comma(s)")],
            true,
        );
    }
    match eval_literal(trimmed) {
        Ok(v) => {
            let mut out = String::new();
            write_json(&v, &mut out);
            Change::to(
                out,
                "read as a Python literal (single quotes, True/False/None, trailing commas) and written as JSON",
            )
        }
        Err(_) => Change::none(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_string_scan_places_quotes_escapes_and_content() {
        use Place::*;
        let mut s = Strings::default();
        let got: Vec<Place> = r#"a"b\"c"d"#.chars().map(|c| s.feed(c)).collect();
        assert_eq!(
            got,
            [
                Outside, Quote, Content, Escape, Escape, Content, Quote, Outside
            ]
        );
        assert!(!s.open());
        s.feed('"');
        assert!(s.open());
    }

    #[test]
    fn fences_and_prose_around_the_value() {
        // Shapes of the goal-interpretation parity corpus' `malformed_json` replies.
        let c = extract_json("Sure! Here are the goals: {\"node goals\": [], \"edge goals\": []}");
        assert_eq!(c.text, "{\"node goals\": [], \"edge goals\": []}");
        assert!(c.note.unwrap().contains("25 characters before"));
        let c = extract_json(
            "Plan:\n```json\n[{\"action\": \"RIGHT_GRASP\", \"object\": \"printer_0\"}]\n```\nDone [ok].",
        );
        assert_eq!(
            c.text,
            "[{\"action\": \"RIGHT_GRASP\", \"object\": \"printer_0\"}]"
        );
        assert!(c.note.unwrap().contains("fence"));
        // A bracket in prose before the value does not win; brackets in strings do not count.
        let c = extract_json("I [carefully] checked: {\"output\": [\"GRAB(a]\", \"it's {x\"]}");
        assert_eq!(c.text, "{\"output\": [\"GRAB(a]\", \"it's {x\"]}");
    }

    #[test]
    fn several_values_or_keyed_values_are_not_cut_out() {
        // The official VirtualHome pattern reads these pairs without braces.
        let pairs = "Plan:\n\"WALK\": [\"kitchen\", 205],\n\"FIND\": [\"cup\", 3]";
        assert_eq!(extract_json(pairs), Change::none(pairs));
        let one = "\"WALK\": [\"kitchen\", 205]";
        assert_eq!(extract_json(one), Change::none(one));
        let two = "first {\"a\": 1} then {\"a\": 2}";
        assert_eq!(extract_json(two), Change::none(two));
        // Script lines (the parity corpus' malformed action sequences): `[WALK]` is no value.
        let script = "[WALK] <home_office> (319)\n[FIND] <light> (411)";
        assert_eq!(extract_json(script), Change::none(script));
    }

    #[test]
    fn a_truncated_value_is_kept_to_the_end_and_clean_json_is_unchanged() {
        let c = extract_json("Answer: {\"WALK\": [\"kitchen\", 205], \"FIND\": [\"cup");
        assert_eq!(c.text, "{\"WALK\": [\"kitchen\", 205], \"FIND\": [\"cup");
        assert!(c.note.unwrap().contains("not closed"));
        let clean = "\n{\"a\": [1, 2]}\n";
        assert_eq!(extract_json(clean), Change::none(clean));
        assert_eq!(extract_json("no json here"), Change::none("no json here"));
    }

    #[test]
    fn trailing_commas_go_and_strings_keep_their_apostrophes() {
        let c =
            repair_json("{\"edge goals\": [{\"from_name\": \"soap\",},], \"d\": \"don't, ok\",}");
        assert_eq!(
            c.text,
            "{\"edge goals\": [{\"from_name\": \"soap\"}], \"d\": \"don\\u0027t, ok\"}"
        );
        let v: Value = serde_json::from_str(&c.text).unwrap();
        assert_eq!(v["d"], "don't, ok");
        assert!(c.note.unwrap().contains("3 trailing"));
    }

    #[test]
    fn python_literals_are_read_not_replaced() {
        // The old textual repair turned "don't" into "don"t" and True inside strings into true.
        let c = repair_json(
            "{'description': \"don't stop\", 'ok': True, 'x': None, 'name': 'True Love',}",
        );
        assert_eq!(
            c.text,
            "{\"description\": \"don\\u0027t stop\", \"ok\": true, \"x\": null, \"name\": \"True Love\"}"
        );
        assert!(c.note.unwrap().contains("Python literal"));
        // Duplicate keys (VirtualHome action sequencing) survive.
        let c = repair_json("{'WALK': ['kitchen', 205], 'WALK': ['bathroom', 11]}");
        assert_eq!(
            c.text,
            "{\"WALK\": [\"kitchen\", 205], \"WALK\": [\"bathroom\", 11]}"
        );
    }

    #[test]
    fn valid_json_and_unreadable_text_are_left_alone() {
        let ok = "{\"WALK\": [\"kitchen\", 205], \"WALK\": [\"bathroom\", 11]}";
        assert_eq!(repair_json(ok), Change::none(ok));
        let bad = "{node goals= [{name= floor_lamp, state= ON}]}";
        assert_eq!(repair_json(bad), Change::none(bad));
    }
}
