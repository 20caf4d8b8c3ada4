//! Parity of the Rust action-sequencing scorer with the official evaluator:
//! every variant of the corpus in `../shared/parity/virtualhome/action_sequencing/`
//! (summary to 1e-9 on every metric, `error_info.json` per instance), and the
//! peer outputs of `../shared/peer-outputs/v2/` against the official summary
//! committed in `tests/expected/`.

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::vh_action_sequencing::{
    AsInstance, InstanceResult, Metrics, Verdict, score, summarize,
};
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("skipped: ../shared/{rel} absent");
        None
    }
}

/// All 342 prepared instances, keyed by the official identifier (`27_2`).
fn instances() -> HashMap<String, AsInstance> {
    let data = EaiData::fetch_and_open().expect("data");
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
        .expect("pair");
    let mut out = HashMap::new();
    for inst in set.iter() {
        let file_id = inst.data.vh_script().expect("vh").file_id.clone();
        let scene = data.vh_scene(&file_id).expect("scene");
        out.insert(file_id, AsInstance::new(inst, &scene).expect("instance"));
    }
    out
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn score_file(insts: &HashMap<String, AsInstance>, responses: &Value) -> Vec<InstanceResult> {
    responses
        .as_array()
        .expect("list")
        .iter()
        .map(|r| {
            let id = r["identifier"].as_str().expect("identifier");
            score(&insts[id], r["llm_output"].as_str().expect("llm_output"))
        })
        .collect()
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Object(m) => {
            for (k, v) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => out.push((prefix.to_string(), other.as_f64().expect("number"))),
    }
}

fn compare_summary(name: &str, ours: &Metrics, official: &Value) -> Vec<String> {
    let mut want = Vec::new();
    flatten("", official, &mut want);
    let mut diffs = Vec::new();
    let keys: Vec<&str> = ours.values.iter().map(|(k, _)| k.as_str()).collect();
    let want_keys: Vec<&str> = want.iter().map(|(k, _)| k.as_str()).collect();
    if keys != want_keys {
        diffs.push(format!("{name}: keys {keys:?} != official {want_keys:?}"));
    }
    for (k, v) in &want {
        match ours.get(k) {
            Some(o) if (o - v).abs() <= 1e-9 => {}
            o => diffs.push(format!("{name}: {k} = {o:?}, official {v}")),
        }
    }
    diffs
}

/// Compares with `error_info.json`; returns (instances agreeing, compared, diffs).
fn compare_instances(
    name: &str,
    results: &[InstanceResult],
    error_info: &Value,
) -> (usize, usize, Vec<String>) {
    let info = error_info.as_object().expect("object");
    let mut last: HashMap<&str, &InstanceResult> = HashMap::new();
    for r in results {
        last.insert(r.id.as_str(), r);
    }
    let mut diffs = Vec::new();
    let mut agree = 0;
    let mut compared = 0;
    for (id, r) in &last {
        let id_key = results
            .iter()
            .find(|x| x.id == *id)
            .map(|x| x.id.clone())
            .expect("id");
        match info.get(&id_key) {
            None => {
                compared += 1;
                if matches!(r.verdict, Verdict::Excluded | Verdict::GoldCopy) {
                    agree += 1;
                } else {
                    diffs.push(format!(
                        "{name}/{id}: no official entry, ours {:?}",
                        r.verdict
                    ));
                }
            }
            Some(o) => {
                compared += 1;
                let ours = serde_json::json!({
                    "executable": r.executable,
                    "actions": r.actions,
                    "error_type": r.error_type,
                    "error_action": r.error_action,
                });
                if &ours == o {
                    agree += 1;
                } else {
                    diffs.push(format!("{name}/{id}: ours {ours}\n   official {o}"));
                }
            }
        }
    }
    (agree, compared, diffs)
}

fn variant_paths(dir: &Path) -> (PathBuf, PathBuf) {
    let name = dir.file_name().unwrap().to_str().unwrap();
    (
        dir.join(format!(
            "input/virtualhome/action_sequencing/{name}_outputs.json"
        )),
        dir.join(format!(
            "output/virtualhome/evaluate_results/action_sequencing/{name}"
        )),
    )
}

#[test]
fn corpus_variants_match_the_official_evaluator() {
    let Some(root) = shared("parity/virtualhome/action_sequencing") else {
        return;
    };
    let t = std::time::Instant::now();
    let insts = instances();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("corpus")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let mut diffs = Vec::new();
    let (mut matched, mut total) = (0, 0);
    for dir in &dirs {
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let (input, output) = variant_paths(dir);
        let results = score_file(&insts, &read_json(&input));
        let ours = summarize(&results);
        if name.starts_with("crash_") {
            // The official run crashed: each response must be flagged as a crash case.
            for r in &results {
                if r.official_crash.is_none() {
                    diffs.push(format!("{name}/{}: not flagged as an official crash", r.id));
                }
            }
            println!("{name}: official crashed; ours {}", ours.to_official_json());
            continue;
        }
        total += 1;
        let official = read_json(&output.join("summary.json"));
        let d = compare_summary(&name, &ours, &official);
        let (agree, compared, inst_diffs) =
            compare_instances(&name, &results, &read_json(&output.join("error_info.json")));
        println!(
            "{name}: summary {} ; instances {agree}/{compared}",
            if d.is_empty() { "equal" } else { "DIFFERS" }
        );
        if d.is_empty() && inst_diffs.is_empty() {
            matched += 1;
        }
        diffs.extend(d);
        diffs.extend(inst_diffs);
    }
    println!("variants matched: {matched}/{total}");
    assert!(
        diffs.is_empty(),
        "{} differences:\n{}",
        diffs.len(),
        diffs.join("\n")
    );
}

#[test]
fn peer_outputs_match_the_official_summary() {
    let Some(path) = shared("peer-outputs/v2/virtualhome_action_sequencing_outputs.json") else {
        return;
    };
    let insts = instances();
    let responses = read_json(&path);
    // Only scene 1 has ground truth; `scene_1_27_2` is the official `27_2`.
    let results: Vec<InstanceResult> = responses
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|r| {
            let id = r["identifier"].as_str()?.strip_prefix("scene_1_")?;
            Some(score(
                &insts[id],
                r["llm_output"].as_str().expect("llm_output"),
            ))
        })
        .collect();
    assert_eq!(results.len(), 342);
    let expected = read_json(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/expected/vh_action_sequencing_peer_v2_summary.json"),
    );
    let diffs = compare_summary("peer_v2", &summarize(&results), &expected);
    assert!(diffs.is_empty(), "{}", diffs.join("\n"));
}
