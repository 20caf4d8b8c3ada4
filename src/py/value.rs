//! The one Python value model of the crate: what a reply's literal display
//! evaluates to (`literal`), what `json.load` makes of a JSON text
//! ([`PyVal::from_json`]), and the values the organizers' prompt generators
//! print (`template::vars`); one `repr` / `str` for all of them.

use super::{repr_float, repr_str};
use serde_json::Value;

/// A Python value.
#[derive(Debug, Clone, PartialEq)]
pub enum PyVal {
    None,
    Bool(bool),
    /// Python's int as far as eaiw reads one: every JSON integer (`i64` and
    /// `u64`); a literal display's ints up to `i64` (larger ones are read as
    /// floats, a documented deviation of `literal`).
    Int(i128),
    Float(f64),
    Str(String),
    Bytes(Vec<u8>),
    List(Vec<PyVal>),
    Tuple(Vec<PyVal>),
    /// A set in the iteration order the caller determined.
    Set(Vec<PyVal>),
    /// A dict in insertion order.
    Dict(Vec<(PyVal, PyVal)>),
}

impl PyVal {
    pub fn str(s: impl Into<String>) -> PyVal {
        PyVal::Str(s.into())
    }

    /// A list of strings.
    pub fn strs<S: AsRef<str>>(items: impl IntoIterator<Item = S>) -> PyVal {
        PyVal::List(items.into_iter().map(|s| PyVal::str(s.as_ref())).collect())
    }

    /// What `json.load` makes of `v`: objects as dicts in file key order,
    /// integers as ints, other numbers as floats.
    pub fn from_json(v: &Value) -> PyVal {
        match v {
            Value::Null => PyVal::None,
            Value::Bool(b) => PyVal::Bool(*b),
            Value::Number(n) => match n.as_i64().map(i128::from).or(n.as_u64().map(i128::from)) {
                Some(i) => PyVal::Int(i),
                None => PyVal::Float(n.as_f64().unwrap_or(f64::NAN)),
            },
            Value::String(s) => PyVal::Str(s.clone()),
            Value::Array(a) => PyVal::List(a.iter().map(PyVal::from_json).collect()),
            Value::Object(o) => PyVal::Dict(
                o.iter()
                    .map(|(k, x)| (PyVal::Str(k.clone()), PyVal::from_json(x)))
                    .collect(),
            ),
        }
    }

    /// `d[key]` for a string key of a dict (the last duplicate wins).
    pub fn get(&self, key: &str) -> Option<&PyVal> {
        match self {
            PyVal::Dict(items) => items
                .iter()
                .rev()
                .find(|(k, _)| matches!(k, PyVal::Str(s) if s == key))
                .map(|(_, v)| v),
            _ => None,
        }
    }

    /// Whether the value can be a set member (`x in some_set` raises otherwise).
    pub fn hashable(&self) -> bool {
        match self {
            PyVal::List(_) | PyVal::Set(_) | PyVal::Dict(_) => false,
            PyVal::Tuple(items) => items.iter().all(PyVal::hashable),
            _ => true,
        }
    }

    /// `str(x)`: a string itself, anything else its `repr`.
    pub fn to_py_str(&self) -> String {
        match self {
            PyVal::Str(s) => s.clone(),
            other => other.repr(),
        }
    }

    /// `repr(x)`.
    pub fn repr(&self) -> String {
        let mut out = String::new();
        self.write_repr(&mut out);
        out
    }

    fn write_repr(&self, out: &mut String) {
        match self {
            PyVal::None => out.push_str("None"),
            PyVal::Bool(b) => out.push_str(if *b { "True" } else { "False" }),
            PyVal::Int(i) => out.push_str(&i.to_string()),
            PyVal::Float(f) => out.push_str(&repr_float(*f)),
            PyVal::Str(s) => out.push_str(&repr_str(s)),
            PyVal::Bytes(b) => {
                out.push('b');
                out.push_str(&repr_str(&String::from_utf8_lossy(b)));
            }
            PyVal::List(items) => seq(out, "[", "]", items),
            PyVal::Tuple(items) if items.len() == 1 => {
                out.push('(');
                items[0].write_repr(out);
                out.push_str(",)");
            }
            PyVal::Tuple(items) => seq(out, "(", ")", items),
            PyVal::Set(items) if items.is_empty() => out.push_str("set()"),
            PyVal::Set(items) => seq(out, "{", "}", items),
            PyVal::Dict(items) => {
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

fn seq(out: &mut String, open: &str, close: &str, items: &[PyVal]) {
    out.push_str(open);
    for (i, item) in items.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        item.write_repr(out);
    }
    out.push_str(close);
}

/// `str(list_of_strings)`.
pub fn str_list<S: AsRef<str>>(items: &[S]) -> String {
    PyVal::strs(items.iter().map(AsRef::as_ref)).repr()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn containers_print_like_python() {
        let v = PyVal::List(vec![
            PyVal::str("not"),
            PyVal::strs(["inside", "a.n.01_1"]),
            PyVal::Int(3),
            PyVal::None,
        ]);
        assert_eq!(v.repr(), "['not', ['inside', 'a.n.01_1'], 3, None]");
        let d = PyVal::Dict(vec![(PyVal::str("k"), PyVal::Set(vec![PyVal::str("x")]))]);
        assert_eq!(d.repr(), "{'k': {'x'}}");
        assert_eq!(PyVal::Set(vec![]).repr(), "set()");
        assert_eq!(PyVal::List(vec![]).repr(), "[]");
        let t = PyVal::Tuple(vec![PyVal::Float(0.5)]);
        assert_eq!(t.repr(), "(0.5,)");
        assert_eq!(PyVal::Tuple(vec![t.clone(), t]).repr(), "((0.5,), (0.5,))");
        assert_eq!(PyVal::Bytes(b"it's".to_vec()).repr(), "b\"it's\"");
        assert_eq!(PyVal::str("x").to_py_str(), "x");
        assert_eq!(str_list(&["a", "b"]), "['a', 'b']");
    }

    #[test]
    fn json_load_keeps_every_integer_an_int() {
        let v = PyVal::from_json(&json!([u64::MAX, -1, 1.5, 1e300, {"k": null}]));
        assert_eq!(
            v.repr(),
            "[18446744073709551615, -1, 1.5, 1e+300, {'k': None}]"
        );
    }
}
