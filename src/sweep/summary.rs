//! The sweep's results, read back from the arms' sessions: per arm the
//! success rate over its scored instances with a 95 % Wilson interval,
//! the instances it fixed and broke against the baseline with the exact
//! McNemar p-value (`session::compare`), tokens and cost spent, and how it
//! ended (baseline, complete, stopped worse / better at a look). The
//! winner is the arm with the highest rate among those not stopped as
//! worse (the first in grid order on a tie).

use super::sequential::{self, Stop};
use super::state::SweepState;
use crate::session::compare::compare;
use crate::session::{Session, SessionError, Store};
use crate::task::record::Verdict;
use serde::Serialize;
use std::collections::BTreeSet;

/// One arm's line of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmRow {
    pub arm: String,
    pub variant: String,
    pub setting: String,
    pub session: String,
    /// `baseline`, `complete`, `running`, `stopped worse at look K` …
    pub status: String,
    pub stopped: Option<Stop>,
    /// Scored replies, those the official evaluator crashes on left out (`crashed`).
    pub scored: usize,
    pub passed: usize,
    pub crashed: usize,
    pub rate: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    /// Against the baseline (empty for the baseline itself).
    pub fixed: Vec<String>,
    pub broken: Vec<String>,
    pub p_value: Option<f64>,
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    pub cost_usd: f64,
}

/// The whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSummary {
    pub name: String,
    pub pair: String,
    pub baseline: String,
    pub winner: Option<String>,
    pub looks_done: usize,
    pub looks: usize,
    pub instances: usize,
    /// Requests that reached the provider (not answered from the cache).
    pub requests_sent: u64,
    pub rule: String,
    pub arms: Vec<ArmRow>,
}

/// The 95 % Wilson score interval of `k` successes in `n`.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z) = (k as f64, n as f64, 1.959_963_985);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// What a session's records say was sent: requests that reached the
/// provider (live replies and failed requests; cached replies and render
/// failures did not), their tokens and cost. Read from the records, so a
/// run killed before it saved its totals is counted too.
#[derive(Debug, Clone, Copy, Default)]
struct Spent {
    requests: u64,
    prompt_tokens: u64,
    completion_tokens: u64,
    cost_usd: f64,
}

fn spent(s: &Session) -> Spent {
    let mut out = Spent::default();
    for r in &s.records {
        match &r.reply {
            Some(reply) if !reply.cached => {
                out.requests += 1;
                out.prompt_tokens += reply.usage.prompt_tokens.unwrap_or(0);
                out.completion_tokens += reply.usage.completion_tokens.unwrap_or(0);
                out.cost_usd += reply.cost_usd.unwrap_or(0.0);
            }
            None if r.prompt_sha256.is_some() => out.requests += 1,
            _ => {}
        }
    }
    out
}

/// The summary of `state` from the arms' sessions in `store` (an arm not
/// started yet has none).
pub fn load(
    store: &Store,
    state: &SweepState,
    excluded: &BTreeSet<String>,
) -> Result<SweepSummary, SessionError> {
    let sessions = state
        .arms
        .iter()
        .map(|a| {
            store
                .exists(&a.arm.session)
                .then(|| store.load(&a.arm.session))
                .transpose()
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(build(state, &sessions, excluded))
}

/// The summary of `state` with its arms' sessions (same order; `None`: not started).
pub fn build(
    state: &SweepState,
    sessions: &[Option<Session>],
    excluded: &BTreeSet<String>,
) -> SweepSummary {
    let baseline = sessions.first().and_then(Option::as_ref);
    let mut rows = Vec::new();
    let mut sent = 0;
    for (k, (a, s)) in state.arms.iter().zip(sessions).enumerate() {
        let latest: Vec<_> = s
            .as_ref()
            .map(|s| {
                s.latest()
                    .into_iter()
                    .filter(|r| r.score.is_some() && !excluded.contains(&r.identifier))
                    .collect()
            })
            .unwrap_or_default();
        // As `session::compare` pairs them: a reply the official evaluator crashes on is left out.
        let crashed = latest
            .iter()
            .filter(|r| {
                r.score
                    .as_ref()
                    .is_some_and(|x| x.verdict == Verdict::Crash)
            })
            .count();
        let latest: Vec<_> = latest
            .into_iter()
            .filter(|r| {
                r.score
                    .as_ref()
                    .is_some_and(|x| x.verdict != Verdict::Crash)
            })
            .collect();
        let passed = latest.iter().filter(|r| r.success()).count();
        let (lo, hi) = wilson(passed, latest.len());
        let cmp = match (k, baseline, s) {
            (0, _, _) => None,
            (_, Some(b), Some(s)) => compare(b, s, excluded).ok(),
            _ => None,
        };
        let spent = s.as_ref().map(spent).unwrap_or_default();
        sent += spent.requests;
        let status = match (&a.stopped, k) {
            (_, 0) => "baseline".to_string(),
            (Some(st), _) => format!(
                "stopped {} at look {}",
                match st.verdict {
                    sequential::Verdict::Worse => "worse",
                    sequential::Verdict::Better => "better",
                },
                st.look
            ),
            (None, _) if a.looks_done >= state.design.looks.len() => "complete".into(),
            (None, _) => format!(
                "running (look {}/{})",
                a.looks_done,
                state.design.looks.len()
            ),
        };
        rows.push(ArmRow {
            arm: a.arm.name.clone(),
            variant: a.arm.variant.clone(),
            setting: a.arm.setting.name.clone(),
            session: a.arm.session.clone(),
            status,
            stopped: a.stopped,
            scored: latest.len(),
            passed,
            crashed,
            rate: if latest.is_empty() {
                0.0
            } else {
                passed as f64 / latest.len() as f64
            },
            ci_low: lo,
            ci_high: hi,
            fixed: cmp.as_ref().map(|c| c.fixed.clone()).unwrap_or_default(),
            broken: cmp.as_ref().map(|c| c.broken.clone()).unwrap_or_default(),
            p_value: cmp.as_ref().map(|c| c.mcnemar.p_value),
            prompt_tokens: spent.prompt_tokens,
            completion_tokens: spent.completion_tokens,
            cost_usd: spent.cost_usd,
        });
    }
    let winner = rows
        .iter()
        .filter(|r| {
            r.scored > 0
                && !r
                    .stopped
                    .is_some_and(|s| s.verdict == sequential::Verdict::Worse)
        })
        .fold(None::<&ArmRow>, |best, r| match best {
            Some(b) if b.rate >= r.rate => Some(b),
            _ => Some(r),
        })
        .map(|r| r.arm.clone());
    SweepSummary {
        name: state.spec.name.clone(),
        pair: state.spec.pair().to_string(),
        baseline: state
            .arms
            .first()
            .map(|a| a.arm.name.clone())
            .unwrap_or_default(),
        winner,
        looks_done: state.looks_done,
        looks: state.design.looks.len(),
        instances: state.order.len(),
        requests_sent: sent,
        rule: state.design.describe(),
        arms: rows,
    }
}

/// The table as lines.
pub fn table(s: &SweepSummary) -> Vec<String> {
    let mut out = vec![
        format!(
            "sweep {} ({}): {} arms, {} instances, look {}/{}; {} request(s) sent",
            s.name,
            s.pair,
            s.arms.len(),
            s.instances,
            s.looks_done,
            s.looks,
            s.requests_sent
        ),
        format!(
            "{:<36} {:>7} {:>15} {:>5} {:>6} {:>9}  {:<24} {:>10}",
            "arm", "success", "95% CI", "fixed", "broken", "p", "status", "cost"
        ),
    ];
    for r in &s.arms {
        out.push(format!(
            "{:<36} {:>6.1}% {:>15} {:>5} {:>6} {:>9}  {:<24} {:>10}",
            r.arm,
            100.0 * r.rate,
            format!("{:.1}–{:.1}%", 100.0 * r.ci_low, 100.0 * r.ci_high),
            r.fixed.len(),
            r.broken.len(),
            r.p_value.map_or("-".into(), |p| format!("{p:.2e}")),
            r.status,
            format!("${:.4}", r.cost_usd),
        ));
    }
    let best = s
        .winner
        .as_ref()
        .and_then(|w| s.arms.iter().find(|r| r.arm == *w));
    out.push(match best {
        Some(r) => format!(
            "best arm: {} (its batch config: eaiw export {} --out {}.toml)",
            r.arm, r.session, r.session
        ),
        None => "best arm: none yet (nothing scored)".into(),
    });
    out.push(format!("rule: {}", s.rule));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_intervals_match_known_values() {
        let (lo, hi) = wilson(8, 10);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        assert_eq!(wilson(0, 0), (0.0, 1.0));
        let (lo, hi) = wilson(0, 20);
        assert_eq!(lo, 0.0);
        assert!(hi > 0.15 && hi < 0.17, "{hi}");
    }
}
