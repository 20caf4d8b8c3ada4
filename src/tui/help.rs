//! The help overlay (`?`): generated from the one key table
//! (`keys::BINDINGS`), grouped, and scrollable so it fits any screen the
//! layout works in. A component: it owns whether it is open and its
//! scroll, takes its keys (`handle`) and draws itself.

use super::keys::{Action, BINDINGS, Group};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph};
use std::cell::Cell;

/// The lines of the help: each group's title, then its keys.
pub fn lines() -> Vec<Line<'static>> {
    let mut out = Vec::new();
    for group in Group::ALL {
        if !out.is_empty() {
            out.push(Line::raw(""));
        }
        out.push(Line::styled(group.title(), Style::new().bold()));
        for b in BINDINGS.iter().filter(|b| b.group == group) {
            out.push(Line::from(vec![
                Span::styled(
                    format!("{:>16}  ", b.label()),
                    Style::new().fg(Color::Yellow),
                ),
                Span::raw(b.what),
            ]));
        }
    }
    out.push(Line::raw(""));
    out.push(Line::styled("editor (i)", Style::new().bold()));
    out.push(Line::raw(format!("  {}", super::editor::KEYS)));
    out.push(Line::raw(""));
    out.push(Line::styled(
        "Every run is saved as a session (sessions/, or $EAIW_SESSIONS).",
        Style::new().fg(Color::DarkGray),
    ));
    out
}

/// The first line shown when the help is scrolled by `scroll` in `rows` rows.
fn clamp(scroll: usize, rows: usize) -> usize {
    scroll.min(lines().len().saturating_sub(rows))
}

/// The overlay's state.
#[derive(Debug, Default)]
pub struct Help {
    pub open: bool,
    /// First line shown (kept within the help by drawing).
    scroll: Cell<usize>,
}

impl Help {
    /// An action while the help is open: scroll (`page` rows a page) or close.
    pub fn handle(&mut self, action: &Action, page: usize) {
        let at = self.scroll.get();
        let next = match action {
            Action::ToggleHelp | Action::Escape | Action::Quit => {
                self.open = false;
                0
            }
            Action::Up => at.saturating_sub(1),
            Action::Down => at + 1,
            Action::PageUp => at.saturating_sub(page.max(1)),
            Action::PageDown => at + page.max(1),
            Action::Top => 0,
            Action::Bottom => usize::MAX / 2,
            _ => at,
        };
        self.scroll.set(clamp(next, 1));
    }

    /// Draws the help over `area` (the last page stops at the last line).
    pub fn draw(&self, frame: &mut Frame, area: Rect) {
        draw(frame, area, &self.scroll)
    }
}

fn draw(frame: &mut Frame, area: Rect, scroll: &Cell<usize>) {
    let all = lines();
    let width = 104.min(area.width.saturating_sub(4));
    let height = (all.len() as u16 + 2).min(area.height.saturating_sub(2));
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let rows = height.saturating_sub(2) as usize;
    let first = clamp(scroll.get(), rows);
    scroll.set(first);
    let more = if all.len() > rows {
        format!(
            " keys {}–{} of {} · ↑ ↓ PgUp PgDn scroll · Esc closes ",
            first + 1,
            (first + rows).min(all.len()),
            all.len()
        )
    } else {
        " keys · Esc closes ".to_string()
    };
    let shown: Vec<Line> = all.into_iter().skip(first).take(rows).collect();
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(shown).block(
            Block::new()
                .borders(Borders::ALL)
                .title(more)
                .border_style(Style::new().fg(Color::Yellow)),
        ),
        popup,
    );
}
