//! Real model outputs (`../shared/peer-outputs/v2`) against the official
//! evaluator's summaries of them, committed as numbers in
//! `tests/expected/peer_outputs_v2.json` with the commands that produced them.

mod common;
mod parity_common;

use common::require_shared;
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::outputs::read_outputs;
use eaiw::task::scorer::Scorer;
use parity_common::compare;

fn check(env: Env, task: Task, planner_fields: bool) {
    let pair = Pair::new(env, task);
    let Some(file) = require_shared(&format!(
        "peer-outputs/v2/{}_outputs.json",
        pair.file_stem()
    )) else {
        return;
    };
    let want = &parity_common::expected("peer_outputs_v2.json")["summaries"][pair.file_stem()];
    if want.is_null() {
        panic!("no official summary recorded for {pair}");
    }
    let data = EaiData::fetch_and_open().unwrap();
    let planner = match planner_fields {
        false => None,
        true => {
            let Some((new, old)) = common::require_tm_fd() else {
                return;
            };
            Some(parity_common::planner(new, old))
        }
    };
    let report = Scorer::new(&data, planner)
        .score(pair, &read_outputs(&file).unwrap())
        .unwrap();
    let mut diffs = Vec::new();
    compare(want, &report.metrics, &pair.to_string(), &mut diffs);
    if !planner_fields {
        diffs.retain(|d| !d.contains("planner_success_rate"));
    }
    assert!(diffs.is_empty(), "{diffs:#?}");
    if env == Env::VirtualHome {
        assert!(report.skipped.iter().all(|s| !s.starts_with("scene_1_")));
    }
}

#[test]
fn virtualhome_goal_interpretation_peer_outputs() {
    check(Env::VirtualHome, Task::GoalInterpretation, false);
}

#[test]
fn behavior_goal_interpretation_peer_outputs() {
    check(Env::Behavior, Task::GoalInterpretation, false);
}

#[test]
fn virtualhome_transition_modeling_peer_outputs_predicates() {
    check(Env::VirtualHome, Task::TransitionModeling, false);
}

/// With the planner (296 Fast Downward calls on a cold cache). Run with `--ignored`.
#[test]
#[ignore]
fn virtualhome_transition_modeling_peer_outputs_with_planner() {
    check(Env::VirtualHome, Task::TransitionModeling, true);
}

#[test]
fn behavior_transition_modeling_peer_outputs_predicates() {
    check(Env::Behavior, Task::TransitionModeling, false);
}

/// With the planner (100 Fast Downward calls, some slow). Run with `--ignored`.
#[test]
#[ignore]
fn behavior_transition_modeling_peer_outputs_with_planner() {
    check(Env::Behavior, Task::TransitionModeling, true);
}
