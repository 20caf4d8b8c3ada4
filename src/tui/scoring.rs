//! One long-lived scorer for the TUI: a thread that owns the data and a
//! `task::scorer::Scorer`, so the scorer's caches (VirtualHome name maps,
//! loaded tables) survive from one rescore to the next; jobs go in and
//! reports come back over channels.

use crate::data::{EaiData, Pair};
use crate::task::outputs::OutputEntry;
use crate::task::record::Report;
use crate::task::scorer::{ScoreError, Scorer};
use std::sync::Arc;
use std::sync::mpsc::{Sender, channel};

type Job = (Pair, Vec<OutputEntry>, Sender<Result<Report, ScoreError>>);

/// The handle of the scoring thread.
pub struct ScoringService {
    jobs: Sender<Job>,
}

impl ScoringService {
    /// Starts the thread over `data` (no planner: transition modeling's
    /// planner success is not scored in the TUI yet).
    pub fn start(data: Arc<EaiData>) -> ScoringService {
        let (jobs, rx) = channel::<Job>();
        std::thread::spawn(move || {
            let scorer = Scorer::new(&data, None);
            for (pair, entries, reply) in rx {
                let _ = reply.send(scorer.score(pair, &entries));
            }
        });
        ScoringService { jobs }
    }

    /// Scores `entries` for `pair` (blocks until the report is ready).
    pub fn score(&self, pair: Pair, entries: Vec<OutputEntry>) -> Result<Report, String> {
        let (tx, rx) = channel();
        self.jobs
            .send((pair, entries, tx))
            .map_err(|_| "the scoring thread stopped".to_string())?;
        rx.recv()
            .map_err(|_| "the scoring thread stopped (a scorer panicked)".to_string())?
            .map_err(|e| e.to_string())
    }
}
