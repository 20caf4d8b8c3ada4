//! The variables a run renders its prompts from: the template layer's, plus
//! the PDDL scaffold's drafts, which the template layer lists but leaves to
//! this layer to compute (it knows nothing of the scaffold).

use crate::data::{DataError, EaiData, Instance, Pair, VhScene};
use crate::scaffold::{self, Draft};
use crate::template::vars::{DraftText, Drafts, Variables};

/// The variables of `pair`'s instances, scaffold drafts included: what every
/// front end renders prompts from.
pub fn variables(data: &EaiData, pair: Pair) -> Result<Variables<'_>, DataError> {
    Ok(Variables::new(data, pair)?.with_drafts(&ScaffoldDrafts))
}

/// The scaffold's drafter, seen from the template layer.
struct ScaffoldDrafts;

impl Drafts for ScaffoldDrafts {
    fn virtualhome(&self, inst: &Instance, scene: &VhScene) -> Result<DraftText, String> {
        text(scaffold::draft_virtualhome(inst, scene))
    }

    fn behavior(&self, inst: &Instance) -> Result<DraftText, String> {
        text(scaffold::draft_behavior_files(inst))
    }
}

fn text(draft: Result<Draft, scaffold::ScaffoldError>) -> Result<DraftText, String> {
    let draft = draft.map_err(|e| e.to_string())?;
    Ok(DraftText {
        domain: draft.domain,
        problem: draft.problem,
        notes: draft.notes,
    })
}
