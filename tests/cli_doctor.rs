//! The real `eaiw` binary: `doctor` and `eval --no-planner`.

use serde_json::Value;
use std::process::{Command, Output};

fn eaiw(args: &[&str], env: &[(&str, &str)]) -> Output {
    eaiw::data::EaiData::fetch_and_open().expect("fetch the EAI package");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_eaiw"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("run eaiw")
}

#[test]
fn doctor_json_names_the_wheel_and_the_planner_choice() {
    let o = eaiw(
        &["doctor", "--json"],
        &[("EAIW_FAST_DOWNWARD", "/nonexistent/fast-downward.py")],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let findings = v["findings"].as_array().unwrap();
    let find = |what: &str| {
        findings
            .iter()
            .find(|f| f["what"] == what)
            .unwrap_or_else(|| panic!("no `{what}` in {v}"))
    };
    assert_eq!(find("eai-eval wheel")["found"], true);
    assert_eq!(find("eai-eval wheel")["version"], "1.0.5");
    let over = find("$EAIW_FAST_DOWNWARD (planner)");
    assert_eq!(over["found"], false, "nothing is at the override");
    let used = find("Fast Downward used");
    assert_eq!(used["found"], false);
    assert!(
        used["note"]
            .as_str()
            .unwrap()
            .contains("/nonexistent/fast-downward.py"),
        "{used}"
    );
}

#[test]
fn no_planner_scores_the_logic_forms_without_fast_downward() {
    // Five real replies (one reply leaves categories empty: no summary).
    let peer = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/peer-outputs/v2/virtualhome_transition_modeling_outputs.json"
    );
    let all: Vec<Value> = serde_json::from_slice(
        &std::fs::read(peer).unwrap_or_else(|e| panic!("{peer}: {e} (the shared peer outputs)")),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let outputs = dir.path().join("outputs.json");
    std::fs::write(&outputs, Value::from(all[..5].to_vec()).to_string()).unwrap();
    let path = outputs.to_str().unwrap();
    let args = [
        "eval",
        "--env",
        "virtualhome",
        "--task",
        "transition_modeling",
        "--outputs",
        path,
    ];
    // A planner override that points nowhere: without --no-planner it is an error.
    let bad = [("EAIW_FAST_DOWNWARD", "/nonexistent/fast-downward.py")];
    let o = eaiw(&args, &bad);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/fast-downward.py"));

    let o = eaiw(&[&args[..], &["--no-planner", "--json"]].concat(), &bad);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scored"], 5);
    assert!(v["metrics"]["object_states"]["planner_success_rate"].is_null());
    assert!(
        v["metrics"]["object_states"]["precision"].is_number(),
        "{v}"
    );

    let o = eaiw(&[&args[..], &["--no-planner"]].concat(), &bad);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("planner success rates are missing"), "{text}");
}
