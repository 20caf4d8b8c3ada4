//! `eaiw eval`: scores an outputs file with the official evaluator's parsing
//! and metrics (`docs/CLI.md` gives the JSON shape); with `--session NAME`
//! it also saves the scored file as a session (an import), so any outputs
//! file joins the ablation table.

use super::{EvalArgs, Failure};
use crate::data::{EaiData, Env, Pair, Task};
use crate::pddl::fast_downward::FastDownward;
use crate::task::outputs::read_outputs;
use crate::task::record::Verdict;
use crate::task::scorer::{ScoreError, Scorer};
use std::io::Write;

pub fn run(args: &EvalArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    if let Some(name) = &args.session {
        crate::session::store::check_name(name)?;
        let store = args.store.store();
        if store.exists(name) {
            return Err(crate::session::SessionError::Exists {
                name: name.clone(),
                dir: store.dir().to_path_buf(),
            }
            .into());
        }
    }
    let entries = read_outputs(&args.outputs).map_err(|e| Failure::input(e.to_string()))?;
    let data = EaiData::open_cached()?;
    let planner = match pair.task {
        // Against the official folder, the other metrics are still compared without a planner.
        Task::TransitionModeling if args.against_official.is_some() => {
            FastDownward::from_env().ok()
        }
        Task::TransitionModeling => {
            Some(FastDownward::from_env().map_err(|e| Failure::other(e.to_string()))?)
        }
        _ => None,
    };
    let planned = planner.is_some();
    let scorer = Scorer::new(&data, planner);
    let report = scorer.score(pair, &entries).map_err(|e| match e {
        ScoreError::Data(d) => Failure::from(d),
        other => Failure::other(other.to_string()),
    })?;
    if let Some(name) = &args.session {
        let store = args.store.store();
        let session = crate::session::import::import(
            &store,
            &scorer,
            name,
            pair,
            &args.outputs,
            &entries,
            &report,
        )?;
        eprintln!(
            "saved as session {name} in {} ({} records)",
            store.dir().display(),
            session.records.len()
        );
    }
    if let Some(dir) = &args.against_official {
        return super::against::run(&report, &args.outputs, dir, planned, args.json, out);
    }
    if args.json {
        serde_json::to_writer_pretty(&mut *out, &report)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(
        out,
        "{pair}: {} scored, {} skipped",
        report.scored,
        report.skipped.len()
    )?;
    if pair.env == Env::Behavior
        && matches!(
            pair.task,
            Task::ActionSequencing | Task::SubgoalDecomposition
        )
    {
        let goals = if pair.task == Task::ActionSequencing {
            "; state/relation/total goal rates evaluate the BDDL goal on the final symbolic state"
        } else {
            ""
        };
        writeln!(
            out,
            "note: scored by eaiw's symbolic BEHAVIOR simulator (no iGibson){goals} \
             (docs/ARCHITECTURE.md lists the deviations)"
        )?;
    }
    if let Some(c) = &report.official_crash {
        writeln!(
            out,
            "note: the official evaluator would stop here without a summary: {c}"
        )?;
    }
    writeln!(
        out,
        "{}",
        serde_json::to_string_pretty(&report.metrics).unwrap_or_default()
    )?;
    let failed: Vec<_> = report.instances.iter().filter(|r| !r.success).collect();
    writeln!(
        out,
        "{} of {} instances not perfect",
        failed.len(),
        report.instances.len()
    )?;
    for r in failed.iter().take(20) {
        let verdict = match r.verdict {
            Verdict::Scored => "scored",
            Verdict::FormatError => "format error",
            Verdict::Crash => "crash",
            Verdict::Excluded => "excluded",
        };
        let lenient = r
            .lenient
            .as_ref()
            .map(|l| format!(" — {}", l.message))
            .unwrap_or_default();
        writeln!(
            out,
            "  {} [{verdict}] {}{lenient}",
            r.identifier,
            r.errors.join(", ")
        )?;
    }
    if !report.skipped.is_empty() {
        const SHOWN: usize = 8;
        let more = report.skipped.len().saturating_sub(SHOWN);
        writeln!(
            out,
            "skipped {} (no ground truth or superseded): {}{}",
            report.skipped.len(),
            report.skipped[..report.skipped.len().min(SHOWN)].join(", "),
            if more > 0 {
                format!(", … and {more} more (all of them: --json)")
            } else {
                String::new()
            }
        )?;
    }
    Ok(())
}
