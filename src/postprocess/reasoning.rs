//! `strip_reasoning`: removes the reasoning a model writes into its reply —
//! `<think>…</think>`, `<thinking>…</thinking>`, `<reasoning>…</reasoning>`
//! (tags in any case) — and the two half blocks reasoning models leave: text
//! ending in a closing tag whose opening tag was in the prompt (chat
//! templates that open `<think>` for the model), and an opening tag never
//! closed (the reply ran out inside its reasoning: all of it goes). The rest
//! is trimmed, so the official `startswith("```json")` checks see the answer.

use super::Change;

const TAGS: [&str; 3] = ["think", "thinking", "reasoning"];

/// The first `<tag>` or `</tag>` of any of [`TAGS`] at or after `from` in
/// `lower` (the text in ASCII lower case): `(start, end, tag, closing)`.
fn next_tag(lower: &str, from: usize) -> Option<(usize, usize, &'static str, bool)> {
    let mut best: Option<(usize, usize, &'static str, bool)> = None;
    for tag in TAGS {
        for (closing, pat) in [(false, format!("<{tag}>")), (true, format!("</{tag}>"))] {
            if let Some(i) = lower[from..].find(&pat) {
                let at = from + i;
                if best.is_none_or(|b| at < b.0) {
                    best = Some((at, at + pat.len(), tag, closing));
                }
            }
        }
    }
    best
}

pub fn strip_reasoning(text: &str) -> Change {
    let lower = text.to_ascii_lowercase();
    let mut out = String::with_capacity(text.len());
    let mut notes = Vec::new();
    let mut at = 0;
    while let Some((start, end, tag, closing)) = next_tag(&lower, at) {
        if closing {
            if at == 0 {
                notes.push(format!(
                    "removed {start} characters of reasoning before </{tag}> (its opening was not in the reply)"
                ));
            } else {
                out.push_str(&text[at..start]);
                notes.push(format!("removed a stray </{tag}>"));
            }
            at = end;
            continue;
        }
        out.push_str(&text[at..start]);
        let close = format!("</{tag}>");
        match lower[end..].find(&close) {
            Some(i) => {
                notes.push(format!("removed a <{tag}> block ({i} characters)"));
                at = end + i + close.len();
            }
            None => {
                notes.push(format!(
                    "removed an unclosed <{tag}> block to the end ({} characters)",
                    text.len() - end
                ));
                at = text.len();
            }
        }
    }
    if notes.is_empty() {
        return Change::none(text);
    }
    out.push_str(&text[at..]);
    Change::to(out.trim().to_string(), notes.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_blocks_of_every_kind_go() {
        let c = strip_reasoning(
            "<think>\nThe user wants {\"node goals\"}…\n</think>\n\n```json\n{\"a\": 1}\n```",
        );
        assert_eq!(c.text, "```json\n{\"a\": 1}\n```");
        assert!(c.note.unwrap().contains("<think> block"));
        let c = strip_reasoning(
            "<Thinking>plan [WALK]</Thinking>{\"WALK\": [\"x\", 1]}<reasoning>r</reasoning>",
        );
        assert_eq!(c.text, "{\"WALK\": [\"x\", 1]}");
        assert_eq!(c.note.unwrap().matches("block").count(), 2);
    }

    #[test]
    fn half_blocks_reasoning_models_leave() {
        // DeepSeek-R1 style: the chat template opened <think> in the prompt.
        let c = strip_reasoning("Okay, the goal is ON.\n</think>\n{\"a\": 1}");
        assert_eq!(c.text, "{\"a\": 1}");
        assert!(c.note.unwrap().contains("before </think>"));
        // Cut off at max_tokens inside its reasoning: nothing of it is an answer.
        let c = strip_reasoning("<think>Let me list the steps: {\"WALK\"");
        assert_eq!(c.text, "");
        assert!(c.note.unwrap().contains("unclosed"));
    }

    #[test]
    fn a_reply_without_reasoning_is_unchanged() {
        let raw = "  {\"description\": \"think of the <thinker>\"}\n";
        assert_eq!(strip_reasoning(raw), Change::none(raw));
    }
}
