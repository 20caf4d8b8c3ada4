//! The VirtualHome goal-interpretation name → id map against the official
//! evaluator's own log (`name_to_id=` lines of the `gt` parity run, seed 0).

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::py::repr_str;
use eaiw::task::vh_names::name_to_id;
use std::io::Read;

mod common;

/// The `gt` run's evaluator log; `None` without the corpus (a skip outside strict mode).
fn corpus_log() -> Option<String> {
    let dir = common::require_shared("parity/virtualhome/goal_interpretation/gt/run")?;
    let entry = std::fs::read_dir(&dir)
        .expect("the run directory")
        .flatten()
        .find(|e| e.file_name().to_string_lossy().ends_with(".log.gz"))
        .expect("a .log.gz in the gt run");
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(entry.path()).unwrap())
        .read_to_string(&mut text)
        .expect("the log inflates");
    Some(text)
}

#[test]
fn name_map_matches_the_official_log_for_every_instance() {
    let Some(log) = corpus_log() else {
        return;
    };
    let mut expected = std::collections::HashMap::new();
    let mut current = String::new();
    for line in log.lines() {
        if let Some(i) = line.find("file_id is ") {
            current = line[i + 11..].trim().to_string();
        } else if let Some(i) = line.find("name_to_id=") {
            expected.insert(current.clone(), line[i + 11..].trim().to_string());
        }
    }
    let data = EaiData::fetch_and_open().expect("EAI data");
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::GoalInterpretation))
        .unwrap();
    let mut bad = Vec::new();
    for inst in set.iter() {
        let fid = inst.data.vh_script().unwrap().file_id.clone();
        let scene = data.vh_scene_json(&fid).unwrap();
        let map = name_to_id(&scene).unwrap();
        let repr = format!(
            "{{{}}}",
            map.iter()
                .map(|(k, v)| format!("{}: {v}", repr_str(k)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        if expected.get(&fid) != Some(&repr) {
            bad.push(fid);
        }
    }
    assert_eq!(expected.len(), 342);
    assert!(bad.is_empty(), "{} instances differ: {:?}", bad.len(), bad);
}
