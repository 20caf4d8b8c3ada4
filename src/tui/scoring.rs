//! One long-lived scorer for the TUI: a thread that owns the data and a
//! `task::scorer::Scorer` (with the Fast Downward planner when
//! `EAIW_FAST_DOWNWARD` names one), so the scorer's caches (VirtualHome name
//! maps, loaded tables, planner results) survive from one rescore to the
//! next; jobs go in and their results come back over channels.

use crate::data::{EaiData, Pair};
use crate::pddl::fast_downward::FastDownward;
use crate::task::outputs::OutputEntry;
use crate::task::record::Report;
use crate::task::scorer::Scorer;
use std::sync::Arc;
use std::sync::mpsc::{Sender, channel};

type Job = Box<dyn FnOnce(&Scorer<'_>) + Send>;

/// The handle of the scoring thread (clones send to the same thread).
#[derive(Clone)]
pub struct ScoringService {
    jobs: Sender<Job>,
    /// Whether transition modeling's planner success is scored.
    pub planner: bool,
}

impl ScoringService {
    /// Starts the thread over `data`, with the planner of
    /// `FastDownward::from_env` in the eaiw cache when there is one.
    pub fn start(data: Arc<EaiData>) -> ScoringService {
        let planner = FastDownward::from_env(crate::data::cache_dir().ok().as_deref()).ok();
        let has_planner = planner.is_some();
        let (jobs, rx) = channel::<Job>();
        std::thread::spawn(move || {
            let scorer = Scorer::new(&data, planner);
            for job in rx {
                job(&scorer);
            }
        });
        ScoringService {
            jobs,
            planner: has_planner,
        }
    }

    /// Runs `job` with the scorer on the scoring thread (blocks until done).
    pub fn with<T: Send + 'static>(
        &self,
        job: impl FnOnce(&Scorer<'_>) -> T + Send + 'static,
    ) -> Result<T, String> {
        let (tx, rx) = channel();
        self.jobs
            .send(Box::new(move |s: &Scorer<'_>| {
                let _ = tx.send(job(s));
            }))
            .map_err(|_| "the scoring thread stopped".to_string())?;
        rx.recv()
            .map_err(|_| "the scoring thread stopped (a scorer panicked)".to_string())
    }

    /// Scores `entries` for `pair` (blocks until the report is ready).
    pub fn score(&self, pair: Pair, entries: Vec<OutputEntry>) -> Result<Report, String> {
        self.with(move |s| s.score(pair, &entries).map_err(|e| e.to_string()))?
    }
}
