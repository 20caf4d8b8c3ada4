//! The text of rendered lines without their styles, one per line: what
//! `App::detail_text` and the view tests read.

use ratatui::text::Line;

/// `lines` as plain text, joined by newlines.
pub fn plain(lines: &[Line]) -> String {
    lines
        .iter()
        .map(|l| {
            l.spans
                .iter()
                .map(|s| s.content.as_ref())
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("\n")
}
