//! The metrics tab: the official summary metrics of the current run of the
//! pair, each with its change against the baseline run and a sparkline over
//! every run of the pair in this sitting, plus the instances that got fixed or
//! broke between the two runs.

use super::app::App;
use super::scores::{self, flat_metrics, sparkline};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};

/// The tab's lines.
pub fn lines(app: &App) -> Vec<Line<'static>> {
    let Some(current) = app.current_run() else {
        return vec![Line::styled(
            format!(
                "No run of {} yet: o imports an outputs file, r runs the selection through a provider.",
                app.pair
            ),
            Style::new().fg(Color::DarkGray),
        )];
    };
    let runs: Vec<(usize, &scores::Run)> = app
        .runs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.pair == app.pair)
        .collect();
    let baseline = app.baseline_run();
    let mut out = vec![Line::from(vec![
        Span::styled("current  ", Style::new().bold()),
        Span::raw(format!(
            "run {} · {}",
            app.current_index().map_or(0, |i| i + 1),
            current.label()
        )),
    ])];
    out.push(Line::from(vec![
        Span::styled("baseline ", Style::new().bold()),
        Span::raw(match baseline {
            Some((i, b)) => format!("run {} · {} (b picks another)", i + 1, b.label()),
            None => "none yet (a second run of this pair becomes comparable)".into(),
        }),
    ]));
    if let Some(crash) = &current.report.official_crash {
        out.push(Line::styled(
            format!("the official evaluator would abort on this run: {crash}"),
            Style::new().fg(Color::Magenta),
        ));
    }
    out.push(Line::raw(""));
    out.push(Line::styled(
        format!(
            "{:<32} {:>10} {:>10}  runs 1..{}",
            "official metric",
            "value",
            "Δ baseline",
            runs.len()
        ),
        Style::new().bold(),
    ));
    let before = baseline
        .map(|(_, b)| flat_metrics(&b.report.metrics))
        .unwrap_or_default();
    for (key, value) in flat_metrics(&current.report.metrics) {
        let delta = before
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| value - v);
        let delta_span = match delta {
            None => Span::styled(format!("{:>10}", "—"), Style::new().fg(Color::DarkGray)),
            Some(d) if d.abs() < 1e-12 => {
                Span::styled(format!("{:>10}", "="), Style::new().fg(Color::DarkGray))
            }
            Some(d) => Span::styled(
                format!("{:>+10.4}", d),
                Style::new().fg(if d > 0.0 { Color::Green } else { Color::Red }),
            ),
        };
        let series: Vec<f64> = runs
            .iter()
            .filter_map(|(_, r)| {
                flat_metrics(&r.report.metrics)
                    .into_iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v)
            })
            .collect();
        out.push(Line::from(vec![
            Span::raw(format!("{key:<32} {value:>10.4} ")),
            delta_span,
            Span::styled(
                format!("  {}", sparkline(&series)),
                Style::new().fg(Color::Cyan),
            ),
        ]));
    }
    if let Some((_, b)) = baseline {
        let mut fixed = Vec::new();
        let mut broke = Vec::new();
        for inst in app.set.iter() {
            let id = inst.id.to_string();
            match (scores::passed(b, &id), scores::passed(current, &id)) {
                (Some(false) | None, Some(true)) => fixed.push(id),
                (Some(true), Some(false)) => broke.push(id),
                _ => {}
            }
        }
        out.push(Line::raw(""));
        out.push(Line::from(vec![
            Span::styled(
                format!("fixed {}: ", fixed.len()),
                Style::new().bold().fg(Color::Green),
            ),
            Span::raw(fixed.join(" ")),
        ]));
        out.push(Line::from(vec![
            Span::styled(
                format!("broke {}: ", broke.len()),
                Style::new().bold().fg(Color::Red),
            ),
            Span::raw(broke.join(" ")),
        ]));
        out.push(Line::styled(
            "v cycles the list to “changed since baseline”",
            Style::new().fg(Color::DarkGray),
        ));
    }
    out
}
