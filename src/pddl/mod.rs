//! PDDL: the action-block extractor the official transition-modeling scorer
//! uses and domain completion; a tolerant reader (`ast`, over the crate's one S-expression reader `crate::sexp`), a printer,
//! checks of a problem against its domain, one evaluator of formulas in a
//! state (`world`) read by plan validation by simulation and by the delete
//! relaxation, planner verdicts proved without the planner (`shortcut`), and
//! the Fast Downward adapter and its provisioning (pinned releases installed
//! into the eaiw cache).

pub mod actions;
pub mod ast;
pub mod check;
pub mod fast_downward;
pub mod install;
pub mod print;
pub mod relaxed;
pub mod repair;
pub mod search;
pub mod shortcut;
pub mod validate;
pub mod world;
