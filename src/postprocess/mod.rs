//! Post-processing: a named, ordered list of pure steps between the
//! provider's reply and the `llm_output` that is scored, exported and
//! submitted. Each step takes the text and returns the new text with a short
//! description of what it changed (`None`: nothing). The steps:
//! * `strip_reasoning` — `<think>`, `<thinking>`, `<reasoning>` blocks ([`reasoning`]);
//! * `extract_json` — a code fence or prose around the JSON value ([`json`]);
//! * `repair_json` — trailing commas, Python literals, characters the official
//!   parsers break on inside strings ([`json`]);
//! * `canonical_actions` — action sequencing in the official reply format ([`actions`]);
//! * `drop_plugin`, `drop_navigation` — remove PLUGIN / NAVIGATE_TO actions
//!   (the scaffold's filters of the same names, on the reply).
//!
//! A run records the steps (`SessionMeta::postprocess`) and, per reply, what
//! each changed and the final text (`SessionRecord::postprocess`); the raw
//! reply stays in `SessionRecord::reply`.

pub mod actions;
pub mod json;
pub mod lenient_json;
pub mod reasoning;

use crate::data::Pair;
use serde::{Deserialize, Serialize};

/// One named post-processing step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    StripReasoning,
    ExtractJson,
    RepairJson,
    CanonicalActions,
    /// `drop-plugin` is the scaffold filter's earlier spelling.
    #[serde(alias = "drop-plugin")]
    DropPlugin,
    /// `drop-navigation` is the scaffold filter's earlier spelling.
    #[serde(alias = "drop-navigation")]
    DropNavigation,
}

impl Step {
    pub const ALL: [Step; 6] = [
        Step::StripReasoning,
        Step::ExtractJson,
        Step::RepairJson,
        Step::CanonicalActions,
        Step::DropPlugin,
        Step::DropNavigation,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Step::StripReasoning => "strip_reasoning",
            Step::ExtractJson => "extract_json",
            Step::RepairJson => "repair_json",
            Step::CanonicalActions => "canonical_actions",
            Step::DropPlugin => "drop_plugin",
            Step::DropNavigation => "drop_navigation",
        }
    }

    /// A step by name; the scaffold filters' `drop-plugin` / `drop-navigation` too.
    pub fn parse(s: &str) -> Option<Step> {
        let s = s.trim();
        Step::ALL
            .into_iter()
            .find(|st| st.name() == s || st.name().replace('_', "-") == s)
    }

    /// `STEP,STEP,…` (`none` or nothing: no step), in order; an unknown name is an error naming it.
    pub fn parse_list<S: AsRef<str>>(items: &[S]) -> Result<Vec<Step>, String> {
        let mut steps = Vec::new();
        for item in items {
            let item = item.as_ref().trim();
            if item.is_empty() || item == "none" {
                continue;
            }
            let step = Step::parse(item).ok_or_else(|| {
                format!(
                    "unknown post-processing step `{item}` (the steps are {}; `none` for no step)",
                    Step::ALL.map(Step::name).join(", ")
                )
            })?;
            steps.push(step);
        }
        Ok(steps)
    }

    /// Applies this step to `text`, the reply of an instance of `pair`.
    pub fn apply(self, pair: Pair, text: &str) -> Change {
        match self {
            Step::StripReasoning => reasoning::strip_reasoning(text),
            Step::ExtractJson => json::extract_json(text),
            Step::RepairJson => json::repair_json(text),
            Step::CanonicalActions => actions::canonical_actions(pair, text),
            Step::DropPlugin => actions::drop_action(pair, text, "PLUGIN"),
            Step::DropNavigation => actions::drop_action(pair, text, "NAVIGATE_TO"),
        }
    }
}

/// `strip_reasoning, extract_json` for lists and summaries (`none` for no step).
pub fn describe(steps: &[Step]) -> String {
    if steps.is_empty() {
        return "none".into();
    }
    steps
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// What one step did to a text.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    pub text: String,
    /// What changed, in a few words; `None` when the text is unchanged.
    pub note: Option<String>,
}

impl Change {
    /// The text unchanged.
    pub fn none(text: &str) -> Change {
        Change {
            text: text.to_string(),
            note: None,
        }
    }

    /// `text`, changed as `note` says.
    pub fn to(text: String, note: impl Into<String>) -> Change {
        Change {
            text,
            note: Some(note.into()),
        }
    }
}

/// One applied step in a record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub step: Step,
    /// What it changed (`None`: nothing).
    pub change: Option<String>,
}

/// A reply's post-processing: each step with what it changed, and the final
/// text (the `llm_output` that was scored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PostProcessed {
    pub steps: Vec<StepRecord>,
    pub output: String,
}

/// One stage of [`trace`]: the step, what it changed, and the text after it.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub step: Step,
    pub change: Change,
}

/// Every step's text in order (the TUI's raw → each step → final view).
pub fn trace(steps: &[Step], pair: Pair, raw: &str) -> Vec<Stage> {
    let mut stages: Vec<Stage> = Vec::with_capacity(steps.len());
    for &step in steps {
        let input = stages.last().map_or(raw, |s| s.change.text.as_str());
        let change = step.apply(pair, input);
        stages.push(Stage { step, change });
    }
    stages
}

/// Applies `steps` in order to `raw`.
pub fn apply(steps: &[Step], pair: Pair, raw: &str) -> PostProcessed {
    let stages = trace(steps, pair, raw);
    let output = stages
        .last()
        .map_or_else(|| raw.to_string(), |s| s.change.text.clone());
    PostProcessed {
        steps: stages
            .into_iter()
            .map(|s| StepRecord {
                step: s.step,
                change: s.change.note,
            })
            .collect(),
        output,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};

    #[test]
    fn names_round_trip_and_old_spellings_are_accepted() {
        for s in Step::ALL {
            assert_eq!(Step::parse(s.name()), Some(s));
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{}\"", s.name()));
        }
        assert_eq!(Step::parse("drop-plugin"), Some(Step::DropPlugin));
        let s: Step = serde_json::from_str("\"drop-navigation\"").unwrap();
        assert_eq!(s, Step::DropNavigation);
        assert_eq!(
            Step::parse_list(&["strip_reasoning", " none", ""]).unwrap(),
            [Step::StripReasoning]
        );
        let e = Step::parse_list(&["strip"]).unwrap_err();
        assert!(e.contains("`strip`") && e.contains("repair_json"), "{e}");
    }

    #[test]
    fn the_steps_chain_and_each_says_what_it_changed() {
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let raw = "<think>maybe {\"x\": 1}</think>\nHere it is:\n```json\n{\"node goals\": [{\"name\": \"tv\", \"state\": \"ON\"},],}\n```";
        let steps = [Step::StripReasoning, Step::ExtractJson, Step::RepairJson];
        let p = apply(&steps, pair, raw);
        assert_eq!(
            p.output,
            r#"{"node goals": [{"name": "tv", "state": "ON"}]}"#
        );
        assert!(p.steps.iter().all(|s| s.change.is_some()), "{p:?}");
        let t = trace(&steps, pair, raw);
        assert_eq!(t.len(), 3);
        assert!(t[0].change.text.starts_with("Here it is"));
        assert_eq!(apply(&[], pair, raw).output, raw);
    }
}
