//! `eaiw eval --against-official DIR`: prints the comparison of the scored
//! file with the official evaluator's output folder (`docs/CLI.md` gives the
//! JSON shape); exit 1 when any metric or instance disagrees.

use super::Failure;
use crate::task::against_official::{self, Comparison, Scope};
use crate::task::record::Report;
use std::io::Write;
use std::path::Path;

pub fn run(
    report: &Report,
    outputs: &Path,
    dir: &Path,
    planner: bool,
    json: bool,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let pair = crate::data::Pair::new(report.env, report.task);
    let c = against_official::compare(pair, outputs, dir, report, planner)
        .map_err(|e| Failure::input(e.to_string()))?;
    if json {
        serde_json::to_writer_pretty(&mut *out, &c)?;
        writeln!(out)?;
    } else {
        print_text(&c, out)?;
    }
    if c.agree() {
        Ok(())
    } else {
        Err(Failure::other(format!(
            "{} disagreements with the official evaluator",
            c.disagreements.len()
        )))
    }
}

fn print_text(c: &Comparison, out: &mut impl Write) -> std::io::Result<()> {
    writeln!(out, "official summary: {}", c.summary_file.display())?;
    if let Some(f) = &c.instance_file {
        writeln!(out, "official per-instance file: {}", f.display())?;
    }
    for d in &c.disagreements {
        let scope = match d.scope {
            Scope::Metric => "metric",
            Scope::Instance => "instance",
        };
        writeln!(
            out,
            "disagree {scope} {}: official {}, eaiw {}",
            d.at, d.official, d.eaiw
        )?;
    }
    for n in &c.notes {
        writeln!(out, "note: {n}")?;
    }
    let (metrics, instances) = (c.metrics_compared, c.instances_compared);
    if c.agree() {
        writeln!(
            out,
            "agree: {metrics} metrics, {instances} instances compared"
        )
    } else {
        writeln!(
            out,
            "disagree: {} of {metrics} metrics, {instances} instances compared ({} disagreements)",
            c.disagreements
                .iter()
                .filter(|d| d.scope == Scope::Metric)
                .count(),
            c.disagreements.len()
        )
    }
}
