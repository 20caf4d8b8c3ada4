//! `eaiw eval` end to end: the JSON shape of `docs/CLI.md`, skipped
//! identifiers, exit codes.

mod cli_common;

use cli_common::{eaiw, succeed_json, vh_goal};
use serde_json::Value;

#[test]
fn eval_json_has_the_documented_shape_and_skips_other_scenes() {
    eaiw::data::EaiData::fetch_and_open().expect("EAI data");
    let dir = tempfile::tempdir().unwrap();
    let file = dir
        .path()
        .join("virtualhome_goal_interpretation_outputs.json");
    let reply = r#"{"node goals": [{"name": "washing_machine", "state": "ON"}], "edge goals": [], "action goals": []}"#;
    let entries = serde_json::json!([
        {"identifier": "scene_1_27_2", "llm_output": reply},
        {"identifier": "27_2", "llm_output": "not json"},
        {"identifier": "scene_2_27_2", "llm_output": reply},
    ]);
    std::fs::write(&file, entries.to_string()).unwrap();
    let v: Value = succeed_json(eaiw(&vh_goal(&["eval"], &["--json", "--outputs"])).arg(&file));
    assert_eq!(v["env"], "virtualhome");
    assert_eq!(v["task"], "goal_interpretation");
    assert_eq!(v["scored"], 2);
    assert_eq!(v["skipped"], serde_json::json!(["scene_2_27_2"]));
    assert_eq!(v["metrics"]["node_precision"], 100.0);
    let inst = v["instances"].as_array().unwrap();
    assert_eq!(inst.len(), 2);
    assert_eq!(inst[0]["identifier"], "scene_1_27_2");
    assert_eq!(inst[1]["errors"][0], "format_error");
    assert!(inst[0]["success"].is_boolean());
}

#[test]
fn eval_rejects_bad_files_with_exit_2_with_or_without_session() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.json");
    std::fs::write(&file, "[{\"identifier\": 1}").unwrap();
    let run = |extra: &[&str]| {
        eaiw(&["eval", "--env", "behavior", "--task", "goal_interpretation"])
            .arg("--outputs")
            .arg(&file)
            .args(extra)
            .output()
            .unwrap()
    };
    // With --session the bad file is refused the same way, before any session exists.
    let out = run(&["--session", "s"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.json: not JSON"));
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.json: not JSON"));
}
