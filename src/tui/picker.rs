//! Drawing the sessions picker: the ablation table of the pair's sessions
//! (fixed columns, then every metric), the sort column marked in its header.

use super::app::SessionPicker;
use crate::data::Pair;
use crate::session::ablation::AblationRow;
use crate::session::time::format_utc;
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Row, Table, TableState};

/// The text of one cell of `row` in `column`.
pub fn cell(row: &AblationRow, column: &str) -> String {
    match column {
        "name" => row.name.clone(),
        "template" => row.template.clone(),
        "model" => row.model.clone(),
        "date" => format_utc(row.created_ms),
        "cost" => format!("${:.4}", row.cost_usd),
        "scored" => row.scored.to_string(),
        "succeeded" => {
            if row.excluded > 0 {
                format!("{} (-{} flagged)", row.succeeded, row.excluded)
            } else {
                row.succeeded.to_string()
            }
        }
        metric => row
            .metrics
            .get(metric)
            .map_or("—".to_string(), |v| format!("{v:.4}")),
    }
}

/// Draws the table into `area`.
pub fn draw(frame: &mut Frame, p: &SessionPicker, pair: Pair, area: Rect) {
    let columns = p.columns();
    let arrow = if p.descending { "▼" } else { "▲" };
    let header = Row::new(columns.iter().enumerate().map(|(i, c)| {
        let text = if i == p.column {
            format!("{c} {arrow}")
        } else {
            c.clone()
        };
        Line::styled(
            text,
            if i == p.column {
                Style::new().bold().fg(Color::Yellow)
            } else {
                Style::new().bold()
            },
        )
    }));
    let rows = p
        .table
        .rows
        .iter()
        .map(|r| Row::new(columns.iter().map(|c| cell(r, c))));
    let widths = columns.iter().map(|c| {
        let widest = p
            .table
            .rows
            .iter()
            .map(|r| cell(r, c).chars().count())
            .max()
            .unwrap_or(0);
        Constraint::Length((widest.max(c.chars().count() + 2)).min(40) as u16)
    });
    let table = Table::new(rows, widths)
        .header(header)
        .block(
            Block::new()
                .borders(Borders::ALL)
                .border_style(Style::new().fg(Color::Yellow))
                .title(format!(
                    " sessions of {pair} · sort: {} {arrow} (< > column, r reverse) · Enter reopens · Esc closes ",
                    p.sort_column()
                )),
        )
        .row_highlight_style(Style::new().add_modifier(Modifier::REVERSED));
    let mut state = TableState::default().with_selected(Some(p.cursor));
    frame.render_stateful_widget(table, area, &mut state);
}
