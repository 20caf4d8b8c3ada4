//! The in-TUI template editor: a multi-line text area (ratatui-textarea: undo,
//! redo, selection, search) over one template file, saved atomically so the
//! template reloads through the same path an outside editor's save takes.
//! Undo and redo go by groups as editors do: a word with the spaces after
//! it, a run of deletions, or whatever was typed before a pause.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::style::{Color, Modifier, Style};
use ratatui_textarea::{TextArea, WrapMode};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A pause this long between two edits starts a new undo group.
pub const UNDO_PAUSE: Duration = Duration::from_millis(800);

/// What an edit was, for grouping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EditKind {
    Word,
    Space,
    Other(KeyCode),
}

/// The edits of the text area, grouped: each group is how many of the
/// area's own undo steps it spans.
#[derive(Debug, Default)]
struct UndoGroups {
    done: Vec<usize>,
    undone: Vec<usize>,
    last: Option<(EditKind, Instant)>,
}

impl UndoGroups {
    fn edited(&mut self, kind: EditKind, at: Instant) {
        let joins = match self.last {
            Some((prev, when)) => {
                at.duration_since(when) < UNDO_PAUSE
                    && match (prev, kind) {
                        (EditKind::Word, EditKind::Word) => true,
                        (EditKind::Word | EditKind::Space, EditKind::Space) => true,
                        (EditKind::Other(a), EditKind::Other(b)) => a == b,
                        _ => false,
                    }
            }
            None => false,
        };
        match self.done.last_mut() {
            Some(n) if joins => *n += 1,
            _ => self.done.push(1),
        }
        self.undone.clear();
        self.last = Some((kind, at));
    }
}

/// The editor's keys, for the help overlay and its title bar.
pub const KEYS: &str = "Ctrl-S save · Ctrl-Z undo · Ctrl-Y redo · Ctrl-F search · F3/Ctrl-G next · Shift-F3 previous · Ctrl-W wrap · Esc close";

/// What a key did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    Stay,
    /// The file was written; the caller reloads the template from it.
    Saved,
    /// Writing failed (the message names the file).
    SaveFailed(String),
    Close,
}

/// An open template file.
pub struct Editor {
    pub path: PathBuf,
    pub area: TextArea<'static>,
    saved: Vec<String>,
    /// The search pattern being typed (Ctrl-F), if the search line is open.
    pub search: Option<String>,
    /// Set after Esc with unsaved changes: a second Esc discards them.
    pub confirm_discard: bool,
    /// A message for the editor's status line (search misses, bad patterns).
    pub note: Option<String>,
    groups: UndoGroups,
}

impl Editor {
    /// Opens `path` for editing.
    pub fn open(path: &Path) -> Result<Editor, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read it to edit: {e}", path.display()))?;
        let lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut area = TextArea::new(lines.clone());
        area.set_line_number_style(Style::new().fg(Color::DarkGray));
        area.set_cursor_line_style(Style::new().add_modifier(Modifier::UNDERLINED));
        area.set_search_style(Style::new().bg(Color::Yellow).fg(Color::Black));
        area.set_max_histories(1000);
        area.set_wrap_mode(WrapMode::WordOrGlyph);
        Ok(Editor {
            path: path.to_path_buf(),
            area,
            saved: lines,
            search: None,
            confirm_discard: false,
            note: None,
            groups: UndoGroups::default(),
        })
    }

    /// True when the text differs from the file as last read or saved.
    pub fn dirty(&self) -> bool {
        self.area.lines() != self.saved.as_slice()
    }

    /// The text as it would be saved.
    pub fn text(&self) -> String {
        let mut t = self.area.lines().join("\n");
        t.push('\n');
        t
    }

    /// Writes the text to the file (atomically).
    pub fn save(&mut self) -> Result<(), String> {
        crate::atomic::write(&self.path, self.text().as_bytes())
            .map_err(|e| format!("{}: cannot save: {e}", self.path.display()))?;
        self.saved = self.area.lines().to_vec();
        Ok(())
    }

    /// Applies one key.
    pub fn key(&mut self, key: KeyEvent) -> Outcome {
        self.key_at(key, Instant::now())
    }

    /// Applies one key pressed at `at` (undo groups split at pauses).
    pub fn key_at(&mut self, key: KeyEvent, at: Instant) -> Outcome {
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        if let Some(pattern) = self.search.as_mut() {
            match key.code {
                KeyCode::Esc => self.search = None,
                KeyCode::Enter => {
                    let pattern = self.search.take().unwrap_or_default();
                    self.find(&pattern);
                }
                KeyCode::Backspace => {
                    pattern.pop();
                }
                KeyCode::Char(c) if !ctrl => pattern.push(c),
                _ => {}
            }
            return Outcome::Stay;
        }
        if key.code != KeyCode::Esc {
            self.confirm_discard = false;
        }
        self.note = None;
        match key.code {
            KeyCode::Char('s') if ctrl => match self.save() {
                Ok(()) => Outcome::Saved,
                Err(e) => Outcome::SaveFailed(e),
            },
            KeyCode::Esc => self.close(),
            KeyCode::Char('c') if ctrl => self.close(),
            KeyCode::Char('z') if ctrl => self.step_history(true),
            KeyCode::Char('y') if ctrl => self.step_history(false),
            KeyCode::Char('f') if ctrl => {
                self.search = Some(String::new());
                Outcome::Stay
            }
            KeyCode::Char('w') if ctrl => {
                let (mode, word) = match self.area.wrap_mode() {
                    WrapMode::None => (WrapMode::WordOrGlyph, "on"),
                    _ => (WrapMode::None, "off"),
                };
                self.area.set_wrap_mode(mode);
                self.note = Some(format!("long lines wrap: {word} (Ctrl-W)"));
                Outcome::Stay
            }
            KeyCode::Char('g') if ctrl => self.next(true),
            KeyCode::F(3) if key.modifiers.contains(KeyModifiers::SHIFT) => self.next(false),
            KeyCode::F(3) => self.next(true),
            _ => {
                if self.area.input(key) {
                    let kind = match key.code {
                        KeyCode::Char(c) if c.is_whitespace() => EditKind::Space,
                        KeyCode::Char(_) if !ctrl => EditKind::Word,
                        code => EditKind::Other(code),
                    };
                    self.groups.edited(kind, at);
                } else {
                    // Moving the cursor ends the group being typed.
                    self.groups.last = None;
                }
                Outcome::Stay
            }
        }
    }

    /// Closes, unless there are unsaved changes and this is the first try.
    fn close(&mut self) -> Outcome {
        if self.dirty() && !self.confirm_discard {
            self.confirm_discard = true;
            self.note = Some("unsaved changes: Ctrl-S saves, Esc again discards".into());
            Outcome::Stay
        } else {
            Outcome::Close
        }
    }

    fn find(&mut self, pattern: &str) {
        match self.area.set_search_pattern(pattern) {
            Err(e) => self.note = Some(format!("search pattern: {e}")),
            Ok(()) if pattern.is_empty() => {}
            Ok(()) => {
                if !self.area.search_forward(true) {
                    self.note = Some(format!("`{pattern}` not found"));
                }
            }
        }
    }

    fn next(&mut self, forward: bool) -> Outcome {
        if self.area.search_pattern().is_none() {
            self.note = Some("no search yet: Ctrl-F".into());
        } else if !(if forward {
            self.area.search_forward(false)
        } else {
            self.area.search_back(false)
        }) {
            self.note = Some("no more matches".into());
        }
        Outcome::Stay
    }

    /// Ctrl-Z (`undo`) or Ctrl-Y: one whole group of edits back or forward.
    fn step_history(&mut self, undo: bool) -> Outcome {
        let g = &mut self.groups;
        let (from, to) = if undo {
            (&mut g.done, &mut g.undone)
        } else {
            (&mut g.undone, &mut g.done)
        };
        if let Some(n) = from.pop() {
            for _ in 0..n {
                if undo {
                    self.area.undo();
                } else {
                    self.area.redo();
                }
            }
            to.push(n);
        }
        g.last = None;
        Outcome::Stay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(code: KeyCode, mods: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, mods)
    }

    fn typed(ed: &mut Editor, text: &str) {
        for c in text.chars() {
            ed.key(key(KeyCode::Char(c), KeyModifiers::NONE));
        }
    }

    #[test]
    fn undo_goes_by_word_and_by_pause() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("t.md");
        std::fs::write(&file, "x\n").unwrap();
        let mut ed = Editor::open(&file).unwrap();
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        for (i, c) in "Our Goal".chars().enumerate() {
            ed.key_at(key(KeyCode::Char(c), KeyModifiers::NONE), at(i as u64 * 50));
        }
        for (i, c) in "ie".chars().enumerate() {
            ed.key_at(
                key(KeyCode::Char(c), KeyModifiers::NONE),
                at(2_000 + i as u64 * 50),
            );
        }
        assert_eq!(ed.area.lines()[0], "Our Goaliex");
        let undo = |ed: &mut Editor| ed.key(key(KeyCode::Char('z'), KeyModifiers::CONTROL));
        undo(&mut ed);
        assert_eq!(ed.area.lines()[0], "Our Goalx", "the pause split the word");
        undo(&mut ed);
        assert_eq!(ed.area.lines()[0], "Our x", "a word at once");
        undo(&mut ed);
        assert_eq!(ed.area.lines()[0], "x", "a word with its space");
        ed.key(key(KeyCode::Char('y'), KeyModifiers::CONTROL));
        assert_eq!(ed.area.lines()[0], "Our x");
    }

    #[test]
    fn edit_undo_redo_search_and_save() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("t.md");
        std::fs::write(&file, "one\ntwo three\n").unwrap();
        let mut ed = Editor::open(&file).unwrap();
        typed(&mut ed, "X");
        assert_eq!(ed.area.lines()[0], "Xone");
        assert!(ed.dirty());
        ed.key(key(KeyCode::Char('z'), KeyModifiers::CONTROL));
        assert_eq!(ed.area.lines()[0], "one");
        ed.key(key(KeyCode::Char('y'), KeyModifiers::CONTROL));
        assert_eq!(ed.area.lines()[0], "Xone");

        ed.key(key(KeyCode::Char('f'), KeyModifiers::CONTROL));
        typed(&mut ed, "three");
        ed.key(key(KeyCode::Enter, KeyModifiers::NONE));
        assert_eq!(ed.area.cursor(), (1usize, 4usize), "cursor on the match");
        typed(&mut ed, "3 ");
        assert_eq!(ed.area.lines()[1], "two 3 three");

        assert_eq!(
            ed.key(key(KeyCode::Esc, KeyModifiers::NONE)),
            Outcome::Stay,
            "unsaved changes are not dropped on the first Esc"
        );
        assert_eq!(
            ed.key(key(KeyCode::Char('s'), KeyModifiers::CONTROL)),
            Outcome::Saved
        );
        assert_eq!(
            std::fs::read_to_string(&file).unwrap(),
            "Xone\ntwo 3 three\n"
        );
        assert!(!ed.dirty());
        assert_eq!(
            ed.key(key(KeyCode::Esc, KeyModifiers::NONE)),
            Outcome::Close
        );
    }
}
