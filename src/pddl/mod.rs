//! PDDL pieces transition modeling needs: the action-block extractor the
//! official scorer uses, domain completion, and the Fast Downward adapter.

pub mod actions;
pub mod fast_downward;
