//! eaiw, the EAI workbench: prompt engineering on the Embodied Agent Interface
//! benchmark. The library is the pipeline (see `docs/ARCHITECTURE.md`); the
//! `eaiw` binary is a thin command line over it.

pub mod cli;
pub mod data;
pub mod pddl;
pub mod task;
