//! Python's dynamic operations on `json.loads` results (`len`, `x[i]`,
//! `k in x`, iteration), with the exception the official code would raise as
//! the error. Strings iterate and index by character, dicts by key.

use super::py_eq;
use serde_json::Value;

/// An exception the official code does not catch: the run aborts.
pub type Raise = String;

/// `type(v).__name__` of a `json.loads` result.
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "NoneType",
        Value::Bool(_) => "bool",
        Value::Number(n) if n.is_f64() => "float",
        Value::Number(_) => "int",
        Value::String(_) => "str",
        Value::Array(_) => "list",
        Value::Object(_) => "dict",
    }
}

/// `len(v)`.
pub fn len(v: &Value) -> Result<usize, Raise> {
    match v {
        Value::String(s) => Ok(s.chars().count()),
        Value::Array(a) => Ok(a.len()),
        Value::Object(m) => Ok(m.len()),
        other => Err(format!(
            "TypeError: object of type '{}' has no len()",
            type_name(other)
        )),
    }
}

/// `v[i]` for a non-negative int index.
pub fn index(v: &Value, i: usize) -> Result<Value, Raise> {
    match v {
        Value::String(s) => s
            .chars()
            .nth(i)
            .map(|c| Value::String(c.to_string()))
            .ok_or_else(|| "IndexError: string index out of range".to_string()),
        Value::Array(a) => a
            .get(i)
            .cloned()
            .ok_or_else(|| "IndexError: list index out of range".to_string()),
        Value::Object(_) => Err(format!("KeyError: {i}")),
        other => Err(format!(
            "TypeError: '{}' object is not subscriptable",
            type_name(other)
        )),
    }
}

/// `v[key]` for a string key.
pub fn get(v: &Value, key: &str) -> Result<Value, Raise> {
    match v {
        Value::Object(m) => m
            .get(key)
            .cloned()
            .ok_or_else(|| format!("KeyError: '{key}'")),
        Value::String(_) => Err("TypeError: string indices must be integers".into()),
        Value::Array(_) => {
            Err("TypeError: list indices must be integers or slices, not str".into())
        }
        other => Err(format!(
            "TypeError: '{}' object is not subscriptable",
            type_name(other)
        )),
    }
}

/// `key in v` for a string key.
pub fn contains(v: &Value, key: &str) -> Result<bool, Raise> {
    match v {
        Value::Object(m) => Ok(m.contains_key(key)),
        Value::Array(a) => Ok(a.iter().any(|x| py_eq(x, &Value::String(key.into())))),
        Value::String(s) => Ok(s.contains(key)),
        other => Err(format!(
            "TypeError: argument of type '{}' is not iterable",
            type_name(other)
        )),
    }
}

/// `list(v)`.
pub fn iterate(v: &Value) -> Result<Vec<Value>, Raise> {
    match v {
        Value::Array(a) => Ok(a.clone()),
        Value::String(s) => Ok(s.chars().map(|c| Value::String(c.to_string())).collect()),
        Value::Object(m) => Ok(m.keys().map(|k| Value::String(k.clone())).collect()),
        other => Err(format!(
            "TypeError: '{}' object is not iterable",
            type_name(other)
        )),
    }
}

/// Whether `hash(v)` would raise (lists and dicts are unhashable).
pub fn is_hashable(v: &Value) -> bool {
    !matches!(v, Value::Array(_) | Value::Object(_))
}

/// `remove_duplicate_dicts`: first position, last value, Python equality.
pub fn dedup(items: Vec<Value>) -> Vec<Value> {
    let mut out: Vec<Value> = Vec::new();
    for item in items {
        match out.iter_mut().find(|x| py_eq(x, &item)) {
            Some(slot) => *slot = item,
            None => out.push(item),
        }
    }
    out
}
