//! `eval --against-official`: an eaiw [`Report`] next to the official
//! evaluator's own output folder for the same outputs file. Every number of
//! the official summary is compared with eaiw's metrics at 1e-9, and per
//! instance the fields the official per-instance file holds (see
//! [`instances`]); every disagreement names the metric path or the instance,
//! the official value and eaiw's.

mod instances;
pub mod locate;

use super::record::Report;
use crate::data::{Env, Pair, Task};
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Two numbers agree when they differ by at most this.
pub const TOLERANCE: f64 = 1e-9;

/// What a disagreement is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    Metric,
    Instance,
}

/// One place where eaiw and the official evaluator differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Disagreement {
    pub scope: Scope,
    /// The metric path (`goal_evaluation.task_success_rate`) or the instance
    /// identifier, with the field (`27_2 error_type`).
    pub at: String,
    /// `null` where the official file lacks the entry.
    pub official: Value,
    /// `null` where eaiw lacks it.
    pub eaiw: Value,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub summary_file: PathBuf,
    /// `None` where the official evaluator writes no per-instance file for this pair.
    pub instance_file: Option<PathBuf>,
    pub metrics_compared: usize,
    pub instances_compared: usize,
    pub disagreements: Vec<Disagreement>,
    /// What was not compared, and why.
    pub notes: Vec<String>,
}

impl Comparison {
    pub fn agree(&self) -> bool {
        self.disagreements.is_empty()
    }
}

/// Why the official files could not be compared.
#[derive(Debug, thiserror::Error)]
pub enum AgainstError {
    #[error("no official {wanted} below {}", dir.display())]
    Missing { dir: PathBuf, wanted: String },
    #[error("several official files fit below {}: {}", dir.display(), files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    Ambiguous { dir: PathBuf, files: Vec<PathBuf> },
    #[error("{}: {message}", file.display())]
    Read { file: PathBuf, message: String },
}

/// Compares `report` (eaiw's score of `outputs`) with the official output
/// folder `dir`. `planner` says whether eaiw ran Fast Downward (transition
/// modeling); without it the planner metrics are not compared.
pub fn compare(
    pair: Pair,
    outputs: &Path,
    dir: &Path,
    report: &Report,
    planner: bool,
) -> Result<Comparison, AgainstError> {
    let model = locate::model_name(outputs);
    let summary_file = locate::find(dir, pair, &model, locate::Role::Summary)?
        .expect("every pair has an official summary");
    let instance_file = locate::find(dir, pair, &model, locate::Role::PerInstance)?;
    let mut official = read_json(&summary_file)?;
    if pair.env == Env::Behavior && pair.task == Task::SubgoalDecomposition {
        // The SD summary file nests the metrics under "summary".
        if let Some(inner) = official.get("summary").cloned() {
            official = inner;
        }
    }
    let mut disagreements = Vec::new();
    let mut notes = Vec::new();
    let mut skipped_planner = false;
    let metrics_compared = compare_metrics(
        &official,
        &report.metrics,
        "",
        !planner && crate::task::pairs::scorer_for(pair).uses_planner(),
        &mut skipped_planner,
        &mut disagreements,
    );
    if skipped_planner {
        notes.push(
            "planner_success_rate not compared: Fast Downward is not available \
             (set EAIW_FAST_DOWNWARD)"
                .into(),
        );
    }
    let instances_compared = match &instance_file {
        Some(file) => {
            let official = read_json(file)?;
            instances::compare(pair, &official, report, &mut disagreements).map_err(|message| {
                AgainstError::Read {
                    file: file.clone(),
                    message,
                }
            })?
        }
        None => {
            notes.push(format!(
                "per-instance results not compared: the official evaluator writes none for {pair} \
                 (only its summary and log)"
            ));
            0
        }
    };
    Ok(Comparison {
        summary_file,
        instance_file,
        metrics_compared,
        instances_compared,
        disagreements,
        notes,
    })
}

fn read_json(file: &Path) -> Result<Value, AgainstError> {
    let text = std::fs::read_to_string(file).map_err(|e| AgainstError::Read {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| AgainstError::Read {
        file: file.to_path_buf(),
        message: format!("not JSON: {e}"),
    })
}

/// Compares every leaf of `official` with `ours` at the same path (numbers at
/// [`TOLERANCE`]); keys only eaiw has are disagreements too. Returns the
/// number of official leaves compared. With `skip_planner`, a
/// `planner_success_rate` that eaiw left `null` is skipped (and flagged).
pub fn compare_metrics(
    official: &Value,
    ours: &Value,
    path: &str,
    skip_planner: bool,
    skipped: &mut bool,
    out: &mut Vec<Disagreement>,
) -> usize {
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    let differ = |out: &mut Vec<Disagreement>| {
        out.push(Disagreement {
            scope: Scope::Metric,
            at: if path.is_empty() {
                "(summary)".into()
            } else {
                path.to_string()
            },
            official: official.clone(),
            eaiw: ours.clone(),
        })
    };
    match (official, ours) {
        (Value::Object(a), Value::Object(b)) => {
            let mut n = 0;
            for (k, v) in a {
                let missing = Value::Null;
                let w = b.get(k).unwrap_or(&missing);
                n += compare_metrics(v, w, &join(k), skip_planner, skipped, out);
            }
            for (k, w) in b.iter().filter(|(k, _)| !a.contains_key(*k)) {
                out.push(Disagreement {
                    scope: Scope::Metric,
                    at: join(k),
                    official: Value::Null,
                    eaiw: w.clone(),
                });
            }
            n
        }
        (Value::Object(_), _) | (Value::Array(_), _) => {
            differ(out);
            1
        }
        (Value::Number(_), Value::Null)
            if skip_planner && path.ends_with("planner_success_rate") =>
        {
            *skipped = true;
            0
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            // NaN (a number serde cannot read as f64) never agrees.
            let close = (x - y).abs() <= TOLERANCE;
            if !close {
                differ(out);
            }
            1
        }
        (a, b) => {
            if a != b {
                differ(out);
            }
            1
        }
    }
}
