//! Script lines (`[PUTBACK] <soap> (1002) <washing_machine> (1001)`) and the
//! official action space with its arities (`scripts.py:Action`,
//! `scripts.py:parse_script_line`).

use regex::Regex;
use std::sync::OnceLock;
use thiserror::Error;

macro_rules! actions {
    ($($v:ident = ($s:literal, $n:literal)),* $(,)?) => {
        /// Every member of `scripts.py:Action` (`LOOKAT_MEDIUM` is an alias of `LOOKAT`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
        #[serde(rename_all = "SCREAMING_SNAKE_CASE")]
        pub enum Action { $($v),* }

        impl Action {
            pub fn name(self) -> &'static str {
                match self { $(Action::$v => $s),* }
            }
            /// Number of object arguments.
            pub fn arity(self) -> usize {
                match self { $(Action::$v => $n),* }
            }
            /// `Action[name]` for an upper-case name, aliases included.
            pub fn member(name: &str) -> Option<Action> {
                match name {
                    $($s => Some(Action::$v),)*
                    "LOOKAT_MEDIUM" => Some(Action::Lookat),
                    _ => None,
                }
            }
        }
    };
}

actions!(
    Close = ("CLOSE", 1),
    Drink = ("DRINK", 1),
    Find = ("FIND", 1),
    Walk = ("WALK", 1),
    Grab = ("GRAB", 1),
    Lookat = ("LOOKAT", 1),
    LookatShort = ("LOOKAT_SHORT", 1),
    LookatLong = ("LOOKAT_LONG", 1),
    Open = ("OPEN", 1),
    Pointat = ("POINTAT", 1),
    Putback = ("PUTBACK", 2),
    Putin = ("PUTIN", 2),
    Putobjback = ("PUTOBJBACK", 1),
    Run = ("RUN", 1),
    Sit = ("SIT", 1),
    Standup = ("STANDUP", 0),
    Switchoff = ("SWITCHOFF", 1),
    Switchon = ("SWITCHON", 1),
    Touch = ("TOUCH", 1),
    Turnto = ("TURNTO", 1),
    Watch = ("WATCH", 1),
    Wipe = ("WIPE", 1),
    Puton = ("PUTON", 1),
    Putoff = ("PUTOFF", 1),
    Greet = ("GREET", 1),
    Drop = ("DROP", 1),
    Read = ("READ", 1),
    Lie = ("LIE", 1),
    Pour = ("POUR", 2),
    Type = ("TYPE", 1),
    Push = ("PUSH", 1),
    Pull = ("PULL", 1),
    Move = ("MOVE", 1),
    Wash = ("WASH", 1),
    Rinse = ("RINSE", 1),
    Scrub = ("SCRUB", 1),
    Squeeze = ("SQUEEZE", 1),
    Plugin = ("PLUGIN", 1),
    Plugout = ("PLUGOUT", 1),
    Cut = ("CUT", 1),
    Eat = ("EAT", 1),
    Sleep = ("SLEEP", 0),
    Wakeup = ("WAKEUP", 0),
    Release = ("RELEASE", 1),
);

/// One parsed script line: the action and the object ids of its arguments
/// (names are ignored by the official code with `instance_selection=True`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScriptLine {
    pub action: Action,
    pub args: Vec<u32>,
}

/// `ScriptParseException` of the official parser.
#[derive(Debug, Clone, Error, PartialEq, Eq)]
pub enum ScriptParseError {
    #[error("cannot parse action in `{0}`")]
    NoAction(String),
    #[error("unknown action `{0}`")]
    UnknownAction(String),
    #[error("object id `{0}` is not an integer")]
    BadId(String),
    #[error("wrong number of parameters for {action}: got {got}, expected {expected}")]
    Arity {
        action: &'static str,
        got: usize,
        expected: usize,
    },
}

fn action_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"^\[(\w+)\]").expect("static regex"))
}

fn param_re() -> &'static Regex {
    static RE: OnceLock<Regex> = OnceLock::new();
    RE.get_or_init(|| Regex::new(r"<(.+?)>\s*\((.+?)\)").expect("static regex"))
}

/// Parses a line like `scripts.py:parse_script_line`: the action (upper-cased)
/// must be an `Action` member, then `<name> (id)` pairs are read left to right.
pub fn parse_script_line(line: &str) -> Result<ScriptLine, ScriptParseError> {
    let s = line.trim();
    let m = action_re()
        .captures(s)
        .ok_or_else(|| ScriptParseError::NoAction(s.to_string()))?;
    let name = m[1].to_uppercase();
    let action =
        Action::member(&name).ok_or_else(|| ScriptParseError::UnknownAction(name.clone()))?;
    let mut rest = &s[m.get(1).expect("group 1").end()..];
    let mut args = Vec::new();
    while let Some(p) = param_re().captures(rest) {
        let id_text = p.get(2).expect("group 2");
        let id = parse_python_int(id_text.as_str())
            .ok_or_else(|| ScriptParseError::BadId(id_text.as_str().to_string()))?;
        args.push(id);
        rest = &rest[id_text.end()..];
    }
    if args.len() != action.arity() {
        return Err(ScriptParseError::Arity {
            action: action.name(),
            got: args.len(),
            expected: action.arity(),
        });
    }
    Ok(ScriptLine { action, args })
}

/// `int(s)` for the ids the simulator can hold (surrounding whitespace and a
/// sign allowed, `_` digit separators as Python allows).
fn parse_python_int(s: &str) -> Option<u32> {
    let t = s.trim();
    let t = t.strip_prefix('+').unwrap_or(t);
    if t.is_empty() || t.starts_with('_') || t.ends_with('_') || t.contains("__") {
        return None;
    }
    t.replace('_', "").parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_official_lines() {
        let l = parse_script_line("[PUTBACK] <soap> (1002) <washing_machine> (1001)").unwrap();
        assert_eq!(l.action, Action::Putback);
        assert_eq!(l.args, vec![1002, 1001]);
        assert_eq!(parse_script_line("[sleep]").unwrap().action, Action::Sleep);
        assert_eq!(
            parse_script_line("[LOOKAT_MEDIUM] <tv> (5)")
                .unwrap()
                .action,
            Action::Lookat
        );
        assert!(matches!(
            parse_script_line("[WALK]"),
            Err(ScriptParseError::Arity { .. })
        ));
        assert!(matches!(
            parse_script_line("[FLY] <a> (1)"),
            Err(ScriptParseError::UnknownAction(_))
        ));
    }
}
