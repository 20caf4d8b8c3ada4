//! Tab 7, pictures: the headline metric of every run of the pair in this
//! sitting as a bar chart (the baseline's bar marked `b` and yellow, the
//! current one `*` and cyan), and the error categories of the current run
//! as bars with the change against the baseline; the category `c` filters
//! the instance list by is the highlighted bar. Also the pass/fail strip of
//! an instance over the last runs, drawn in the instance list.

use super::scores::{self, Run};
use crate::data::Pair;
use crate::session::compare::flatten_metrics;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Bar, BarChart, Block, Borders, Paragraph};

/// What the charts are drawn from (a snapshot of the app's state).
pub struct ChartsView<'a> {
    pub pair: Pair,
    pub runs: &'a [Run],
    pub current: Option<usize>,
    pub baseline: Option<usize>,
    /// The error category the instance list is filtered by.
    pub category: Option<&'a str>,
}

/// How many instances of `run` have each error category, in first-seen order.
pub fn category_counts(run: &Run) -> Vec<(String, u64)> {
    run.categories()
        .into_iter()
        .map(|c| {
            let n = run
                .report
                .instances
                .iter()
                .filter(|r| {
                    r.errors.contains(&c) || r.items.iter().any(|i| i.category.as_ref() == Some(&c))
                })
                .count() as u64;
            (c, n)
        })
        .collect()
}

/// The headline metric's name and value of `run`.
fn headline(run: &Run) -> Option<(String, f64)> {
    crate::session::compare::headline(run.metrics())
        .or_else(|| flatten_metrics(run.metrics()).into_iter().next())
}

/// The runs of the pair: their index into `runs` and headline value.
fn series(v: &ChartsView) -> (Option<String>, Vec<(usize, f64)>) {
    let name = v.current.and_then(|i| headline(&v.runs[i])).map(|(k, _)| k);
    let points = v
        .runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.pair == v.pair)
        .filter_map(|(i, r)| {
            let key = name.as_ref()?;
            flatten_metrics(r.metrics())
                .into_iter()
                .find(|(k, _)| k == key)
                .map(|(_, x)| (i, x))
        })
        .collect();
    (name, points)
}

/// The same pictures as text (what tests and screen readers get).
pub fn lines(v: &ChartsView) -> Vec<Line<'static>> {
    let Some(current) = v.current.map(|i| &v.runs[i]) else {
        return vec![Line::styled(
            format!("No run of {} yet: the charts need one.", v.pair),
            Style::new().fg(Color::DarkGray),
        )];
    };
    let (name, points) = series(v);
    let mut out = vec![Line::raw(format!(
        "{} over the runs: {}",
        name.unwrap_or_else(|| "no metric".into()),
        points
            .iter()
            .map(|(i, x)| format!("run {}{} {x:.1}", i + 1, mark(v, *i)))
            .collect::<Vec<_>>()
            .join(" · ")
    ))];
    let before = v.baseline.map(|b| category_counts(&v.runs[b]));
    for (c, n) in category_counts(current) {
        out.push(Line::raw(format!(
            "{c} {n}{}",
            change(before.as_deref(), &c, n)
        )));
    }
    out
}

fn mark(v: &ChartsView, i: usize) -> &'static str {
    if Some(i) == v.current {
        "*"
    } else if Some(i) == v.baseline {
        "b"
    } else {
        ""
    }
}

/// ` (+3)` against the baseline's count, ` (=)`, or nothing without a baseline.
fn change(before: Option<&[(String, u64)]>, category: &str, n: u64) -> String {
    let Some(before) = before else {
        return String::new();
    };
    let was = before
        .iter()
        .find(|(c, _)| c == category)
        .map_or(0, |(_, m)| *m) as i64;
    match n as i64 - was {
        0 => " (=)".into(),
        d => format!(" ({d:+})"),
    }
}

/// Draws both charts into `area`.
pub fn draw(frame: &mut Frame, area: Rect, v: &ChartsView) {
    let Some(current) = v.current.map(|i| &v.runs[i]) else {
        frame.render_widget(Paragraph::new(lines(v)), area);
        return;
    };
    let [top, bottom] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(area);
    let (name, points) = series(v);
    let bars: Vec<Bar> = points
        .iter()
        .map(|&(i, x)| {
            let colour = if Some(i) == v.current {
                Color::Cyan
            } else if Some(i) == v.baseline {
                Color::Yellow
            } else {
                Color::DarkGray
            };
            Bar::with_label(
                format!("{}{}", i + 1, mark(v, i)),
                (x * 10.0).round().max(0.0) as u64,
            )
            .text_value(format!("{x:.1}"))
            .style(Style::new().fg(colour))
        })
        .collect();
    frame.render_widget(
        BarChart::vertical(bars).bar_width(6).bar_gap(1).block(
            Block::new().borders(Borders::BOTTOM).title(Line::from(vec![
                Span::styled(name.unwrap_or_else(|| "metric".into()), Style::new().bold()),
                Span::raw(" over the runs of this sitting · "),
                Span::styled("b baseline", Style::new().fg(Color::Yellow)),
                Span::raw(" · "),
                Span::styled("* current", Style::new().fg(Color::Cyan)),
            ])),
        ),
        top,
    );
    let before = v.baseline.map(|b| category_counts(&v.runs[b]));
    let bars: Vec<Bar> = category_counts(current)
        .into_iter()
        .map(|(c, n)| {
            let chosen = v.category == Some(c.as_str());
            Bar::with_label(format!("{c}{}", change(before.as_deref(), &c, n)), n)
                .style(Style::new().fg(if chosen { Color::Magenta } else { Color::Red }))
        })
        .collect();
    frame.render_widget(
        BarChart::horizontal(bars)
            .bar_gap(0)
            .block(Block::new().title(Line::from(vec![
                Span::styled("error categories", Style::new().bold()),
                Span::raw(
                    " of the current run (change against the baseline) · c filters the list by one",
                ),
            ]))),
        bottom,
    );
}

/// An instance's verdicts over the last `n` runs of the pair, oldest first:
/// `✓` passed, `✗` failed, `·` no reply.
pub fn strip(runs: &[&Run], id: &str) -> Vec<Span<'static>> {
    runs.iter()
        .map(|r| match scores::passed(r, id) {
            Some(true) => Span::styled("✓", Style::new().fg(Color::Green)),
            Some(false) => Span::styled("✗", Style::new().fg(Color::Red)),
            None => Span::styled("·", Style::new().fg(Color::DarkGray)),
        })
        .collect()
}
