//! What scoring produces: a per-instance record (verdict, each predicted and
//! gold item with its match status and error category, the lenient parse's
//! note) and the report over a whole outputs file. Serde types, so sessions
//! store and reload them and the TUI's diff view shows them.

use crate::data::{Env, Pair, Task};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// How the official evaluator treats one reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Parsed and scored.
    Scored,
    /// The official parse failed; scored as the official code scores such replies.
    FormatError,
    /// The official evaluator raises on this reply and the whole run dies
    /// without a summary; the record is kept out of our metrics.
    Crash,
    /// The official evaluator drops the instance from every denominator
    /// (VirtualHome action sequencing: its own gold program fails the check).
    Excluded,
}

/// Where one predicted or gold item ended up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchStatus {
    TruePositive,
    FalsePositive,
    FalseNegative,
    /// Counted by the official code in an error counter but not in P/R/F1.
    NotCounted,
}

/// One predicate, goal or action of the diff view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ItemDiff {
    /// What kind of item (`node`, `edge`, `action`, `precondition:open`, ...).
    pub kind: String,
    /// The item as written (predicted) or as in the ground truth (gold).
    pub item: String,
    pub status: MatchStatus,
    /// The official error category of a difference (`hallucination`,
    /// `format_error`, `state_hallucination`, ...), absent for matches.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub category: Option<String>,
}

impl ItemDiff {
    pub fn new(kind: &str, item: String, status: MatchStatus, category: Option<&str>) -> Self {
        ItemDiff {
            kind: kind.to_string(),
            item,
            status,
            category: category.map(str::to_string),
        }
    }
}

/// The lenient diagnostic parse, shown beside the official one; it never
/// changes the official score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LenientNote {
    /// What the lenient parser had to repair (`reasoning tags`, `code fence`, ...).
    pub repairs: Vec<String>,
    /// "would score X if well-formed", when the official parse failed or
    /// read less than the lenient one.
    pub message: String,
}

/// The scored record of one reply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstanceRecord {
    pub identifier: String,
    /// The official notion of a perfect answer for this pair (see each scorer).
    pub success: bool,
    pub verdict: Verdict,
    /// Official error category names present in this instance.
    pub errors: Vec<String>,
    /// Why the official evaluator failed on it (format error message or crash).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    pub items: Vec<ItemDiff>,
    /// The pair's per-instance counters (TP/FP/FN and friends), official names.
    pub counts: Value,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lenient: Option<LenientNote>,
    /// The simulated tasks' executed steps, each with the state change it caused.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trace: Option<Value>,
}

impl InstanceRecord {
    /// The record of a reply the official evaluator raises on (kept out of the metrics).
    pub fn crash(identifier: &str, why: &str) -> Self {
        InstanceRecord {
            identifier: identifier.to_string(),
            success: false,
            verdict: Verdict::Crash,
            errors: vec!["crash".into()],
            detail: Some(why.to_string()),
            items: Vec::new(),
            counts: Value::Null,
            lenient: None,
            trace: None,
        }
    }

    /// Error categories of the items, de-duplicated in first-seen order.
    pub fn collect_errors(items: &[ItemDiff]) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for c in items.iter().filter_map(|i| i.category.clone()) {
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }
}

/// A scored outputs file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub env: Env,
    pub task: Task,
    /// Replies that were scored (crash records excluded).
    pub scored: usize,
    /// Identifiers not scored: no ground truth (other scenes, unknown names),
    /// or superseded by a later entry where the official code keeps the last.
    pub skipped: Vec<String>,
    /// Same keys, values and units as the official summary file.
    pub metrics: Value,
    pub instances: Vec<InstanceRecord>,
    /// Set when the official evaluator would abort on this file (no summary);
    /// `metrics` are then ours over the replies it could score.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub official_crash: Option<String>,
    /// Counters the official code only logs (format-error and hallucination rates).
    pub diagnostics: Value,
}

impl Report {
    /// The report of `pair` whose scored replies are its records but the crashes.
    pub fn counting_records(
        pair: Pair,
        instances: Vec<InstanceRecord>,
        skipped: Vec<String>,
        metrics: Value,
        official_crash: Option<String>,
        diagnostics: Value,
    ) -> Report {
        Report {
            env: pair.env,
            task: pair.task,
            scored: instances
                .iter()
                .filter(|r| r.verdict != Verdict::Crash)
                .count(),
            skipped,
            metrics,
            instances,
            official_crash,
            diagnostics,
        }
    }
}
