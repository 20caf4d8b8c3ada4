//! Reads a string constant out of Python source: `name = """…"""` (also `'''`,
//! single-quoted, `r`-prefixed, and a `\`-continued assignment), with Python's
//! escape processing. The organizers keep most prompt templates as such
//! constants; extracting them at run time keeps their text out of this repo.

/// Why a constant could not be read from a Python source.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PyLiteralError {
    #[error("no top-level assignment `{name} = <string>` found")]
    NotFound { name: String },
    #[error("line {line}: the string assigned to `{name}` is not closed")]
    Unclosed { name: String, line: usize },
}

/// The value of the top-level string constant `name` in `source`.
pub fn string_constant(source: &str, name: &str) -> Result<String, PyLiteralError> {
    let mut offset = 0;
    for line in source.split_inclusive('\n') {
        let start = offset;
        offset += line.len();
        let Some(rest) = line.strip_prefix(name) else {
            continue;
        };
        let rest = rest.trim_start_matches([' ', '\t']);
        let Some(rest) = rest.strip_prefix('=') else {
            continue;
        };
        if rest.starts_with('=') {
            continue;
        }
        let after_eq = start + (line.len() - rest.len());
        let value_at = skip_blank_and_continuations(source, after_eq);
        return parse_literal(source, value_at).ok_or(PyLiteralError::Unclosed {
            name: name.to_string(),
            line: source[..start].matches('\n').count() + 1,
        });
    }
    Err(PyLiteralError::NotFound {
        name: name.to_string(),
    })
}

/// Skips spaces, tabs and `\`+newline continuations.
fn skip_blank_and_continuations(s: &str, mut at: usize) -> usize {
    let b = s.as_bytes();
    loop {
        match b.get(at) {
            Some(b' ' | b'\t') => at += 1,
            Some(b'\\') if b.get(at + 1) == Some(&b'\n') => at += 2,
            Some(b'\\') if b.get(at + 1) == Some(&b'\r') && b.get(at + 2) == Some(&b'\n') => {
                at += 3
            }
            _ => return at,
        }
    }
}

/// Parses the (possibly prefixed) string literal that starts at `at`.
fn parse_literal(s: &str, at: usize) -> Option<String> {
    let rest = &s[at..];
    let (raw, rest) = match rest.as_bytes().first()? {
        b'r' | b'R' => (true, &rest[1..]),
        _ => (false, rest),
    };
    let quote = if rest.starts_with("\"\"\"") {
        "\"\"\""
    } else if rest.starts_with("'''") {
        "'''"
    } else if rest.starts_with('"') {
        "\""
    } else if rest.starts_with('\'') {
        "'"
    } else {
        return None;
    };
    let body = &rest[quote.len()..];
    let mut i = 0;
    let bytes = body.as_bytes();
    while i < bytes.len() {
        if bytes[i] == b'\\' {
            i += 2;
            continue;
        }
        if body[i..].starts_with(quote) {
            let text = &body[..i];
            return Some(if raw {
                text.to_string()
            } else {
                unescape(text)
            });
        }
        if quote.len() == 1 && bytes[i] == b'\n' {
            return None;
        }
        i += 1;
    }
    None
}

/// Python's escape sequences in a non-raw string literal; unknown escapes stay as written.
fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        let Some(e) = chars.next() else {
            out.push('\\');
            break;
        };
        match e {
            '\n' => {}
            '\\' => out.push('\\'),
            '\'' => out.push('\''),
            '"' => out.push('"'),
            'n' => out.push('\n'),
            't' => out.push('\t'),
            'r' => out.push('\r'),
            'a' => out.push('\x07'),
            'b' => out.push('\x08'),
            'f' => out.push('\x0c'),
            'v' => out.push('\x0b'),
            'x' | 'u' | 'U' => {
                let n = match e {
                    'x' => 2,
                    'u' => 4,
                    _ => 8,
                };
                let hex: String = (0..n).filter_map(|_| chars.next()).collect();
                match u32::from_str_radix(&hex, 16).ok().and_then(char::from_u32) {
                    Some(ch) if hex.len() == n => out.push(ch),
                    _ => {
                        out.push('\\');
                        out.push(e);
                        out.push_str(&hex);
                    }
                }
            }
            '0'..='7' => {
                let mut v = e.to_digit(8).unwrap_or(0);
                for _ in 0..2 {
                    match chars.peek().and_then(|c| c.to_digit(8)) {
                        Some(d) => {
                            v = v * 8 + d;
                            chars.next();
                        }
                        None => break,
                    }
                }
                out.extend(char::from_u32(v));
            }
            other => {
                out.push('\\');
                out.push(other);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triple_quoted_constants_with_and_without_spaces() {
        let src = "x = 1\nprompt=\"\"\"\nA {b}\n\"\"\"\nother = '''z'''\n";
        assert_eq!(string_constant(src, "prompt").unwrap(), "\nA {b}\n");
        assert_eq!(string_constant(src, "other").unwrap(), "z");
    }

    #[test]
    fn continued_assignment_and_escapes() {
        let src = "system_prompt = \\\n'''a\\nb \\\\ c\\\nd \\q \\x41'''\n";
        assert_eq!(
            string_constant(src, "system_prompt").unwrap(),
            "a\nb \\ cd \\q A"
        );
    }

    #[test]
    fn a_prefix_of_another_name_is_not_a_match() {
        let src = "prompt2 = 'two'\nprompt = 'one'\n";
        assert_eq!(string_constant(src, "prompt").unwrap(), "one");
        assert_eq!(string_constant(src, "prompt2").unwrap(), "two");
    }

    #[test]
    fn raw_strings_keep_backslashes_and_quotes_inside_are_skipped() {
        let src = "p = r'a\\nb'\nq = \"it\\\"s\"\n";
        assert_eq!(string_constant(src, "p").unwrap(), "a\\nb");
        assert_eq!(string_constant(src, "q").unwrap(), "it\"s");
    }

    #[test]
    fn missing_and_unclosed_constants_are_reported() {
        assert!(matches!(
            string_constant("a = 1\n", "prompt"),
            Err(PyLiteralError::NotFound { .. })
        ));
        assert_eq!(
            string_constant("\n\nprompt = '''open\n", "prompt"),
            Err(PyLiteralError::Unclosed {
                name: "prompt".into(),
                line: 3
            })
        );
    }
}
