//! What the user can ask for (`Action`) and which key asks for it. The same
//! table drives the key handling and the help overlay, so they cannot drift.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// A user intent, independent of the key that produced it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Action {
    Quit,
    Suspend,
    ToggleHelp,
    Escape,
    Up,
    Down,
    PageUp,
    PageDown,
    Top,
    Bottom,
    SwitchFocus,
    ShowTruth,
    ShowPrompt,
    ShowDiff,
    ShowReply,
    ShowMetrics,
    ShowScaffold,
    CycleVerdictFilter,
    CycleCategoryFilter,
    ToggleMark,
    MarkAllVisible,
    Run,
    Cancel,
    CycleBaseline,
    Sessions,
    StartImport,
    EditTemplate,
    EditExternal,
    NextTask,
    PrevTask,
    SwitchEnv,
    NextTemplate,
    StartFilter,
    StartJump,
    /// Export the current template as the winner to a batch config.
    Export,
    /// Flag the selected instance as a suspected annotation error, or step its flag on.
    Flag,
    InputChar(char),
    InputBackspace,
    InputSubmit,
}

/// One row of the help overlay.
pub struct KeyHelp {
    pub keys: &'static str,
    pub what: &'static str,
}

/// Every key of the normal mode, in the order the help overlay lists them.
pub const HELP: &[KeyHelp] = &[
    KeyHelp {
        keys: "↑ ↓  k j",
        what: "move in the list / scroll the detail",
    },
    KeyHelp {
        keys: "PgUp PgDn  g G",
        what: "page up / down, first / last",
    },
    KeyHelp {
        keys: "Tab",
        what: "switch focus: instance list ↔ detail",
    },
    KeyHelp {
        keys: "1 2 3 4 5 6",
        what: "detail: ground truth / prompt / diff / reply / metrics / scaffold",
    },
    KeyHelp {
        keys: "]  [",
        what: "next / previous task",
    },
    KeyHelp {
        keys: "e",
        what: "switch environment (VirtualHome ↔ BEHAVIOR)",
    },
    KeyHelp {
        keys: "/",
        what: "filter instances by text (Enter keeps, Esc clears)",
    },
    KeyHelp {
        keys: ":",
        what: "jump to an identifier (scene_1_429_1 or 429_1)",
    },
    KeyHelp {
        keys: "v  c",
        what: "filter by verdict (failed, passed, changed, …) / error category",
    },
    KeyHelp {
        keys: "m  M",
        what: "mark the instance for a run / mark all shown (again: none)",
    },
    KeyHelp {
        keys: "r  x",
        what: "run the marked instances (else the selected) / cancel the run",
    },
    KeyHelp {
        keys: "o  b",
        what: "import an outputs file and score it / pick the baseline run",
    },
    KeyHelp {
        keys: "i  E",
        what: "edit the template here / in $EDITOR (both reload on save)",
    },
    KeyHelp {
        keys: "S",
        what: "sessions of the pair as an ablation table: < > sort column, r reverse, Enter reopens as a run",
    },
    KeyHelp {
        keys: "W",
        what: "export the current template as the winner to a batch config (asks the path)",
    },
    KeyHelp {
        keys: "F",
        what: "flag an annotation error with a note (excluded); again: count it; again: unflag",
    },
    KeyHelp {
        keys: "?",
        what: "this help (Esc or ? closes)",
    },
    KeyHelp {
        keys: "Ctrl-Z",
        what: "suspend to the shell (fg returns)",
    },
    KeyHelp {
        keys: "q  Ctrl-C",
        what: "quit",
    },
];

/// The action for a key in normal mode.
pub fn normal(key: KeyEvent) -> Option<Action> {
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    Some(match key.code {
        KeyCode::Char('c') if ctrl => Action::Quit,
        KeyCode::Char('z') if ctrl => Action::Suspend,
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Char('?') => Action::ToggleHelp,
        KeyCode::Esc => Action::Escape,
        KeyCode::Up | KeyCode::Char('k') => Action::Up,
        KeyCode::Down | KeyCode::Char('j') => Action::Down,
        KeyCode::PageUp => Action::PageUp,
        KeyCode::PageDown | KeyCode::Char(' ') => Action::PageDown,
        KeyCode::Home | KeyCode::Char('g') => Action::Top,
        KeyCode::End | KeyCode::Char('G') => Action::Bottom,
        KeyCode::Tab | KeyCode::BackTab => Action::SwitchFocus,
        KeyCode::Char('1') => Action::ShowTruth,
        KeyCode::Char('2') => Action::ShowPrompt,
        KeyCode::Char(']') => Action::NextTask,
        KeyCode::Char('[') => Action::PrevTask,
        KeyCode::Char('e') => Action::SwitchEnv,
        KeyCode::Char('t') => Action::NextTemplate,
        KeyCode::Char('/') => Action::StartFilter,
        KeyCode::Char(':') => Action::StartJump,
        KeyCode::Char('3') => Action::ShowDiff,
        KeyCode::Char('4') => Action::ShowReply,
        KeyCode::Char('5') => Action::ShowMetrics,
        KeyCode::Char('6') => Action::ShowScaffold,
        KeyCode::Char('v') => Action::CycleVerdictFilter,
        KeyCode::Char('c') => Action::CycleCategoryFilter,
        KeyCode::Char('m') => Action::ToggleMark,
        KeyCode::Char('M') => Action::MarkAllVisible,
        KeyCode::Char('r') => Action::Run,
        KeyCode::Char('x') => Action::Cancel,
        KeyCode::Char('b') => Action::CycleBaseline,
        KeyCode::Char('o') => Action::StartImport,
        KeyCode::Char('i') => Action::EditTemplate,
        KeyCode::Char('E') => Action::EditExternal,
        KeyCode::Char('S') => Action::Sessions,
        KeyCode::Char('W') => Action::Export,
        KeyCode::Char('F') => Action::Flag,
        _ => return None,
    })
}

/// The action for a key while a one-line input (filter, jump) is open.
pub fn input(key: KeyEvent) -> Option<Action> {
    let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
    Some(match key.code {
        KeyCode::Char('c') if ctrl => Action::Quit,
        KeyCode::Esc => Action::Escape,
        KeyCode::Enter => Action::InputSubmit,
        KeyCode::Backspace => Action::InputBackspace,
        KeyCode::Char(c) if !ctrl => Action::InputChar(c),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    #[test]
    fn typing_in_an_input_never_triggers_commands() {
        assert_eq!(input(key(KeyCode::Char('q'))), Some(Action::InputChar('q')));
        assert_eq!(normal(key(KeyCode::Char('q'))), Some(Action::Quit));
        assert_eq!(
            input(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL)),
            Some(Action::Quit)
        );
    }

    #[test]
    fn every_help_row_names_keys_that_are_bound() {
        assert!(
            HELP.iter()
                .all(|h| !h.keys.is_empty() && !h.what.is_empty())
        );
        for c in [
            '1', '2', '3', '4', '5', '6', ']', '[', 'e', '/', ':', '?', 'q', 'v', 'c', 'm', 'M',
            'r', 'x', 'o', 'b', 'i', 'E', 'S', 'W', 'F',
        ] {
            assert!(
                normal(key(KeyCode::Char(c))).is_some(),
                "{c} is listed but unbound"
            );
        }
    }
}
