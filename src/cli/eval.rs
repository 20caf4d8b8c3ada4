//! `eaiw eval`: scores an outputs file with the official evaluator's parsing
//! and metrics (`docs/CLI.md` gives the JSON shape); with `--session NAME`
//! it also saves the scored file as a session (an import), so any outputs
//! file joins the ablation table. `--postprocess STEP,…` applies the
//! post-processing steps to each `llm_output` first (an import records the raw
//! text and each step's change).

use super::{EvalArgs, Failure};
use crate::data::{EaiData, Pair, Task};
use crate::postprocess::Step;
use crate::task::error::ScoreError;
use crate::task::outputs::{OutputEntry, read_outputs};
use crate::task::pairs::scorer_for;
use crate::task::record::Verdict;
use crate::task::scorer::Scorer;
use crate::task::vh_scene_cache;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;

/// The entries with `steps` applied to each `llm_output` (a note on stderr
/// says how many each step changed).
fn postprocessed(pair: Pair, steps: &[Step], raw: &[OutputEntry]) -> Vec<OutputEntry> {
    if steps.is_empty() {
        return raw.to_vec();
    }
    let mut changed = vec![0usize; steps.len()];
    let entries = raw
        .iter()
        .map(|e| OutputEntry {
            identifier: e.identifier.clone(),
            llm_output: e.llm_output.as_ref().map(|text| {
                let p = crate::postprocess::apply(steps, pair, text);
                for (n, s) in changed.iter_mut().zip(&p.steps) {
                    *n += usize::from(s.change.is_some());
                }
                p.output
            }),
        })
        .collect();
    let counts: Vec<String> = steps
        .iter()
        .zip(&changed)
        .map(|(s, n)| format!("{} {n}", s.name()))
        .collect();
    eprintln!(
        "post-processing changed, of {} outputs: {}",
        raw.len(),
        counts.join(", ")
    );
    entries
}

/// Fills the derived scene cache for `ids` (the first use only), with a bar on stderr.
fn build_scene_cache(data: &EaiData, ids: &[&str]) {
    let bar = std::sync::OnceLock::new();
    vh_scene_cache::prefetch(data, ids, |done, total| {
        let b = bar.get_or_init(|| {
            let b = ProgressBar::new(total as u64);
            b.set_style(
                ProgressStyle::with_template(
                    "building the VirtualHome scene cache (once) [{bar:30}] {pos}/{len} {elapsed_precise}",
                )
                .expect("progress template")
                .progress_chars("=> "),
            );
            b
        });
        b.set_position(done as u64);
        if done == total {
            b.finish_and_clear();
        }
    });
}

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
    let steps = crate::postprocess::Step::parse_list(&args.postprocess)
        .map_err(|e| Failure::input(format!("--postprocess: {e}")))?;
    let raw = read_outputs(&args.outputs).map_err(|e| Failure::input(e.to_string()))?;
    let entries = postprocessed(pair, &steps, &raw);
    let data = EaiData::open_cached()?;
    let planner = if args.no_planner {
        None
    } else if args.against_official.is_some() {
        // Against the official folder, the other metrics are still compared without a planner.
        super::runner::installed_planner(pair)
    } else {
        super::runner::planner(pair)?
    };
    let planner = match planner {
        Some(fd) if args.no_shortcuts => Some(fd.without_shortcuts()),
        other => other,
    };
    let planned = planner.is_some();
    let pair_scorer = scorer_for(pair);
    let files = pair_scorer
        .scene_files(&data, &entries)
        .map_err(|e| match e {
            ScoreError::Data(d) => Failure::from(d),
            other => Failure::other(other.to_string()),
        })?;
    let ids: Vec<&str> = files.iter().map(String::as_str).collect();
    build_scene_cache(&data, &ids);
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
            crate::session::import::OutputsFile {
                path: &args.outputs,
                entries: &raw,
                steps: &steps,
            },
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
    if pair_scorer.symbolic_behavior() {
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
    if args.no_planner && pair_scorer.uses_planner() {
        writeln!(
            out,
            "note: --no-planner: the planner success rates are missing (null); the logic-form metrics are complete"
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
