//! The inspect view of one scored instance, as styled lines: the verdict, the
//! predicate-level diff (matched / extra / missing, each difference with its
//! official error category), the lenient parse beside the official one, the
//! simulated tasks' executed steps with the first failing one highlighted, and
//! the raw reply with a text diff (`similar`) against an earlier run's reply.

use super::trace_view::{Names, readable, step_lines};
use crate::task::record::{InstanceRecord, MatchStatus, Verdict};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use serde_json::Value;
use similar::{ChangeTag, TextDiff};

fn heading(text: &str) -> Line<'static> {
    Line::styled(text.to_string(), Style::new().bold())
}

/// The diff tab: verdict, items (objects by name), lenient note, trace.
pub fn diff_lines(record: &InstanceRecord, names: &Names) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    let verdict = match record.verdict {
        Verdict::Scored if record.success => ("scored · success", Color::Green),
        Verdict::Scored => ("scored · not a success", Color::Red),
        Verdict::FormatError => ("format error (official parse failed)", Color::Red),
        Verdict::Crash => (
            "the official evaluator crashes on this reply (kept out of the metrics)",
            Color::Magenta,
        ),
        Verdict::Excluded => (
            "excluded by the official evaluator (not in any denominator)",
            Color::DarkGray,
        ),
    };
    out.push(Line::from(vec![
        Span::styled("verdict  ", Style::new().bold()),
        Span::styled(verdict.0, Style::new().fg(verdict.1)),
    ]));
    if !record.errors.is_empty() {
        out.push(Line::from(vec![
            Span::styled("errors   ", Style::new().bold()),
            Span::styled(record.errors.join(", "), Style::new().fg(Color::Yellow)),
        ]));
    }
    if let Some(d) = &record.detail {
        out.push(Line::raw(format!("detail   {d}")));
    }
    let count = |s: MatchStatus| record.items.iter().filter(|i| i.status == s).count();
    out.push(Line::raw(""));
    out.push(heading(&format!(
        "Items: {} matched · {} extra · {} missing · {} not counted",
        count(MatchStatus::TruePositive),
        count(MatchStatus::FalsePositive),
        count(MatchStatus::FalseNegative),
        count(MatchStatus::NotCounted),
    )));
    for item in &record.items {
        let (sign, style) = match item.status {
            MatchStatus::TruePositive => ("  = ", Style::new().fg(Color::Green)),
            MatchStatus::FalsePositive => ("  + ", Style::new().fg(Color::Red)),
            MatchStatus::FalseNegative => ("  - ", Style::new().fg(Color::Yellow)),
            MatchStatus::NotCounted => ("  ~ ", Style::new().fg(Color::DarkGray)),
        };
        let mut spans = vec![
            Span::styled(sign, style),
            Span::styled(
                format!("{:<14} ", item.kind),
                Style::new().fg(Color::DarkGray),
            ),
            Span::styled(readable(&item.item, names), style),
        ];
        if let Some(c) = &item.category {
            spans.push(Span::styled(
                format!("  [{c}]"),
                Style::new().fg(Color::Magenta),
            ));
        }
        out.push(Line::from(spans));
    }
    out.push(Line::styled(
        "  = matched  + extra (predicted, not in the ground truth)  - missing  ~ not counted in P/R/F1",
        Style::new().fg(Color::DarkGray),
    ));
    out.push(Line::raw(""));
    match &record.lenient {
        Some(note) => {
            out.push(heading("Official parse vs lenient parse"));
            if !note.repairs.is_empty() {
                out.push(Line::raw(format!(
                    "  the lenient parse repaired: {}",
                    note.repairs.join(", ")
                )));
            }
            out.push(Line::styled(
                format!("  {}", note.message),
                Style::new().fg(Color::Cyan),
            ));
        }
        None => out.push(Line::styled(
            "Official parse vs lenient parse: no difference reported for this reply",
            Style::new().fg(Color::DarkGray),
        )),
    }
    if let Some(trace) = &record.trace {
        out.push(Line::raw(""));
        trace_lines(trace, first_failure(record), names, &mut out);
    }
    out
}

/// The step index the simulated scorers report as the first failure.
fn first_failure(record: &InstanceRecord) -> Option<usize> {
    record
        .counts
        .get("first_failure")
        .and_then(Value::as_u64)
        .map(|n| n as usize)
}

fn trace_lines(trace: &Value, failing: Option<usize>, names: &Names, out: &mut Vec<Line<'static>>) {
    let steps = trace.as_array().map(Vec::as_slice).unwrap_or_default();
    out.push(heading(&format!(
        "Executed steps: {}{}",
        steps.len(),
        failing.map_or(String::new(), |n| format!(" · step {n} fails first"))
    )));
    out.extend(step_lines(steps, failing, names));
    if let Some(n) = failing.filter(|&n| n >= steps.len()) {
        out.push(Line::styled(
            format!("▶ {n:>3} (the failing step did not execute)"),
            Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
        ));
    }
}

/// The reply tab: the scored reply (the raw reply unless it was
/// post-processed), then what changed against `earlier`.
pub fn reply_lines(reply: &str, earlier: Option<(&str, &str)>) -> Vec<Line<'static>> {
    let mut out = vec![heading("Scored reply (llm_output)")];
    out.extend(reply.lines().map(|l| Line::raw(l.to_string())));
    let Some((label, before)) = earlier else {
        return out;
    };
    out.push(Line::raw(""));
    if before == reply {
        out.push(Line::styled(
            format!("Same reply as in {label}"),
            Style::new().fg(Color::DarkGray),
        ));
        return out;
    }
    out.push(heading(&format!("Changes since {label}")));
    let diff = TextDiff::from_lines(before, reply);
    for change in diff.iter_all_changes() {
        let text = change.value().trim_end_matches('\n').to_string();
        out.push(match change.tag() {
            ChangeTag::Equal => Line::raw(format!("  {text}")),
            ChangeTag::Insert => Line::styled(format!("+ {text}"), Style::new().fg(Color::Green)),
            ChangeTag::Delete => Line::styled(format!("- {text}"), Style::new().fg(Color::Red)),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::record::ItemDiff;
    use crate::tui::plain::plain;
    use serde_json::json;

    #[test]
    fn items_show_status_and_category_and_the_first_failing_step_is_marked() {
        let record = InstanceRecord {
            identifier: "27_2".into(),
            success: false,
            verdict: Verdict::Scored,
            errors: vec!["hallucination".into()],
            detail: None,
            items: vec![
                ItemDiff::new("edge", "a ON b".into(), MatchStatus::TruePositive, None),
                ItemDiff::new(
                    "edge",
                    "x ON y".into(),
                    MatchStatus::FalsePositive,
                    Some("hallucination"),
                ),
            ],
            counts: json!({"first_failure": 1}),
            lenient: None,
            trace: Some(json!(["walk", "grab"])),
        };
        let lines = diff_lines(&record, &Names::default());
        let text = plain(&lines);
        assert!(text.contains("1 matched · 1 extra · 0 missing"), "{text}");
        assert!(
            text.contains("  + edge           x ON y  [hallucination]"),
            "{text}"
        );
        assert!(text.contains("▶   1 \"grab\""), "{text}");
        let failing = lines
            .iter()
            .find(|l| plain(&[(*l).clone()]).starts_with('▶'));
        assert_eq!(failing.unwrap().style.fg, Some(Color::Red));
    }

    #[test]
    fn the_reply_diff_marks_changed_lines() {
        let lines = reply_lines("a\nc\n", Some(("run 1", "a\nb\n")));
        let text = plain(&lines);
        assert!(text.contains("Changes since run 1"), "{text}");
        assert!(text.contains("- b") && text.contains("+ c"), "{text}");
        assert!(plain(&reply_lines("a", Some(("run 1", "a")))).contains("Same reply"));
    }
}
