//! Drawing: a pure function of the [`App`] state onto a ratatui frame.

use super::app::{App, DetailTab, Focus, InputKind, Status};
use super::keys::HELP;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, List, ListItem, ListState, Paragraph, Wrap};

/// The smallest screen the layout works in.
pub const MIN_WIDTH: u16 = 60;
pub const MIN_HEIGHT: u16 = 12;

pub fn draw(frame: &mut Frame, app: &App) {
    let area = frame.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        let msg = format!(
            "The terminal is too small: eaiw needs {MIN_WIDTH}×{MIN_HEIGHT}, this one is {}×{}.\nEnlarge it, or press q to quit.",
            area.width, area.height
        );
        frame.render_widget(Paragraph::new(msg).wrap(Wrap { trim: true }), area);
        return;
    }
    let [top, body, status] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(3),
        Constraint::Length(1),
    ])
    .areas(area);
    draw_top(frame, app, top);
    let [list, detail] =
        Layout::horizontal([Constraint::Percentage(38), Constraint::Percentage(62)]).areas(body);
    draw_list(frame, app, list);
    draw_detail(frame, app, detail);
    draw_status(frame, app, status);
    if app.help {
        draw_help(frame, area);
    }
}

fn draw_top(frame: &mut Frame, app: &App, area: Rect) {
    let line = Line::from(vec![
        Span::styled(" eaiw ", Style::new().bold().reversed()),
        Span::raw("  "),
        Span::styled(app.pair.env.name(), Style::new().bold()),
        Span::raw(" · "),
        Span::styled(app.pair.task.name(), Style::new().bold()),
        Span::raw("  ·  template: "),
        Span::styled(app.template.as_str(), Style::new().fg(Color::Cyan)),
        Span::raw("  ·  provider: "),
        Span::styled("none", Style::new().fg(Color::DarkGray)),
    ]);
    frame.render_widget(Paragraph::new(line), area);
}

fn pane(title: String, focused: bool) -> Block<'static> {
    let style = if focused {
        Style::new().fg(Color::Cyan)
    } else {
        Style::new().fg(Color::DarkGray)
    };
    Block::new()
        .borders(Borders::ALL)
        .border_style(style)
        .title(title)
}

fn draw_list(frame: &mut Frame, app: &App, area: Rect) {
    let title = if app.filter.is_empty() {
        format!(" instances {} ", app.set.len())
    } else {
        format!(
            " instances {}/{} · /{} ",
            app.visible.len(),
            app.set.len(),
            app.filter
        )
    };
    let block = pane(title, app.focus == Focus::List);
    let inner = block.inner(area);
    let rows = inner.height as usize;
    app.list_rows.set(rows);
    // Keep the selection in view, moving the window as little as possible.
    let mut offset = app.list_offset.get();
    if app.cursor < offset {
        offset = app.cursor;
    } else if rows > 0 && app.cursor >= offset + rows {
        offset = app.cursor + 1 - rows;
    }
    app.list_offset.set(offset);
    let items: Vec<ListItem> = app
        .visible
        .iter()
        .filter_map(|&i| app.set.at(i))
        .map(|inst| {
            ListItem::new(Line::from(vec![
                Span::raw(inst.id.to_string()),
                Span::raw("  "),
                Span::styled(inst.task_name.clone(), Style::new().fg(Color::DarkGray)),
            ]))
        })
        .collect();
    let list = List::new(items)
        .block(block)
        .highlight_style(Style::new().add_modifier(Modifier::REVERSED));
    let mut state = ListState::default()
        .with_offset(offset)
        .with_selected((!app.visible.is_empty()).then_some(app.cursor));
    frame.render_stateful_widget(list, area, &mut state);
}

fn draw_detail(frame: &mut Frame, app: &App, area: Rect) {
    let tab = |name: &'static str, active: bool| {
        if active {
            Span::styled(name, Style::new().bold().fg(Color::Yellow))
        } else {
            Span::styled(name, Style::new().fg(Color::DarkGray))
        }
    };
    let title = Line::from(vec![
        Span::raw(" "),
        tab("1 ground truth", app.tab == DetailTab::Truth),
        Span::raw(" │ "),
        tab("2 prompt", app.tab == DetailTab::Prompt),
        Span::raw(" "),
    ]);
    let block = pane(String::new(), app.focus == Focus::Detail).title(title);
    let inner = block.inner(area);
    app.detail_rows.set(inner.height as usize);
    let lines: Vec<Line> = app
        .detail_text()
        .lines()
        .map(|l| {
            if !l.is_empty() && !l.starts_with(' ') && app.tab == DetailTab::Truth {
                Line::styled(l.to_string(), Style::new().bold())
            } else {
                Line::raw(l.to_string())
            }
        })
        .collect();
    let scroll = u16::try_from(app.detail_scroll).unwrap_or(u16::MAX);
    frame.render_widget(
        Paragraph::new(lines)
            .block(block)
            .wrap(Wrap { trim: false })
            .scroll((scroll, 0)),
        area,
    );
}

fn draw_status(frame: &mut Frame, app: &App, area: Rect) {
    let line = match &app.input {
        Some((kind, text)) => {
            let prompt = match kind {
                InputKind::Filter => "filter: ",
                InputKind::Jump => "jump to: ",
            };
            Line::from(vec![
                Span::styled(prompt, Style::new().fg(Color::Yellow)),
                Span::raw(text.clone()),
                Span::styled("█", Style::new().fg(Color::Yellow)),
            ])
        }
        None => match &app.status {
            Status::Info(m) => Line::styled(m.clone(), Style::new().fg(Color::DarkGray)),
            Status::Error(m) => Line::styled(m.clone(), Style::new().fg(Color::Red)),
        },
    };
    frame.render_widget(Paragraph::new(line), area);
}

fn draw_help(frame: &mut Frame, area: Rect) {
    let width = 80.min(area.width.saturating_sub(4));
    let height = (HELP.len() as u16 + 4).min(area.height.saturating_sub(2));
    let popup = Rect {
        x: area.x + (area.width - width) / 2,
        y: area.y + (area.height - height) / 2,
        width,
        height,
    };
    let mut lines: Vec<Line> = HELP
        .iter()
        .map(|h| {
            Line::from(vec![
                Span::styled(format!("{:>16}  ", h.keys), Style::new().fg(Color::Yellow)),
                Span::raw(h.what),
            ])
        })
        .collect();
    lines.push(Line::raw(""));
    lines.push(Line::styled(
        "Built: browsing, templates with live reload. Not built yet: runs, scores, sessions.",
        Style::new().fg(Color::DarkGray),
    ));
    frame.render_widget(Clear, popup);
    frame.render_widget(
        Paragraph::new(lines).wrap(Wrap { trim: false }).block(
            Block::new()
                .borders(Borders::ALL)
                .title(" keys ")
                .border_style(Style::new().fg(Color::Yellow)),
        ),
        popup,
    );
}
