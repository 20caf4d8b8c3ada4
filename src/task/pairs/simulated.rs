//! The four simulated pairs (action sequencing and subgoal decomposition in
//! both environments): one [`PairScorer`] over the whole-file reports of
//! `task::vh_simulated` (the VirtualHome simulator) and `task::bh_simulated`
//! (eaiw's symbolic BEHAVIOR simulator).

use crate::data::{EaiData, Env, Pair, Task};
use crate::task::error::ScoreError;
use crate::task::outputs::OutputEntry;
use crate::task::pair_scorer::{Context, PairScorer};
use crate::task::record::Report;
use crate::task::{bh_simulated, vh_simulated};

/// A simulated pair and its whole-file report.
pub struct Simulated {
    pair: Pair,
    report: ReportFn,
}

/// A whole-file report of a simulated pair.
type ReportFn = fn(&Context<'_>, Pair, &[OutputEntry]) -> Result<Report, ScoreError>;

pub const VH_ACTION_SEQUENCING: Simulated = Simulated::new(
    Env::VirtualHome,
    Task::ActionSequencing,
    |cx, pair, entries| vh_simulated::action_sequencing(cx.data, pair, entries),
);

pub const VH_SUBGOAL_DECOMPOSITION: Simulated = Simulated::new(
    Env::VirtualHome,
    Task::SubgoalDecomposition,
    |cx, pair, entries| vh_simulated::subgoal_decomposition(cx.data, pair, entries),
);

pub const BH_ACTION_SEQUENCING: Simulated = Simulated::new(
    Env::Behavior,
    Task::ActionSequencing,
    |cx, pair, entries| bh_simulated::action_sequencing(cx.data, pair, entries, cx.bh_rules),
);

pub const BH_SUBGOAL_DECOMPOSITION: Simulated = Simulated::new(
    Env::Behavior,
    Task::SubgoalDecomposition,
    |cx, pair, entries| bh_simulated::subgoal_decomposition(cx.data, pair, entries, cx.bh_rules),
);

impl Simulated {
    const fn new(env: Env, task: Task, report: ReportFn) -> Simulated {
        Simulated {
            pair: Pair { env, task },
            report,
        }
    }
}

impl PairScorer for Simulated {
    fn pair(&self) -> Pair {
        self.pair
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        (self.report)(cx, self.pair, entries)
    }

    /// VirtualHome's scoring scenes come from the derived scene cache.
    fn scene_files(
        &self,
        data: &EaiData,
        entries: &[OutputEntry],
    ) -> Result<Vec<String>, ScoreError> {
        match self.pair.env {
            Env::VirtualHome => vh_simulated::scene_files(data, self.pair, entries),
            Env::Behavior => Ok(Vec::new()),
        }
    }

    fn symbolic_behavior(&self) -> bool {
        self.pair.env == Env::Behavior
    }
}
