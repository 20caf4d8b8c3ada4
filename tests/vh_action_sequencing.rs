//! The action-sequencing scorer against the official evaluator: the gold
//! programs of the package (official numbers of the corpus runs `gt` and
//! `gt_dup_first`, needing no shared files), single behaviours, every variant of the corpus in `../shared/parity/virtualhome/action_sequencing/`
//! (summary to 1e-9 on every metric, `error_info.json` per instance), and the
//! peer outputs of `../shared/peer-outputs/v2/` against the official summary
//! committed in `tests/expected/`.

use eaiw::data::{EaiData, Env, Pair, ProgramStep, Task};
use eaiw::task::vh_action_sequencing::{
    AsInstance, InstanceResult, Metrics, Verdict, score, summarize,
};
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
mod parity_common;
use parity_common::read_json;
mod data_common;
use common::require_shared as shared;

struct Prepared {
    /// Package order.
    order: Vec<String>,
    by_id: HashMap<String, (AsInstance, Vec<ProgramStep>)>,
}

/// All 342 prepared instances with their gold programs, keyed by the official
/// identifier (`27_2`), loaded once for all tests of this file.
fn prepared() -> &'static Prepared {
    static PREPARED: OnceLock<Prepared> = OnceLock::new();
    PREPARED.get_or_init(|| {
        let data = EaiData::fetch_and_open().expect("data");
        let set = data
            .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
            .expect("pair");
        let mut p = Prepared {
            order: Vec::new(),
            by_id: HashMap::new(),
        };
        for inst in set.iter() {
            let script = inst.data.vh_script().expect("vh");
            let scene = data_common::scene_of(&data, inst);
            let prepared = AsInstance::new(inst, &scene).expect("instance");
            p.order.push(script.file_id.clone());
            p.by_id
                .insert(script.file_id.clone(), (prepared, script.program.clone()));
        }
        p
    })
}

fn inst(id: &str) -> &'static AsInstance {
    &prepared().by_id[id].0
}

/// A reply in the official format: `{"WALK": ["dining_room", 201], ...}`.
fn reply(steps: &[ProgramStep]) -> String {
    let pairs: Vec<String> = steps
        .iter()
        .map(|s| {
            format!(
                "\"{}\": [{}]",
                s.action,
                data_common::reply_args(s).join(", ")
            )
        })
        .collect();
    format!("{{{}}}", pairs.join(", "))
}

fn official(values: [f64; 13]) -> Value {
    let [
        sr,
        st,
        rel,
        act,
        tot,
        exec,
        parse,
        hall,
        arg,
        order,
        missing,
        afford,
        add,
    ] = values;
    serde_json::json!({
        "goal_evaluation": {"task_success_rate": sr, "state_goal": st, "relation_goal": rel,
                            "action_goal": act, "total_goal": tot},
        "trajectory_evaluation": {"execution_success_rate": exec,
            "grammar_error": {"parsing": parse, "hallucination": hall, "predicate_argument_number": arg},
            "runtime_error": {"wrong_order": order, "missing_step": missing,
                              "affordance_error": afford, "additional_step": add}}
    })
}

#[test]
fn gold_programs_give_the_official_numbers() {
    let p = prepared();
    let verbatim: Vec<InstanceResult> = p
        .order
        .iter()
        .map(|id| score(inst(id), &reply(&p.by_id[id].1)))
        .collect();
    assert_eq!(
        verbatim
            .iter()
            .filter(|r| r.verdict == Verdict::Excluded)
            .count(),
        37
    );
    // Official summaries of the corpus runs `gt` and `gt_dup_first` (eai-eval 1.0.5).
    let d = compare_summary(
        "gt",
        &summarize(&verbatim),
        &official([
            2.623, 5.036, 7.2222, 0.0, 4.4554, 89.2, 0.0, 8.8525, 0.0, 0.3279, 1.6393, 0.0, 0.0,
        ]),
    );
    assert!(d.is_empty(), "{}", d.join("\n"));
    let doubled: Vec<InstanceResult> = p
        .order
        .iter()
        .map(|id| {
            let prog = &p.by_id[id].1;
            let mut steps = prog[..1].to_vec();
            steps.extend(prog.iter().cloned());
            score(inst(id), &reply(&steps))
        })
        .collect();
    let d = compare_summary(
        "gt_dup_first",
        &summarize(&doubled),
        &official([
            86.8852, 85.2518, 91.1111, 83.7838, 86.6337, 89.2, 0.0, 8.8525, 0.0, 0.3279, 1.6393,
            0.0, 0.0,
        ]),
    );
    assert!(d.is_empty(), "{}", d.join("\n"));
}

#[test]
fn single_replies_follow_the_official_quirks() {
    let i = inst("11_1");
    let gold = &prepared().by_id["11_1"].1;
    for odd in ["", "{", "\u{1F600}"] {
        assert_eq!(score(i, odd).verdict, Verdict::ParsingError, "{odd}");
    }
    // A list of one-key objects is read like an object; a float id is no relevant object.
    let list = score(i, r#"[{"WALK": ["bedroom", 67]}]"#);
    assert_eq!(list.verdict, Verdict::Executable);
    let float = score(i, r#"{"WALK": ["bedroom", 67.0]}"#);
    assert_eq!(float.verdict, Verdict::HallucinationError);
    let nested = score(i, r#"{"actions": [{"WALK": ["bedroom", 67]}]}"#);
    assert_eq!(
        (nested.verdict, nested.parsing_count),
        (Verdict::ParsingError, 2)
    );
    let empty = score(i, r#"{"SLEEP": []}"#);
    assert_eq!(
        (empty.verdict, empty.parsing_count),
        (Verdict::ParsingError, 1)
    );
    let plugin = score(i, r#"{"WALK": ["bedroom", 67], "PLUGIN": ["bedroom", 67]}"#);
    assert_eq!(plugin.verdict, Verdict::HallucinationError);
    let arity = score(i, r#"{"WALK": ["bedroom", 67, "bedroom", 67]}"#);
    assert_eq!(arity.verdict, Verdict::ParameterError);
    let copy = score(i, &reply(gold));
    assert_eq!(
        (copy.verdict, copy.executable, copy.goals.all_success),
        (Verdict::GoldCopy, true, false)
    );
    let lower = score(i, &reply(gold).replace("WALK", "walk"));
    assert!(
        lower
            .official_crash
            .as_deref()
            .unwrap()
            .starts_with("KeyError")
    );
    let short = score(
        i,
        r#"{"WALK": ["bedroom", 67], "LOOKAT_SHORT": ["bedroom", 67]}"#,
    );
    assert_eq!(short.error_type.as_deref(), Some("unseen_object"));
    assert_eq!(short.first_failure, Some(1));
    assert!(
        short
            .official_crash
            .as_deref()
            .unwrap()
            .starts_with("TypeError")
    );
    // The step trace: what each executed step changed, and the goals met at the end.
    let mut steps = gold[..1].to_vec();
    steps.extend(gold.iter().cloned());
    let run = score(i, &reply(&steps));
    assert_eq!(run.verdict, Verdict::Executable);
    assert!(run.goals.all_success && run.steps.iter().all(|s| s.ok));
    assert!(run.steps.iter().any(|s| !s.change.nodes.is_empty()));
}

fn score_file(responses: &Value) -> Vec<InstanceResult> {
    responses
        .as_array()
        .expect("list")
        .iter()
        .map(|r| {
            let id = r["identifier"].as_str().expect("identifier");
            score(inst(id), r["llm_output"].as_str().expect("llm_output"))
        })
        .collect()
}

fn compare_summary(name: &str, ours: &Metrics, official: &Value) -> Vec<String> {
    let want = parity_common::flatten(official);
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
    let dirs = parity_common::variants(&root);
    let mut diffs = Vec::new();
    let (mut matched, mut total) = (0, 0);
    for dir in &dirs {
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let (input, output) = variant_paths(dir);
        let results = score_file(&read_json(&input));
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
    common::assert_compared(total, "scored corpus variants");
    parity_common::assert_no_diffs(&diffs);
}

#[test]
fn peer_outputs_match_the_official_summary() {
    let Some(path) = shared("peer-outputs/v2/virtualhome_action_sequencing_outputs.json") else {
        return;
    };
    let responses = read_json(&path);
    // Only scene 1 has ground truth; `scene_1_27_2` is the official `27_2`.
    let results: Vec<InstanceResult> = responses
        .as_array()
        .expect("list")
        .iter()
        .filter_map(|r| {
            let id = r["identifier"].as_str()?.strip_prefix("scene_1_")?;
            Some(score(
                inst(id),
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

/// Prints our `summary.json` for any response file:
/// `EAIW_VH_AS_OUTPUTS=path/to/x_outputs.json cargo test --test vh_action_sequencing print_summary -- --ignored --nocapture`.
/// Identifiers may be `27_2` or `scene_1_27_2`; other scenes have no ground truth and are skipped.
#[test]
#[ignore = "harness: needs EAIW_VH_AS_OUTPUTS"]
fn print_summary() {
    let Ok(path) = std::env::var("EAIW_VH_AS_OUTPUTS") else {
        println!("skipped: set EAIW_VH_AS_OUTPUTS to a response file");
        return;
    };
    let responses = read_json(Path::new(&path));
    let mut skipped = 0;
    let results: Vec<InstanceResult> = responses
        .as_array()
        .expect("a JSON list of {identifier, llm_output}")
        .iter()
        .filter_map(|r| {
            let id = r["identifier"].as_str().expect("identifier");
            let id = id.strip_prefix("scene_1_").unwrap_or(id);
            match prepared().by_id.get(id) {
                Some((i, _)) => Some(score(i, r["llm_output"].as_str().expect("llm_output"))),
                None => {
                    skipped += 1;
                    None
                }
            }
        })
        .collect();
    let m = summarize(&results);
    println!(
        "{}",
        serde_json::to_string_pretty(&m.to_official_json()).unwrap()
    );
    let crashes = results
        .iter()
        .filter(|r| r.official_crash.is_some())
        .count();
    println!(
        "{} scored, {skipped} skipped (no scene-1 ground truth), {crashes} on which the official evaluator crashes, zero denominators: {:?}",
        results.iter().filter(|r| r.scored()).count(),
        m.zero_denominators
    );
}
