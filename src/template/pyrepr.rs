//! Python's `str()` / `repr()` of the values the organizers' prompt generators
//! print (strings, ints, lists, dicts, sets), and `json.dumps(..., indent=4)`,
//! reproduced byte for byte.

use std::fmt::Write;

/// A Python value, as far as the prompt generators print one.
#[derive(Debug, Clone, PartialEq)]
pub enum Py {
    None,
    Bool(bool),
    Int(i64),
    Str(String),
    List(Vec<Py>),
    /// A dict in insertion order.
    Dict(Vec<(Py, Py)>),
    /// A set in the iteration order the caller determined.
    Set(Vec<Py>),
}

impl Py {
    pub fn str(s: impl Into<String>) -> Py {
        Py::Str(s.into())
    }

    /// A list of strings.
    pub fn strs<S: AsRef<str>>(items: impl IntoIterator<Item = S>) -> Py {
        Py::List(items.into_iter().map(|s| Py::str(s.as_ref())).collect())
    }

    /// `repr(self)`; equal to `str(self)` for everything but a top-level string.
    pub fn repr(&self) -> String {
        let mut out = String::new();
        self.write_repr(&mut out);
        out
    }

    fn write_repr(&self, out: &mut String) {
        match self {
            Py::None => out.push_str("None"),
            Py::Bool(b) => out.push_str(if *b { "True" } else { "False" }),
            Py::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Py::Str(s) => out.push_str(&repr_str(s)),
            Py::List(items) => seq(out, "[", "]", items),
            Py::Set(items) if items.is_empty() => out.push_str("set()"),
            Py::Set(items) => seq(out, "{", "}", items),
            Py::Dict(items) => {
                out.push('{');
                for (i, (k, v)) in items.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    k.write_repr(out);
                    out.push_str(": ");
                    v.write_repr(out);
                }
                out.push('}');
            }
        }
    }
}

fn seq(out: &mut String, open: &str, close: &str, items: &[Py]) {
    out.push_str(open);
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        item.write_repr(out);
    }
    out.push_str(close);
}

/// `repr(s)` of a Python 3 `str`: single quotes unless the text has `'` and no `"`.
pub use crate::py::repr_str;

/// `str(list_of_strings)`.
pub fn str_list<S: AsRef<str>>(items: &[S]) -> String {
    Py::strs(items.iter().map(AsRef::as_ref)).repr()
}

/// `json.dumps(value, indent=4)` with Python's defaults (`ensure_ascii=True`).
pub fn json_dumps_indent4(value: &serde_json::Value) -> String {
    let mut out = String::new();
    dump(value, 0, &mut out);
    out
}

fn dump(v: &serde_json::Value, depth: usize, out: &mut String) {
    use serde_json::Value;
    let pad = |out: &mut String, d: usize| {
        out.push('\n');
        out.push_str(&" ".repeat(4 * d));
    };
    match v {
        Value::Null => out.push_str("null"),
        Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Value::Number(n) => out.push_str(&n.to_string()),
        Value::String(s) => json_str(s, out),
        Value::Array(items) if items.is_empty() => out.push_str("[]"),
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                pad(out, depth + 1);
                dump(item, depth + 1, out);
            }
            pad(out, depth);
            out.push(']');
        }
        Value::Object(map) if map.is_empty() => out.push_str("{}"),
        Value::Object(map) => {
            out.push('{');
            for (i, (k, item)) in map.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                pad(out, depth + 1);
                json_str(k, out);
                out.push_str(": ");
                dump(item, depth + 1, out);
            }
            pad(out, depth);
            out.push('}');
        }
    }
}

fn json_str(s: &str, out: &mut String) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\x08' => out.push_str("\\b"),
            '\x0c' => out.push_str("\\f"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn string_quotes_follow_python() {
        assert_eq!(repr_str("abc"), "'abc'");
        assert_eq!(repr_str("it's"), "\"it's\"");
        assert_eq!(repr_str("it's \"x\""), "'it\\'s \"x\"'");
        assert_eq!(repr_str("a\\b\nc\x01"), "'a\\\\b\\nc\\x01'");
        assert_eq!(repr_str("café"), "'café'");
    }

    #[test]
    fn containers_print_like_python() {
        let v = Py::List(vec![
            Py::str("not"),
            Py::strs(["inside", "a.n.01_1"]),
            Py::Int(3),
            Py::None,
        ]);
        assert_eq!(v.repr(), "['not', ['inside', 'a.n.01_1'], 3, None]");
        let d = Py::Dict(vec![(Py::str("k"), Py::Set(vec![Py::str("x")]))]);
        assert_eq!(d.repr(), "{'k': {'x'}}");
        assert_eq!(Py::Set(vec![]).repr(), "set()");
        assert_eq!(Py::List(vec![]).repr(), "[]");
    }

    #[test]
    fn json_dumps_matches_python_indent_and_ascii() {
        let v = json!({"Task Name": "a", "Goal Instructions": "é\"x\"", "l": [1, []], "e": {}});
        assert_eq!(
            json_dumps_indent4(&v),
            "{\n    \"Task Name\": \"a\",\n    \"Goal Instructions\": \"\\u00e9\\\"x\\\"\",\n    \"l\": [\n        1,\n        []\n    ],\n    \"e\": {}\n}"
        );
    }
}
