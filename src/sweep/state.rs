//! The sweep's state file, `<sessions dir>/.sweeps/<name>.json` (a hidden
//! folder: no session can be named so), written atomically after every
//! arm's batch and every decision, so a sweep killed at any point (even
//! `kill -9`) resumes where it was: the arms' sessions resume by name and
//! ask only for the instances without a reply, and decisions already made
//! stand.

use super::grid::{Arm, Spec};
use super::sequential::{Design, Stop};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One arm as the sweep left it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmState {
    pub arm: Arm,
    /// Looks this arm has answered (all its instances up to that look have a reply).
    pub looks_done: usize,
    /// Set when the arm was stopped early.
    pub stopped: Option<Stop>,
}

/// Everything a resumed sweep needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepState {
    pub spec: Spec,
    pub spec_sha256: String,
    /// The instances in the order they are asked for.
    pub order: Vec<String>,
    pub design: Design,
    /// The baseline first.
    pub arms: Vec<ArmState>,
    /// Looks decided (every active arm answered it and was compared).
    pub looks_done: usize,
}

impl SweepState {
    pub fn new(spec: Spec, order: Vec<String>, design: Design, arms: Vec<Arm>) -> SweepState {
        SweepState {
            spec_sha256: spec.sha256(),
            spec,
            order,
            design,
            arms: arms
                .into_iter()
                .map(|arm| ArmState {
                    arm,
                    looks_done: 0,
                    stopped: None,
                })
                .collect(),
            looks_done: 0,
        }
    }

    /// The instances up to look `look` (1-based).
    pub fn ids_at(&self, look: usize) -> &[String] {
        let n = self
            .design
            .looks
            .get(look.wrapping_sub(1))
            .copied()
            .unwrap_or(0);
        &self.order[..n.min(self.order.len())]
    }

    pub fn finished(&self) -> bool {
        self.looks_done >= self.design.looks.len()
    }
}

/// Where the state of sweep `name` lives in the store at `store_dir`.
pub fn path(store_dir: &Path, name: &str) -> PathBuf {
    store_dir.join(".sweeps").join(format!("{name}.json"))
}

/// The state at `path`, `None` when there is none yet.
pub fn load(path: &Path) -> Result<Option<SweepState>, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
            format!(
                "{}: not a sweep state file ({e}); remove it to start the sweep again",
                path.display()
            )
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// Writes `state` to `path` atomically.
pub fn save(path: &Path, state: &SweepState) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let text = serde_json::to_string_pretty(state).map_err(|e| e.to_string())?;
    crate::atomic::write(path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))
}
