//! BEHAVIOR subgoal decomposition against the corpus of the official SD
//! pipeline run on the symbolic shim (`../shared/parity/behavior/subgoal_decomposition`):
//! every variant's summary, and per demo the category, success, goal check
//! and runtime error types.

mod common;
mod parity_common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::against_official;
use eaiw::task::outputs::read_outputs;
use eaiw::task::scorer::Scorer;
use serde_json::json;
use std::path::Path;

fn pair() -> Pair {
    Pair::new(Env::Behavior, Task::SubgoalDecomposition)
}

const VARIANTS: [&str; 8] = [
    "human_derived",
    "missing_subgoal",
    "hallucinated_object",
    "unknown_primitive",
    "wrong_param_length",
    "malformed",
    "empty_response",
    "with_quantifier",
];

#[test]
fn every_variant_matches_the_symbolic_reference_per_demo_and_in_summary() {
    let Some(root) = common::require_shared("parity/behavior/subgoal_decomposition") else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let scorer = Scorer::new(&data, None);
    let mut diffs = Vec::new();
    let mut compared = 0;
    for v in VARIANTS {
        let dir = root.join(v);
        let entries = read_outputs(&dir.join(format!("responses/{v}_outputs.json"))).unwrap();
        let report = scorer.score(pair(), &entries).unwrap();
        // Per demo (category, success, goal check, runtime error types) and
        // the summary, through the comparison `eval --against-official` uses.
        let c = against_official::compare(
            pair(),
            Path::new(&format!("{v}_outputs.json")),
            &dir.join("official_code_symbolic_output"),
            &report,
            false,
        )
        .unwrap();
        assert_eq!(c.instances_compared, 100, "{v}");
        assert_eq!(c.metrics_compared, 13, "{v}");
        compared += c.instances_compared;
        diffs.extend(
            c.disagreements
                .iter()
                .map(|d| format!("{v} {}: official {} ours {}", d.at, d.official, d.eaiw)),
        );
    }
    common::assert_compared(compared, "per-demo records");
    parity_common::assert_no_diffs(&diffs);
}

/// `eaiw eval --json` on real model outputs equals the official SD pipeline on the symbolic shim.
#[test]
fn peer_outputs_scored_end_to_end_by_eaiw_eval() {
    let Some(input) =
        common::require_shared("peer-outputs/v2/behavior_subgoal_decomposition_outputs.json")
    else {
        return;
    };
    let report = parity_common::assert_eval_matches(
        "behavior",
        "subgoal_decomposition",
        &input,
        "bh_subgoal_decomposition_peer_v2_summary.json",
    );
    assert_eq!(report["diagnostics"]["nondeterministic"], json!([]));
}

/// One plan per official behaviour, on package data only.
#[test]
fn plans_hit_each_official_category() {
    use eaiw::sim::behavior::InitRules;
    use eaiw::task::bh_subgoal::{Kind, score};
    use eaiw::task::{bh_scene, bh_simulated};
    let data = EaiData::fetch_and_open().unwrap();
    let vocab = bh_simulated::sd_vocab(&data).unwrap();
    let run = |demo: &str, plan: &str| {
        let scene = bh_scene::scene(&data, demo, InitRules::default()).unwrap();
        score(&scene, &vocab, demo, Some(plan))
    };
    let cars = "waxing_cars_or_other_vehicles_0_Ihlen_0_int_0_2021-10-25_23-03-46";
    let ok = run(
        cars,
        r#"{"output": ["holds_rh(rag.52)", "not dusty(car.50)"]}"#,
    );
    assert_eq!(ok.kind, Kind::Correct);
    assert_eq!(
        ok.actions,
        vec![
            ("RIGHT_GRASP".to_string(), "rag_52".to_string()),
            ("CLEAN".to_string(), "car_50".to_string())
        ]
    );
    // Quantified lines and lines naming the agent are dropped before parsing.
    let q = run(
        cars,
        r#"{"output": ["holds_rh(rag.52)", "forall(x, not open(x))", "not dusty(car.50)", "nextto(agent.0, car.50)"]}"#,
    );
    assert_eq!(q.kind, Kind::Correct);
    let half = run(cars, r#"{"output": ["holds_rh(rag.52)"]}"#);
    assert_eq!(half.kind, Kind::GoalUnreachable);
    assert_eq!(
        half.runtime_report.last().unwrap().error_type,
        ["ErrorType.GOAL_FAILED"]
    );
    for (plan, kind) in [
        ("", Kind::NotParseable),
        (r#"{"output": "holds_rh(rag.52)"}"#, Kind::NotParseable),
        (r#"{"output": ["teleported(car.50)"]}"#, Kind::Hallucination),
        // De Morgan gives an `Or`, which has no `.arg`: AttributeError.
        (
            r#"{"output": ["not (holds_rh(rag.52) and dusty(car.50))"]}"#,
            Kind::NotParseable,
        ),
        // Likewise the primitive of `not not a`; `not not not a` is `not a`.
        (
            r#"{"output": ["holds_rh(rag.52)", "not not dusty(car.50)"]}"#,
            Kind::NotParseable,
        ),
        (
            r#"{"output": ["holds_rh(rag.52)", "not (not (not dusty(car.50)))"]}"#,
            Kind::Correct,
        ),
        (
            r#"{"output": ["holds_rh(unicorn.0)"]}"#,
            Kind::Hallucination,
        ),
    ] {
        assert_eq!(run(cars, plan).kind, kind, "{plan}");
    }
    let arity = run(cars, r#"{"output": ["inside(car.50)"]}"#);
    assert!(arity.hallucination.unwrap().param_length);
    // Both hands full: "not dusty" releases the right hand (the cleaning tool) first.
    let chair = run(
        "cleaning_high_chair_0_Wainscott_0_int_0_2021-06-05_18-03-15",
        r#"{"output": ["open(bottom_cabinet_no_top.80)", "holds_rh(paper_towel.0)", "holds_lh(highchair.0)", "not dusty(highchair.0)"]}"#,
    );
    assert_eq!(chair.kind, Kind::Runtime);
    assert!(!chair.executable);
    assert_eq!(
        chair.actions.last().unwrap(),
        &("RIGHT_RELEASE".to_string(), "paper_towel_0".to_string())
    );
}

#[test]
fn tl_names_replace_the_last_underscore() {
    use eaiw::task::bh_subgoal::tl_name;
    assert_eq!(tl_name("fridge_97"), "fridge.97");
    assert_eq!(tl_name("peach_0_part_1"), "peach_0_part.1");
    assert_eq!(tl_name("room_floor_kitchen_0"), "room_floor_kitchen.0");
    assert_eq!(tl_name("toggled_thing_0"), "toggledon");
}
