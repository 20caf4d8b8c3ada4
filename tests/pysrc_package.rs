//! The Python string-constant extractor against CPython itself, on every
//! prompt constant of the package the workbench reads.

use eaiw::data::EaiData;
use eaiw::template::pysrc::string_constant;
use std::process::Command;

mod cli_common;
mod common;

const CONSTANTS: &[(&str, &str)] = &[
    (
        "virtualhome_eval/evaluation/goal_interpretation/prompts/one_shot.py",
        "prompt",
    ),
    (
        "virtualhome_eval/evaluation/action_sequencing/prompts/one_shot.py",
        "prompt",
    ),
    (
        "virtualhome_eval/evaluation/transition_modeling/prompts/one_shot.py",
        "prompt",
    ),
    (
        "virtualhome_eval/evaluation/subgoal_decomposition/prompts/meta_prompt.py",
        "system_prompt",
    ),
    (
        "virtualhome_eval/evaluation/subgoal_decomposition/prompts/meta_prompt.py",
        "target_task_prompt",
    ),
    (
        "behavior_eval/evaluation/transition_modeling/resources/prompt_templates/prompts.py",
        "prompt1",
    ),
    (
        "behavior_eval/evaluation/transition_modeling/resources/prompt_templates/prompts.py",
        "prompt2",
    ),
    (
        "behavior_eval/evaluation/action_sequencing/resources/prompt_templates/one_shot.py",
        "prompt",
    ),
    (
        "behavior_eval/evaluation/subgoal_decomposition/resources/prompt_template/meta_prompt.py",
        "system_prompt",
    ),
    (
        "behavior_eval/evaluation/subgoal_decomposition/resources/prompt_template/meta_prompt.py",
        "target_task_info",
    ),
];

#[test]
fn extracted_constants_equal_what_python_evaluates() {
    if common::require_python().is_none() {
        return;
    }
    let data = EaiData::fetch_and_open().expect("EAI data");
    let dir = tempfile::tempdir().unwrap();
    for (member, name) in CONSTANTS {
        let source = data.package().read_text(member).unwrap();
        let ours = string_constant(&source, name).unwrap_or_else(|e| panic!("{member}: {e}"));
        let file = dir.path().join("m.py");
        std::fs::write(&file, &source).unwrap();
        let theirs: String = cli_common::succeed_json(
            Command::new("python3")
                .arg("-c")
                .arg(format!(
                    "import json,runpy,sys; sys.stdout.write(json.dumps(runpy.run_path(sys.argv[1])[{name:?}]))"
                ))
                .arg(&file),
        );
        assert_eq!(ours, theirs, "{member}: {name}");
    }
}
