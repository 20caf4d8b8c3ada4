//! The lenient diagnostic parse: what the model probably meant. The
//! post-processing steps `strip_reasoning` (reasoning braces fool every
//! repairer), `extract_json` and `repair_json` run first, then a truncated
//! value is closed. The result is only shown
//! ("would score X if well-formed"); it never changes the official score.
//! Every step is linear in the reply, and replies over the size limit get no note.

use super::bh_goal::DemoResult;
use super::record::{InstanceRecord, LenientNote, Verdict};
use super::vh_goal::Counts;
use serde_json::Value;

/// Repairs a reply into a JSON value, with the list of repairs made
/// ([`crate::postprocess::lenient_json::repair`]), for replies within the
/// size limit.
pub fn repair_json(reply: &str) -> Option<(Value, Vec<String>)> {
    if super::limits::reply_too_large(reply).is_some() {
        return None;
    }
    crate::postprocess::lenient_json::repair(reply)
}

/// The note for a VirtualHome goal-interpretation record.
pub fn note_vh_goal(
    reply: &str,
    rec: &InstanceRecord,
    score: impl FnOnce(&Value) -> Option<Counts>,
) -> Option<LenientNote> {
    if rec.verdict == Verdict::Scored {
        return None;
    }
    let (v, repairs) = repair_json(reply)?;
    let c = score(&v)?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would score TP/FP/FN node {}/{}/{}, edge {}/{}/{}, action {}/{}/{} if well-formed",
            c.tp_node,
            c.fp_node,
            c.fn_node,
            c.tp_edge,
            c.fp_edge,
            c.fn_edge,
            c.tp_action,
            c.fp_action,
            c.fn_action
        ),
    })
}

/// The note for a transition-modeling record that was a format error.
pub fn note_transition(reply: &str, rec: &InstanceRecord) -> Option<LenientNote> {
    if rec.verdict != Verdict::FormatError {
        return None;
    }
    let (v, repairs) = repair_json(reply)?;
    let text = v.get("output")?.as_str()?;
    let actions = crate::pddl::actions::extract_actions(text).ok()?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would be scored with {} action definition(s) ({}) if well-formed",
            actions.len(),
            actions
                .iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// The note for a BEHAVIOR goal-interpretation record.
pub fn note_bh_goal(
    reply: &str,
    rec: &InstanceRecord,
    score: impl FnOnce(&Value) -> Option<DemoResult>,
) -> Option<LenientNote> {
    if rec.verdict == Verdict::Scored {
        return None;
    }
    let (v, repairs) = repair_json(&reply.to_lowercase().replace("toggledon", "toggled_on"))?;
    let d = score(&v)?;
    Some(LenientNote {
        repairs,
        message: format!(
            "would score {} of {} goal literals with {} false positives if well-formed",
            d.satisfied.len(),
            d.satisfied.len() + d.unsatisfied.len(),
            d.false_positive.len()
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn repairs_the_usual_damage() {
        let (v, r) =
            repair_json("<think>{not this}</think>Here:\n```json\n{'a': [1, 2,], 'b': True}\n```")
                .unwrap();
        assert_eq!(v, json!({"a": [1, 2], "b": true}));
        assert!(r.iter().any(|x| x.contains("<think> block")), "{r:?}");
        let (v, _) = repair_json("{'d': \"don't\", 'ok': True}").unwrap();
        assert_eq!(v, json!({"d": "don't", "ok": true}));
        let (v, _) = repair_json(r#"{"a": [1, 2"#).unwrap();
        assert_eq!(v, json!({"a": [1, 2]}));
    }
}
