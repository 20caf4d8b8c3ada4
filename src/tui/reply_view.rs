//! The top of the reply tab (`4`) for a record saved in a session: the
//! reasoning the provider returned apart from the answer (never scored), then
//! raw reply → each post-processing step (what it changed and the text after
//! it) → the text that was scored. The steps are pure, so each stage is
//! recomputed from the raw text; a recomputed end that differs from the
//! recorded `llm_output` (another eaiw version) is said, and the recorded
//! one is what was scored.

use crate::data::Pair;
use crate::postprocess::{self, Step};
use crate::session::{SessionRecord, Store};
use crate::tui::scores::Source;
use ratatui::style::{Color, Style};
use ratatui::text::Line;

fn heading(text: String) -> Line<'static> {
    Line::styled(text, Style::new().bold())
}

fn dim(text: String) -> Line<'static> {
    Line::styled(text, Style::new().fg(Color::DarkGray))
}

fn text(out: &mut Vec<Line<'static>>, s: &str) {
    out.extend(s.lines().map(|l| Line::raw(l.to_string())));
}

/// The latest record of `id` in the session of a run from `source`, with the
/// session's pair (`None` for runs not saved as sessions).
pub fn record(store: Option<&Store>, source: &Source, id: &str) -> Option<(Pair, SessionRecord)> {
    let name = source.session()?;
    let session = store?.load(name).ok()?;
    let pair = session.meta.pair();
    let record = session
        .latest()
        .into_iter()
        .find(|r| r.identifier == id)?
        .clone();
    Some((pair, record))
}

/// Reasoning and the post-processing stages of `record` (empty when it has neither).
pub fn lines(pair: Pair, record: &SessionRecord) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    let Some(reply) = &record.reply else {
        return out;
    };
    if let Some(r) = reply.reasoning.as_deref().filter(|r| !r.is_empty()) {
        let tokens = reply
            .usage
            .reasoning_tokens
            .map_or(String::new(), |n| format!(", {n} tokens"));
        out.push(heading(format!(
            "Reasoning (returned apart from the answer, never scored{tokens})"
        )));
        text(&mut out, r);
        out.push(Line::raw(""));
    }
    let Some(p) = &record.postprocess else {
        return out;
    };
    let input = match &record.scaffold {
        Some(s) => {
            out.push(heading(
                "Scaffold output (the post-processing input)".into(),
            ));
            s.output.as_str()
        }
        None => {
            out.push(heading("Raw reply".into()));
            reply.text.as_str()
        }
    };
    text(&mut out, input);
    let steps: Vec<Step> = p.steps.iter().map(|s| s.step).collect();
    let stages = postprocess::trace(&steps, pair, input);
    for (stage, recorded) in stages.iter().zip(&p.steps) {
        out.push(Line::raw(""));
        match &recorded.change {
            Some(change) => {
                out.push(heading(format!("→ {}: {change}", stage.step.name())));
                text(&mut out, &stage.change.text);
            }
            None => out.push(dim(format!("→ {}: unchanged", stage.step.name()))),
        }
    }
    let recomputed = stages.last().map_or(input, |s| s.change.text.as_str());
    if recomputed != p.output {
        out.push(Line::styled(
            "the steps give another text in this eaiw version; the recorded output below was scored"
                .to_string(),
            Style::new().fg(Color::Yellow),
        ));
    }
    out.push(Line::raw(""));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};
    use crate::llm::{Reply, Usage};
    use crate::tui::plain::plain;

    #[test]
    fn reasoning_then_raw_then_each_step() {
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let raw = "<think>hmm</think>\n```json\n{\"node goals\": [],}\n```";
        let steps = [
            Step::StripReasoning,
            Step::ExtractJson,
            Step::RepairJson,
            Step::CanonicalActions,
        ];
        let record = SessionRecord {
            identifier: "scene_1_27_2".into(),
            output_id: "27_2".into(),
            prompt_sha256: None,
            reply: Some(Reply {
                reasoning: Some("the machine is off".into()),
                usage: Usage {
                    reasoning_tokens: Some(12),
                    ..Usage::default()
                },
                attempts: 1,
                ..Reply::offline(raw.into(), String::new())
            }),
            error: None,
            score: None,
            score_error: None,
            started_ms: None,
            finished_ms: 0,
            scaffold: None,
            postprocess: Some(postprocess::apply(&steps, pair, raw)),
        };
        let t = plain(&lines(pair, &record));
        assert!(t.contains("Reasoning (returned apart from the answer, never scored, 12 tokens)\nthe machine is off"), "{t}");
        assert!(t.contains("Raw reply\n<think>hmm</think>"), "{t}");
        assert!(
            t.contains("→ strip_reasoning: removed a <think> block"),
            "{t}"
        );
        assert!(
            t.contains("→ repair_json: removed 1 trailing comma(s)\n{\"node goals\": []}"),
            "{t}"
        );
        assert!(t.contains("→ canonical_actions: unchanged"), "{t}");
        assert!(!t.contains("another text"), "{t}");
        let mut old = record.clone();
        old.postprocess.as_mut().unwrap().output = "{}".into();
        assert!(plain(&lines(pair, &old)).contains("the recorded output below was scored"));
        old.postprocess = None;
        old.reply.as_mut().unwrap().reasoning = None;
        assert!(lines(pair, &old).is_empty());
    }
}
