//! The in-TUI template editor: a multi-line text area (ratatui-textarea: undo,
//! redo, selection, search) over one template file, saved atomically so the
//! template reloads through the same path an outside editor's save takes.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::style::{Color, Modifier, Style};
use ratatui_textarea::TextArea;
use std::path::{Path, PathBuf};

/// The editor's keys, for the help overlay and its title bar.
pub const KEYS: &str = "Ctrl-S save · Ctrl-Z undo · Ctrl-Y redo · Ctrl-F search · F3/Ctrl-G next · Shift-F3 previous · Esc close";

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
        Ok(Editor {
            path: path.to_path_buf(),
            area,
            saved: lines,
            search: None,
            confirm_discard: false,
            note: None,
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
            KeyCode::Char('z') if ctrl => {
                self.area.undo();
                Outcome::Stay
            }
            KeyCode::Char('y') if ctrl => {
                self.area.redo();
                Outcome::Stay
            }
            KeyCode::Char('f') if ctrl => {
                self.search = Some(String::new());
                Outcome::Stay
            }
            KeyCode::Char('g') if ctrl => self.next(true),
            KeyCode::F(3) if key.modifiers.contains(KeyModifiers::SHIFT) => self.next(false),
            KeyCode::F(3) => self.next(true),
            _ => {
                self.area.input(key);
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
