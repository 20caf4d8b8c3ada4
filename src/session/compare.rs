//! Comparing two sessions of one pair: the delta of every official metric,
//! the instances fixed (fail → pass) and broken (pass → fail), and the exact
//! McNemar test on per-instance success over the instances both sessions
//! scored, with the flagged-for-exclusion instances left out (and listed).

use super::stats::{McNemar, mcnemar_exact};
use super::store::Session;
use crate::data::Pair;
use serde::Serialize;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// One metric in both sessions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricDelta {
    /// The dotted path in the official summary (`goal_evaluation.task_success_rate`).
    pub metric: String,
    pub a: Option<f64>,
    pub b: Option<f64>,
    /// `b - a` when both have it.
    pub delta: Option<f64>,
}

/// A comparison of session `a` with session `b`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub a: String,
    pub b: String,
    pub pair: Pair,
    /// The metrics of each summary without the flagged instances when any are excluded.
    pub metrics: Vec<MetricDelta>,
    /// Flagged instances left out of the paired comparison and the metrics.
    pub excluded: Vec<String>,
    /// Instances with a scored reply in both sessions.
    pub paired: usize,
    /// Fail in A, pass in B.
    pub fixed: Vec<String>,
    /// Pass in A, fail in B.
    pub broken: Vec<String>,
    /// Scored in one session only (not in the test).
    pub only_in_a: Vec<String>,
    pub only_in_b: Vec<String>,
    pub mcnemar: McNemar,
}

#[derive(Debug, thiserror::Error)]
#[error(
    "sessions `{a}` ({pa}) and `{b}` ({pb}) are of different pairs; compare sessions of one pair"
)]
pub struct PairMismatch {
    pub a: String,
    pub pa: Pair,
    pub b: String,
    pub pb: Pair,
}

/// The leaves of a JSON object (every value that is not an object), by
/// dotted path, in the object's order.
pub fn leaves(v: &Value) -> Vec<(String, &Value)> {
    fn walk<'a>(prefix: &str, v: &'a Value, out: &mut Vec<(String, &'a Value)>) {
        match v {
            Value::Object(m) => {
                for (k, v) in m {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, v, out);
                }
            }
            leaf => out.push((prefix.to_string(), leaf)),
        }
    }
    let mut out = Vec::new();
    walk("", v, &mut out);
    out
}

/// The numbers of an official summary, by dotted path, in the summary's
/// order; a boolean counts as 0 or 1 (no official summary holds one).
pub fn flatten_metrics(v: &Value) -> Vec<(String, f64)> {
    leaves(v)
        .into_iter()
        .filter_map(|(path, leaf)| match leaf {
            Value::Number(n) => n.as_f64().map(|x| (path, x)),
            Value::Bool(b) => Some((path, f64::from(u8::from(*b)))),
            _ => None,
        })
        .collect()
}

/// The headline metric of a summary: the first of the pairs' main success
/// measures present, else its first number.
pub fn headline(v: &Value) -> Option<(String, f64)> {
    const PREFERRED: [&str; 4] = [
        "task_success_rate",
        "all_f1",
        "execution_success_rate",
        "f1",
    ];
    let flat = flatten_metrics(v);
    PREFERRED
        .iter()
        .find_map(|p| {
            flat.iter()
                .find(|(k, _)| k == p || k.ends_with(&format!(".{p}")))
                .cloned()
        })
        .or_else(|| flat.first().cloned())
}

/// Per-instance success of the latest scored reply, flagged exclusions left out.
fn outcomes(s: &Session, excluded: &BTreeSet<String>) -> BTreeMap<String, bool> {
    s.latest()
        .into_iter()
        .filter(|r| !excluded.contains(&r.identifier))
        .filter_map(|r| {
            r.score
                .as_ref()
                .filter(|sc| sc.verdict != crate::task::record::Verdict::Crash)
                .map(|sc| (r.identifier.clone(), sc.success))
        })
        .collect()
}

/// Compares `a` with `b`, leaving `excluded` (challenge-form identifiers) out.
pub fn compare(
    a: &Session,
    b: &Session,
    excluded: &BTreeSet<String>,
) -> Result<Comparison, PairMismatch> {
    let (pa, pb) = (a.meta.pair(), b.meta.pair());
    if pa != pb {
        return Err(PairMismatch {
            a: a.meta.name.clone(),
            pa,
            b: b.meta.name.clone(),
            pb,
        });
    }
    let oa = outcomes(a, excluded);
    let ob = outcomes(b, excluded);
    let (mut fixed, mut broken, mut only_in_a, mut only_in_b) = (vec![], vec![], vec![], vec![]);
    let mut paired = 0;
    for (id, &sa) in &oa {
        match ob.get(id) {
            Some(&sb) => {
                paired += 1;
                match (sa, sb) {
                    (false, true) => fixed.push(id.clone()),
                    (true, false) => broken.push(id.clone()),
                    _ => {}
                }
            }
            None => only_in_a.push(id.clone()),
        }
    }
    only_in_b.extend(ob.keys().filter(|id| !oa.contains_key(*id)).cloned());
    let mcnemar = mcnemar_exact(broken.len() as u64, fixed.len() as u64);
    let ids: BTreeSet<&String> = a
        .records
        .iter()
        .chain(&b.records)
        .map(|r| &r.identifier)
        .collect();
    let excluded_here = excluded
        .iter()
        .filter(|id| ids.contains(id))
        .cloned()
        .collect();
    Ok(Comparison {
        a: a.meta.name.clone(),
        b: b.meta.name.clone(),
        pair: pa,
        metrics: metric_deltas(
            a.meta.summary.as_ref().map(|s| s.effective_metrics()),
            b.meta.summary.as_ref().map(|s| s.effective_metrics()),
        ),
        excluded: excluded_here,
        paired,
        fixed,
        broken,
        only_in_a,
        only_in_b,
        mcnemar,
    })
}

fn metric_deltas(a: Option<&Value>, b: Option<&Value>) -> Vec<MetricDelta> {
    let fa = a.map(flatten_metrics).unwrap_or_default();
    let fb: BTreeMap<String, f64> = b
        .map(flatten_metrics)
        .unwrap_or_default()
        .into_iter()
        .collect();
    let mut out: Vec<MetricDelta> = fa
        .iter()
        .map(|(k, va)| {
            let vb = fb.get(k).copied();
            MetricDelta {
                metric: k.clone(),
                a: Some(*va),
                b: vb,
                delta: vb.map(|vb| vb - va),
            }
        })
        .collect();
    let seen: BTreeSet<&String> = fa.iter().map(|(k, _)| k).collect();
    for (k, vb) in b.map(flatten_metrics).unwrap_or_default() {
        if !seen.contains(&k) {
            out.push(MetricDelta {
                metric: k,
                a: None,
                b: Some(vb),
                delta: None,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};
    use crate::session::meta::{SessionMeta, Source, Summary, TemplateInfo};
    use crate::session::record::SessionRecord;
    use crate::task::record::{InstanceRecord, Verdict};

    fn session(name: &str, outcomes: &[(&str, bool)], metric: f64) -> Session {
        let mut meta = SessionMeta::new(
            name,
            Pair::new(Env::VirtualHome, Task::GoalInterpretation),
            Source::Run,
            TemplateInfo::imported(),
        );
        meta.summary = Some(Summary {
            metrics: serde_json::json!({"all_f1": metric, "node_f1": 50.0}),
            scored: outcomes.len(),
            succeeded: 0,
            excluded: vec![],
            metrics_excluding_flags: None,
            official_crash: None,
            error: None,
        });
        let records = outcomes
            .iter()
            .map(|(id, ok)| SessionRecord {
                identifier: id.to_string(),
                output_id: id.to_string(),
                prompt_sha256: None,
                reply: None,
                error: None,
                score: Some(InstanceRecord {
                    identifier: id.to_string(),
                    success: *ok,
                    verdict: Verdict::Scored,
                    errors: vec![],
                    detail: None,
                    items: vec![],
                    counts: Value::Null,
                    lenient: None,
                    trace: None,
                }),
                score_error: None,
                started_ms: None,
                finished_ms: 0,
                scaffold: None,
                postprocess: None,
            })
            .collect();
        Session {
            meta,
            records,
            truncated_line: None,
        }
    }

    #[test]
    fn fixed_broken_and_the_paired_test() {
        // 1 broken (a), 5 fixed (b..f), one both-pass, one only in A, one excluded fix.
        let a = session(
            "A",
            &[
                ("a", true),
                ("b", false),
                ("c", false),
                ("d", false),
                ("e", false),
                ("f", false),
                ("g", true),
                ("h", true),
                ("x", false),
            ],
            40.0,
        );
        let b = session(
            "B",
            &[
                ("a", false),
                ("b", true),
                ("c", true),
                ("d", true),
                ("e", true),
                ("f", true),
                ("g", true),
                ("x", true),
            ],
            55.5,
        );
        let excluded: BTreeSet<String> = ["x".to_string()].into();
        let c = compare(&a, &b, &excluded).unwrap();
        assert_eq!(c.fixed, ["b", "c", "d", "e", "f"]);
        assert_eq!(c.broken, ["a"]);
        assert_eq!(c.only_in_a, ["h"]);
        assert_eq!(c.paired, 7);
        assert_eq!(c.excluded, ["x"]);
        assert_eq!((c.mcnemar.b, c.mcnemar.c), (1, 5));
        // 2 · (1 + 6) / 64
        assert!((c.mcnemar.p_value - 14.0 / 64.0).abs() < 1e-12);
        let f1 = c.metrics.iter().find(|m| m.metric == "all_f1").unwrap();
        assert_eq!(f1.delta, Some(15.5));
    }

    #[test]
    fn sessions_of_different_pairs_are_refused() {
        let a = session("A", &[], 0.0);
        let mut b = session("B", &[], 0.0);
        b.meta.task = Task::ActionSequencing;
        assert!(compare(&a, &b, &BTreeSet::new()).is_err());
    }

    #[test]
    fn headline_prefers_the_main_success_measure() {
        let v = serde_json::json!({"goal_evaluation": {"task_success_rate": 77.0, "state_goal": 90.0},
            "trajectory_evaluation": {"execution_success_rate": 85.9}});
        assert_eq!(
            headline(&v),
            Some(("goal_evaluation.task_success_rate".into(), 77.0))
        );
        assert_eq!(flatten_metrics(&v).len(), 3);
    }

    #[test]
    fn metrics_flatten_in_order_with_booleans_as_numbers() {
        let m = serde_json::json!({"goal": {"f1": 0.5, "n": 3}, "name": "x", "ok": true});
        assert_eq!(
            flatten_metrics(&m),
            vec![
                ("goal.f1".to_string(), 0.5),
                ("goal.n".to_string(), 3.0),
                ("ok".to_string(), 1.0)
            ]
        );
    }
}
