//! The four simulated pairs (action sequencing and subgoal decomposition in
//! both environments): thin [`PairScorer`]s over the whole-file reports of
//! `task::vh_simulated` and `task::bh_simulated`.

use crate::data::{EaiData, Env, Pair, Task};
use crate::task::error::ScoreError;
use crate::task::outputs::OutputEntry;
use crate::task::pair_scorer::{Context, PairScorer};
use crate::task::record::Report;
use crate::task::{bh_simulated, vh_simulated};

/// VirtualHome action sequencing, over the VirtualHome simulator.
pub struct VhActionSequencing;

/// VirtualHome subgoal decomposition, over the VirtualHome simulator.
pub struct VhSubgoalDecomposition;

/// BEHAVIOR action sequencing, over eaiw's symbolic simulator.
pub struct BhActionSequencing;

/// BEHAVIOR subgoal decomposition, over eaiw's symbolic simulator.
pub struct BhSubgoalDecomposition;

impl PairScorer for VhActionSequencing {
    fn pair(&self) -> Pair {
        Pair::new(Env::VirtualHome, Task::ActionSequencing)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        vh_simulated::action_sequencing(cx.data, self.pair(), entries)
    }

    fn scene_files(
        &self,
        data: &EaiData,
        entries: &[OutputEntry],
    ) -> Result<Vec<String>, ScoreError> {
        vh_simulated::scene_files(data, self.pair(), entries)
    }
}

impl PairScorer for VhSubgoalDecomposition {
    fn pair(&self) -> Pair {
        Pair::new(Env::VirtualHome, Task::SubgoalDecomposition)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        vh_simulated::subgoal_decomposition(cx.data, self.pair(), entries)
    }

    fn scene_files(
        &self,
        data: &EaiData,
        entries: &[OutputEntry],
    ) -> Result<Vec<String>, ScoreError> {
        vh_simulated::scene_files(data, self.pair(), entries)
    }
}

impl PairScorer for BhActionSequencing {
    fn pair(&self) -> Pair {
        Pair::new(Env::Behavior, Task::ActionSequencing)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        bh_simulated::action_sequencing(cx.data, self.pair(), entries, cx.bh_rules)
    }

    fn symbolic_behavior(&self) -> bool {
        true
    }
}

impl PairScorer for BhSubgoalDecomposition {
    fn pair(&self) -> Pair {
        Pair::new(Env::Behavior, Task::SubgoalDecomposition)
    }

    fn score(&self, cx: &Context<'_>, entries: &[OutputEntry]) -> Result<Report, ScoreError> {
        bh_simulated::subgoal_decomposition(cx.data, self.pair(), entries, cx.bh_rules)
    }

    fn symbolic_behavior(&self) -> bool {
        true
    }
}
