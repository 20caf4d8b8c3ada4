//! The few pieces of Python semantics the official evaluator's behaviour
//! depends on: `str.isspace`/`strip`/`split`, the one Python value model
//! ([`PyVal`]: literal displays, `json.load` results, what the prompt
//! generators print) with its `repr`, `json.dumps(indent=4)` ([`dumps`]),
//! `round`, numbers that print as Python prints them, and the hash/set layout
//! of CPython under `PYTHONHASHSEED=0` ([`hash`]).

pub mod dumps;
pub mod dynamic;
pub mod hash;
pub mod literal;
mod value;

pub use value::{PyVal, str_list};

use serde::{Serialize, Serializer};
use serde_json::Value;

/// `str.isspace` for one character (CPython's definition, which includes the
/// information separators U+001C..U+001F that Rust's `is_whitespace` lacks).
pub fn is_space(c: char) -> bool {
    matches!(
        c,
        '\t' | '\n'
            | '\u{0b}'
            | '\u{0c}'
            | '\r'
            | '\u{1c}'..='\u{1f}'
            | ' '
            | '\u{85}'
            | '\u{a0}'
            | '\u{1680}'
            | '\u{2000}'..='\u{200a}'
            | '\u{2028}'
            | '\u{2029}'
            | '\u{202f}'
            | '\u{205f}'
            | '\u{3000}'
    )
}

/// `s.strip()`.
pub fn strip(s: &str) -> &str {
    s.trim_matches(is_space)
}

/// `s.split()` (runs of whitespace, no empty pieces).
pub fn split(s: &str) -> impl Iterator<Item = &str> {
    s.split(is_space).filter(|p| !p.is_empty())
}

/// `s.strip(chars)` for a set of characters.
pub fn strip_chars<'a>(s: &'a str, chars: &str) -> &'a str {
    s.trim_matches(|c| chars.contains(c))
}

/// `round(x, ndigits)` for the values the evaluator rounds (correctly rounded
/// decimal, as CPython's `round` is).
pub fn round(x: f64, ndigits: usize) -> f64 {
    if !x.is_finite() {
        return x;
    }
    format!("{x:.ndigits$}").parse().unwrap_or(x)
}

/// A number as Python holds it: the evaluator writes int `0` in some places
/// and float `0.0` in others, and the summary files keep the difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PyNum {
    Int(i64),
    Float(f64),
}

impl PyNum {
    pub fn value(self) -> f64 {
        match self {
            PyNum::Int(i) => i as f64,
            PyNum::Float(f) => f,
        }
    }

    /// `a / b` where Python would write `a / b if b else 0` (int zero).
    pub fn ratio_or_int_zero(num: f64, den: f64) -> PyNum {
        if den != 0.0 {
            PyNum::Float(num / den)
        } else {
            PyNum::Int(0)
        }
    }

    /// `round(100 * x, 4)`, keeping an int an int.
    pub fn percent4(self) -> PyNum {
        match self {
            PyNum::Int(i) => PyNum::Int(100 * i),
            PyNum::Float(f) => PyNum::Float(round(100.0 * f, 4)),
        }
    }
}

impl Serialize for PyNum {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            PyNum::Int(i) => s.serialize_i64(i),
            PyNum::Float(f) => s.serialize_f64(f),
        }
    }
}

/// `repr(float)`: shortest round-trip digits, fixed notation for decimal
/// exponents in [-4, 16), scientific (`1e-05`, `1.5e+16`) outside.
pub fn repr_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    let sci = format!("{x:e}");
    let (mantissa, exp) = sci.split_once('e').expect("LowerExp has an exponent");
    let exp: i32 = exp.parse().expect("integer exponent");
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let decpt = exp + 1;
    if -4 < decpt && decpt <= 16 {
        let n = digits.len() as i32;
        let body = if decpt <= 0 {
            format!("0.{}{}", "0".repeat((-decpt) as usize), digits)
        } else if decpt >= n {
            format!("{}{}.0", digits, "0".repeat((decpt - n) as usize))
        } else {
            format!(
                "{}.{}",
                &digits[..decpt as usize],
                &digits[decpt as usize..]
            )
        };
        format!("{sign}{body}")
    } else {
        let m = if digits.len() > 1 {
            format!("{}.{}", &digits[..1], &digits[1..])
        } else {
            digits
        };
        let esign = if exp < 0 { '-' } else { '+' };
        format!("{sign}{m}e{esign}{:02}", exp.abs())
    }
}

/// `repr(str)`.
pub fn repr_str(s: &str) -> String {
    let quote = if s.contains('\'') && !s.contains('"') {
        '"'
    } else {
        '\''
    };
    let mut out = String::with_capacity(s.len() + 2);
    out.push(quote);
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\t' => out.push_str("\\t"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            c if c == quote => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                out.push_str(&format!("\\x{:02x}", c as u32))
            }
            c if (c as u32) >= 0x80 && (c.is_control() || is_space(c) && c != ' ') => {
                let n = c as u32;
                if n < 0x100 {
                    out.push_str(&format!("\\x{n:02x}"));
                } else if n < 0x10000 {
                    out.push_str(&format!("\\u{n:04x}"));
                } else {
                    out.push_str(&format!("\\U{n:08x}"));
                }
            }
            c => out.push(c),
        }
    }
    out.push(quote);
    out
}

/// `repr` of a value loaded by `json.load` (dicts in file key order).
pub fn repr_json(v: &Value) -> String {
    PyVal::from_json(v).repr()
}

/// Python `==` between two JSON-loaded values (`1 == 1.0 == True`).
pub fn py_eq(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| py_eq(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| py_eq(v, w)))
        }
        (Value::String(x), Value::String(y)) => x == y,
        (Value::Null, Value::Null) => true,
        _ => match (num(a), num(b)) {
            (Some(x), Some(y)) => x == y,
            _ => false,
        },
    }
}

fn num(v: &Value) -> Option<f64> {
    match v {
        Value::Bool(b) => Some(*b as i64 as f64),
        Value::Number(n) => n.as_f64(),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn float_repr_follows_python() {
        for (x, want) in [
            (1.0, "1.0"),
            (-5.0, "-5.0"),
            (0.1, "0.1"),
            (1e-5, "1e-05"),
            (0.0001, "0.0001"),
            (1.5e16, "1.5e+16"),
            (1e15, "1000000000000000.0"),
            (123.456, "123.456"),
            (-0.0, "-0.0"),
        ] {
            assert_eq!(repr_float(x), want, "{x}");
        }
    }

    #[test]
    fn string_quotes_follow_python() {
        assert_eq!(repr_str("abc"), "'abc'");
        assert_eq!(repr_str("it's"), "\"it's\"");
        assert_eq!(repr_str("it's \"x\""), "'it\\'s \"x\"'");
        assert_eq!(repr_str("a\\b\nc\x01"), "'a\\\\b\\nc\\x01'");
        assert_eq!(repr_str("café"), "'café'");
    }

    #[test]
    fn dict_repr_follows_python() {
        let v = json!({"id": 1, "name": "it's", "b": null, "c": [1.5, true]});
        assert_eq!(
            repr_json(&v),
            r#"{'id': 1, 'name': "it's", 'b': None, 'c': [1.5, True]}"#
        );
    }

    #[test]
    fn whitespace_includes_separators() {
        assert_eq!(strip("\u{1f} x \n"), "x");
        assert_eq!(split(" a\tb  c ").collect::<Vec<_>>(), ["a", "b", "c"]);
    }

    #[test]
    fn python_equality_of_numbers() {
        assert!(py_eq(&json!([1, "a"]), &json!([1.0, "a"])));
        assert!(py_eq(&json!(true), &json!(1)));
        assert!(!py_eq(&json!("1"), &json!(1)));
    }
}
