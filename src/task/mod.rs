//! Scoring: per env × task, the official evaluator's exact parsing of a reply,
//! a lenient diagnostic parse shown beside it, the scorer producing the
//! official summary metrics, and a predicate-level diff with error categories.

pub mod bh_goal;
pub mod lenient;
pub mod logic_score;
pub mod metrics;
pub mod outputs;
pub mod py;
pub mod record;
pub mod scorer;
pub mod transition;
pub mod vh_goal;
pub mod vh_names;
