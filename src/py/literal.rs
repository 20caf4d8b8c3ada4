//! Python literal displays as `eval()` reads them, for replies the official
//! code evaluates as Python (BEHAVIOR action sequencing): lists, tuples,
//! dicts, sets, strings (adjacent ones concatenated, `r`/`u`/`b` prefixes),
//! numbers, `True`/`False`/`None`, `#` comments and line continuations.
//! Anything else (names such as JSON's `true`, calls, operators) is refused,
//! as `eval` refuses it with a `NameError` or `SyntaxError`; arithmetic that
//! `eval` would compute is refused too, and ints past `i64` are read as
//! floats (documented deviations). The values are the crate's [`PyVal`]s.
//!
//! Hostile nesting is refused as CPython refuses it, without recursion
//! depth growing with the input: more than [`MAX_BRACKETS`] open brackets is
//! CPython's "too many nested parentheses" `SyntaxError`; a run of more than
//! [`MAX_UNARY`] signs is its `RecursionError` / `MemoryError` (measured on
//! CPython 3.11 for a run at the top of a list; with brackets around it CPython
//! gives up a little sooner).

/// CPython's tokenizer limit on open brackets (`MAXLEVEL`).
pub const MAX_BRACKETS: usize = 200;
/// The longest run of unary signs CPython 3.11 compiles inside `[...]`.
pub const MAX_UNARY: usize = 2992;

use super::PyVal;

/// Why `eval` refuses a text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LiteralError {
    /// Not a literal display (`SyntaxError`, `NameError`, …).
    #[error("not a Python literal")]
    Invalid,
    /// Nested past CPython's limits.
    #[error("{0}")]
    TooDeep(String),
}

/// Evaluates `src` as one Python literal expression.
pub fn eval_literal(src: &str) -> Result<PyVal, LiteralError> {
    let mut p = Parser {
        s: src.chars().collect(),
        i: 0,
        depth: 0,
        too_deep: None,
    };
    let v = p.expr();
    if let Some(why) = p.too_deep {
        return Err(LiteralError::TooDeep(why));
    }
    let v = v.ok_or(LiteralError::Invalid)?;
    p.skip();
    (p.i == p.s.len()).then_some(v).ok_or(LiteralError::Invalid)
}

struct Parser {
    s: Vec<char>,
    i: usize,
    /// Bracket nesting: newlines are whitespace only inside brackets.
    depth: usize,
    /// Set when a nesting limit stopped the parse.
    too_deep: Option<String>,
}

impl Parser {
    fn peek(&self) -> Option<char> {
        self.s.get(self.i).copied()
    }

    fn skip(&mut self) {
        while let Some(c) = self.peek() {
            match c {
                ' ' | '\t' | '\x0c' | '\r' => self.i += 1,
                '\n' if self.depth > 0 => self.i += 1,
                '\\' if self.s.get(self.i + 1) == Some(&'\n') => self.i += 2,
                '#' => {
                    while self.peek().is_some_and(|c| c != '\n') {
                        self.i += 1;
                    }
                }
                _ => return,
            }
        }
    }

    fn eat(&mut self, c: char) -> bool {
        self.skip();
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    /// Comma-separated items up to `close`; `true` when a trailing or separating comma was seen.
    fn items(&mut self, close: char) -> Option<(Vec<PyVal>, bool)> {
        self.open()?;
        let mut out = Vec::new();
        let mut comma = false;
        loop {
            if self.eat(close) {
                break;
            }
            out.push(self.expr()?);
            if self.eat(',') {
                comma = true;
                continue;
            }
            if !self.eat(close) {
                return None;
            }
            break;
        }
        self.depth -= 1;
        Some((out, comma))
    }

    fn expr(&mut self) -> Option<PyVal> {
        self.skip();
        let c = self.peek()?;
        match c {
            '[' => {
                self.i += 1;
                Some(PyVal::List(self.items(']')?.0))
            }
            '(' => {
                self.i += 1;
                let (v, comma) = self.items(')')?;
                Some(if v.len() == 1 && !comma {
                    v.into_iter().next().expect("one")
                } else {
                    PyVal::Tuple(v)
                })
            }
            '{' => {
                self.i += 1;
                self.dict_or_set()
            }
            '-' | '+' => self.signed(),
            '0'..='9' | '.' => self.number(),
            _ => self.word_or_string(),
        }
    }

    /// One more open bracket, refused past CPython's limit.
    fn open(&mut self) -> Option<()> {
        self.depth += 1;
        if self.depth > MAX_BRACKETS {
            self.too_deep = Some(format!(
                "SyntaxError: too many nested parentheses (more than {MAX_BRACKETS})"
            ));
            return None;
        }
        Some(())
    }

    /// A run of unary signs and its operand, read without recursing per sign.
    fn signed(&mut self) -> Option<PyVal> {
        let mut negate = false;
        let mut signs = 0usize;
        loop {
            self.skip();
            match self.peek() {
                Some(c @ ('-' | '+')) => {
                    self.i += 1;
                    signs += 1;
                    negate ^= c == '-';
                    if signs > MAX_UNARY {
                        self.too_deep = Some(format!(
                            "RecursionError: more than {MAX_UNARY} unary signs in a row"
                        ));
                        return None;
                    }
                }
                _ => break,
            }
        }
        // `-True` is `-1`; every sign applies to a number (a bool becomes an int).
        match self.expr()? {
            PyVal::Int(n) => Some(PyVal::Int(if negate { n.wrapping_neg() } else { n })),
            PyVal::Float(f) => Some(PyVal::Float(if negate { -f } else { f })),
            PyVal::Bool(b) => Some(PyVal::Int(if negate { -(b as i128) } else { b as i128 })),
            _ => None,
        }
    }

    fn dict_or_set(&mut self) -> Option<PyVal> {
        self.open()?;
        if self.eat('}') {
            self.depth -= 1;
            return Some(PyVal::Dict(Vec::new()));
        }
        let first = self.expr()?;
        if self.eat(':') {
            let first = (first, self.expr()?);
            let items = self.up_to_brace(first, |p| {
                let k = p.expr()?;
                if !p.eat(':') {
                    return None;
                }
                Some((k, p.expr()?))
            })?;
            self.depth -= 1;
            if items.iter().any(|(k, _)| !k.hashable()) {
                return None;
            }
            return Some(PyVal::Dict(items));
        }
        let items = self.up_to_brace(first, Parser::expr)?;
        self.depth -= 1;
        let mut set: Vec<PyVal> = Vec::new();
        for x in items {
            if !x.hashable() {
                return None;
            }
            if !set.contains(&x) {
                set.push(x);
            }
        }
        Some(PyVal::Set(set))
    }

    /// `first` and the comma-separated items after it up to the closing `}`
    /// (a trailing comma allowed).
    fn up_to_brace<T>(
        &mut self,
        first: T,
        mut item: impl FnMut(&mut Self) -> Option<T>,
    ) -> Option<Vec<T>> {
        let mut items = vec![first];
        loop {
            if self.eat('}') {
                return Some(items);
            }
            if !self.eat(',') {
                return None;
            }
            if self.eat('}') {
                return Some(items);
            }
            items.push(item(self)?);
        }
    }

    fn number(&mut self) -> Option<PyVal> {
        let start = self.i;
        while let Some(c) = self.peek() {
            let exponent_sign = matches!(c, '+' | '-')
                && matches!(self.s[self.i - 1], 'e' | 'E')
                && !self.s[start..self.i].iter().any(|c| matches!(c, 'x' | 'X'));
            if c.is_ascii_alphanumeric() || c == '.' || c == '_' || exponent_sign {
                self.i += 1;
            } else {
                break;
            }
        }
        let text: String = self.s[start..self.i]
            .iter()
            .filter(|&&c| c != '_')
            .collect();
        if let Ok(n) = text.parse::<i64>() {
            if text.len() > 1 && text.starts_with('0') && n != 0 {
                return None; // leading zeros are a SyntaxError
            }
            return Some(PyVal::Int(n.into()));
        }
        text.parse::<f64>().ok().map(PyVal::Float)
    }

    fn word_or_string(&mut self) -> Option<PyVal> {
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_alphanumeric() || c == '_') {
            self.i += 1;
        }
        let word: String = self.s[start..self.i].iter().collect();
        if matches!(self.peek(), Some('\'' | '"')) {
            let lower = word.to_lowercase();
            if !["", "r", "u", "b", "br", "rb"].contains(&lower.as_str()) {
                return None;
            }
            self.i = start;
            return self.strings();
        }
        match word.as_str() {
            "True" => Some(PyVal::Bool(true)),
            "False" => Some(PyVal::Bool(false)),
            "None" => Some(PyVal::None),
            _ => None,
        }
    }

    /// One or more adjacent string literals.
    fn strings(&mut self) -> Option<PyVal> {
        let mut text = String::new();
        let mut bytes: Option<bool> = None;
        loop {
            self.skip();
            let start = self.i;
            while self.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
                self.i += 1;
            }
            let prefix: String = self.s[start..self.i]
                .iter()
                .collect::<String>()
                .to_lowercase();
            let Some(q) = self.peek().filter(|c| *c == '\'' || *c == '"') else {
                self.i = start;
                break;
            };
            let is_bytes = prefix.contains('b');
            if bytes.is_some_and(|b| b != is_bytes) {
                return None;
            }
            bytes = Some(is_bytes);
            let raw = prefix.contains('r');
            let triple = self.s.get(self.i + 1) == Some(&q) && self.s.get(self.i + 2) == Some(&q);
            self.i += if triple { 3 } else { 1 };
            loop {
                let c = self.peek()?;
                if c == q
                    && (!triple
                        || (self.s.get(self.i + 1) == Some(&q)
                            && self.s.get(self.i + 2) == Some(&q)))
                {
                    self.i += if triple { 3 } else { 1 };
                    break;
                }
                if c == '\n' && !triple {
                    return None;
                }
                self.i += 1;
                if c != '\\' {
                    text.push(c);
                    continue;
                }
                let e = self.peek()?;
                self.i += 1;
                if raw {
                    text.push('\\');
                    text.push(e);
                    continue;
                }
                match e {
                    '\n' => {}
                    'n' => text.push('\n'),
                    't' => text.push('\t'),
                    'r' => text.push('\r'),
                    '0' => text.push('\0'),
                    'a' => text.push('\x07'),
                    'b' => text.push('\x08'),
                    'f' => text.push('\x0c'),
                    'v' => text.push('\x0b'),
                    '\\' | '\'' | '"' => text.push(e),
                    'x' | 'u' | 'U' => {
                        let n = match e {
                            'x' => 2,
                            'u' => 4,
                            _ => 8,
                        };
                        let hex: String = self.s.get(self.i..self.i + n)?.iter().collect();
                        self.i += n;
                        text.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
                    }
                    other => {
                        text.push('\\');
                        text.push(other);
                    }
                }
            }
        }
        match bytes {
            Some(true) => Some(PyVal::Bytes(text.into_bytes())),
            Some(false) => Some(PyVal::Str(text)),
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_lists_with_comments_and_quotes() {
        let v = eval_literal(
            "[\n  {'action': 'OPEN', \"object\": 'fridge_97'}, # open it\n  {'action': 'X' 'Y', 'object': None},\n]",
        )
        .unwrap();
        let PyVal::List(items) = v else { panic!() };
        assert_eq!(
            items[0].get("object"),
            Some(&PyVal::Str("fridge_97".into()))
        );
        assert_eq!(items[1].get("action"), Some(&PyVal::Str("XY".into())));
        assert_eq!(items[1].get("object"), Some(&PyVal::None));
    }

    #[test]
    fn braces_read_dicts_and_sets_as_python_does() {
        let int = |i| PyVal::Int(i);
        assert_eq!(
            eval_literal("{'a': 1, 'b': 2, 'a': 3,}"),
            Ok(PyVal::Dict(vec![
                (PyVal::str("a"), int(1)),
                (PyVal::str("b"), int(2)),
                (PyVal::str("a"), int(3))
            ]))
        );
        assert_eq!(
            eval_literal("{1, 2, 1,}"),
            Ok(PyVal::Set(vec![int(1), int(2)]))
        );
        for bad in [
            "{1 2}",
            "{'a': 1, 'b'}",
            "{'a': 1 'b': 2}",
            "{,}",
            "{1,,}",
            "{[1]: 2}",
            "{[1]}",
            "{1",
        ] {
            assert_eq!(eval_literal(bad), Err(LiteralError::Invalid), "{bad}");
        }
    }

    #[test]
    fn json_literals_and_garbage_are_refused() {
        for s in [
            "[true]",
            "[{'a': null}]",
            "[1 2]",
            "[",
            "[f'x']",
            "[{[1]: 2}]",
            "[1]x",
        ] {
            assert_eq!(eval_literal(s), Err(LiteralError::Invalid), "{s}");
        }
        assert_eq!(
            eval_literal("[(1,), (2), -3.5, {1, 1}]").unwrap().repr(),
            "[(1,), 2, -3.5, {1}]"
        );
    }

    // CPython 3.11: 200 open brackets parse, 201 are a SyntaxError; 2,992
    // signs in a row compile, 2,993 do not. Deeper input must not recurse.
    #[test]
    fn nesting_stops_where_cpython_stops() {
        let nest = |n: usize| format!("{}{}", "[".repeat(n), "]".repeat(n));
        assert!(eval_literal(&nest(MAX_BRACKETS)).is_ok());
        assert!(matches!(
            eval_literal(&nest(MAX_BRACKETS + 1)),
            Err(LiteralError::TooDeep(_))
        ));
        for open in ["[", "(", "{"] {
            let hostile = open.repeat(20_000) + "]";
            assert!(matches!(
                eval_literal(&hostile),
                Err(LiteralError::TooDeep(_))
            ));
        }
        let signs = |n: usize| format!("[{}1]", "-".repeat(n));
        assert_eq!(
            eval_literal(&signs(MAX_UNARY)).unwrap(),
            PyVal::List(vec![PyVal::Int(1)])
        );
        assert!(matches!(
            eval_literal(&signs(100_000)),
            Err(LiteralError::TooDeep(_))
        ));
        assert_eq!(eval_literal("[- -+ True]").unwrap().repr(), "[1]");
    }
}
