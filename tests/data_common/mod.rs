//! Shared set-up of the tests that work on EAI instances: the first ids of a
//! pair, an instance's VirtualHome scene, and a VirtualHome program written
//! as a reply or a PDDL plan.
#![allow(dead_code)]

use eaiw::data::{EaiData, Instance, Pair, ProgramStep, VhScene};

/// The ids of the first `n` instances of `pair`.
pub fn first_ids(data: &EaiData, pair: Pair, n: usize) -> Vec<String> {
    data.pair(pair)
        .unwrap()
        .iter()
        .take(n)
        .map(|i| i.id.to_string())
        .collect()
}

/// The VirtualHome scene `inst` starts in.
pub fn scene_of(data: &EaiData, inst: &Instance) -> VhScene {
    data.vh_scene(&inst.data.vh_script().expect("vh").file_id)
        .expect("scene")
}

/// A step's arguments as the official reply format writes them: `"name", id`.
pub fn reply_args(step: &ProgramStep) -> Vec<String> {
    step.args
        .iter()
        .map(|a| format!("\"{}\", {}", a.name, a.id))
        .collect()
}

/// A program as a PDDL plan in the scaffold draft's object names:
/// `(walk dining_room_201)`.
pub fn pddl_plan(program: &[ProgramStep]) -> Vec<String> {
    program
        .iter()
        .map(|s| {
            let args: String = s
                .args
                .iter()
                .map(|a| format!(" {}_{}", a.name, a.id))
                .collect();
            format!("({}{args})", s.action.to_lowercase())
        })
        .collect()
}
