//! Why a whole outputs file could not be scored: the data, the planner, a
//! scene file, or a bug in eaiw (a panic the scorer caught). The pair
//! scorers (`vh_simulated`, `bh_simulated`, `bh_scene`) return it and
//! `scorer` aggregates over them, so it lives below both.

use crate::data::DataError;
use crate::pddl::fast_downward::PlannerError;

#[derive(Debug, thiserror::Error)]
pub enum ScoreError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error(transparent)]
    Planner(#[from] PlannerError),
    #[error("scene graph of {0}: {1}")]
    Scene(String, String),
    #[error("eaiw's scorer panicked (a bug in eaiw): {0}")]
    Panic(String),
}
