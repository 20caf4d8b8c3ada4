//! The "simple TL" formulas of VirtualHome subgoal decomposition
//! (`tl_formula/simple_tl_parser.py`, `tl_formula/simple_tl.py`): the
//! grammar (`then` < `or` < `and` < `not` / primitive / parentheses /
//! quantifiers), the classification of primitives by the vocabulary, and the
//! "eventually" semantics on a trajectory of states and actions.
//!
//! Ambiguity: Lark's Earley parser matches `not`, `forall`, `exists` and
//! `forn` with no word boundary and, where a text reads two ways, takes the
//! first alternative of `primitive_stmt` that parses; the reader here tries
//! the same readings in the same order (see `P::unary`). Names run as far
//! as Python's `\w` matches (Unicode letters and numbers, `_`).
//!
//! Nesting: the official Lark transformer recurses about 8 Python frames per
//! parenthesis and 2 per `not`, so past CPython's recursion limit it raises
//! `RecursionError` (a parse error). The reader here charges the same costs
//! against [`NESTING_BUDGET`] and refuses the formula at the same depth
//! (measured: 121 parentheses, 487 `not`, 97 `(not …)` still parse), so
//! its own recursion stays bounded.

use regex::Regex;
use std::fmt;
use std::sync::OnceLock;

/// A primitive: a proposition (`ONTOP(a.1, b.2)`) or an action (`TOUCH(x)`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prim {
    pub name: String,
    pub args: Vec<String>,
    pub is_action: bool,
}

impl fmt::Display for Prim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.name, self.args.join(", "))
    }
}

/// A formula over primitives `P`: the reader's raw tree holds names and
/// arguments, the classified one [`Prim`]s ([`Tl`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Formula<P> {
    Prim(P),
    Not(Box<Formula<P>>),
    And(Vec<Formula<P>>),
    Or(Vec<Formula<P>>),
    Then(Vec<Formula<P>>),
    Forall(String, Box<Formula<P>>),
    Exists(String, Box<Formula<P>>),
    ForN(u64, String, Box<Formula<P>>),
}

/// A parsed formula.
pub type Tl = Formula<Prim>;

/// Why a formula was rejected. `UnknownPrimitive` is the official
/// "Unknown primitive" error; everything else is a parse error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TlError {
    Syntax(String),
    UnknownPrimitive(String),
    /// `SimpleTLAnd` of a state goal and a temporal goal (an assertion).
    MixedAnd,
}

/// The names a formula may use.
pub struct TlVocab<'a> {
    pub predicates: &'a [String],
    pub actions: &'a [String],
}

/// Raw tree, before primitives are classified (the Lark parse tree): each
/// primitive a name and its arguments.
type Raw = Formula<(String, Vec<String>)>;

/// The Python frames the official parser may use on nesting (of 1,000).
pub const NESTING_BUDGET: usize = 975;
/// Frames per parenthesis and per `not` in the official parser.
const PAREN_COST: usize = 8;
const NOT_COST: usize = 2;

struct P<'s> {
    text: &'s str,
    s: &'s [u8],
    i: usize,
    /// The nesting cost of the current path (see [`NESTING_BUDGET`]).
    cost: usize,
}

/// A run of Python `\w` characters (`str.isalnum()` or `_`: Unicode
/// letters and numbers; the regex crate's `\w` also takes marks and
/// connector punctuation, which Python's does not).
fn py_word_run() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"^[\p{L}\p{N}_]*").expect("static regex"))
}

impl TlError {
    /// The official parser's `RecursionError`: the whole parse fails, no
    /// other reading is tried.
    fn is_recursion(&self) -> bool {
        matches!(self, TlError::Syntax(m) if m.starts_with("RecursionError"))
    }
}

impl P<'_> {
    /// The byte length of the run of characters from `i` that Python's `\w`
    /// matches.
    fn word_len(&self, i: usize) -> usize {
        self.text
            .get(i..)
            .and_then(|t| py_word_run().find(t))
            .map_or(0, |m| m.end())
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && matches!(self.s[self.i], b' ' | b'\t' | b'\n' | b'\r' | 0x0c)
        {
            self.i += 1;
        }
    }

    fn err<T>(&self, what: &str) -> Result<T, TlError> {
        Err(TlError::Syntax(format!("{what} at position {}", self.i)))
    }

    /// Reads `inner` one nesting level deeper, refused past the budget.
    fn nested(
        &mut self,
        cost: usize,
        inner: impl FnOnce(&mut Self) -> Result<Raw, TlError>,
    ) -> Result<Raw, TlError> {
        self.cost += cost;
        if self.cost > NESTING_BUDGET {
            return self.err("RecursionError: formula nested too deeply");
        }
        let r = inner(self);
        self.cost -= cost;
        r
    }

    fn lit(&mut self, l: &str) -> bool {
        self.ws();
        if self.s[self.i..].starts_with(l.as_bytes()) {
            self.i += l.len();
            true
        } else {
            false
        }
    }

    fn expect(&mut self, l: &str) -> Result<(), TlError> {
        if self.lit(l) {
            Ok(())
        } else {
            self.err(&format!("expected `{l}`"))
        }
    }

    /// `VARNAME: /[a-zA-Z_\-]\w*/`
    fn varname(&mut self) -> Option<String> {
        self.ws();
        let start = self.i;
        match self.s.get(self.i) {
            Some(c) if c.is_ascii_alphabetic() || *c == b'_' || *c == b'-' => self.i += 1,
            _ => return None,
        }
        self.i += self.word_len(self.i);
        Some(self.text[start..self.i].to_string())
    }

    /// `VARNAME` or `VARNAMEWITHID: /[a-zA-Z_\-]\w*\.[0-9]+/`
    fn object(&mut self) -> Option<String> {
        let mut name = self.varname()?;
        if self.s.get(self.i) == Some(&b'.')
            && self.s.get(self.i + 1).is_some_and(u8::is_ascii_digit)
        {
            let start = self.i;
            self.i += 1;
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            name.push_str(std::str::from_utf8(&self.s[start..self.i]).unwrap_or(""));
        }
        Some(name)
    }

    fn then(&mut self) -> Result<Raw, TlError> {
        self.joined("then", Self::or, Raw::Then)
    }

    fn or(&mut self) -> Result<Raw, TlError> {
        self.joined("or", Self::and, Raw::Or)
    }

    fn and(&mut self) -> Result<Raw, TlError> {
        self.joined("and", Self::unary, Raw::And)
    }

    /// One precedence level: `operand (word operand)*`, the operand alone when
    /// the word never follows, else `join` of them all.
    fn joined(
        &mut self,
        word: &str,
        operand: fn(&mut Self) -> Result<Raw, TlError>,
        join: fn(Vec<Raw>) -> Raw,
    ) -> Result<Raw, TlError> {
        let mut items = vec![operand(self)?];
        while self.lit(word) {
            items.push(operand(self)?);
        }
        Ok(if items.len() == 1 {
            items.pop().expect("one")
        } else {
            join(items)
        })
    }

    fn body(&mut self) -> Result<Raw, TlError> {
        self.expect(".")?;
        self.expect("(")?;
        let inner = self.nested(PAREN_COST, Self::then)?;
        self.expect(")")?;
        Ok(inner)
    }

    /// `primitive_stmt`. Keywords are matched as the official Earley parser
    /// matches its string terminals, without a word boundary, and where a
    /// text reads two ways it takes its first alternative that parses: `not`
    /// takes what follows when that parses (`notON(x.1)` is `not ON(x.1)`,
    /// `nothing(x.1)` is `not hing(x.1)`), else the word is a primitive's
    /// name (`not(x.1)`, `not1(x.1)`); `forall` / `exists` / `forn` open a
    /// quantifier when one follows (`forallx. (…)`), else the word is a
    /// primitive's name (`forall(x.1)`).
    fn unary(&mut self) -> Result<Raw, TlError> {
        self.ws();
        let start = self.i;
        if self.lit("not") {
            match self.nested(NOT_COST, |p| Ok(Raw::Not(Box::new(p.unary()?)))) {
                Err(e) if !e.is_recursion() => self.i = start,
                r => return r,
            }
        }
        if self.lit("(") {
            let inner = self.nested(PAREN_COST, Self::then)?;
            self.expect(")")?;
            return Ok(inner);
        }
        for k in ["forall", "exists", "forn"] {
            if self.lit(k) {
                match self.quantified(k) {
                    Err(e) if !e.is_recursion() => self.i = start,
                    r => return r,
                }
            }
        }
        self.primitive()
    }

    /// The rest of a quantifier after its keyword.
    fn quantified(&mut self, k: &str) -> Result<Raw, TlError> {
        let n = if k == "forn" {
            self.ws();
            let start = self.i;
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            if start == self.i {
                return self.err("expected a number");
            }
            // Python's int is unbounded; past u64 the count saturates.
            let n = self.text[start..self.i].parse().unwrap_or(u64::MAX);
            self.expect(".")?;
            Some(n)
        } else {
            None
        };
        let Some(var) = self.varname() else {
            return self.err("expected a variable");
        };
        let body = Box::new(self.body()?);
        Ok(match n {
            Some(n) => Raw::ForN(n, var, body),
            None if k == "forall" => Raw::Forall(var, body),
            None => Raw::Exists(var, body),
        })
    }

    /// `primitive: VARNAME "(" [args] ")"`.
    fn primitive(&mut self) -> Result<Raw, TlError> {
        let Some(name) = self.varname() else {
            return self.err("expected a primitive");
        };
        self.expect("(")?;
        let mut args = Vec::new();
        if !self.lit(")") {
            loop {
                match self.object() {
                    Some(o) => args.push(o),
                    None => return self.err("expected an object"),
                }
                if self.lit(")") {
                    break;
                }
                self.expect(",")?;
            }
        }
        Ok(Raw::Prim((name, args)))
    }
}

fn classify(raw: Raw, v: &TlVocab) -> Result<Tl, TlError> {
    let all = |items: Vec<Raw>| {
        items
            .into_iter()
            .map(|r| classify(r, v))
            .collect::<Result<Vec<_>, _>>()
    };
    Ok(match raw {
        Raw::Prim((name, args)) => {
            let is_action = if v.predicates.contains(&name) {
                false
            } else if v.actions.contains(&name) {
                true
            } else {
                return Err(TlError::UnknownPrimitive(name));
            };
            Tl::Prim(Prim {
                name,
                args,
                is_action,
            })
        }
        Raw::Not(a) => Tl::Not(Box::new(classify(*a, v)?)),
        Raw::And(items) => {
            let items = all(items)?;
            let first = items[0].is_state_goal();
            if items.iter().any(|i| i.is_state_goal() != first) {
                return Err(TlError::MixedAnd);
            }
            Tl::And(items)
        }
        Raw::Or(items) => Tl::Or(all(items)?),
        Raw::Then(items) => Tl::Then(all(items)?),
        Raw::Forall(var, a) => Tl::Forall(var, Box::new(classify(*a, v)?)),
        Raw::Exists(var, a) => Tl::Exists(var, Box::new(classify(*a, v)?)),
        Raw::ForN(n, var, a) => Tl::ForN(n, var, Box::new(classify(*a, v)?)),
    })
}

/// `parse_simple_tl(text, predicates, actions)`.
pub fn parse_tl(text: &str, v: &TlVocab) -> Result<Tl, TlError> {
    let mut p = P {
        text,
        s: text.as_bytes(),
        i: 0,
        cost: 0,
    };
    let raw = p.then()?;
    p.ws();
    if p.i != p.s.len() {
        return p.err("unexpected input");
    }
    classify(raw, v)
}

impl Tl {
    /// `is_state_goal`: evaluated on single state-action pairs ("eventually").
    pub fn is_state_goal(&self) -> bool {
        match self {
            Tl::Prim(_) => true,
            Tl::Not(a) | Tl::Forall(_, a) | Tl::Exists(_, a) | Tl::ForN(_, _, a) => {
                a.is_state_goal()
            }
            Tl::And(items) => items[0].is_state_goal(),
            Tl::Or(items) => items.iter().all(Tl::is_state_goal),
            Tl::Then(_) => false,
        }
    }

    /// `extract_propositions_and_actions`: propositions first, then actions;
    /// quantified variables become `<wildcard>`.
    pub fn primitives(&self) -> (Vec<Prim>, Vec<Prim>) {
        fn walk(t: &Tl, vars: &mut Vec<String>, props: &mut Vec<Prim>, acts: &mut Vec<Prim>) {
            match t {
                Tl::Prim(p) => {
                    let mut p = p.clone();
                    for a in &mut p.args {
                        if vars.contains(a) {
                            *a = "<wildcard>".into();
                        }
                    }
                    if p.is_action {
                        acts.push(p)
                    } else {
                        props.push(p)
                    }
                }
                Tl::Not(a) => walk(a, vars, props, acts),
                Tl::And(items) | Tl::Or(items) | Tl::Then(items) => {
                    for i in items {
                        walk(i, vars, props, acts);
                    }
                }
                Tl::Forall(v, a) | Tl::Exists(v, a) | Tl::ForN(_, v, a) => {
                    vars.push(v.clone());
                    walk(a, vars, props, acts);
                    vars.pop();
                }
            }
        }
        let (mut props, mut acts) = (Vec::new(), Vec::new());
        walk(self, &mut Vec::new(), &mut props, &mut acts);
        (props, acts)
    }
}

/// One state of a trajectory, as the formula sees it.
pub trait TlState {
    /// Whether the ground proposition holds.
    fn holds(&self, p: &Prim) -> bool;
    /// `state.objects`: every object as `name.id`.
    fn objects(&self) -> &[String];
}

/// An executed action: name and `name.id` arguments.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlAction {
    pub name: String,
    pub args: Vec<String>,
}

fn ground(p: &Prim, map: &[(String, String)]) -> Prim {
    let mut g = p.clone();
    for a in &mut g.args {
        if let Some((_, v)) = map.iter().rev().find(|(k, _)| k == a) {
            *a = v.clone();
        }
    }
    g
}

fn eval_state<S: TlState>(
    t: &Tl,
    s: &S,
    a: Option<&TlAction>,
    map: &mut Vec<(String, String)>,
) -> bool {
    match t {
        Tl::Prim(p) => {
            let g = ground(p, map);
            if p.is_action {
                a.is_some_and(|a| a.name == g.name && a.args == g.args)
            } else {
                s.holds(&g)
            }
        }
        Tl::Not(x) => !eval_state(x, s, a, map),
        Tl::And(items) => items.iter().all(|i| eval_state(i, s, a, map)),
        Tl::Or(items) => items.iter().any(|i| eval_state(i, s, a, map)),
        Tl::Exists(v, x) | Tl::Forall(v, x) => {
            let exists = matches!(t, Tl::Exists(..));
            let mut result = !exists;
            for o in s.objects() {
                map.push((v.clone(), o.clone()));
                let r = eval_state(x, s, a, map);
                map.pop();
                if r == exists {
                    result = exists;
                    break;
                }
            }
            result
        }
        Tl::ForN(n, v, x) => {
            let mut count = 0;
            for o in s.objects() {
                map.push((v.clone(), o.clone()));
                count += eval_state(x, s, a, map) as u64;
                map.pop();
            }
            count >= *n
        }
        Tl::Then(_) => false,
    }
}

/// `(rv, shortest_prefix)` of `expression.eval(trajectory)`.
fn eval<S: TlState>(
    t: &Tl,
    states: &[&S],
    actions: &[TlAction],
    map: &mut Vec<(String, String)>,
) -> Option<usize> {
    let pairs = states.len();
    // Pair i carries action i; the last state carries none.
    let action = |i: usize| actions.get(i);
    if t.is_state_goal() {
        return (0..pairs)
            .find(|&i| eval_state(t, states[i], action(i), map))
            .map(|i| i + 1);
    }
    match t {
        Tl::And(items) => {
            let mut best = 0;
            for i in items {
                best = best.max(eval(i, states, actions, map)?);
            }
            Some(best)
        }
        Tl::Or(items) => items
            .iter()
            .filter_map(|i| eval(i, states, actions, map))
            .min(),
        Tl::Then(items) => {
            let mut used = 0;
            for i in items {
                let (s, a) = if used >= states.len() {
                    (&states[..0], &actions[..0])
                } else {
                    (&states[used..], &actions[used.min(actions.len())..])
                };
                used += eval(i, s, a, map)?;
            }
            Some(states.len())
        }
        Tl::Exists(v, x) => {
            let objects: Vec<String> = states
                .first()
                .map(|s| s.objects().to_vec())
                .unwrap_or_default();
            let mut best = None;
            for o in objects {
                map.push((v.clone(), o));
                if let Some(r) = eval(x, states, actions, map) {
                    best = Some(best.map_or(r, |b: usize| b.min(r)));
                }
                map.pop();
            }
            best
        }
        // Temporal `not`, `forall`, `forn` never occur in the goals.
        _ => None,
    }
}

/// `eval_simple_tl(expression, StateActionSequence(states, actions))`:
/// `states` has one more entry than `actions` (the last state has no action).
pub fn eval_trajectory<S: TlState>(t: &Tl, states: &[&S], actions: &[TlAction]) -> bool {
    eval(t, states, actions, &mut Vec::new()).is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocab() -> (Vec<String>, Vec<String>) {
        (
            ["ON", "ONTOP", "CLOSED"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            ["TOUCH", "SLEEP"].iter().map(|s| s.to_string()).collect(),
        )
    }

    #[test]
    fn precedence_and_errors() {
        let (p, a) = vocab();
        let v = TlVocab {
            predicates: &p,
            actions: &a,
        };
        let t = parse_tl("ON(a.1) and CLOSED(a.1) or ON(b.2) then TOUCH(a.1)", &v).unwrap();
        assert!(
            matches!(&t, Tl::Then(items) if matches!(&items[0], Tl::Or(o) if matches!(&o[0], Tl::And(_))))
        );
        let q = parse_tl("exists x0. ((TOUCH(x0) or TOUCH(x0))) then (ON(tv.4))", &v).unwrap();
        assert!(matches!(q, Tl::Then(_)));
        assert_eq!(parse_tl("SLEEP()", &v).unwrap().primitives().1.len(), 1);
        assert_eq!(
            parse_tl("POUR(a.1, b.2)", &v),
            Err(TlError::UnknownPrimitive("POUR".into()))
        );
        assert!(matches!(parse_tl("", &v), Err(TlError::Syntax(_))));
        assert!(matches!(
            parse_tl("ON(a.1) ON(b.2)", &v),
            Err(TlError::Syntax(_))
        ));
    }

    // Read as the official Earley parser reads them (probed on eai-eval 1.0.5).
    #[test]
    fn keywords_need_no_word_boundary_and_fall_back_to_names() {
        let (p, a) = vocab();
        let v = TlVocab {
            predicates: &p,
            actions: &a,
        };
        let text = |f: &str| format!("{:?}", parse_tl(f, &v));
        let not_on = "Ok(Not(Prim(Prim { name: \"ON\", args: [\"x.1\"], is_action: false })))";
        assert_eq!(text("notON(x.1)"), not_on);
        assert_eq!(text("(notON(x.1))"), not_on);
        assert!(matches!(
            parse_tl("ON(x.1) andnotON(y.2)", &v),
            Ok(Tl::And(items)) if matches!(&items[1], Tl::Not(_))
        ));
        for (f, name) in [
            ("nothing(x.1)", "hing"),
            ("not_ON(x.1)", "_ON"),
            ("not(x.1)", "not"),
            ("not (x.1)", "not"),
            ("not1(x.1)", "not1"),
            ("notnot(x.1)", "not"),
            ("forall(x.1)", "forall"),
            ("fornx(x.1)", "fornx"),
            ("ON(x.1) orand(y.1)", "and"),
            ("forallx.(notXYZ(x))", "XYZ"),
        ] {
            assert_eq!(
                parse_tl(f, &v),
                Err(TlError::UnknownPrimitive(name.into())),
                "{f}"
            );
        }
        assert!(matches!(
            parse_tl("forallx. (ON(x))", &v),
            Ok(Tl::Forall(x, _)) if x == "x"
        ));
        assert!(matches!(
            parse_tl("forn2.x.(ON(x))", &v),
            Ok(Tl::ForN(2, x, _)) if x == "x"
        ));
        // `\w` is Python's: a one-dot leader or a no-break space ends a name.
        for f in ["ON(x\u{2024}1)", "ON\u{a0}(x.1)", "ON(x.1) or(y.2)"] {
            assert!(matches!(parse_tl(f, &v), Err(TlError::Syntax(_))), "{f}");
        }
        for f in [
            "ON\u{24b6}(x.1)",
            "ON(x\u{24b6}.1)",
            "ON(x\u{903}.1)",
            "ON(x\u{203f}.1)",
        ] {
            assert!(matches!(parse_tl(f, &v), Err(TlError::Syntax(_))), "{f}");
        }
        for arg in ["x\u{e9}.1", "x\u{bd}.1"] {
            assert!(matches!(
                parse_tl(&format!("ON({arg})"), &v),
                Ok(Tl::Prim(p)) if p.args == [arg]
            ));
        }
    }

    // The depths measured on the official parser: the last that parses, and one more.
    #[test]
    fn nesting_fails_where_the_official_parser_recurses_too_deep() {
        let (p, a) = vocab();
        let v = TlVocab {
            predicates: &p,
            actions: &a,
        };
        let parens = |n: usize| format!("{}ON(a.1){}", "(".repeat(n), ")".repeat(n));
        let nots = |n: usize| format!("{}ON(a.1)", "not ".repeat(n));
        let both = |n: usize| format!("{}ON(a.1){}", "(not ".repeat(n), ")".repeat(n));
        for (f, last) in [
            (&parens as &dyn Fn(usize) -> String, 121),
            (&nots, 487),
            (&both, 97),
        ] {
            assert!(parse_tl(&f(last), &v).is_ok(), "{last}");
            assert!(matches!(
                parse_tl(&f(last + 1), &v),
                Err(TlError::Syntax(_))
            ));
            assert!(matches!(parse_tl(&f(50_000), &v), Err(TlError::Syntax(_))));
        }
    }
}
