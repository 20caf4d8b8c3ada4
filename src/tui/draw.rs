//! Drawing: a pure function of the [`App`] state onto a ratatui frame.

use super::app::{App, DetailTab, Focus, InputKind, Status, VerdictFilter};
use super::scope::Row;
use super::scores::{self, Outcome};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, List, ListItem, ListState, Paragraph, Wrap};

/// The smallest screen the layout works in.
pub const MIN_WIDTH: u16 = 60;
pub const MIN_HEIGHT: u16 = 12;

/// How many of the last runs the instance list's pass/fail strip shows.
pub const STRIP: usize = 8;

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
    if app.editor.is_some() {
        draw_editor(frame, app, body);
    }
    if app.picker.is_some() {
        draw_picker(frame, app, body);
    }
    if app.help.open {
        app.help.draw(frame, area);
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
        match &app.connection {
            Some(c) => Span::styled(c.provider.name().to_string(), Style::new().fg(Color::Green)),
            None => Span::styled("none (offline)", Style::new().fg(Color::DarkGray)),
        },
        Span::raw("  ·  runs: "),
        Span::raw(
            app.runs
                .iter()
                .filter(|r| r.pair == app.pair)
                .count()
                .to_string(),
        ),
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
    let total = app.rows();
    let mut title = format!(" instances {}/{total} ", app.list.visible().len());
    if app.list.visible().len() == total {
        title = format!(" instances {total} ");
    }
    if let Some(scope) = &app.scope {
        // The file is named on the status line and in the log (`L`).
        title.push_str(&format!("· {} no ground truth ", scope.prompt_only()));
    }
    let list = &app.list;
    if !list.filter.is_empty() {
        title.push_str(&format!("· /{} ", list.filter));
    }
    if list.verdict != VerdictFilter::All {
        title.push_str(&format!("· {} ", list.verdict.name()));
    }
    if let Some(c) = &list.category {
        title.push_str(&format!("· {c} "));
    }
    if !list.marked().is_empty() {
        title.push_str(&format!("· {} marked ", list.marked().len()));
    }
    let block = pane(title, app.focus == Focus::List);
    let inner = block.inner(area);
    let rows = inner.height as usize;
    let offset = list.window(rows);
    let run = app.current_run();
    let flags = app.flags();
    // The pass/fail strip over the last runs, once there are two to compare.
    let mut recent: Vec<&scores::Run> = app.runs.iter().filter(|r| r.pair == app.pair).collect();
    recent.drain(..recent.len().saturating_sub(STRIP));
    if recent.len() < 2 {
        recent.clear();
    }
    // Only the rows in view are built: the list stays cheap for any length.
    let items: Vec<ListItem> = list
        .visible()
        .iter()
        .skip(offset)
        .take(rows.max(1))
        .filter_map(|&i| app.row(i).map(|row| (i, row)))
        .map(|(i, row)| {
            let id = row.id(app.pair);
            let record = run.and_then(|r| r.record(&id));
            let (mark, outcome) = scores::mark(record);
            let colour = match outcome {
                Outcome::Pass => Color::Green,
                Outcome::Fail => Color::Red,
                Outcome::None => Color::DarkGray,
            };
            let score = record
                .and_then(scores::item_score)
                .map_or("    ".to_string(), |s| {
                    format!("{:>3}%", (s * 100.0).round())
                });
            ListItem::new(Line::from(
                [
                    Span::styled(
                        if list.marked().contains(&i) {
                            "● "
                        } else {
                            "  "
                        },
                        Style::new().fg(Color::Yellow),
                    ),
                    match flags.get(&id) {
                        Some(f) if f.exclude => Span::styled("⚑", Style::new().fg(Color::Magenta)),
                        Some(_) => Span::styled("⚐", Style::new().fg(Color::Magenta)),
                        None => Span::raw(" "),
                    },
                    Span::styled(format!("{mark} "), Style::new().fg(colour)),
                    Span::styled(score, Style::new().fg(colour)),
                    Span::raw(" "),
                ]
                .into_iter()
                .chain(super::charts::strip(&recent, &id))
                .chain([
                    Span::raw(if recent.is_empty() { "" } else { " " }),
                    Span::raw(id),
                    Span::raw("  "),
                    match row {
                        Row::Dev(_, inst) => {
                            Span::styled(inst.task_name.clone(), Style::new().fg(Color::DarkGray))
                        }
                        Row::PromptOnly(_) => Span::styled(
                            "no ground truth",
                            Style::new().fg(Color::DarkGray).italic(),
                        ),
                    },
                ])
                .collect::<Vec<_>>(),
            ))
        })
        .collect();
    let mut state = ListState::default()
        .with_selected((!list.visible().is_empty()).then_some(list.cursor() - offset));
    let widget = List::new(items)
        .block(block)
        .highlight_style(Style::new().add_modifier(Modifier::REVERSED));
    frame.render_stateful_widget(widget, area, &mut state);
}

fn draw_detail(frame: &mut Frame, app: &App, area: Rect) {
    let tab = |name: &'static str, active: bool| {
        if active {
            Span::styled(name, Style::new().bold().fg(Color::Yellow))
        } else {
            Span::styled(name, Style::new().fg(Color::DarkGray))
        }
    };
    let mut spans = vec![Span::raw(" ")];
    for (n, (name, t)) in [
        ("1 ground truth", DetailTab::Truth),
        ("2 prompt", DetailTab::Prompt),
        ("3 diff", DetailTab::Diff),
        ("4 reply", DetailTab::Reply),
        ("5 metrics", DetailTab::Metrics),
        ("6 scaffold", DetailTab::Scaffold),
        ("7 charts", DetailTab::Charts),
        ("8 sweeps", DetailTab::Sweeps),
        ("L log", DetailTab::Log),
    ]
    .into_iter()
    // The scaffold tab is named where it applies (action sequencing) or is open.
    .filter(|(_, t)| match t {
        DetailTab::Scaffold => {
            app.pair.task == crate::data::Task::ActionSequencing || app.tab == DetailTab::Scaffold
        }
        // The log is named while it is open, the charts once there is a run.
        DetailTab::Log => app.tab == DetailTab::Log,
        DetailTab::Charts => app.current_run().is_some() || app.tab == DetailTab::Charts,
        DetailTab::Sweeps => app.tab == DetailTab::Sweeps,
        _ => true,
    })
    .enumerate()
    {
        if n > 0 {
            spans.push(Span::raw(" │ "));
        }
        spans.push(tab(name, app.tab == t));
    }
    spans.push(Span::raw(" "));
    let block = pane(String::new(), app.focus == Focus::Detail).title(Line::from(spans));
    let inner = block.inner(area);
    if app.tab == DetailTab::Charts {
        frame.render_widget(block, area);
        return super::charts::draw(frame, inner, &app.charts_view());
    }
    if let (DetailTab::Sweeps, Some(sweep)) = (app.tab, app.sweeps.first()) {
        frame.render_widget(block, area);
        return super::sweep_view::draw(frame, sweep, app.sweep_arm, inner);
    }
    let rows = inner.height as usize;
    app.detail_rows.set(rows);
    // Scrolling is by logical line and only the lines in view are drawn, so
    // a 10k-line reply scrolls as fast as a short one.
    let lines: Vec<Line> = app
        .detail_lines()
        .iter()
        .skip(app.detail_scroll)
        .take(rows)
        .cloned()
        .collect();
    let paragraph = Paragraph::new(lines).block(block);
    frame.render_widget(
        if app.wrap {
            paragraph.wrap(Wrap { trim: false })
        } else {
            paragraph
        },
        area,
    );
}

fn draw_picker(frame: &mut Frame, app: &App, area: Rect) {
    let Some(p) = &app.picker else {
        return;
    };
    frame.render_widget(Clear, area);
    super::picker::draw(frame, p, app.pair, area);
}

fn draw_editor(frame: &mut Frame, app: &App, area: Rect) {
    let Some(ed) = &app.editor else {
        return;
    };
    let [main, line] = Layout::vertical([Constraint::Min(3), Constraint::Length(1)]).areas(area);
    let title = format!(
        " {}{} · {} ",
        ed.path.display(),
        if ed.dirty() { " [modified]" } else { "" },
        super::editor::KEYS
    );
    let block = Block::new()
        .borders(Borders::ALL)
        .border_style(Style::new().fg(Color::Yellow))
        .title(title);
    frame.render_widget(Clear, main);
    let inner = block.inner(main);
    frame.render_widget(block, main);
    frame.render_widget(&ed.area, inner);
    let status = match (&ed.search, &ed.note) {
        (Some(p), _) => Line::from(vec![
            Span::styled("search (regex): ", Style::new().fg(Color::Yellow)),
            Span::raw(p.clone()),
            Span::styled("█", Style::new().fg(Color::Yellow)),
        ]),
        (None, Some(n)) => Line::styled(n.clone(), Style::new().fg(Color::Yellow)),
        (None, None) => Line::styled(
            "saving reloads the template: prompts re-render and cached replies rescore",
            Style::new().fg(Color::DarkGray),
        ),
    };
    frame.render_widget(Clear, line);
    frame.render_widget(Paragraph::new(status), line);
}

fn draw_status(frame: &mut Frame, app: &App, area: Rect) {
    let line = match &app.input {
        Some((kind, text)) => {
            let prompt = match kind {
                InputKind::Filter => "filter: ".to_string(),
                InputKind::Jump => "jump to: ".to_string(),
                InputKind::Import => "outputs file to score: ".to_string(),
                InputKind::Export => {
                    format!("export {} as a batch config to: ", app.export_subject())
                }
                InputKind::Flag => "annotation error, note: ".to_string(),
            };
            Line::from(vec![
                Span::styled(prompt, Style::new().fg(Color::Yellow)),
                Span::raw(text.clone()),
                Span::styled("█", Style::new().fg(Color::Yellow)),
            ])
        }
        None if !app.jobs.is_empty() => Line::styled(
            app.jobs.line().unwrap_or_default(),
            Style::new().fg(Color::Yellow),
        ),
        None => match &app.status {
            Status::Info(m) => Line::styled(m.clone(), Style::new().fg(Color::DarkGray)),
            Status::Error(m) => Line::styled(m.clone(), Style::new().fg(Color::Red)),
        },
    };
    frame.render_widget(Paragraph::new(line), area);
}
