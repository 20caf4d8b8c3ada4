//! Scoring: per env × task, the official evaluator's exact parsing of a reply,
//! a lenient diagnostic parse shown beside it, the scorer producing the
//! official summary metrics, and a predicate-level diff with error categories.
//!
//! Each pair's whole-file scorer is a [`pair_scorer::PairScorer`] in the one
//! table [`pairs::ALL`] ([`pairs::scorer_for`]), run by [`scorer::Scorer`].
//! Built: goal interpretation ([`vh_goal`], [`bh_goal`]) and transition
//! modeling ([`transition`], both environments);
//! VirtualHome action sequencing ([`vh_action_sequencing`]) and subgoal
//! decomposition ([`vh_subgoal`], with its TL parser [`vh_tl`]) over the
//! simulator in `sim::virtualhome`; BEHAVIOR action sequencing
//! ([`bh_action_sequencing`]) and subgoal decomposition ([`bh_subgoal`]),
//! reported by [`bh_simulated`], over the symbolic simulator in `sim::behavior`.
//! Scoring is synchronous and pure given the data (and, for transition
//! modeling, Fast Downward's verdicts).
//!
//! Faithfulness decisions (checked by the parity tests):
//! - Hash-seed dependence: the official VirtualHome GI name → id map depends on
//!   CPython's set order; [`vh_names`] replays it for `PYTHONHASHSEED=0` (the
//!   corpus's seed) with an emulation of CPython 3.11's str/tuple hashing and
//!   set layout ([`crate::py::hash`]); other seeds are not reproduced.
//! - Replies on which the official run raises (and writes no summary) are
//!   `Verdict::Crash` records kept out of the metrics, and the report's
//!   `official_crash` says why.
//! - Known deviations: Python's `json.loads` accepts `NaN`/`Infinity` and lone
//!   surrogate escapes, serde_json does not (such replies become format errors
//!   here); completed domains list the unpredicted gold actions in file order
//!   (the official code uses set order, which does not change verdicts); planner
//!   verdicts are wall-clock bounded (100 s / 200 s as officially), so a
//!   problem near the limit can differ between machines.

pub mod against_official;
pub mod bh_action_sequencing;
pub mod bh_goal;
pub mod bh_scene;
pub mod bh_simulated;
pub mod bh_subgoal;
pub mod error;
pub mod lenient;
pub mod limits;
pub mod logic_score;
pub mod metrics;
pub mod outputs;
pub mod pair_scorer;
pub mod pairs;
pub mod record;
pub mod scorer;
pub mod transition;
pub mod vh_action_sequencing;
mod vh_as_reply;
pub mod vh_goal;
pub mod vh_names;
pub mod vh_scene_cache;
pub mod vh_simulated;
pub mod vh_subgoal;
pub mod vh_tl;
