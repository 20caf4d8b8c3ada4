//! Behaviour of the simulator on a small hand-made kitchen, one official quirk per test.

use super::*;
use crate::data::SceneGraph;
use serde_json::json;

fn kitchen() -> Scene {
    let node = |id: u32, class: &str, cat: &str, props: &[&str], states: &[&str]| json!({"id": id, "class_name": class, "category": cat, "properties": props, "states": states});
    let e = |f: u32, r: &str, t: u32| json!({"from_id": f, "relation_type": r, "to_id": t});
    let g: SceneGraph = serde_json::from_value(json!({
        "nodes": [
            node(1, "kitchen", "Rooms", &[], &[]),
            node(2, "bedroom", "Rooms", &[], &[]),
            node(65, "character", "Characters", &[], &[]),
            node(10, "table", "Furniture", &["SURFACES"], &[]),
            node(11, "cup", "Props", &["GRABBABLE", "RECIPIENT"], &[]),
            node(12, "fridge", "Appliances", &["CAN_OPEN", "CONTAINERS"], &["CLOSED"]),
            node(13, "milk", "Food", &["GRABBABLE", "DRINKABLE"], &[]),
            node(14, "tv", "Electronics", &["HAS_SWITCH", "HAS_PLUG"], &["OFF", "PLUGGED_OUT"]),
            node(15, "chair", "Furniture", &["SITTABLE"], &[]),
        ],
        "edges": [
            e(65, "INSIDE", 2), e(10, "INSIDE", 1), e(11, "INSIDE", 1), e(11, "ON", 10),
            e(12, "INSIDE", 1), e(13, "INSIDE", 12), e(14, "INSIDE", 1), e(15, "INSIDE", 1),
        ],
    }))
    .unwrap();
    Scene::new(&g).unwrap()
}

/// Runs lines like the AS scorer: failures re-labelled, ADDITIONAL_STEP skipped.
fn run(scene: &Scene, lines: &[&str]) -> (VhState, Vec<Option<ErrorCode>>) {
    let mut state = scene.initial_state();
    let mut history = History::new(scene.initial());
    let mut codes = Vec::new();
    for l in lines {
        match execute(scene, &mut state, &parse_script_line(l).unwrap()) {
            Ok(change) => {
                history.push(change);
                codes.push(None);
            }
            Err(f) => codes.push(relabel_temporal_order(scene, &history, f).code),
        }
    }
    (state, codes)
}

#[test]
fn find_far_away_walks_and_gets_close_to_the_surface() {
    let s = kitchen();
    let (st, codes) = run(&s, &["[FIND] <cup> (11)"]);
    assert_eq!(codes, vec![None]);
    assert!(st.has(65, Rel::Inside, 1) && !st.has(65, Rel::Inside, 2));
    assert!(st.has(65, Rel::Close, 11) && st.has(11, Rel::Close, 65));
    assert!(st.has(65, Rel::Close, 10), "close to what the cup is on");
}

#[test]
fn grab_from_a_closed_fridge_is_a_missing_step_that_stays_one() {
    let s = kitchen();
    let (_, codes) = run(&s, &["[WALK] <fridge> (12)", "[GRAB] <milk> (13)"]);
    assert_eq!(codes, vec![None, Some(ErrorCode::MissingStep)]);
}

#[test]
fn putin_a_closed_container_is_an_affordance_error() {
    let s = kitchen();
    let (_, codes) = run(
        &s,
        &[
            "[WALK] <cup> (11)",
            "[GRAB] <cup> (11)",
            "[WALK] <fridge> (12)",
            "[PUTIN] <cup> (11) <fridge> (12)",
        ],
    );
    assert_eq!(
        codes,
        vec![None, None, None, Some(ErrorCode::AffordanceError)]
    );
}

#[test]
fn switching_on_an_unplugged_device_is_an_additional_step() {
    let s = kitchen();
    let (st, codes) = run(&s, &["[WALK] <tv> (14)", "[SWITCHON] <tv> (14)"]);
    assert_eq!(codes, vec![None, Some(ErrorCode::AdditionalStep)]);
    assert!(st.has_state(&s, 14, St::Off));
}

#[test]
fn a_lost_closeness_becomes_wrong_temporal_order() {
    let s = kitchen();
    let (_, codes) = run(
        &s,
        &[
            "[WALK] <cup> (11)",
            "[WALK] <bedroom> (2)",
            "[GRAB] <cup> (11)",
        ],
    );
    assert_eq!(codes[2], Some(ErrorCode::WrongTemporalOrder));
    let (_, codes) = run(&s, &["[GRAB] <cup> (11)"]);
    assert_eq!(codes, vec![Some(ErrorCode::MissingStep)]);
}

#[test]
fn walking_while_sitting_is_wrong_order_and_held_objects_stay_behind_in_the_old_room() {
    let s = kitchen();
    let (st, codes) = run(
        &s,
        &[
            "[WALK] <chair> (15)",
            "[SIT] <chair> (15)",
            "[WALK] <bedroom> (2)",
            "[STANDUP]",
            "[WALK] <cup> (11)",
            "[GRAB] <cup> (11)",
            "[WALK] <bedroom> (2)",
        ],
    );
    assert_eq!(
        codes,
        vec![
            None,
            None,
            Some(ErrorCode::WrongTemporalOrder),
            None,
            None,
            None,
            None
        ]
    );
    assert!(st.has(65, Rel::Inside, 2) && st.has(11, Rel::Inside, 1));
}

#[test]
fn step_changes_are_net() {
    let s = kitchen();
    let mut st = s.initial_state();
    let change = execute(
        &s,
        &mut st,
        &parse_script_line("[WALK] <kitchen> (1)").unwrap(),
    )
    .unwrap();
    assert_eq!(
        change.edges_added,
        vec![EdgeChange {
            from_id: 65,
            relation_type: Rel::Inside,
            to_id: 1
        }]
    );
    assert_eq!(
        change.edges_removed,
        vec![EdgeChange {
            from_id: 65,
            relation_type: Rel::Inside,
            to_id: 2
        }]
    );
}
