//! `json.dumps(value, indent=4)` with Python's defaults (`ensure_ascii=True`),
//! as the organizers' prompt generators print JSON.

use std::fmt::Write;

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
    fn json_dumps_matches_python_indent_and_ascii() {
        let v = json!({"Task Name": "a", "Goal Instructions": "é\"x\"", "l": [1, []], "e": {}});
        assert_eq!(
            json_dumps_indent4(&v),
            "{\n    \"Task Name\": \"a\",\n    \"Goal Instructions\": \"\\u00e9\\\"x\\\"\",\n    \"l\": [\n        1,\n        []\n    ],\n    \"e\": {}\n}"
        );
    }
}
