//! Drawing the sessions picker: the ablation table of the pair's sessions,
//! as many columns as fit the width (the sort column always among them),
//! the sort column marked in its header, and the keys in its title.

use super::app::SessionPicker;
use crate::clock::format_utc;
use crate::data::Pair;
use crate::session::ablation::AblationRow;
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Row, Table, TableState};

/// The text of one cell of `row` of `pair`'s table in `column` (`held`: a
/// live process writes it). Names lose the `<env>_<task>-` every row shares.
pub fn cell(row: &AblationRow, pair: Pair, column: &str, held: bool) -> String {
    match column {
        "name" => row
            .name
            .strip_prefix(&format!("{}-", pair.file_stem()))
            .unwrap_or(&row.name)
            .to_string(),
        "status" => row.status.shown(held).to_string(),
        "template" => row.template_label(),
        "model" if row.provider == "-" => row.model.clone(),
        "model" => format!("{}/{}", row.provider, row.model),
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
    let all = p.columns();
    let width = |c: &str| {
        let widest = p
            .table
            .rows
            .iter()
            .map(|r| cell(r, pair, c, p.held.contains(&r.name)).chars().count())
            .max()
            .unwrap_or(0);
        widest.max(c.chars().count() + 2).min(40)
    };
    // Columns from the left while they fit; the sort column replaces the
    // last that fit when it would fall off.
    let room = area.width.saturating_sub(2) as usize;
    let mut shown: Vec<usize> = Vec::new();
    let mut used = 0;
    for (i, c) in all.iter().enumerate() {
        let w = width(c) + 1;
        if used + w > room {
            break;
        }
        used += w;
        shown.push(i);
    }
    if !shown.contains(&p.column) {
        let w = width(&all[p.column]) + 1;
        while used + w > room {
            match shown.pop() {
                Some(i) => used -= width(&all[i]) + 1,
                None => break,
            }
        }
        shown.push(p.column);
    }
    let arrow = if p.descending { "▼" } else { "▲" };
    let header = Row::new(shown.iter().map(|&i| {
        let c = &all[i];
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
    let rows = p.table.rows.iter().map(|r| {
        Row::new(
            shown
                .iter()
                .map(|&i| cell(r, pair, &all[i], p.held.contains(&r.name))),
        )
    });
    let widths = shown
        .iter()
        .map(|&i| Constraint::Length(width(&all[i]) as u16));
    let hidden = all.len() - shown.len();
    let table = Table::new(rows, widths)
        .header(header)
        .block(
            Block::new()
                .borders(Borders::ALL)
                .border_style(Style::new().fg(Color::Yellow))
                .title(format!(
                    " sessions of {pair} · sort: {} {arrow}{}{} ",
                    p.sort_column(),
                    if hidden > 0 {
                        format!(" · {hidden} columns off-screen")
                    } else {
                        String::new()
                    },
                    match p.hidden() {
                        0 => String::new(),
                        n => format!(" · {n} empty hidden"),
                    }
                ))
                .title_bottom(format!(
                    " Enter reopens · R resumes · A archives · D deletes · < > column · r reverse · a {} empty · Esc ",
                    if p.show_empty { "hides" } else { "shows" }
                )),
        )
        .row_highlight_style(Style::new().add_modifier(Modifier::REVERSED));
    let mut state = TableState::default().with_selected(Some(p.cursor));
    frame.render_stateful_widget(table, area, &mut state);
}
