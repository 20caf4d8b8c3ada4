//! The VirtualHome "evolving graph" simulator of eai-eval 1.0.5, as used by
//! action sequencing and subgoal decomposition: a scene graph per instance,
//! every action of the official action space with its exact preconditions,
//! error codes and effects, and the temporal-order re-labelling of
//! missing-step errors. Pure functions of (scene, program); no I/O.

mod checker;
mod exec;
mod py_order;
mod script;
mod state;
mod types;

pub use checker::{History, relabel_temporal_order, relabel_temporal_order_in};
pub use exec::{Connective, ErrorCode, Failure, Precond, execute};
pub use script::{Action, ScriptLine, ScriptParseError, parse_script_line};
pub use state::{CompactGraph, EdgeChange, NodeChange, Scene, SceneError, StepChange, VhState};
pub use types::{Prop, Rel, St};

#[cfg(test)]
mod tests;
