//! `eaiw sessions list|show|compare|flag|unflag`: the saved sessions as a
//! table (with --env/--task the ablation table, sortable by any metric), one
//! session in full, two compared with the exact McNemar test, and annotation
//! flags. Summaries are recomputed first where the flags changed since, so
//! every number shown says what it excludes.

use super::format::{record_line, summary_text};
use super::runner::installed_planner;
use super::{Failure, SessionsCommand, StoreArgs};
use crate::clock::{format_utc, now_ms};
use crate::data::{EaiData, Pair};
use crate::llm::batch_api::Ledger;
use crate::session::ablation::Ablation;
use crate::session::compare::{compare, headline};
use crate::session::summary::refresh;
use crate::session::{Flag, Session, Store};
use crate::task::scorer::Scorer;
use std::collections::BTreeMap;
use std::io::Write;

pub fn run(cmd: &SessionsCommand, out: &mut impl Write) -> Result<(), Failure> {
    match cmd {
        SessionsCommand::List {
            env,
            task,
            sort,
            asc,
            json,
            store,
        } => {
            let pair = env.zip(*task).map(|(e, t)| Pair::new(e, t));
            list(&store.store(), pair, sort.as_deref(), *asc, *json, out)
        }
        SessionsCommand::Show { name, json, store } => show(&store.store(), name, *json, out),
        SessionsCommand::CancelJobs { name, store } => cancel_jobs(&store.store(), name, out),
        SessionsCommand::Compare { a, b, json, store } => {
            compare_cmd(&store.store(), a, b, *json, out)
        }
        SessionsCommand::Flag {
            id,
            pair,
            note,
            exclude,
            store,
        } => flag(
            store,
            Pair::new(pair.env, pair.task),
            id,
            Some((note, *exclude)),
            out,
        ),
        SessionsCommand::Unflag { id, pair, store } => {
            flag(store, Pair::new(pair.env, pair.task), id, None, out)
        }
    }
}

/// Loads sessions and recomputes the summaries that the current flags make
/// stale (opening the EAI data only when one is).
fn load_fresh(store: &Store, names: &[String]) -> Result<Vec<Session>, Failure> {
    let mut sessions = names
        .iter()
        .map(|n| store.load(n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut by_pair: BTreeMap<Pair, Vec<usize>> = BTreeMap::new();
    for (i, s) in sessions.iter().enumerate() {
        by_pair.entry(s.meta.pair()).or_default().push(i);
    }
    let mut data: Option<EaiData> = None;
    for (pair, idx) in by_pair {
        let excluded = store.flags(pair)?.excluded();
        let stale: Vec<usize> = idx
            .into_iter()
            .filter(|&i| needs_refresh(&sessions[i], &excluded))
            .collect();
        if stale.is_empty() {
            continue;
        }
        if data.is_none() {
            data = Some(EaiData::open_cached()?);
        }
        let scorer = Scorer::new(data.as_ref().expect("data opened"), installed_planner(pair));
        for i in stale {
            refresh(store, &scorer, &mut sessions[i], &excluded)?;
        }
    }
    Ok(sessions)
}

fn needs_refresh(s: &Session, excluded: &std::collections::BTreeSet<String>) -> bool {
    let ids = s
        .records
        .iter()
        .filter(|r| r.has_reply())
        .map(|r| r.identifier.clone())
        .collect();
    !s.records.is_empty()
        && !s
            .meta
            .summary
            .as_ref()
            .is_some_and(|sum| crate::session::summary::is_current(sum, &ids, excluded))
}

fn names(store: &Store) -> Result<Vec<String>, Failure> {
    let mut names = Vec::new();
    for m in store.list()? {
        match m {
            Ok(m) => names.push(m.name),
            Err(e) => eprintln!("warning: {e}"),
        }
    }
    Ok(names)
}

fn list(
    store: &Store,
    pair: Option<Pair>,
    sort: Option<&str>,
    asc: bool,
    json: bool,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let sessions = load_fresh(store, &names(store)?)?;
    let metas: Vec<_> = sessions.iter().map(|s| s.meta.clone()).collect();
    if let Some(pair) = pair {
        let mut table = Ablation::build(pair, &metas);
        if let Some(col) = sort {
            table.sort_by(col, !asc).map_err(Failure::input)?;
        }
        if json {
            serde_json::to_writer_pretty(&mut *out, &table)?;
            writeln!(out)?;
            return Ok(());
        }
        let mut header = vec![
            "name",
            "template",
            "model",
            "date",
            "ok/scored",
            "excl",
            "cost",
        ]
        .into_iter()
        .map(str::to_string)
        .collect::<Vec<_>>();
        header.extend(table.columns.iter().cloned());
        writeln!(out, "{pair}: {} sessions", table.rows.len())?;
        writeln!(out, "{}", header.join("\t"))?;
        for r in &table.rows {
            let mut cells = vec![
                r.name.clone(),
                r.template_label(),
                r.model.clone(),
                format_utc(r.created_ms),
                format!("{}/{}", r.succeeded, r.scored),
                r.excluded.to_string(),
                format!("${:.4}", r.cost_usd),
            ];
            cells.extend(
                table
                    .columns
                    .iter()
                    .map(|c| r.metrics.get(c).map_or("-".into(), |v| format!("{v}"))),
            );
            writeln!(out, "{}", cells.join("\t"))?;
        }
        return Ok(());
    }
    if json {
        serde_json::to_writer_pretty(&mut *out, &metas)?;
        writeln!(out)?;
        return Ok(());
    }
    if metas.is_empty() {
        writeln!(out, "no sessions in {}", store.dir().display())?;
        return Ok(());
    }
    writeln!(
        out,
        "name\tpair\ttemplate\tmodel\tdate\tstatus\tok/scored\theadline\tcost"
    )?;
    for m in &metas {
        let (ok, head) = match &m.summary {
            Some(s) => {
                let h = headline(s.effective_metrics())
                    .map_or("-".to_string(), |(k, v)| format!("{k} {v}"));
                let excl = if s.excluded.is_empty() {
                    String::new()
                } else {
                    format!(" (excl. {} flagged)", s.excluded.len())
                };
                (format!("{}/{}", s.succeeded, s.scored), h + &excl)
            }
            None => ("-".into(), "-".into()),
        };
        writeln!(
            out,
            "{}\t{}\t{}\t{}\t{}\t{}\t{ok}\t{head}\t${:.4}",
            m.name,
            m.pair(),
            m.template.name,
            m.model(),
            format_utc(m.created_ms),
            m.status.shown(store.held(&m.name)),
            m.usage.cost_usd
        )?;
    }
    Ok(())
}

fn show(store: &Store, name: &str, json: bool, out: &mut impl Write) -> Result<(), Failure> {
    let session = load_fresh(store, &[name.to_string()])?.remove(0);
    let flags = store.flags(session.meta.pair())?;
    let ledger = Ledger::load(&Ledger::path(&store.session_dir(name)))
        .map_err(|e| Failure::input(e.to_string()))?;
    if json {
        let jobs: Vec<serde_json::Value> = ledger
            .jobs
            .iter()
            .map(|j| {
                serde_json::json!({
                    "batch_id": j.batch_id,
                    "input_file_id": j.input_file_id,
                    "status": j.status,
                    "pending": j.pending(),
                    "counts": j.counts,
                    "lines": j.lines.len(),
                    "polled_ms": j.polled_ms,
                })
            })
            .collect();
        let v = serde_json::json!({
            "meta": session.meta,
            "instances": session.latest(),
            "flags": flags.flags,
            "truncated_line": session.truncated_line,
            "batch_jobs": jobs,
        });
        serde_json::to_writer_pretty(&mut *out, &v)?;
        writeln!(out)?;
        return Ok(());
    }
    let m = &session.meta;
    writeln!(
        out,
        "session {} ({}, {})",
        m.name,
        m.pair(),
        m.status.shown(store.held(&m.name))
    )?;
    writeln!(
        out,
        "created {} UTC, updated {} UTC, eaiw {}",
        format_utc(m.created_ms),
        format_utc(m.updated_ms),
        m.tool_version
    )?;
    match &m.source {
        crate::session::Source::Import { file } => writeln!(out, "imported from {file}")?,
        crate::session::Source::Run => writeln!(
            out,
            "template {} (sha256 {})",
            m.template.name,
            m.template.sha256.get(..12).unwrap_or(&m.template.sha256)
        )?,
    }
    if let Some(p) = &m.provider {
        writeln!(
            out,
            "provider {} ({} model {}), params {}",
            p.name,
            p.base_url,
            p.model,
            serde_json::to_string(&p.params).unwrap_or_default()
        )?;
    }
    if !m.postprocess.is_empty() {
        writeln!(
            out,
            "post-processing: {}",
            crate::postprocess::describe(&m.postprocess)
        )?;
    }
    if m.provider.is_some() {
        writeln!(
            out,
            "usage: {} replies ({} cached), {} failed, tokens {} in / {} out ({} reasoning), cost ${:.4}",
            m.usage.succeeded,
            m.usage.cached,
            m.usage.failed,
            m.usage.prompt_tokens,
            m.usage.completion_tokens,
            m.usage.reasoning_tokens,
            m.usage.cost_usd
        )?;
    }
    match &m.summary {
        Some(_) if session.records.is_empty() => writeln!(
            out,
            "warning: {} holds no record, so the summary saved in meta.json describes nothing that is here and is not shown; `eaiw run`/`batch` with --session {} asks for the instances again",
            store.session_dir(&m.name).join("records.jsonl").display(),
            m.name
        )?,
        Some(s) => {
            for line in summary_text(s) {
                writeln!(out, "{line}")?;
            }
        }
        None if session.records.is_empty() => writeln!(out, "no records yet")?,
        None => {}
    }
    batch_jobs_text(&ledger, out)?;
    if let Some(l) = session.truncated_line {
        writeln!(
            out,
            "note: records.jsonl line {l} was cut short by a crash and is ignored"
        )?;
    }
    for r in session.latest() {
        let flag = flags.get(&r.identifier).map_or(String::new(), |f| {
            format!(
                "  [flagged{}: {}]",
                if f.exclude { ", excluded" } else { "" },
                f.note
            )
        });
        writeln!(out, "  {}{flag}", record_line(r))?;
    }
    Ok(())
}

/// Asks the provider to cancel each pending job of session `name` (with
/// the provider the session ran on) and records the answer in the ledger.
/// Refused while a writer holds the session: it polls the same ledger.
fn cancel_jobs(store: &Store, name: &str, out: &mut impl Write) -> Result<(), Failure> {
    let session = store.load(name)?;
    if store.held(name) {
        return Err(Failure::input(format!(
            "session {name} is being run; stop that run first (Ctrl-C leaves its jobs running), then cancel"
        )));
    }
    let provider = session.meta.provider.as_ref().ok_or_else(|| {
        Failure::input(format!("session {name} is an import: it has no batch jobs"))
    })?;
    let file = Ledger::path(&store.session_dir(name));
    let mut ledger = Ledger::load(&file).map_err(|e| Failure::input(e.to_string()))?;
    let client = crate::llm::batch_api::BatchClient::new(&provider.to_config())
        .map_err(|e| Failure::input(e.to_string()))?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| Failure::other(format!("starting the async runtime: {e}")))?;
    let mut cancelled = 0;
    for j in 0..ledger.jobs.len() {
        let job = &ledger.jobs[j];
        let Some(id) = job.batch_id.clone().filter(|_| job.pending()) else {
            continue;
        };
        let answer = rt
            .block_on(client.cancel(&id))
            .map_err(|e| Failure::other(e.to_string()))?;
        ledger.jobs[j].update(&answer, now_ms());
        ledger
            .save(&file)
            .map_err(|e| Failure::other(e.to_string()))?;
        writeln!(out, "{id}: {}", answer.status)?;
        cancelled += 1;
    }
    writeln!(
        out,
        "{cancelled} job(s) asked to cancel; rerun the batch to collect what they answered and ask again for the rest"
    )?;
    Ok(())
}

/// The session's provider batch jobs, pending ones marked, with the status
/// and counts of their last poll.
fn batch_jobs_text(ledger: &Ledger, out: &mut impl Write) -> Result<(), Failure> {
    if ledger.jobs.is_empty() {
        return Ok(());
    }
    let pending = ledger.jobs.iter().filter(|j| j.pending()).count();
    writeln!(
        out,
        "batch jobs: {} ({pending} pending at the provider as last polled; a rerun of the batch resumes polling them)",
        ledger.jobs.len()
    )?;
    for j in &ledger.jobs {
        writeln!(
            out,
            "  {}  {}  {} lines: {} done, {} failed{}{}",
            j.batch_id.as_deref().unwrap_or("(creation unconfirmed)"),
            j.status.as_deref().unwrap_or("submitted"),
            j.lines.len(),
            j.counts.completed,
            j.counts.failed,
            j.polled_ms
                .map_or(String::new(), |t| format!(", polled {} UTC", format_utc(t))),
            if j.pending() { "  [pending]" } else { "" }
        )?;
    }
    Ok(())
}

fn compare_cmd(
    store: &Store,
    a: &str,
    b: &str,
    json: bool,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let sessions = load_fresh(store, &[a.to_string(), b.to_string()])?;
    let excluded = store.flags(sessions[0].meta.pair())?.excluded();
    let c = compare(&sessions[0], &sessions[1], &excluded)
        .map_err(|e| Failure::input(e.to_string()))?;
    if c.paired == 0 {
        let scored = |s: &Session| s.records.iter().filter(|r| r.score.is_some()).count();
        return Err(Failure::input(format!(
            "sessions {a} ({} scored records) and {b} ({} scored records) have no scored instance in common: there is nothing to compare",
            scored(&sessions[0]),
            scored(&sessions[1])
        )));
    }
    if json {
        serde_json::to_writer_pretty(&mut *out, &c)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "{} → {} ({})", c.a, c.b, c.pair)?;
    if !c.excluded.is_empty() {
        writeln!(
            out,
            "excluding {} flagged instances: {}",
            c.excluded.len(),
            c.excluded.join(", ")
        )?;
    }
    writeln!(out, "metric\tA\tB\tdelta")?;
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x}"));
    for m in &c.metrics {
        writeln!(
            out,
            "{}\t{}\t{}\t{}",
            m.metric,
            f(m.a),
            f(m.b),
            m.delta.map_or("-".to_string(), |d| format!("{d:+}"))
        )?;
    }
    writeln!(
        out,
        "paired instances: {}; fixed (fail → pass): {}; broken (pass → fail): {}",
        c.paired,
        c.fixed.len(),
        c.broken.len()
    )?;
    writeln!(
        out,
        "exact McNemar test: b = {}, c = {}, p = {:.4}{}",
        c.mcnemar.b,
        c.mcnemar.c,
        c.mcnemar.p_value,
        if c.mcnemar.p_value < 0.05 {
            " (significant at 0.05)"
        } else {
            " (not significant at 0.05)"
        }
    )?;
    if !c.fixed.is_empty() {
        writeln!(out, "fixed: {}", c.fixed.join(", "))?;
    }
    if !c.broken.is_empty() {
        writeln!(out, "broken: {}", c.broken.join(", "))?;
    }
    if !c.only_in_a.is_empty() || !c.only_in_b.is_empty() {
        writeln!(
            out,
            "unpaired (scored in one session only): {} in A, {} in B",
            c.only_in_a.len(),
            c.only_in_b.len()
        )?;
    }
    Ok(())
}

fn flag(
    store: &StoreArgs,
    pair: Pair,
    id: &str,
    set: Option<(&String, bool)>,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let data = EaiData::open_cached()?;
    let inst = data.pair(pair)?;
    let id = inst.find(id)?.id.to_string();
    let store = store.store();
    let flag = set.map(|(note, exclude)| Flag {
        note: note.clone(),
        exclude,
        flagged_ms: now_ms(),
    });
    let flags = store.set_flag(pair, &id, flag)?;
    writeln!(
        out,
        "{pair}: {} flagged ({} excluded from metrics)",
        flags.flags.len(),
        flags.excluded().len()
    )?;
    Ok(())
}
