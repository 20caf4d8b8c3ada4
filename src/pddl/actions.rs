//! `(:action …)` blocks read as `eval_utils.extract_action_details` reads them,
//! and the completed domain `complete_pddl_domain` writes.

use crate::py::hash::{PySet, str_hash};
use crate::py::{is_space, split};

/// One action of a reply or of the gold table, as text.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ActionText {
    pub name: String,
    pub parameters: String,
    pub preconditions: String,
    pub effects: String,
}

/// Why the official extractor raises (the reply is then a format error).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ExtractError(pub String);

fn is_word(c: char) -> bool {
    c == '_' || c.is_alphanumeric()
}

/// Finds `\(:action\s+(\w+)` from char index `from`: (name, end index).
fn find_action(c: &[char], from: usize) -> Option<(String, usize)> {
    let pat: Vec<char> = "(:action".chars().collect();
    let mut i = from;
    while i + pat.len() <= c.len() {
        if c[i..i + pat.len()] == pat[..] {
            let mut j = i + pat.len();
            let ws = j;
            while j < c.len() && is_space(c[j]) {
                j += 1;
            }
            let w = j;
            while j < c.len() && is_word(c[j]) {
                j += 1;
            }
            if j > ws && w > ws && j > w {
                return Some((c[w..j].iter().collect(), j));
            }
        }
        i += 1;
    }
    None
}

fn find(c: &[char], needle: &str, from: usize) -> Option<usize> {
    let n: Vec<char> = needle.chars().collect();
    (from..c.len().saturating_sub(n.len() - 1)).find(|&i| c[i..i + n.len()] == n[..])
}

/// `extract_block`: from the char after an opening paren to its balance.
fn block(c: &[char], start: usize) -> Result<String, ExtractError> {
    let overrun = || ExtractError("IndexError: string index out of range".into());
    if *c.get(start).ok_or_else(overrun)? == ')' {
        return Ok(")".into());
    }
    let mut open = 1;
    let mut i = start;
    while open > 0 {
        i += 1;
        match c.get(i).ok_or_else(overrun)? {
            '(' => open += 1,
            ')' => open -= 1,
            _ => {}
        }
    }
    Ok(c[start..=i].iter().collect())
}

/// `content.find("(", idx) + 1` (0 when there is none, as in Python).
fn after_paren(c: &[char], idx: usize) -> usize {
    find(c, "(", idx).map(|p| p + 1).unwrap_or(0)
}

fn tidy(block: &str) -> String {
    format!("({}", split(block).collect::<Vec<_>>().join(" ")).replace(") )", "))")
}

/// The actions of a reply, in dict order (a repeated name keeps its first
/// position and its last definition).
pub fn extract_actions(content: &str) -> Result<Vec<ActionText>, ExtractError> {
    let no_comments: String = content
        .split('\n')
        .map(|line| line.split(';').next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let text = split(&no_comments).collect::<Vec<_>>().join(" ");
    let c: Vec<char> = text.chars().collect();
    let mut out: Vec<ActionText> = Vec::new();
    let mut idx = 0;
    while let Some((name, start)) = find_action(&c, idx) {
        let (Some(p), Some(pre), Some(eff)) = (
            find(&c, ":parameters", start),
            find(&c, ":precondition", start),
            find(&c, ":effect", start),
        ) else {
            break;
        };
        let params = block(&c, after_paren(&c, p))?;
        let pres = block(&c, after_paren(&c, pre)).unwrap_or_else(|_| "()".into());
        let effs = block(&c, after_paren(&c, eff)).unwrap_or_else(|_| "()".into());
        let action = ActionText {
            name: name.clone(),
            parameters: tidy(&params),
            preconditions: tidy(&pres),
            effects: tidy(&effs),
        };
        match out.iter_mut().find(|a| a.name == name) {
            Some(slot) => *slot = action,
            None => out.push(action),
        }
        let first_close = effs
            .chars()
            .position(|ch| ch == ')')
            .map(|p| p as i64)
            .unwrap_or(-1);
        idx = (first_close + eff as i64 + 1).max(0) as usize;
    }
    Ok(out)
}

/// `complete_pddl_domain`: the header, the predicted actions, every gold
/// action the reply did not define, and the closing parenthesis. The gold
/// actions come in the order the official code iterates them,
/// `set(gold_action_dict.keys()) - set(action_dict.keys())` under
/// `PYTHONHASHSEED=0`, so the file is the official one byte for byte (`gold`
/// in `gold_action.json` order).
pub fn complete_domain(header: &str, predicted: &[ActionText], gold: &[ActionText]) -> String {
    let mut d = header.to_string();
    let write = |d: &mut String, a: &ActionText| {
        d.push_str(&format!(
            "\n\n    (:action {}\n        :parameters {}\n        :precondition {}\n        :effect {}\n    )",
            a.name, a.parameters, a.preconditions, a.effects
        ));
    };
    for a in predicted {
        write(&mut d, a);
    }
    fn names(actions: &[ActionText]) -> PySet<&str> {
        let mut set = PySet::new();
        for a in actions {
            set.add(str_hash(&a.name), a.name.as_str());
        }
        set
    }
    for (_, name) in names(gold).difference(&names(predicted)).iter() {
        if let Some(a) = gold.iter().find(|g| g.name == *name) {
            write(&mut d, a);
        }
    }
    d.push(')');
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extracts_actions_like_the_official_regex() {
        let text = "(:action slice-carvingknife :parameters (?o - object) :precondition (and (a ?o)) :effect (and (b ?o)))\n; note\n(:action open :parameters (?c - character ?o - object) :precondition () :effect (open ?o))";
        let acts = extract_actions(text).unwrap();
        assert_eq!(acts.len(), 2);
        assert_eq!(acts[0].name, "slice");
        assert_eq!(acts[0].preconditions, "(and (a ?o))");
        assert_eq!(acts[1].preconditions, "()");
        assert_eq!(acts[1].effects, "(open ?o)");
    }

    #[test]
    fn unbalanced_bodies_become_empty_and_unbalanced_parameters_raise() {
        let a =
            extract_actions("(:action a :parameters (?x) :precondition (and (p ?x) :effect (q ?x)")
                .unwrap();
        assert_eq!(a[0].preconditions, "(()");
        assert_eq!(a[0].effects, "(q ?x)");
        assert!(extract_actions("(:action a :parameters (?x :precondition :effect").is_err());
    }
}
