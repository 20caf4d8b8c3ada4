//! The ablation table: the sessions of one pair side by side — template,
//! model, date, cost, success count and every official metric — sortable by
//! any column. Metrics are each session's effective ones (flagged instances
//! left out when any are excluded; `excluded` says how many).

use super::compare::flatten_metrics;
use super::meta::{SessionMeta, SessionStatus};
use crate::data::Pair;
use serde::Serialize;
use std::collections::BTreeMap;

/// One session in the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AblationRow {
    pub name: String,
    pub template: String,
    pub template_sha256: String,
    /// A scaffold run's finishing path and filters (`fd:astar-hmax + drop_plugin`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scaffold: Option<String>,
    /// The post-processing steps applied before scoring (`strip_reasoning, extract_json`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub postprocess: Option<String>,
    pub model: String,
    /// The provider's name in the config files (`-` for an import).
    pub provider: String,
    pub created_ms: u64,
    pub status: SessionStatus,
    pub scored: usize,
    pub succeeded: usize,
    /// Flagged instances left out of `metrics`.
    pub excluded: usize,
    pub cost_usd: f64,
    pub metrics: BTreeMap<String, f64>,
}

impl AblationRow {
    /// The template, with the scaffold's finishing in brackets for a scaffold
    /// run and the post-processing steps in braces when any ran.
    pub fn template_label(&self) -> String {
        let mut label = self.template.clone();
        if let Some(s) = &self.scaffold {
            label.push_str(&format!(" [{s}]"));
        }
        if let Some(p) = &self.postprocess {
            label.push_str(&format!(" {{{p}}}"));
        }
        label
    }
}

/// The sessions of one pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ablation {
    pub pair: Pair,
    /// Metric columns, in the official summary's order.
    pub columns: Vec<String>,
    pub rows: Vec<AblationRow>,
}

/// The columns other than metrics that a table sorts by.
pub const FIXED_COLUMNS: [&str; 8] = [
    "name",
    "status",
    "template",
    "model",
    "date",
    "cost",
    "scored",
    "succeeded",
];

impl Ablation {
    /// The table of the sessions of `pair` among `metas`.
    pub fn build(pair: Pair, metas: &[SessionMeta]) -> Ablation {
        let mut columns: Vec<String> = Vec::new();
        let rows = metas
            .iter()
            .filter(|m| m.pair() == pair)
            .map(|m| {
                let (metrics, scored, succeeded, excluded) = match &m.summary {
                    Some(s) => (
                        flatten_metrics(s.effective_metrics()),
                        s.scored,
                        s.succeeded,
                        s.excluded.len(),
                    ),
                    None => (Vec::new(), 0, 0, 0),
                };
                for (k, _) in &metrics {
                    if !columns.contains(k) {
                        columns.push(k.clone());
                    }
                }
                AblationRow {
                    name: m.name.clone(),
                    template: m.template.name.clone(),
                    template_sha256: m.template.sha256.clone(),
                    scaffold: m.scaffold.as_ref().map(|s| s.describe()),
                    postprocess: (!m.postprocess.is_empty())
                        .then(|| crate::postprocess::describe(&m.postprocess)),
                    model: m.model().to_string(),
                    provider: m.provider.as_ref().map_or("-".into(), |p| p.name.clone()),
                    created_ms: m.created_ms,
                    status: m.status,
                    scored,
                    succeeded,
                    excluded,
                    cost_usd: m.usage.cost_usd,
                    metrics: metrics.into_iter().collect(),
                }
            })
            .collect();
        Ablation {
            pair,
            columns,
            rows,
        }
    }

    /// Sorts by `column` (a metric path, or one of [`FIXED_COLUMNS`]),
    /// highest first when `descending`; rows lacking a metric go last.
    pub fn sort_by(&mut self, column: &str, descending: bool) -> Result<(), String> {
        use std::cmp::Ordering;
        let is_metric = self.columns.iter().any(|c| c == column);
        if !is_metric && !FIXED_COLUMNS.contains(&column) {
            return Err(format!(
                "no column `{column}`; sort by one of: {}, {}",
                FIXED_COLUMNS.join(", "),
                self.columns.join(", ")
            ));
        }
        let key = |r: &AblationRow| -> (Option<f64>, String) {
            match column {
                "name" => (None, r.name.clone()),
                "status" => (None, r.status.shown(false).to_string()),
                "template" => (None, r.template_label()),
                "model" => (None, r.model.clone()),
                "date" => (Some(r.created_ms as f64), String::new()),
                "cost" => (Some(r.cost_usd), String::new()),
                "scored" => (Some(r.scored as f64), String::new()),
                "succeeded" => (Some(r.succeeded as f64), String::new()),
                m => (r.metrics.get(m).copied(), String::new()),
            }
        };
        let numeric = is_metric || !matches!(column, "name" | "status" | "template" | "model");
        self.rows.sort_by(|x, y| {
            let (kx, ky) = (key(x), key(y));
            let ord = if numeric {
                match (kx.0, ky.0) {
                    (Some(a), Some(b)) => a.partial_cmp(&b).unwrap_or(Ordering::Equal),
                    (Some(_), None) => return Ordering::Less,
                    (None, Some(_)) => return Ordering::Greater,
                    (None, None) => Ordering::Equal,
                }
            } else {
                kx.1.cmp(&ky.1)
            };
            if descending { ord.reverse() } else { ord }
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Task};
    use crate::session::meta::{Source, Summary, TemplateInfo};

    fn meta(name: &str, f1: Option<f64>, task: Task) -> SessionMeta {
        let mut m = SessionMeta::new(
            name,
            Pair::new(Env::VirtualHome, task),
            Source::Run,
            TemplateInfo::imported(),
        );
        m.summary = Some(Summary {
            metrics: match f1 {
                Some(f) => serde_json::json!({"all_f1": f, "node_f1": 100.0 - f}),
                None => serde_json::json!({"node_f1": 1.0}),
            },
            scored: 3,
            succeeded: 1,
            excluded: vec![],
            metrics_excluding_flags: None,
            official_crash: None,
            error: None,
        });
        m
    }

    #[test]
    fn sorts_by_any_metric_with_missing_values_last() {
        let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
        let metas = [
            meta("a", Some(40.0), Task::GoalInterpretation),
            meta("b", Some(70.0), Task::GoalInterpretation),
            meta("c", None, Task::GoalInterpretation),
            meta("other", Some(99.0), Task::ActionSequencing),
        ];
        let mut t = Ablation::build(pair, &metas);
        assert_eq!(t.columns, ["all_f1", "node_f1"]);
        let names = |t: &Ablation| t.rows.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
        t.sort_by("all_f1", true).unwrap();
        assert_eq!(names(&t), ["b", "a", "c"]);
        t.sort_by("all_f1", false).unwrap();
        assert_eq!(names(&t), ["a", "b", "c"]);
        t.sort_by("node_f1", true).unwrap();
        assert_eq!(names(&t), ["a", "b", "c"]);
        t.sort_by("name", true).unwrap();
        assert_eq!(names(&t), ["c", "b", "a"]);
        assert!(t.sort_by("nope", true).unwrap_err().contains("all_f1"));
    }
}
