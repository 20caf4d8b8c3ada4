//! How the commands print a session's pieces as text: one finished record
//! as a line, a summary as the lines under a session. Shared by `run`,
//! `batch`, `eval` and `sessions`, so both sides print alike.

use crate::session::compare::headline;
use crate::session::{SessionRecord, Summary};

/// The metric lines of a summary, saying what is excluded.
pub fn summary_text(s: &Summary) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(e) = &s.error {
        out.push(format!("metrics: not computed: {e}"));
        return out;
    }
    let head = |v: &serde_json::Value| {
        headline(v).map_or_else(|| "-".to_string(), |(k, x)| format!("{k} {x}"))
    };
    out.push(format!(
        "metrics over {} scored ({} succeeded): {}",
        s.scored,
        s.succeeded,
        head(&s.metrics)
    ));
    if let Some(m) = &s.metrics_excluding_flags {
        out.push(format!(
            "excluding {} flagged ({}): {}",
            s.excluded.len(),
            s.excluded.join(", "),
            head(m)
        ));
    }
    if let Some(c) = &s.official_crash {
        out.push(format!(
            "note: the official evaluator would stop on these replies: {c}"
        ));
    }
    out
}

/// One finished instance as a line: identifier, outcome, verdict and errors.
pub fn record_line(r: &SessionRecord) -> String {
    match (&r.error, &r.score, &r.score_error) {
        (Some(e), _, _) => format!("{}  error  {e}", r.identifier),
        (None, Some(s), _) => {
            let cached = if r.reply.as_ref().is_some_and(|x| x.cached) {
                " (cached)"
            } else {
                ""
            };
            format!(
                "{}  {}  {:?}{}{cached}",
                r.identifier,
                if s.success { "pass" } else { "fail" },
                s.verdict,
                if s.errors.is_empty() {
                    String::new()
                } else {
                    format!("  {}", s.errors.join(", "))
                }
            )
        }
        (None, None, Some(e)) => format!("{}  unscored  {e}", r.identifier),
        (None, None, None) => format!("{}  unscored", r.identifier),
    }
}
