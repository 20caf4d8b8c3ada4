//! The vocabulary the subgoal checker reads: TL predicates and actions with
//! their arities, from the package's `resources/vocabulary.json`.

use crate::data::{DataError, EaiData};
use crate::task::vh_tl::TlVocab;
use serde_json::Value;
use std::collections::HashMap;

/// `resources/vocabulary.json` as the SG checker uses it.
#[derive(Debug, Clone)]
pub struct SgVocab {
    pub(super) predicates: Vec<String>,
    pub(super) actions: Vec<String>,
    pub(super) action_arity: HashMap<String, i64>,
    pub(super) predicate_arity: HashMap<String, i64>,
}

/// The vocabulary the official SG checker reads (not
/// `resources/virtualhome/vocabulary.json`, which lacks `WIPE`).
pub const VOCABULARY: &str = "virtualhome_eval/resources/vocabulary.json";

impl SgVocab {
    /// The package's [`VOCABULARY`], read and checked.
    pub fn load(data: &EaiData) -> Result<SgVocab, DataError> {
        let v: Value = data.package().read_json(VOCABULARY)?;
        Self::from_json(&v).ok_or_else(|| {
            data.package()
                .format_error(VOCABULARY, "not the vocabulary shape the scorer expects")
        })
    }

    /// From the parsed `virtualhome_eval/resources/vocabulary.json`.
    pub fn from_json(v: &Value) -> Option<SgVocab> {
        let strs = |k: &str| -> Option<Vec<String>> {
            v.get(k)?
                .as_array()?
                .iter()
                .map(|x| x.as_str().map(str::to_string))
                .collect()
        };
        let map = |k: &str| -> Option<HashMap<String, String>> {
            v.get(k)?
                .as_object()?
                .iter()
                .map(|(a, b)| b.as_str().map(|b| (a.clone(), b.to_string())))
                .collect()
        };
        let predicates = strs("tl_predicates")?;
        let (props, states, rels) = (
            strs("properties")?,
            strs("vh_states")?,
            strs("vh_relations")?,
        );
        let (to_vh, st_tl, rel_tl) = (
            map("tl_predicates_to_vh")?,
            map("vh_states_to_tl")?,
            map("vh_relations_to_tl")?,
        );
        let mut predicate_arity = HashMap::new();
        for p in &predicates {
            let vh = to_vh.get(p)?;
            let n = if props.contains(vh) || (states.contains(vh) && st_tl.get(vh) == Some(p)) {
                1
            } else if rels.contains(vh) && rel_tl.get(vh) == Some(p) {
                2
            } else {
                -1
            };
            predicate_arity.insert(p.clone(), n);
        }
        let acts = v.get("subgoal_actions")?.as_object()?;
        Some(SgVocab {
            predicates,
            actions: acts.keys().cloned().collect(),
            action_arity: acts
                .iter()
                .map(|(k, n)| n.as_i64().map(|n| (k.clone(), n)))
                .collect::<Option<_>>()?,
            predicate_arity,
        })
    }

    pub(super) fn tl(&self) -> TlVocab<'_> {
        TlVocab {
            predicates: &self.predicates,
            actions: &self.actions,
        }
    }
}
