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
    ShowCharts,
    ShowSweeps,
    /// Long lines of the detail pane wrap, or are cut at its edge.
    ToggleWrap,
    /// The log of every status message of this sitting.
    MessageLog,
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

/// Which part of the help a binding is listed under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    Move,
    View,
    Filter,
    Run,
    Templates,
    Sessions,
    App,
}

impl Group {
    /// Every group in the order the help lists them.
    pub const ALL: [Group; 7] = [
        Group::Move,
        Group::View,
        Group::Filter,
        Group::Run,
        Group::Templates,
        Group::Sessions,
        Group::App,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Group::Move => "moving",
            Group::View => "what the detail pane shows",
            Group::Filter => "choosing instances",
            Group::Run => "runs and scores",
            Group::Templates => "templates",
            Group::Sessions => "sessions",
            Group::App => "the workbench",
        }
    }
}

/// One key of a binding: a key code, with or without Ctrl.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    pub code: KeyCode,
    pub ctrl: bool,
}

const fn k(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: false,
    }
}

const fn code(code: KeyCode) -> Key {
    Key { code, ctrl: false }
}

const fn ctrl(c: char) -> Key {
    Key {
        code: KeyCode::Char(c),
        ctrl: true,
    }
}

impl Key {
    fn matches(&self, key: &KeyEvent) -> bool {
        self.code == key.code && self.ctrl == key.modifiers.contains(KeyModifiers::CONTROL)
    }

    /// How the help names the key.
    pub fn label(&self) -> String {
        let base = match self.code {
            KeyCode::Char(' ') => "Space".to_string(),
            KeyCode::Char(c) if self.ctrl => c.to_ascii_uppercase().to_string(),
            KeyCode::Char(c) => c.to_string(),
            KeyCode::Up => "↑".into(),
            KeyCode::Down => "↓".into(),
            KeyCode::PageUp => "PgUp".into(),
            KeyCode::PageDown => "PgDn".into(),
            KeyCode::Home => "Home".into(),
            KeyCode::End => "End".into(),
            KeyCode::Tab => "Tab".into(),
            KeyCode::BackTab => "S-Tab".into(),
            KeyCode::Esc => "Esc".into(),
            other => format!("{other:?}"),
        };
        if self.ctrl {
            format!("Ctrl-{base}")
        } else {
            base
        }
    }
}

/// Keys, what they ask for, and how the help describes it.
pub struct Binding {
    pub keys: &'static [Key],
    pub action: Action,
    pub group: Group,
    pub what: &'static str,
}

impl Binding {
    /// The keys as the help lists them (`↑ k`).
    pub fn label(&self) -> String {
        self.keys
            .iter()
            .map(Key::label)
            .collect::<Vec<_>>()
            .join(" ")
    }
}

const fn bind(keys: &'static [Key], action: Action, group: Group, what: &'static str) -> Binding {
    Binding {
        keys,
        action,
        group,
        what,
    }
}

/// Every key of the normal mode: what `normal` answers and what the help
/// overlay lists, grouped, in this order.
pub const BINDINGS: &[Binding] = &[
    bind(
        &[code(KeyCode::Up), k('k')],
        Action::Up,
        Group::Move,
        "up in the list / scroll the detail up",
    ),
    bind(
        &[code(KeyCode::Down), k('j')],
        Action::Down,
        Group::Move,
        "down in the list / scroll the detail down",
    ),
    bind(
        &[code(KeyCode::PageUp)],
        Action::PageUp,
        Group::Move,
        "page up",
    ),
    bind(
        &[code(KeyCode::PageDown), k(' ')],
        Action::PageDown,
        Group::Move,
        "page down",
    ),
    bind(
        &[code(KeyCode::Home), k('g')],
        Action::Top,
        Group::Move,
        "first instance / top of the detail",
    ),
    bind(
        &[code(KeyCode::End), k('G')],
        Action::Bottom,
        Group::Move,
        "last instance / end of the detail",
    ),
    bind(
        &[code(KeyCode::Tab), code(KeyCode::BackTab)],
        Action::SwitchFocus,
        Group::Move,
        "switch focus: instance list ↔ detail",
    ),
    bind(
        &[k(':')],
        Action::StartJump,
        Group::Move,
        "jump to an identifier (scene_1_429_1 or 429_1)",
    ),
    bind(&[k('1')], Action::ShowTruth, Group::View, "ground truth"),
    bind(
        &[k('2')],
        Action::ShowPrompt,
        Group::View,
        "the prompt the template renders",
    ),
    bind(
        &[k('3')],
        Action::ShowDiff,
        Group::View,
        "diff: items, error categories, step trace",
    ),
    bind(
        &[k('4')],
        Action::ShowReply,
        Group::View,
        "reply: post-processing steps, change against the baseline",
    ),
    bind(
        &[k('5')],
        Action::ShowMetrics,
        Group::View,
        "metrics against the baseline, McNemar",
    ),
    bind(
        &[k('6')],
        Action::ShowScaffold,
        Group::View,
        "scaffold: PDDL files, plan, Fast Downward verdict",
    ),
    bind(
        &[k('7')],
        Action::ShowCharts,
        Group::View,
        "charts: the metric over the runs, error categories against the baseline",
    ),
    bind(
        &[k('8')],
        Action::ShowSweeps,
        Group::View,
        "sweeps of this pair: arms as bars with intervals, what the selected arm fixed or broke",
    ),
    bind(
        &[k('w')],
        Action::ToggleWrap,
        Group::View,
        "wrap long lines of the detail, or cut them",
    ),
    bind(&[k(']')], Action::NextTask, Group::View, "next task"),
    bind(&[k('[')], Action::PrevTask, Group::View, "previous task"),
    bind(
        &[k('e')],
        Action::SwitchEnv,
        Group::View,
        "switch environment (VirtualHome ↔ BEHAVIOR)",
    ),
    bind(
        &[k('/')],
        Action::StartFilter,
        Group::Filter,
        "filter instances by text (Enter keeps, Esc clears)",
    ),
    bind(
        &[k('v')],
        Action::CycleVerdictFilter,
        Group::Filter,
        "filter by verdict: failed, passed, changed, not scored",
    ),
    bind(
        &[k('c')],
        Action::CycleCategoryFilter,
        Group::Filter,
        "filter by error category",
    ),
    bind(
        &[k('m')],
        Action::ToggleMark,
        Group::Filter,
        "mark the instance for a run",
    ),
    bind(
        &[k('M')],
        Action::MarkAllVisible,
        Group::Filter,
        "mark all shown (again: none)",
    ),
    bind(
        &[k('r')],
        Action::Run,
        Group::Run,
        "run the marked instances (else the selected)",
    ),
    bind(
        &[k('x')],
        Action::Cancel,
        Group::Run,
        "cancel the run (what finished is saved)",
    ),
    bind(
        &[k('o')],
        Action::StartImport,
        Group::Run,
        "import an outputs file and score it",
    ),
    bind(
        &[k('b')],
        Action::CycleBaseline,
        Group::Run,
        "pick the baseline run",
    ),
    bind(
        &[k('F')],
        Action::Flag,
        Group::Run,
        "flag an annotation error with a note (excluded); again: count it; again: unflag",
    ),
    bind(
        &[k('t')],
        Action::NextTemplate,
        Group::Templates,
        "switch to the next template of the pair",
    ),
    bind(
        &[k('i')],
        Action::EditTemplate,
        Group::Templates,
        "edit the template here (reloads on save)",
    ),
    bind(
        &[k('E')],
        Action::EditExternal,
        Group::Templates,
        "edit the template in $EDITOR (reloads on save)",
    ),
    bind(
        &[k('S')],
        Action::Sessions,
        Group::Sessions,
        "sessions of the pair as an ablation table",
    ),
    bind(
        &[k('W')],
        Action::Export,
        Group::Sessions,
        "export the session looked at as a batch config (asks the path)",
    ),
    bind(
        &[k('?')],
        Action::ToggleHelp,
        Group::App,
        "this help (↑ ↓ scroll, Esc or ? closes)",
    ),
    bind(
        &[k('L')],
        Action::MessageLog,
        Group::App,
        "the log of every message of this sitting (again: back)",
    ),
    bind(
        &[ctrl('z')],
        Action::Suspend,
        Group::App,
        "suspend to the shell (fg returns)",
    ),
    bind(
        &[k('q'), ctrl('c')],
        Action::Quit,
        Group::App,
        "quit (a run in progress is cancelled and saved first)",
    ),
    bind(
        &[code(KeyCode::Esc)],
        Action::Escape,
        Group::App,
        "clear the text filter",
    ),
];

/// The action for a key in normal mode.
pub fn normal(key: KeyEvent) -> Option<Action> {
    BINDINGS
        .iter()
        .find(|b| b.keys.iter().any(|k| k.matches(&key)))
        .map(|b| b.action.clone())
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
    fn every_action_of_the_normal_mode_has_one_binding() {
        let mut seen = Vec::new();
        for b in BINDINGS {
            assert!(!b.keys.is_empty() && !b.what.is_empty());
            assert!(!seen.contains(&b.action), "{:?} bound twice", b.action);
            seen.push(b.action.clone());
            for key in b.keys {
                let mods = if key.ctrl {
                    KeyModifiers::CONTROL
                } else {
                    KeyModifiers::NONE
                };
                assert_eq!(
                    normal(KeyEvent::new(key.code, mods)),
                    Some(b.action.clone())
                );
            }
        }
        assert!(seen.contains(&Action::NextTemplate), "t is listed");
    }

    #[test]
    fn shifted_letters_and_ctrl_keys_are_told_apart() {
        assert_eq!(
            normal(KeyEvent::new(KeyCode::Char('G'), KeyModifiers::SHIFT)),
            Some(Action::Bottom)
        );
        assert_eq!(
            normal(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL)),
            Some(Action::Quit)
        );
        assert_eq!(
            normal(key(KeyCode::Char('c'))),
            Some(Action::CycleCategoryFilter)
        );
    }
}
