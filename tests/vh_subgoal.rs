//! The subgoal-decomposition scorer against the official evaluator on the
//! corpus in `../shared/parity/virtualhome/subgoal_decomposition/`: summary to
//! 1e-9 and, per instance, `success` and the report kind of `error_info.json`.
//! The default suite scores the first `SUBSET` responses of each variant
//! against the per-instance results; the ignored test runs every response
//! and also compares the summaries.

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::vh_subgoal::{SgCategory, SgInstance, SgResult, SgVocab, score, summarize};
use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

mod common;
mod data_common;
mod parity_common;
use common::require_shared as shared;
use parity_common::read_json;

const SUBSET: usize = 12;

fn prepared() -> &'static (SgVocab, HashMap<String, SgInstance>) {
    static P: OnceLock<(SgVocab, HashMap<String, SgInstance>)> = OnceLock::new();
    P.get_or_init(|| {
        let data = EaiData::fetch_and_open().expect("data");
        let vocab = SgVocab::load(&data).expect("vocabulary");
        let set = data
            .pair(Pair::new(Env::VirtualHome, Task::SubgoalDecomposition))
            .expect("pair");
        let mut by_id = HashMap::new();
        for inst in set.iter() {
            let scene = data_common::scene_of(&data, inst);
            let sg = SgInstance::new(inst, &scene).expect("instance");
            by_id.insert(sg.id.clone(), sg);
        }
        (vocab, by_id)
    })
}

fn category_name(c: SgCategory) -> &'static str {
    match c {
        SgCategory::NotParseable => "NotParseable",
        SgCategory::Hallucination => "Hallucination",
        SgCategory::Runtime => "Runtime",
        SgCategory::GoalUnreachable => "GoalUnreachable",
        SgCategory::Correct => "Correct",
    }
}

/// Scores the first `limit` responses of every variant; returns the
/// differences (`None`: no corpus, a skip outside strict mode).
fn run(limit: Option<usize>) -> Option<Vec<String>> {
    let root = shared("parity/virtualhome/subgoal_decomposition")?;
    let (vocab, insts) = prepared();
    let dirs = parity_common::variants(&root);
    let mut diffs = Vec::new();
    let mut compared = 0;
    for dir in &dirs {
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let input = dir.join(format!(
            "input/virtualhome/subgoal_decomposition/{name}_outputs.json"
        ));
        let out = dir.join(format!(
            "output/virtualhome/evaluate_results/subgoal_decomposition/{name}"
        ));
        let responses = read_json(&input);
        let list = responses.as_array().expect("list");
        let take = limit.unwrap_or(list.len()).min(list.len());
        let results: Vec<SgResult> = list[..take]
            .iter()
            .map(|r| {
                let id = r["identifier"].as_str().expect("identifier");
                score(
                    &insts[id],
                    vocab,
                    r["llm_output"].as_str().expect("llm_output"),
                )
            })
            .collect();
        let info = read_json(&out.join("error_info.json"));
        let mut agree = 0;
        compared += results.len();
        for r in &results {
            let o = &info[&r.id];
            let kind = o["info"]
                .as_str()
                .unwrap_or("")
                .trim_start_matches("('")
                .split('\'')
                .next()
                .unwrap_or("");
            let ours = category_name(r.category);
            if o["success"].as_bool() == Some(r.category == SgCategory::Correct) && kind == ours {
                agree += 1;
            } else {
                diffs.push(format!(
                    "{name}/{}: ours {ours} ({}), official {kind}",
                    r.id, r.message
                ));
            }
        }
        let mut line = format!("{name}: instances {agree}/{}", results.len());
        if take == list.len() {
            let want = parity_common::flatten(&read_json(&out.join("summary.json")));
            let ours = summarize(&results);
            let keys: Vec<&String> = ours.iter().map(|(k, _)| k).collect();
            let want_keys: Vec<&String> = want.iter().map(|(k, _)| k).collect();
            if keys != want_keys {
                diffs.push(format!("{name}: keys {keys:?} != {want_keys:?}"));
            }
            let mut same = true;
            for (k, v) in &want {
                let o = ours.iter().find(|(ok, _)| ok == k).map(|(_, v)| *v);
                if o.is_none_or(|o| (o - v).abs() > 1e-9) {
                    same = false;
                    diffs.push(format!("{name}: {k} = {o:?}, official {v}"));
                }
            }
            line.push_str(if same {
                "; summary equal"
            } else {
                "; summary DIFFERS"
            });
        }
        println!("{line}");
    }
    common::assert_compared(compared, "corpus responses");
    Some(diffs)
}

#[test]
fn corpus_subsets_match_per_instance() {
    let Some(diffs) = run(Some(SUBSET)) else {
        return;
    };
    parity_common::assert_no_diffs(&diffs);
}

#[test]
#[ignore = "scores every corpus response, 933 in 11 variants (the SG search is the slow part); run with --ignored"]
fn corpus_full_matches_the_official_evaluator() {
    let Some(diffs) = run(None) else {
        return;
    };
    parity_common::assert_no_diffs(&diffs);
}

fn plan(lines: &[&str]) -> String {
    serde_json::json!({"necessity_to_use_action": "no", "actions_to_include": [], "output": lines})
        .to_string()
}

#[test]
fn single_replies_follow_the_official_quirks() {
    let (vocab, insts) = prepared();
    let i = &insts["scene_1_27_2"];
    let kind = |reply: &str| score(i, vocab, reply).category;
    assert_eq!(kind("no json here"), SgCategory::NotParseable);
    assert_eq!(
        kind(&plan(&["FLY(character.65)"])),
        SgCategory::Hallucination
    );
    assert_eq!(
        kind(&plan(&["not OPEN(washing_machine.1001)"])),
        SgCategory::NotParseable
    );
    let between = score(
        i,
        vocab,
        &plan(&["BETWEEN(soap.1002, washing_machine.1001, character.65)"]),
    );
    assert!(between.incorrect_param_length && between.category == SgCategory::Hallucination);
    let missing = score(
        i,
        vocab,
        &plan(&["NEXT_TO(character.65, washing_machine.999)"]),
    );
    assert!(missing.object_not_in_scene);
    // Both semantic checks run; each failure adds a line to `error_info`.
    assert_eq!(
        missing.message,
        "Object washing_machine.999 is not in the scene\n"
    );
    let both = score(
        i,
        vocab,
        &plan(&["BETWEEN(soap.1002, washing_machine.999, character.65)"]),
    );
    assert!(both.incorrect_param_length && both.object_not_in_scene);
    assert_eq!(
        both.message,
        "Primitive BETWEEN(soap.1002, washing_machine.999, character.65) has incorrect number of parameters\n\
         Object washing_machine.999 is not in the scene\n"
    );
    // A line is kept when Python's `\w+\(.*?\)` finds a call in it: its `\w`
    // takes letters and numbers, not marks or connector punctuation.
    for (odd, kept) in [
        ("\u{24b6}(x.1)", false),
        ("ON\u{301}(x.1)", false),
        ("ON\u{203f}(x.1)", false),
        ("\u{bd}(x.1)", true),
    ] {
        let mut want = vec!["SLEEP()".to_string()];
        if kept {
            want.insert(0, odd.to_string());
        }
        assert_eq!(
            score(i, vocab, &plan(&[odd, "SLEEP"])).subgoals,
            want,
            "{odd}"
        );
    }
    // The object named is the first outside the scene in the iteration
    // order of the official `set` of arguments, not in plan order.
    let order = score(
        i,
        vocab,
        &plan(&[
            "NEXT_TO(and.65, washing_machine.1001)",
            "ON(washing_machine.99999)",
        ]),
    );
    assert_eq!(
        order.message,
        "Object washing_machine.99999 is not in the scene\n"
    );
    let good = plan(&[
        "NEXT_TO(character.65, washing_machine.1001)",
        "OPEN(washing_machine.1001)",
        "ONTOP(soap.1002, washing_machine.1001)",
        "ONTOP(clothes_jacket.1003, washing_machine.1001)",
        "CLOSED(washing_machine.1001)",
        "PLUGGED_IN(washing_machine.1001)",
        "ON(washing_machine.1001)",
    ]);
    let r = score(i, vocab, &good);
    assert_eq!(r.category, SgCategory::Correct, "{r:?}");
    assert!(r.actions.iter().any(|a| a.starts_with("[SWITCHON]")));
    assert_eq!(r.steps.len(), r.actions.len());
    assert!(r.steps.iter().all(|s| s.ok) && r.steps.iter().any(|s| !s.change.nodes.is_empty()));
    // Its goal formula uses POUR, which the vocabulary lacks: never scorable.
    assert_eq!(
        score(&insts["scene_1_183_2"], vocab, &plan(&["SLEEP"])).category,
        SgCategory::NotParseable
    );
    for odd in [
        "",
        "{",
        r#"{"output": [1, 2]}"#,
        r#"{"output": ["ON(\u00e9t\u00e9.1) and"]}"#,
        "{\"output\": [\"ON(a.1\"]}",
    ] {
        assert_eq!(kind(odd), SgCategory::NotParseable, "{odd}");
    }
    let either = score(
        i,
        vocab,
        &plan(&["ON(washing_machine.1001) or OFF(washing_machine.1001)"]),
    );
    assert!(either.nondeterministic);
}

/// The scene-1 peer replies of `../shared/peer-outputs/v2/` against the
/// official summary in `tests/expected/` (see its README for the command).
#[test]
fn peer_outputs_match_the_official_summary() {
    let Some(path) = shared("peer-outputs/v2/virtualhome_subgoal_decomposition_outputs.json")
    else {
        return;
    };
    let (vocab, insts) = prepared();
    let results: Vec<SgResult> = read_json(&path)
        .as_array()
        .expect("list")
        .iter()
        .filter(|r| {
            r["identifier"]
                .as_str()
                .is_some_and(|i| i.starts_with("scene_1_"))
        })
        .map(|r| {
            score(
                &insts[r["identifier"].as_str().unwrap()],
                vocab,
                r["llm_output"].as_str().expect("llm_output"),
            )
        })
        .collect();
    let want = parity_common::flatten(&read_json(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/expected/vh_subgoal_decomposition_peer_v2_summary.json"),
    ));
    let ours = summarize(&results);
    for (k, v) in &want {
        let o = ours.iter().find(|(ok, _)| ok == k).map(|(_, v)| *v);
        assert!(
            o.is_some_and(|o| (o - v).abs() <= 1e-9),
            "{k} = {o:?}, official {v}"
        );
    }
    assert_eq!(ours.len(), want.len());
}
