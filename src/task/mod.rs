//! Scoring: per env × task, the official evaluator's exact parsing of a reply,
//! a lenient diagnostic parse shown beside it, the scorer producing the
//! official summary metrics, and a predicate-level diff with error categories.

pub mod py;
pub mod vh_names;
