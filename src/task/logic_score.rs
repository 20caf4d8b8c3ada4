//! The structural precondition/effect comparison of transition modeling,
//! literally as `virtualhome_eval/simulation/evolving_graph/logic_score.py`:
//! tokenise → stack-parse into nested tuples → align (pad `and`/`or` children
//! with `()`, rename the gold quantifier variable by substring replacement) →
//! expressions → match (literals by exact text; `and`/`or` children by
//! SciPy's Hopcroft–Karp on the 0/1 score matrix, scores truncated to int),
//! reduced to sets of predicate names. The official quirks are kept: every
//! fully matching child pair contributes to "matched", and a predicted child
//! counts as unmatched when its index is not among the matched *column*
//! indices.

//!
//! The official functions recurse once per nesting level, so CPython's
//! recursion limit (1,000 frames) makes them raise on text nested about
//! [`MAX_NESTING`] parentheses deep; the failure is caught like any other
//! (three empty sets). The reader here refuses the same depth before
//! building anything, so its own recursion stays bounded too.

use crate::py::{is_space, strip};
use std::collections::BTreeSet;

/// The parenthesis depth past which the official functions hit CPython's
/// recursion limit (measured: 991 levels of `not` score, 996 raise; the
/// evaluator's own frames make the exact level shift by a few).
pub const MAX_NESTING: usize = 992;

/// A parsed PDDL piece: an atom text (`next_to ?char ?obj`, `()`) or a tuple
/// whose first element is the operator.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Node {
    Atom(String),
    Tuple(Vec<Node>),
}

#[derive(Debug, Clone, PartialEq)]
enum Expr {
    Literal(String),
    Not(Box<Expr>),
    And(Vec<Expr>),
    Or(Vec<Expr>),
    When(Box<Expr>, Box<Expr>),
    Exists(Node, Box<Expr>),
    Forall(Node, Box<Expr>),
}

/// The predicate names of one comparison.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LogicMatch {
    pub matched: BTreeSet<String>,
    pub unmatched_pred: BTreeSet<String>,
    pub unmatched_gold: BTreeSet<String>,
    /// Set when the text nests past [`MAX_NESTING`] (the official recursion
    /// limit): the comparison failed, so the three sets are empty.
    pub too_deep: Option<String>,
}

fn tokenize(s: &str) -> Vec<String> {
    let mut tokens = Vec::new();
    let mut buf = String::new();
    for c in s.chars() {
        if c == '(' || c == ')' {
            if !buf.is_empty() {
                tokens.push(strip(&buf).to_string());
                buf.clear();
            }
            tokens.push(c.to_string());
        } else if is_space(c) {
            if !buf.is_empty() {
                buf.push(c);
            }
        } else {
            buf.push(c);
        }
    }
    if !buf.is_empty() {
        tokens.push(strip(&buf).to_string());
    }
    tokens
}

enum Item {
    Open,
    Node(Node),
}

fn parse_pddl(s: &str) -> Result<Node, String> {
    let mut stack: Vec<Item> = Vec::new();
    let mut depth = 0usize;
    for t in tokenize(s) {
        if t == "(" {
            depth += 1;
            if depth > MAX_NESTING {
                return Err(format!(
                    "RecursionError: nested more than {MAX_NESTING} parentheses deep"
                ));
            }
            stack.push(Item::Open);
        } else if t == ")" {
            depth = depth.saturating_sub(1);
            match stack.last() {
                None => return Err("IndexError: unbalanced ')'".into()),
                Some(Item::Open) => {
                    stack.pop();
                    stack.push(Item::Node(Node::Atom("()".into())));
                    continue;
                }
                Some(_) => {}
            }
            let mut sub = Vec::new();
            while let Some(Item::Node(_)) = stack.last() {
                if let Some(Item::Node(n)) = stack.pop() {
                    sub.push(n);
                }
            }
            if stack.pop().is_none() {
                return Err("IndexError: pop from empty list".into());
            }
            sub.reverse();
            let op = match &sub[0] {
                Node::Atom(a) => Some(a.as_str()),
                Node::Tuple(_) => None,
            };
            let node = match op {
                Some("and" | "or") => Node::Tuple(sub),
                Some("not") if sub.len() == 2 => Node::Tuple(sub),
                Some("exists" | "forall" | "when") if sub.len() == 3 => Node::Tuple(sub),
                Some("not" | "exists" | "forall" | "when") => {
                    return Err("AssertionError: wrong operator arity".into());
                }
                _ => {
                    let mut words = Vec::new();
                    for n in &sub {
                        match n {
                            Node::Atom(a) => words.push(a.as_str()),
                            Node::Tuple(_) => {
                                return Err(
                                    "TypeError: sequence item: expected str, tuple found".into()
                                );
                            }
                        }
                    }
                    Node::Atom(words.join(" "))
                }
            };
            stack.push(Item::Node(node));
        } else {
            stack.push(Item::Node(Node::Atom(t)));
        }
    }
    if stack.len() == 1 {
        return Ok(match stack.pop() {
            Some(Item::Node(n)) => n,
            _ => Node::Atom("(".into()),
        });
    }
    Err("Parsing error, check the structure of the input expression".into())
}

fn replace_in(n: &Node, old: &str, new: &str) -> Node {
    match n {
        Node::Atom(a) => Node::Atom(a.replace(old, new)),
        Node::Tuple(items) => Node::Tuple(items.iter().map(|i| replace_in(i, old, new)).collect()),
    }
}

fn op(n: &Node) -> Option<&str> {
    match n {
        Node::Tuple(items) => match items.first() {
            Some(Node::Atom(a)) => Some(a.as_str()),
            _ => None,
        },
        Node::Atom(_) => None,
    }
}

fn align(e1: Node, e2: Node) -> Result<(Node, Node), String> {
    let (Node::Tuple(t1), Node::Tuple(t2)) = (&e1, &e2) else {
        return Ok((e1, e2));
    };
    let (op1, op2) = (op(&e1).unwrap_or(""), op(&e2).unwrap_or(""));
    if op1 == op2 && (op1 == "exists" || op1 == "forall") {
        let var_name = |v: &Node| match v {
            Node::Atom(a) => Ok(strip(a.split('-').next().unwrap_or("")).to_string()),
            Node::Tuple(_) => {
                Err("AttributeError: 'tuple' object has no attribute 'split'".to_string())
            }
        };
        let (v1, v2) = (var_name(&t1[1])?, var_name(&t2[1])?);
        let var2 = replace_in(&t2[1], &v2, &v1);
        let body2 = replace_in(&t2[2], &v2, &v1);
        return Ok((e1.clone(), Node::Tuple(vec![t2[0].clone(), var2, body2])));
    }
    let logical = |o: &str| o == "and" || o == "or";
    if logical(op1) && logical(op2) {
        let (a1, a2) = (&t1[1..], &t2[1..]);
        let n = a1.len().max(a2.len());
        let mut out1 = vec![t1[0].clone()];
        let mut out2 = vec![t2[0].clone()];
        let pad = Node::Atom("()".into());
        for i in 0..n {
            let s1 = a1.get(i).cloned().unwrap_or_else(|| pad.clone());
            let s2 = a2.get(i).cloned().unwrap_or_else(|| pad.clone());
            let (x, y) = align(s1, s2)?;
            out1.push(x);
            out2.push(y);
        }
        return Ok((Node::Tuple(out1), Node::Tuple(out2)));
    }
    Ok((e1, e2))
}

fn to_expr(n: &Node) -> Result<Expr, String> {
    let Node::Tuple(items) = n else {
        let Node::Atom(a) = n else { unreachable!() };
        return Ok(Expr::Literal(a.clone()));
    };
    let args = &items[1..];
    Ok(match op(n).unwrap_or("") {
        "not" => Expr::Not(Box::new(to_expr(&args[0])?)),
        "when" => Expr::When(Box::new(to_expr(&args[0])?), Box::new(to_expr(&args[1])?)),
        "exists" => Expr::Exists(args[0].clone(), Box::new(to_expr(&args[1])?)),
        "forall" => Expr::Forall(args[0].clone(), Box::new(to_expr(&args[1])?)),
        "and" => Expr::And(args.iter().map(to_expr).collect::<Result<_, _>>()?),
        "or" => Expr::Or(args.iter().map(to_expr).collect::<Result<_, _>>()?),
        other => return Err(format!("unknown operator `{other}`")),
    })
}

type Matched = (f64, Vec<Expr>, Vec<Expr>, Vec<Expr>);

fn same_kind(a: &Expr, b: &Expr) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

fn match_exprs(e1: &Expr, e2: &Expr) -> Matched {
    use Expr::*;
    if let (Literal(a), Literal(b)) = (e1, e2) {
        return if a == b {
            (1.0, vec![e1.clone()], vec![], vec![])
        } else {
            (0.0, vec![], vec![e1.clone()], vec![e2.clone()])
        };
    }
    if !same_kind(e1, e2) {
        return (0.0, vec![], vec![e1.clone()], vec![e2.clone()]);
    }
    let keep = |score: f64, full: bool| {
        if full {
            (score, vec![e1.clone()], vec![], vec![])
        } else {
            (score, vec![], vec![e1.clone()], vec![e2.clone()])
        }
    };
    match (e1, e2) {
        (Not(a), Not(b)) => {
            let s = match_exprs(a, b).0;
            keep(s, s > 0.0)
        }
        (When(c1, q1), When(c2, q2)) => {
            let ok = match_exprs(c1, c2).0 == 1.0 && match_exprs(q1, q2).0 == 1.0;
            keep(if ok { 1.0 } else { 0.0 }, ok)
        }
        (Exists(v1, b1), Exists(v2, b2)) | (Forall(v1, b1), Forall(v2, b2)) => {
            if v1 == v2 {
                let s = match_exprs(b1, b2).0;
                keep(s, s > 0.0)
            } else {
                (0.0, vec![], vec![e1.clone()], vec![e2.clone()])
            }
        }
        (And(s1), And(s2)) | (Or(s1), Or(s2)) => {
            let mut adj = vec![vec![false; s2.len()]; s1.len()];
            let mut matched = Vec::new();
            for (i, a) in s1.iter().enumerate() {
                for (j, b) in s2.iter().enumerate() {
                    let (score, sub, _, _) = match_exprs(a, b);
                    // numpy int array assignment truncates the float score.
                    if score.trunc() > 0.0 {
                        adj[i][j] = true;
                        matched.extend(sub);
                    }
                }
            }
            let rows = hopcroft_karp(&adj, s2.len());
            let total = rows.iter().filter(|r| r.is_some()).count();
            let min = s1.len().min(s2.len());
            let cols: Vec<usize> = rows.iter().flatten().copied().collect();
            let um1 = s1
                .iter()
                .enumerate()
                .filter(|(i, _)| !cols.contains(i) || rows[*i].is_none())
                .map(|(_, e)| e.clone())
                .collect();
            let um2 = s2
                .iter()
                .enumerate()
                .filter(|(j, _)| !cols.contains(j))
                .map(|(_, e)| e.clone())
                .collect();
            let score = if min > 0 {
                total as f64 / min as f64
            } else {
                0.0
            };
            (score, matched, um1, um2)
        }
        _ => (0.0, vec![], vec![e1.clone()], vec![e2.clone()]),
    }
}

/// `scipy.sparse.csgraph.maximum_bipartite_matching(perm_type="column")`:
/// the column matched to each row, as SciPy's Hopcroft–Karp finds it.
fn hopcroft_karp(adj: &[Vec<bool>], ncols: usize) -> Vec<Option<usize>> {
    let i = adj.len();
    let inf = i64::from(i32::MAX);
    let neighbours: Vec<Vec<usize>> = adj
        .iter()
        .map(|row| (0..ncols).filter(|&c| row[c]).collect())
        .collect();
    let mut x: Vec<i64> = vec![-1; i];
    let mut y: Vec<usize> = vec![i; ncols];
    let mut dist = vec![0i64; i + 1];
    let mut parents = vec![0usize; i];
    loop {
        let mut q = Vec::with_capacity(i + 1);
        for v in 0..i {
            if x[v] < 0 {
                dist[v] = 0;
                q.push(v);
            } else {
                dist[v] = inf;
            }
        }
        dist[i] = inf;
        let mut head = 0;
        while head < q.len() {
            let v = q[head];
            head += 1;
            if dist[v] < dist[i] {
                for &u in &neighbours[v] {
                    if dist[y[u]] == inf {
                        dist[y[u]] = dist[v] + 1;
                        q.push(y[u]);
                    }
                }
            }
        }
        if dist[i] == inf {
            break;
        }
        for w in 0..i {
            if x[w] >= 0 {
                continue;
            }
            let mut done = false;
            let mut stack = vec![w];
            while let Some(v) = stack.pop() {
                for &u in &neighbours[v] {
                    let yu = y[u];
                    if dist[yu] == dist[v] + 1 {
                        if yu == i {
                            done = true;
                            let (mut v, mut u) = (v, u as i64);
                            loop {
                                dist[v] = inf;
                                let u_old = x[v];
                                y[u as usize] = v;
                                x[v] = u;
                                u = u_old;
                                if v == w {
                                    break;
                                }
                                v = parents[v];
                            }
                            break;
                        }
                        stack.push(yu);
                        parents[yu] = v;
                    }
                }
                if done {
                    break;
                }
            }
        }
    }
    x.into_iter()
        .map(|c| (c >= 0).then_some(c as usize))
        .collect()
}

fn names(e: &Expr, out: &mut BTreeSet<String>) {
    match e {
        Expr::Literal(s) => {
            out.insert(s.split(' ').next().unwrap_or("").to_string());
        }
        Expr::Not(a) => names(a, out),
        Expr::And(xs) | Expr::Or(xs) => xs.iter().for_each(|x| names(x, out)),
        Expr::When(c, q) => {
            names(c, out);
            names(q, out);
        }
        Expr::Exists(_, b) | Expr::Forall(_, b) => names(b, out),
    }
}

fn name_set(es: &[Expr]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    es.iter().for_each(|e| names(e, &mut out));
    out
}

/// `calculate_logic_score(pred, gold)` reduced to predicate-name sets; any
/// failure (unbalanced or ill-formed text) yields three empty sets.
pub fn logic_match(pred: &str, gold: &str) -> LogicMatch {
    let run = || -> Result<LogicMatch, String> {
        let (a, b) = align(parse_pddl(pred)?, parse_pddl(gold)?)?;
        let (_, m, u1, u2) = match_exprs(&to_expr(&a)?, &to_expr(&b)?);
        let found = LogicMatch {
            matched: name_set(&m),
            unmatched_pred: name_set(&u1),
            unmatched_gold: name_set(&u2),
            too_deep: None,
        };
        Ok(found)
    };
    // The recursive steps take a few KB of stack per level in a debug build:
    // nesting near the limit is compared on a thread with room for it.
    let deep = [pred, gold]
        .iter()
        .any(|t| t.matches('(').count() > SHALLOW);
    let result = if deep {
        std::thread::scope(|s| {
            std::thread::Builder::new()
                .stack_size(DEEP_STACK)
                .spawn_scoped(s, run)
                .map_err(|e| format!("cannot start a thread for a deep comparison: {e}"))?
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p))
        })
    } else {
        run()
    };
    result.unwrap_or_else(|e| LogicMatch {
        too_deep: e.starts_with("RecursionError").then_some(e),
        ..LogicMatch::default()
    })
}

/// Texts with more parentheses than this are compared on a [`DEEP_STACK`] thread.
const SHALLOW: usize = 64;
/// Room for [`MAX_NESTING`] levels of the recursive steps.
const DEEP_STACK: usize = 64 * 1024 * 1024;

#[cfg(test)]
mod tests {
    use super::*;

    fn set(xs: &[&str]) -> BTreeSet<String> {
        xs.iter().map(|s| s.to_string()).collect()
    }

    // The verified examples of the research note (eai-virtualhome.md §7).
    #[test]
    fn documented_examples() {
        let gold = "(and (next_to ?char ?obj) (grabbable ?obj))";
        let m = logic_match("(and (next_to ?char ?obj))", gold);
        assert_eq!(m.matched, set(&["next_to"]));
        assert_eq!(m.unmatched_pred, set(&["()"]));
        assert_eq!(m.unmatched_gold, set(&["grabbable"]));
        let m = logic_match("(next_to ?char ?obj)", gold);
        assert_eq!(m.matched, set(&[]));
        assert_eq!(m.unmatched_pred, set(&["next_to"]));
        assert_eq!(m.unmatched_gold, set(&["grabbable", "next_to"]));
        let m = logic_match("(and (next_to ?c ?o))", "(and (next_to ?char ?obj))");
        assert_eq!(
            (m.unmatched_pred, m.unmatched_gold),
            (set(&["next_to"]), set(&["next_to"]))
        );
        let m = logic_match("(and (next_to ?char ?obj) (grabbable ?obj)", gold);
        assert_eq!(m, LogicMatch::default());
    }

    // Checked against the official function: renaming `?o` to `?x` also turns
    // `?obj` into `?xbj`, so the bodies differ; with equal names they match.
    #[test]
    fn quantifier_renaming_is_plain_substring_replacement() {
        let m = logic_match(
            "(forall (?x - object) (not (inside ?x ?obj)))",
            "(forall (?o - object) (not (inside ?o ?obj)))",
        );
        assert_eq!(m.matched, set(&[]));
        assert_eq!(
            (m.unmatched_pred, m.unmatched_gold),
            (set(&["inside"]), set(&["inside"]))
        );
        let m = logic_match(
            "(forall (?x - object) (not (inside ?x ?obj)))",
            "(forall (?x - object) (not (inside ?x ?obj)))",
        );
        assert_eq!(m.matched, set(&["inside"]));
    }

    // Checked against the official function: 990 levels of `not` are
    // compared, 995 raise RecursionError (empty sets); 50,000 must not recurse.
    #[test]
    fn deep_nesting_fails_like_the_recursion_limit() {
        let gold = "(and (next_to ?char ?obj) (grabbable ?obj))";
        let nots = |n: usize| format!("({}next_to ?char ?obj{})", "not (".repeat(n), ")".repeat(n));
        let m = logic_match(&nots(990), gold);
        assert_eq!(m.unmatched_pred, set(&["next_to"]));
        assert_eq!(m.unmatched_gold, set(&["grabbable", "next_to"]));
        let refused = |m: LogicMatch| {
            assert!(m.too_deep.is_some());
            assert!(
                m.matched.is_empty() && m.unmatched_pred.is_empty() && m.unmatched_gold.is_empty()
            );
        };
        refused(logic_match(&nots(995), gold));
        refused(logic_match(
            &format!("{}(a){}", "(not ".repeat(50_000), ")".repeat(50_000)),
            gold,
        ));
    }

    #[test]
    fn matching_follows_scipy() {
        // Two rows that both fit column 0 only: one stays unmatched.
        let adj = vec![vec![true, false], vec![true, false]];
        assert_eq!(hopcroft_karp(&adj, 2), vec![Some(0), None]);
        let adj = vec![vec![true, true], vec![true, false]];
        assert_eq!(hopcroft_karp(&adj, 2), vec![Some(1), Some(0)]);
    }
}
