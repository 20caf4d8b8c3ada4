//! The crate's one S-expression reader, for PDDL and BDDL text alike
//! (`pddl::ast`, `data::bddl`, the scaffold): `;` comments, any case, names
//! with dots, dashes and `?` (BDDL's `jar.n.01_1`). Every node keeps its line
//! and column so checks can point at it; an unbalanced parenthesis is
//! reported where it opens or where the stray one closes. Nesting deeper
//! than [`MAX_DEPTH`] is refused where it passes the limit, so the recursive
//! readers, printers and checkers above stay bounded.

use serde::Serialize;

/// The deepest parenthesis nesting read (real domains and problems nest a few levels).
pub const MAX_DEPTH: usize = 100;

/// A place in the source text, 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Pos {
    pub line: usize,
    pub col: usize,
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// An atom (lower-cased) or a parenthesised list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sexp {
    Atom(String, Pos),
    List(Vec<Sexp>, Pos),
}

impl Sexp {
    pub fn pos(&self) -> Pos {
        match self {
            Sexp::Atom(_, p) | Sexp::List(_, p) => *p,
        }
    }

    pub fn atom(&self) -> Option<&str> {
        match self {
            Sexp::Atom(a, _) => Some(a),
            Sexp::List(..) => None,
        }
    }

    pub fn list(&self) -> Option<&[Sexp]> {
        match self {
            Sexp::List(l, _) => Some(l),
            Sexp::Atom(..) => None,
        }
    }

    /// The first element's name, for a list that starts with an atom.
    pub fn head(&self) -> Option<&str> {
        self.list().and_then(|l| l.first()).and_then(Sexp::atom)
    }

    /// Every atom, depth first (bddl's `flatten_list`).
    pub fn flatten(&self, out: &mut Vec<String>) {
        match self {
            Sexp::Atom(a, _) => out.push(a.clone()),
            Sexp::List(items, _) => items.iter().for_each(|i| i.flatten(out)),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize)]
pub enum SyntaxError {
    #[error("{pos}: this `(` is never closed ({depth} closing parenthes{} missing at the end)", if *depth == 1 { "is" } else { "es" })]
    Unclosed { pos: Pos, depth: usize },
    #[error("{pos}: `)` without a matching `(`")]
    StrayClose { pos: Pos },
    #[error("{pos}: parentheses nested more than {MAX_DEPTH} deep")]
    TooDeep { pos: Pos },
    #[error("empty text: no `(define …)` found")]
    Empty,
}

/// Reads every top-level expression of `text`.
pub fn parse_all(text: &str) -> Result<Vec<Sexp>, SyntaxError> {
    let mut stack: Vec<(Vec<Sexp>, Pos)> = vec![(Vec::new(), Pos::default())];
    let (mut line, mut col) = (1usize, 0usize);
    let mut chars = text.chars().peekable();
    let mut word = String::new();
    let mut word_pos = Pos::default();
    let flush = |word: &mut String, pos: Pos, stack: &mut Vec<(Vec<Sexp>, Pos)>| {
        if !word.is_empty() {
            let w = std::mem::take(word).to_lowercase();
            stack.last_mut().expect("root").0.push(Sexp::Atom(w, pos));
        }
    };
    while let Some(c) = chars.next() {
        col += 1;
        let here = Pos { line, col };
        match c {
            ';' => {
                flush(&mut word, word_pos, &mut stack);
                for n in chars.by_ref() {
                    if n == '\n' {
                        line += 1;
                        col = 0;
                        break;
                    }
                }
            }
            '(' => {
                flush(&mut word, word_pos, &mut stack);
                if stack.len() > MAX_DEPTH {
                    return Err(SyntaxError::TooDeep { pos: here });
                }
                stack.push((Vec::new(), here));
            }
            ')' => {
                flush(&mut word, word_pos, &mut stack);
                if stack.len() == 1 {
                    return Err(SyntaxError::StrayClose { pos: here });
                }
                let (items, pos) = stack.pop().expect("open list");
                stack
                    .last_mut()
                    .expect("root")
                    .0
                    .push(Sexp::List(items, pos));
            }
            c if c.is_whitespace() => {
                flush(&mut word, word_pos, &mut stack);
                if c == '\n' {
                    line += 1;
                    col = 0;
                }
            }
            c => {
                if word.is_empty() {
                    word_pos = here;
                }
                word.push(c);
            }
        }
    }
    flush(&mut word, word_pos, &mut stack);
    if stack.len() > 1 {
        let depth = stack.len() - 1;
        let pos = stack[1].1;
        return Err(SyntaxError::Unclosed { pos, depth });
    }
    Ok(stack.pop().expect("root").0)
}

/// Reads the first `(define …)` of `text` (text before it, such as prose
/// around a model's reply, is skipped).
pub fn parse_define(text: &str) -> Result<Sexp, SyntaxError> {
    parse_all(text)?
        .into_iter()
        .find(|s| s.head() == Some("define"))
        .ok_or(SyntaxError::Empty)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_case_and_dotted_names() {
        let s = parse_all("; head\n(Define (problem x) ; tail\n (:objects jar.n.01_1 - jar.n.01))")
            .unwrap();
        assert_eq!(s.len(), 1);
        let l = s[0].list().unwrap();
        assert_eq!(l[0].atom(), Some("define"));
        let objs = l[2].list().unwrap();
        assert_eq!(objs[1].atom(), Some("jar.n.01_1"));
        assert_eq!(objs[1].pos(), Pos { line: 3, col: 12 });
    }

    #[test]
    fn unbalanced_parentheses_are_located() {
        assert_eq!(
            parse_all("(a\n  (b c)\n  (d").unwrap_err(),
            SyntaxError::Unclosed {
                pos: Pos { line: 1, col: 1 },
                depth: 2
            }
        );
        assert_eq!(
            parse_all("(a))").unwrap_err(),
            SyntaxError::StrayClose {
                pos: Pos { line: 1, col: 4 }
            }
        );
        let deep = "(".repeat(MAX_DEPTH) + &")".repeat(MAX_DEPTH);
        assert_eq!(parse_all(&deep).unwrap().len(), 1);
        let hostile = "(not ".repeat(50_000) + &")".repeat(50_000);
        assert_eq!(
            parse_all(&hostile).unwrap_err(),
            SyntaxError::TooDeep {
                pos: Pos {
                    line: 1,
                    col: 5 * MAX_DEPTH + 1
                }
            }
        );
        assert!(
            parse_all("(a ; )\n")
                .unwrap_err()
                .to_string()
                .contains("1:1")
        );
    }
}
