//! The one table of the eight pairs' whole-file scorers: [`scorer_for`] is
//! what `task::scorer::Scorer`, the CLI, the TUI and the run layer ask for a
//! pair's scoring and its per-pair decisions. A new pair is its `task`
//! module(s), a [`PairScorer`] implementation here, and its row in [`ALL`].

mod goal;
mod simulated;
mod transition;

use super::pair_scorer::PairScorer;
use crate::data::{Env, Pair};

/// Every pair's scorer, one row per pair.
pub static ALL: [&dyn PairScorer; 8] = [
    &goal::VhGoalInterpretation,
    &simulated::VH_SUBGOAL_DECOMPOSITION,
    &simulated::VH_ACTION_SEQUENCING,
    &transition::TransitionModeling(Env::VirtualHome),
    &goal::BhGoalInterpretation,
    &simulated::BH_SUBGOAL_DECOMPOSITION,
    &simulated::BH_ACTION_SEQUENCING,
    &transition::TransitionModeling(Env::Behavior),
];

/// The scorer of `pair`.
pub fn scorer_for(pair: Pair) -> &'static dyn PairScorer {
    *ALL.iter()
        .find(|s| s.pair() == pair)
        .expect("every pair has a row in task::pairs::ALL")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pair_has_exactly_one_scorer() {
        for pair in Pair::all() {
            let rows = ALL.iter().filter(|s| s.pair() == pair).count();
            assert_eq!(rows, 1, "{pair}: {rows} rows");
        }
        assert_eq!(ALL.len(), Pair::all().count());
    }

    #[test]
    fn only_transition_modeling_uses_the_planner() {
        for pair in Pair::all() {
            assert_eq!(
                scorer_for(pair).uses_planner(),
                pair.task == crate::data::Task::TransitionModeling,
                "{pair}"
            );
        }
    }
}
