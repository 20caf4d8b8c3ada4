//! The scaffold tab (`6`) of a record from a scaffold run: the finishing path
//! and filters, the Fast Downward verdict, the plan with its validation on the
//! corrected files, the converted EAI actions and what each filter removed,
//! the reply's notes and diagnostics, then draft → corrected domain and
//! problem as unified diffs (`similar`). The result is read from the session
//! the run was saved as (`SessionRecord::scaffold`).

use crate::scaffold::ScaffoldResult;
use crate::session::Store;
use crate::tui::scores::Source;
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use similar::TextDiff;

fn heading(text: String) -> Line<'static> {
    Line::styled(text, Style::new().bold())
}

fn dim(text: String) -> Line<'static> {
    Line::styled(text, Style::new().fg(Color::DarkGray))
}

fn colored(text: String, color: Color) -> Line<'static> {
    Line::styled(text, Style::new().fg(color))
}

/// The latest scaffold result of instance `id` (challenge form) in session
/// `name`, or why there is none (shown in the tab).
pub fn from_session(store: &Store, name: &str, id: &str) -> Result<ScaffoldResult, String> {
    let session = store
        .load(name)
        .map_err(|e| format!("cannot read session {name}: {e}"))?;
    let record = session
        .latest()
        .into_iter()
        .find(|r| r.identifier == id)
        .ok_or_else(|| format!("session {name} has no record of {id}"))?;
    match &record.scaffold {
        Some(s) => Ok((**s).clone()),
        None if session.meta.scaffold.is_none() => Err(format!(
            "session {name} is not a scaffold run (run with --scaffold-finish or a template with `scaffold:`)"
        )),
        None => Err(format!(
            "{id} has no scaffold result in session {name}: {}",
            record
                .score_error
                .as_deref()
                .or(record.error.as_deref())
                .unwrap_or("no reply")
        )),
    }
}

/// The tab for instance `id` of a run from `source`: the scaffold result
/// from the run's session, or a line saying why there is none.
pub fn tab_lines(store: Option<&Store>, source: &Source, id: &str) -> Vec<Line<'static>> {
    let Some(name) = source.session() else {
        return vec![dim(format!(
            "the current run ({source}) is not a saved session: the scaffold tab shows scaffold runs saved as sessions"
        ))];
    };
    let Some(store) = store else {
        return vec![dim(
            "no session store (runs are not saved in this mode)".into()
        )];
    };
    match from_session(store, name, id) {
        Ok(r) => lines(&r),
        Err(e) => vec![dim(e)],
    }
}

/// A unified diff of `from` → `to`, or a note that they are the same.
fn diff(label: &str, from: &str, to: &str, out: &mut Vec<Line<'static>>) {
    out.push(heading(format!("── {label}: draft → corrected ──")));
    if from == to {
        out.push(dim("unchanged (the draft was used)".into()));
        return;
    }
    let d = TextDiff::from_lines(from, to);
    for line in d.unified_diff().context_radius(2).to_string().lines() {
        let color = match line.chars().next() {
            Some('+') => Color::Green,
            Some('-') => Color::Red,
            Some('@') => Color::Cyan,
            _ => Color::Reset,
        };
        out.push(colored(line.to_string(), color));
    }
}

/// The tab's lines for one scaffold result.
pub fn lines(r: &ScaffoldResult) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    let filters: Vec<&str> = r.filters.iter().map(|f| f.name()).collect();
    out.push(heading(format!(
        "scaffold · finish {} · filters {}",
        r.finish.name(),
        if filters.is_empty() {
            "none".to_string()
        } else {
            filters.join(", ")
        }
    )));
    if let Some(p) = &r.planner {
        out.push(match &p.result {
            Ok(plan) => colored(
                format!(
                    "Fast Downward ({}): plan of {} steps in {:.2} s",
                    p.search.name(),
                    plan.steps.len(),
                    plan.seconds
                ),
                Color::Green,
            ),
            Err(e) => colored(
                format!("Fast Downward ({}): {e}", p.search.name()),
                Color::Red,
            ),
        });
    }
    match &r.validation {
        None => out.push(colored(
            "validation: not run (the corrected files do not parse)".into(),
            Color::Yellow,
        )),
        Some(v) if v.valid() => out.push(colored(
            "validation: the plan reaches the goal in the corrected files".into(),
            Color::Green,
        )),
        Some(v) => {
            if let Some(i) = v.failed_at {
                out.push(colored(
                    format!("validation: step {} cannot be applied", i + 1),
                    Color::Red,
                ));
            } else {
                out.push(colored(
                    format!(
                        "validation: goal not reached: {}",
                        v.goal_message.as_deref().unwrap_or("")
                    ),
                    Color::Red,
                ));
            }
        }
    }
    if let Some(e) = &r.reply_error {
        out.push(colored(format!("reply: {e}"), Color::Red));
    }
    for n in r.reply_notes.iter().chain(&r.draft_notes) {
        out.push(dim(format!("note: {n}")));
    }
    for d in &r.diagnostics {
        out.push(colored(format!("check: {d}"), Color::Yellow));
    }
    out.push(Line::raw(""));
    out.push(heading(format!("── plan ({} steps) ──", r.plan.len())));
    let checks = r.validation.as_ref().map(|v| &v.steps);
    for (i, step) in r.plan.iter().enumerate() {
        let check = checks.and_then(|c| c.get(i));
        out.push(match check {
            Some(c) if c.ok => colored(format!("{:>3} ✓ {step}", i + 1), Color::Green),
            Some(c) => colored(
                format!(
                    "{:>3} ✗ {step}  — {}",
                    i + 1,
                    c.message.as_deref().unwrap_or("")
                ),
                Color::Red,
            ),
            None => Line::raw(format!("{:>3}   {step}", i + 1)),
        });
    }
    out.push(Line::raw(""));
    out.push(heading("── converted EAI actions ──".into()));
    for c in &r.converted {
        out.push(match (&c.eai, &c.error) {
            (Some(a), _) => Line::raw(format!("{} → {a}", c.pddl)),
            (None, e) => colored(
                format!("{} → (none: {})", c.pddl, e.as_deref().unwrap_or("")),
                Color::Red,
            ),
        });
    }
    for f in &r.filtered {
        out.push(dim(format!(
            "{} removed {}",
            f.filter.name(),
            if f.removed.is_empty() {
                "nothing".to_string()
            } else {
                f.removed.join(", ")
            }
        )));
    }
    out.push(heading("── output (scored) ──".into()));
    out.push(Line::raw(r.output.clone()));
    out.push(Line::raw(""));
    diff("domain", &r.draft_domain, &r.corrected_domain, &mut out);
    out.push(Line::raw(""));
    diff("problem", &r.draft_problem, &r.corrected_problem, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scaffold::{Draft, EaiNames, Filter, Finish, finish};
    use crate::tui::plain::plain;
    use std::collections::BTreeMap;
    use std::time::Duration;

    #[test]
    fn shows_the_plan_its_validation_conversion_filters_and_file_diffs() {
        let draft = Draft {
            domain: "(define (domain t)\n(:predicates (close ?o) (on ?o))\n(:action walk :parameters (?o) :precondition (and) :effect (close ?o))\n(:action switchon :parameters (?o) :precondition (close ?o) :effect (on ?o)))\n".into(),
            problem: "(define (problem p) (:domain t)\n(:objects tv_410)\n(:init)\n(:goal (on tv_410)))\n".into(),
            names: EaiNames::VirtualHome(BTreeMap::from([(
                "tv_410".to_string(),
                ("tv".to_string(), 410),
            )])),
            notes: vec![],
        };
        let corrected = draft.problem.replace("(:init)", "(:init (close tv_410))");
        let reply = serde_json::json!({
            "corrected_problem": corrected,
            "action_plan": ["(switchon tv_410)", "(walk tv_410)"],
        })
        .to_string();
        let r = finish(
            &draft,
            &reply,
            Finish::LlmPddl,
            &[Filter::DropPlugin],
            None,
            Duration::from_secs(1),
        );
        let t = plain(&lines(&r));
        assert!(t.contains("finish llm-pddl · filters drop_plugin"), "{t}");
        assert!(t.contains("1 ✓ (switchon tv_410)"), "{t}");
        assert!(t.contains("(walk tv_410) → [WALK] <tv> (410)"), "{t}");
        assert!(t.contains("drop_plugin removed nothing"), "{t}");
        assert!(
            t.contains("── domain: draft → corrected ──\nunchanged"),
            "{t}"
        );
        assert!(t.contains("-(:init)\n+(:init (close tv_410))"), "{t}");
        assert!(!t.contains("Fast Downward"), "{t}");
    }
}
