//! The symbolic BEHAVIOR simulator: behavior_eval's evolving graph (eai-eval
//! 1.0.5) rebuilt without iGibson. A demo's scene comes from package data
//! ([`scene`]: BDDL problem, prompt name mapping, object abilities, named
//! initial-state rules), goals are bddl-eval's compiled conditions with the
//! official truncated options ([`bddl`]), [`graph`] holds the state and the
//! goal checks, [`actions`] the action handlers. Pure functions; no I/O.

pub mod actions;
pub mod goal;
pub mod graph;
pub mod scene;
pub mod vocab;

pub use actions::{Action, ActionError, ErrorType, Outcome, Raised, World};
pub use graph::{GoalCheck, GraphState, Hand};
pub use scene::{InitRules, Scene, SceneError};
pub use vocab::Rel;
