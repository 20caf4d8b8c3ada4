//! `eaiw prompts` and `eaiw templates` through the real binary.

mod cli_common;

use cli_common::on;
use eaiw::data::{EaiData, Env, Pair, Task};
use std::process::{Command, Output};

/// `eaiw args` run from the repository (its templates).
fn in_repo(args: &[&str]) -> Command {
    let mut c = cli_common::eaiw(args);
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn eaiw(args: &[&str]) -> Output {
    in_repo(args).output().expect("the binary runs")
}

/// [`in_repo`], which must succeed; its stdout as JSON.
fn json(args: &[&str]) -> serde_json::Value {
    cli_common::succeed_json(&mut in_repo(args))
}

#[test]
fn official_prompts_are_the_package_prompts_in_the_package_shape() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let set = data
        .pair(Pair::new(Env::Behavior, Task::GoalInterpretation))
        .unwrap();
    let first = set.iter().next().unwrap();
    let id = first.id.to_string();
    let v = json(&on(
        &["prompts"],
        "behavior",
        "goal_interpretation",
        &["--template", "official", "--ids", &id],
    ));
    let entries = v.as_array().unwrap();
    assert_eq!(entries.len(), 1);
    let keys: Vec<&String> = entries[0].as_object().unwrap().keys().collect();
    assert_eq!(keys, ["identifier", "llm_prompt"]);
    assert_eq!(entries[0]["identifier"], id.as_str());
    assert_eq!(
        entries[0]["llm_prompt"].as_str().unwrap(),
        first.official_prompt.as_ref().unwrap().user
    );
}

#[test]
fn our_template_renders_into_a_file_and_unknown_templates_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.json");
    cli_common::succeed(&mut in_repo(&on(
        &["prompts"],
        "behavior",
        "transition_modeling",
        &[
            "--template",
            "inversion_gold",
            "--out",
            file.to_str().unwrap(),
        ],
    )));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let entries = v.as_array().unwrap();
    assert_eq!(entries.len(), 100);
    let prompt = entries[0]["llm_prompt"].as_str().unwrap();
    assert!(prompt.contains("(:action "), "{prompt}");
    assert!(!prompt.contains("<action_handler>"), "{prompt}");

    let out = eaiw(&on(
        &["prompts"],
        "behavior",
        "transition_modeling",
        &["--template", "nope"],
    ));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("inversion_gold"), "{err}");
}

#[test]
fn templates_list_shows_official_and_ours_and_check_reports_locations() {
    let out = eaiw(&["templates", "list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let official_rows = text.lines().filter(|l| l.starts_with("official ")).count();
    assert_eq!(official_rows, 8, "{text}");
    assert!(text.contains("predicate_table"), "{text}");

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("behavior/goal_interpretation/bad.md");
    std::fs::create_dir_all(bad.parent().unwrap()).unwrap();
    std::fs::write(&bad, "---\ndescription: x\n---\nTask: {task_nam}\n").unwrap();
    let out = eaiw(&["templates", "check", dir.path().to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    // Errors go to stderr; stdout keeps only the report of what rendered.
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("bad.md:4:8"), "{text}");
    assert!(text.contains("did you mean `task_name`?"), "{text}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("error:"));
}

#[test]
fn official_prompt_file_equals_the_package_file_for_virtualhome_subgoals() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let member = "virtualhome_eval/evaluation/subgoal_decomposition/prompts/helm_prompts.json";
    let package: serde_json::Value = data.package().read_json(member).unwrap();
    let ours = json(&on(
        &["prompts"],
        "virtualhome",
        "subgoal_decomposition",
        &["--template", "official"],
    ));
    assert_eq!(ours, package);
}
