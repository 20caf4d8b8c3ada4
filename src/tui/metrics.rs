//! The metrics tab: the official summary metrics of the current run of the
//! pair (without the instances flagged as annotation errors, saying how many),
//! each with its change against the baseline run and a sparkline over every
//! run of the pair in this sitting, plus the instances that got fixed or broke
//! between the two runs with the paired exact McNemar p-value. It says where
//! scores are not the official evaluator's: BEHAVIOR's simulated tasks, and
//! transition modeling without a planner.

use super::scores::{self, Run, sparkline};
use crate::data::{InstanceSet, Pair};
use crate::session::compare::flatten_metrics;
use crate::session::stats::mcnemar_exact;
use crate::task::pairs::scorer_for;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};

/// What the tab is drawn from (a snapshot of the app's state).
pub struct MetricsView<'a> {
    pub pair: Pair,
    /// Every run of this sitting, oldest first.
    pub runs: &'a [Run],
    /// Index into `runs` of the current run of the pair.
    pub current: Option<usize>,
    /// The run compared against, and its index.
    pub baseline: Option<(usize, &'a Run)>,
    pub set: &'a InstanceSet,
    /// Instances flagged as annotation errors and excluded.
    pub excluded: std::collections::BTreeSet<String>,
    /// Whether transition modeling's planner success is scored.
    pub planner: bool,
}

/// The tab's lines.
pub fn lines(app: &MetricsView) -> Vec<Line<'static>> {
    let Some(current) = app.current.map(|i| &app.runs[i]) else {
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
    let baseline = app.baseline;
    let mut out = vec![Line::from(vec![
        Span::styled("current  ", Style::new().bold()),
        Span::raw(format!(
            "run {} · {}",
            app.current.map_or(0, |i| i + 1),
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
    if !current.excluded.is_empty() {
        out.push(Line::styled(
            format!(
                "excluded {} flagged as annotation errors (metrics leave them out; F steps a flag): {}",
                current.excluded.len(),
                current.excluded.join(" ")
            ),
            Style::new().fg(Color::Magenta),
        ));
    }
    if let Some(note) = score_note(app.pair, app.planner) {
        out.push(Line::styled(note, Style::new().fg(Color::Yellow)));
    }
    out.push(Line::raw(""));
    let metrics = flatten_metrics(current.metrics());
    // One width for every name (BEHAVIOR's are longer than VirtualHome's).
    let width = metrics
        .iter()
        .map(|(k, _)| k.chars().count())
        .chain(["official metric".len()])
        .max()
        .unwrap_or(0);
    out.push(Line::styled(
        format!(
            "{:<width$} {:>10} {:>10}  runs 1..{}",
            "official metric",
            "value",
            "Δ baseline",
            runs.len()
        ),
        Style::new().bold(),
    ));
    let before = baseline
        .map(|(_, b)| flatten_metrics(b.metrics()))
        .unwrap_or_default();
    for (key, value) in metrics {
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
                flatten_metrics(r.metrics())
                    .into_iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v)
            })
            .collect();
        out.push(Line::from(vec![
            Span::raw(format!("{key:<width$} {value:>10.4} ")),
            delta_span,
            Span::styled(
                format!("  {}", sparkline(&series)),
                Style::new().fg(Color::Cyan),
            ),
        ]));
    }
    if let Some((_, b)) = baseline {
        let excluded = &app.excluded;
        let mut fixed = Vec::new();
        let mut broke = Vec::new();
        let (mut paired, mut b_only, mut c_only) = (0, 0u64, 0u64);
        for inst in app.set.iter() {
            let id = inst.id.to_string();
            if excluded.contains(&id) {
                continue;
            }
            let (before, now) = (scores::passed(b, &id), scores::passed(current, &id));
            if before.is_some() && now.is_some() {
                paired += 1;
            }
            match (before, now) {
                (Some(false), Some(true)) => b_only += 1,
                (Some(true), Some(false)) => c_only += 1,
                _ => {}
            }
            match (before, now) {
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
        let test = mcnemar_exact(b_only, c_only);
        out.push(Line::raw(format!(
            "McNemar exact p = {:.4} · {b_only} fixed vs {c_only} broke among {paired} paired{}",
            test.p_value,
            if excluded.is_empty() {
                String::new()
            } else {
                format!(" ({} flagged excluded)", excluded.len())
            }
        )));
        out.push(Line::styled(
            "v cycles the list to “changed since baseline”",
            Style::new().fg(Color::DarkGray),
        ));
    }
    out
}

/// What the scores of `pair` are when they are not the official evaluator's
/// (`planner`: transition modeling's planner is available).
pub fn score_note(pair: Pair, planner: bool) -> Option<&'static str> {
    let scorer = scorer_for(pair);
    if scorer.symbolic_behavior() {
        Some(
            "these scores come from eaiw's symbolic BEHAVIOR simulator, not an official iGibson run (README, docs/ARCHITECTURE.md)",
        )
    } else if scorer.uses_planner() && !planner {
        Some(
            "planner success is not computed: no Fast Downward found (`eaiw data fetch` installs it, or set EAIW_FAST_DOWNWARD)",
        )
    } else {
        None
    }
}
