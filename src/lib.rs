//! eaiw, the EAI workbench: prompt engineering on the Embodied Agent Interface
//! benchmark. The library is the pipeline (see `docs/ARCHITECTURE.md`); the
//! `eaiw` binary is a thin command line over it.

pub mod atomic;
pub mod cli;
pub mod clock;
pub mod data;
pub mod digest;
pub mod llm;
pub mod par;
pub mod pddl;
pub mod postprocess;
pub mod py;
pub mod run;
pub mod scaffold;
pub mod session;
pub mod sexp;
pub mod sim;
pub mod sweep;
pub mod task;
pub mod template;
pub mod tui;
