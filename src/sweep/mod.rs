//! Sweeps: ablations the workbench runs by itself. A grid of arms —
//! template variants × provider settings over one instance subset
//! ([`grid`]) — is priced before anything is sent ([`estimate`]), run in
//! batches on the same instances, each arm compared with the baseline
//! after every batch by the exact paired McNemar test and stopped early
//! when it is clearly worse (or, optionally, clearly better) under a
//! stated alpha-spending rule ([`sequential`]). The sweep's progress and
//! decisions live in one state file, written atomically after every step
//! ([`state`]); every arm is an ordinary session, and [`summary`] reads
//! them back into the sweep's table.
//!
//! The CLI (`eaiw sweep`) drives the runs through `run::start`; this module
//! holds the plain, synchronous parts.

pub mod estimate;
pub mod grid;
pub mod sequential;
pub mod state;
pub mod summary;
