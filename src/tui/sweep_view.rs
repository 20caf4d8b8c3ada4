//! The sweep view: a sweep's arms (`sweep::summary::SweepSummary`) as
//! bars of their success rate with the 95 % interval around it, how each
//! arm ended (baseline, complete, stopped worse / better at a look), and
//! for the selected arm the instances it fixed and broke against the
//! baseline. Pure drawing: the caller owns the summary and the selection.

use crate::sweep::summary::{ArmRow, SweepSummary};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Wrap};

/// The bar of `r` in `width` cells: `█` up to the interval's low end, `▒`
/// across the interval, `┃` at the rate, `·` beyond.
pub fn bar(r: &ArmRow, width: usize) -> String {
    let at = |x: f64| ((x * width as f64).round() as usize).min(width);
    let (lo, hi) = (at(r.ci_low), at(r.ci_high));
    let rate = at(r.rate).min(width.saturating_sub(1));
    (0..width)
        .map(|i| match i {
            _ if r.scored > 0 && i == rate => '┃',
            _ if i < lo => '█',
            _ if i < hi => '▒',
            _ => '·',
        })
        .collect()
}

fn style(s: &SweepSummary, r: &ArmRow, index: usize) -> Style {
    if index == 0 {
        Style::default().fg(Color::Cyan)
    } else if r
        .stopped
        .is_some_and(|x| x.verdict == crate::sweep::sequential::Verdict::Worse)
    {
        Style::default().fg(Color::Red)
    } else if s.winner.as_deref() == Some(r.arm.as_str()) {
        Style::default().fg(Color::Green)
    } else {
        Style::default()
    }
}

/// Draws the view of `s` into `area`, arm `selected` highlighted.
pub fn draw(frame: &mut Frame, s: &SweepSummary, selected: usize, area: Rect) {
    let rows = s.arms.len() as u16 + 2;
    let [top, bottom] = Layout::vertical([
        Constraint::Length(rows.min(area.height.saturating_sub(4))),
        Constraint::Min(3),
    ])
    .areas(area);
    let name_w = s
        .arms
        .iter()
        .map(|r| r.arm.chars().count())
        .max()
        .unwrap_or(3)
        .min(32);
    let tail_w = 30
        + s.arms
            .iter()
            .map(|r| r.status.chars().count())
            .max()
            .unwrap_or(0);
    let bar_w = (top.width as usize)
        .saturating_sub(name_w + tail_w + 4)
        .max(10);
    let lines: Vec<Line> = s
        .arms
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mark = if i == selected { "▶ " } else { "  " };
            let name: String = r.arm.chars().take(name_w).collect();
            let st = style(s, r, i);
            let st = if i == selected {
                st.add_modifier(Modifier::BOLD)
            } else {
                st
            };
            Line::from(vec![
                Span::raw(mark),
                Span::styled(format!("{name:<name_w$} "), st),
                Span::styled(bar(r, bar_w), st),
                Span::raw(format!(
                    " {:>5.1}% [{:>4.1}–{:>5.1}] n={:<3} ",
                    100.0 * r.rate,
                    100.0 * r.ci_low,
                    100.0 * r.ci_high,
                    r.scored
                )),
                Span::styled(r.status.clone(), st),
            ])
        })
        .collect();
    let title = format!(
        " sweep {} · {} · look {}/{} · {} sent · best {} ",
        s.name,
        s.pair,
        s.looks_done,
        s.looks,
        s.requests_sent,
        s.winner.as_deref().unwrap_or("—")
    );
    frame.render_widget(
        Paragraph::new(lines).block(Block::default().borders(Borders::ALL).title(title)),
        top,
    );
    let detail = match s.arms.get(selected) {
        Some(r) if selected > 0 => {
            let list = |ids: &[String]| {
                if ids.is_empty() {
                    "none".to_string()
                } else {
                    ids.join(", ")
                }
            };
            vec![
                Line::from(format!(
                    "vs baseline {}: McNemar p = {}",
                    s.baseline,
                    r.p_value.map_or("—".into(), |p| format!("{p:.3e}"))
                )),
                Line::from(vec![
                    Span::styled(
                        format!("fixed ({}): ", r.fixed.len()),
                        Style::default().fg(Color::Green),
                    ),
                    Span::raw(list(&r.fixed)),
                ]),
                Line::from(vec![
                    Span::styled(
                        format!("broke ({}): ", r.broken.len()),
                        Style::default().fg(Color::Red),
                    ),
                    Span::raw(list(&r.broken)),
                ]),
            ]
        }
        Some(r) => vec![Line::from(format!(
            "{} is the baseline: {} of {} passed; select another arm for what it fixed and broke",
            r.arm, r.passed, r.scored
        ))],
        None => vec![Line::from("no arm")],
    };
    let title = s.arms.get(selected).map_or(" arm ".to_string(), |r| {
        format!(" {} · session {} ", r.arm, r.session)
    });
    frame.render_widget(
        Paragraph::new(detail)
            .wrap(Wrap { trim: true })
            .block(Block::default().borders(Borders::ALL).title(title)),
        bottom,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::sequential::{Stop, Verdict};
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;

    fn row(arm: &str, passed: usize, scored: usize, status: &str) -> ArmRow {
        let (lo, hi) = crate::sweep::summary::wilson(passed, scored);
        ArmRow {
            arm: arm.into(),
            variant: arm.split('@').next().unwrap_or(arm).into(),
            setting: arm.split('@').nth(1).unwrap_or("").into(),
            session: format!("s.{}", arm.replace(['+', '@'], ".")),
            status: status.into(),
            stopped: None,
            scored,
            passed,
            crashed: 0,
            rate: passed as f64 / scored as f64,
            ci_low: lo,
            ci_high: hi,
            fixed: Vec::new(),
            broken: Vec::new(),
            p_value: None,
            prompt_tokens: 0,
            completion_tokens: 0,
            cost_usd: 0.0,
        }
    }

    fn summary() -> SweepSummary {
        let mut bad = row("fam+bad@t0", 0, 20, "stopped worse at look 2");
        bad.stopped = Some(Stop {
            verdict: Verdict::Worse,
            look: 2,
            broken: 10,
            fixed: 0,
            p_value: 0.000_976,
            level: 0.0131,
        });
        bad.broken = vec!["scene_1_27_2".into(), "scene_1_429_1".into()];
        bad.p_value = Some(0.001_953);
        let mut good = row("fam+good@t0", 40, 40, "complete");
        good.fixed = vec![
            "scene_1_10_1".into(),
            "scene_1_88_2".into(),
            "scene_1_5_3".into(),
        ];
        good.p_value = Some(1.9e-6);
        SweepSummary {
            name: "gi".into(),
            pair: "virtualhome goal_interpretation".into(),
            baseline: "fam@t0".into(),
            winner: Some("fam+good@t0".into()),
            looks_done: 4,
            looks: 4,
            instances: 40,
            requests_sent: 140,
            rule: String::new(),
            arms: vec![row("fam@t0", 20, 40, "baseline"), bad, good],
        }
    }

    fn screen(selected: usize) -> String {
        let mut t = Terminal::new(TestBackend::new(110, 12)).unwrap();
        t.draw(|f| draw(f, &summary(), selected, f.area())).unwrap();
        let buf = t.backend().buffer();
        (0..buf.area.height)
            .map(|y| {
                (0..buf.area.width)
                    .map(|x| buf[(x, y)].symbol().to_string())
                    .collect::<String>()
                    .trim_end()
                    .to_string()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn arms_are_bars_with_intervals_and_the_selected_arm_lists_what_it_changed() {
        insta::assert_snapshot!("sweep_view_better_arm", screen(2));
        insta::assert_snapshot!("sweep_view_stopped_arm", screen(1));
        let r = row("x", 5, 10, "");
        let b = bar(&r, 20);
        assert_eq!(b.chars().count(), 20);
        assert_eq!(b.chars().nth(10), Some('┃'));
        assert!(b.starts_with('█') && b.ends_with('·'), "{b}");
    }
}
