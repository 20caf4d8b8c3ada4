//! Symbolic simulators that execute an agent's plan the way the official EAI
//! evaluators do.

pub mod behavior;
pub mod virtualhome;
