//! The batch jobs of one session, in `<session dir>/batch_jobs.json`,
//! rewritten atomically whenever something about a job becomes known: the
//! input file id as soon as the upload answers, the job id as soon as the
//! job exists, the provider status and counts at each poll. A rerun reads
//! it and resumes polling these jobs instead of submitting the requests
//! again; `eaiw sessions show` lists them.

use super::client::{JobCounts, ProviderJob};
use crate::llm::error::LlmError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file name inside a session directory.
pub const FILE: &str = "batch_jobs.json";

/// One request of a job: its id in the files and the cache key of its body.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LedgerLine {
    pub custom_id: String,
    pub key: String,
}

/// One job, from its upload on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LedgerJob {
    pub input_file_id: String,
    /// `None` until the provider answered the creation (a rerun then looks
    /// the job up by its input file before creating one).
    pub batch_id: Option<String>,
    pub created_ms: u64,
    pub lines: Vec<LedgerLine>,
    /// The provider's status at the last poll (`None` before the first).
    pub status: Option<String>,
    #[serde(default)]
    pub counts: JobCounts,
    pub polled_ms: Option<u64>,
    /// Lines this job ended with an error (a per-line error, a failed job):
    /// a rerun asks for them again instead of collecting the error again.
    #[serde(default)]
    pub errored: Vec<String>,
}

impl LedgerJob {
    /// Records what a poll said.
    pub fn update(&mut self, job: &ProviderJob, now_ms: u64) {
        self.status = Some(job.status.clone());
        self.counts = job.counts;
        self.polled_ms = Some(now_ms);
    }

    /// Whether the provider may still be working on it (as last seen).
    pub fn pending(&self) -> bool {
        !matches!(
            self.status.as_deref(),
            Some("completed" | "failed" | "expired" | "cancelled")
        )
    }
}

/// The jobs of a session, oldest first.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Ledger {
    pub jobs: Vec<LedgerJob>,
}

impl Ledger {
    /// The ledger file of the session in `session_dir`.
    pub fn path(session_dir: &Path) -> PathBuf {
        session_dir.join(FILE)
    }

    /// Reads `file`; a missing file is an empty ledger.
    pub fn load(file: &Path) -> Result<Ledger, LlmError> {
        let text = match std::fs::read_to_string(file) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Ledger::default()),
            Err(e) => return Err(ledger_error(file, format!("cannot read it: {e}"))),
        };
        serde_json::from_str(&text).map_err(|e| {
            ledger_error(
                file,
                format!(
                    "line {}, column {}: {e}; it lists the session's batch jobs: repair it, or delete it to submit the missing requests again",
                    e.line(),
                    e.column()
                ),
            )
        })
    }

    /// Writes the ledger to `file` atomically.
    pub fn save(&self, file: &Path) -> Result<(), LlmError> {
        let text = serde_json::to_string_pretty(self).expect("the ledger serializes");
        crate::atomic::write(file, (text + "\n").as_bytes())
            .map_err(|e| ledger_error(file, format!("cannot write it: {e}")))
    }
}

fn ledger_error(file: &Path, message: String) -> LlmError {
    LlmError::BatchLedger {
        file: file.to_path_buf(),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ledger_round_trips_and_a_corrupt_one_names_its_file_and_place() {
        let dir = tempfile::tempdir().unwrap();
        let file = Ledger::path(dir.path());
        assert_eq!(Ledger::load(&file).unwrap(), Ledger::default());
        let ledger = Ledger {
            jobs: vec![LedgerJob {
                input_file_id: "file-1".into(),
                batch_id: Some("batch_1".into()),
                created_ms: 5,
                lines: vec![LedgerLine {
                    custom_id: "a".into(),
                    key: "k".into(),
                }],
                status: Some("in_progress".into()),
                counts: JobCounts {
                    total: 1,
                    completed: 0,
                    failed: 0,
                },
                polled_ms: Some(6),
                errored: vec![],
            }],
        };
        ledger.save(&file).unwrap();
        assert_eq!(Ledger::load(&file).unwrap(), ledger);
        assert!(ledger.jobs[0].pending());
        std::fs::write(&file, "{\"jobs\": [\n{\"oops\"").unwrap();
        let e = Ledger::load(&file).unwrap_err().to_string();
        assert!(e.contains("batch_jobs.json") && e.contains("line 2"), "{e}");
    }
}
