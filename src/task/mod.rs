//! Scoring of agent replies per task, in parity with the official evaluators.

pub mod vh_action_sequencing;
mod vh_as_reply;
pub mod vh_pyset;
pub mod vh_subgoal;
pub mod vh_tl;
