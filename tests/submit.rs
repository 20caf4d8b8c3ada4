//! `eaiw submit` through the real binary and the loopback server, on a
//! synthetic evaluation-phase set: the package's own prompts (`eaiw prompts
//! --template official`) of a few dev instances per pair, plus, for
//! VirtualHome, copies relabelled to scenes 2–7 (no ground truth). The
//! leaderboard form names every identifier once (challenge form) with its
//! reply, and the zip holds the 8 files; the package form holds the dev
//! instances and the official `eai-eval --mode evaluate_results` accepts
//! it; `eaiw eval` reads both forms; a `kill -9` midway and a rerun lose
//! nothing and ask for no instance twice; our own templates on prompt-only
//! instances go through `template::recover` and never vanish silently.

use eaiw::data::{Env, InstanceId, Pair, Task};
use eaiw::llm::mock_reply::Behavior;
use eaiw::llm::mock_server::MockServer;
use serde_json::Value;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Duration;

mod cli_common;
mod common;

use cli_common::{Work, entries, kill9, official, on_pair, succeed, vh_goal, wait_for};

/// Dev instances per pair in the synthetic set.
const DEV: usize = 4;

/// What the loopback server answers a transition-modeling prompt of each
/// environment (`(needle, reply)`): one action in the asked form, whose
/// precondition names a predicate of every category of the environment's
/// `predicates_category.json`. The official evaluator needs both: it
/// divides by the predicted actions (a file of echoes, all format errors,
/// raises ZeroDivisionError) and looks every instance's task category up
/// among the predicate categories it counted (a missing one: KeyError).
const TM_REPLIES: [(&str, &str); 2] = [
    (
        "(:domain virtualhome)",
        "{\"output\": \"(:action walk_towards\\n  :parameters (?char - character ?obj - object)\\n  :precondition (and (closed ?obj) (inside ?char ?obj) (facing ?char ?obj) (holds_rh ?char ?obj) (grabbable ?obj) (containers ?obj))\\n  :effect (next_to ?char ?obj)\\n)\"}",
    ),
    (
        "(:domain igibson)",
        "{\"output\": \"(:action navigate_to\\n  :parameters (?objto - object ?agent - agent)\\n  :precondition (and (open ?objto) (nextto ?objto ?agent) (holding ?objto))\\n  :effect (in_reach_of_agent ?objto)\\n)\"}",
    ),
];

/// A loopback server that echoes prompts, and answers [`TM_REPLIES`] to
/// transition modeling's.
fn server() -> MockServer {
    let server = MockServer::start();
    for (needle, reply) in TM_REPLIES {
        server.when_prompt_contains(needle, Behavior::Reply(reply.to_string()));
    }
    server
}

/// The reply the server gives `prompt` of `pair`.
fn reply_to(pair: Pair, prompt: &str) -> String {
    TM_REPLIES
        .iter()
        .find(|(needle, _)| pair.task == Task::TransitionModeling && prompt.contains(needle))
        .map_or_else(|| format!("echo: {prompt}"), |(_, reply)| reply.to_string())
}

/// Writes `eval/<env>_<task>_prompts.json` for all 8 pairs: `DEV` dev
/// instances each, and for VirtualHome one relabelled copy per scene 2–7
/// (its prompt marked, so no two requests are alike). Returns the
/// directory and the number of identifiers.
fn synthetic_set(work: &Work) -> (PathBuf, usize) {
    let dir = work.path().join("eval");
    std::fs::create_dir_all(&dir).unwrap();
    let mut total = 0;
    for pair in Pair::all() {
        let file = dir.join(eaiw::data::prompt_file::file_name(pair));
        work.ok(&on_pair(
            &["prompts"],
            pair,
            &["--template", "official", "--out", file.to_str().unwrap()],
        ));
        let all = entries(&file, "llm_prompt");
        let mut chosen = dev_instances(pair, all.clone());
        if pair.env == Env::VirtualHome {
            // Prompt-only instances as the evaluation phase has them: another
            // scene's identifier, a prompt of the same version. Each takes the
            // prompt of a dev instance not chosen above (so no two prompts are
            // equal) under that instance's file id in scene N.
            let spare: Vec<_> = all
                .iter()
                .filter(|(id, _)| !chosen.iter().any(|(c, _)| c == id))
                .take(6)
                .cloned()
                .collect();
            for (scene, (id, prompt)) in (2..=7).zip(spare) {
                chosen.push((relabelled(pair, &id, scene), prompt));
            }
        }
        total += chosen.len();
        let list: Vec<Value> = chosen
            .iter()
            .map(|(i, p)| serde_json::json!({"identifier": i, "llm_prompt": p}))
            .collect();
        std::fs::write(&file, serde_json::to_string_pretty(&list).unwrap()).unwrap();
    }
    (dir, total)
}

/// The dev identifier `id` moved to `scene` (`scene_1_27_2` → `scene_3_27_2`).
fn relabelled(pair: Pair, id: &str, scene: u32) -> String {
    let InstanceId::VirtualHome { file_id, .. } = InstanceId::parse(pair.env, id) else {
        unreachable!("VirtualHome identifiers")
    };
    format!("scene_{scene}_{file_id}")
}

/// `DEV` of the package's prompts of `pair` (all of BEHAVIOR goal
/// interpretation's): for VirtualHome, instances with
/// node, edge and action goals first (the official action-sequencing
/// evaluator divides by each kind's total).
fn dev_instances(pair: Pair, all: Vec<(String, String)>) -> Vec<(String, String)> {
    if pair == Pair::new(Env::Behavior, Task::GoalInterpretation) {
        // The official BEHAVIOR goal-interpretation evaluator looks up every
        // demo of its dataset in the file (a missing one is a KeyError).
        return all;
    }
    if pair.env != Env::VirtualHome {
        return all.into_iter().take(DEV).collect();
    }
    let data = eaiw::data::EaiData::fetch_and_open().unwrap();
    let set = data.pair(pair).unwrap();
    let full = |id: &str| {
        set.get(id)
            .and_then(|i| i.data.vh_script())
            .is_some_and(|s| {
                !s.goal.nodes.is_empty() && !s.goal.edges.is_empty() && !s.goal.actions.is_empty()
            })
    };
    let (mut first, rest): (Vec<_>, Vec<_>) = all.into_iter().partition(|(id, _)| full(id));
    first.extend(rest);
    first.truncate(DEV);
    first
}

/// A submission config the documented way: a `challenge` batch of one pair,
/// `eaiw export` of its session, and a `[[pair]]` table for each other pair.
fn submission_config(work: &Work, eval: &Path) -> PathBuf {
    let first = Pair::new(Env::Behavior, Task::GoalInterpretation);
    let file = eval.join(eaiw::data::prompt_file::file_name(first));
    work.ok(&[
        "batch",
        "--env",
        "behavior",
        "--task",
        "goal_interpretation",
        "--template",
        "challenge",
        "--prompts",
        file.to_str().unwrap(),
        "--provider",
        "mock",
        "--session",
        "seed",
        "--out",
        "seed-out",
    ]);
    let config = work.path().join("submission.toml");
    work.ok(&["export", "seed", "--out", config.to_str().unwrap()]);
    let mut text = std::fs::read_to_string(&config).unwrap();
    assert!(text.contains("template = \"challenge\""), "{text}");
    assert!(
        text.contains(&format!("prompts = {:?}", file.display().to_string())),
        "{text}"
    );
    // The exported config runs the same instances from the same file.
    work.ok(&[
        "batch",
        "--config",
        config.to_str().unwrap(),
        "--out",
        "seed-again",
    ]);
    let again = entries(
        &work
            .path()
            .join("seed-again/behavior_goal_interpretation_outputs.json"),
        "llm_output",
    );
    let ids: Vec<String> = again.into_iter().map(|(id, _)| id).collect();
    let file_ids: Vec<String> = entries(&file, "llm_prompt")
        .into_iter()
        .map(|(id, _)| id)
        .collect();
    assert_eq!(ids, file_ids);
    for pair in Pair::all().filter(|p| *p != first) {
        text.push_str(&format!(
            "\n[[pair]]\nenv = \"{}\"\ntask = \"{}\"\ntemplate = \"challenge\"\n",
            pair.env.name(),
            pair.task.name()
        ));
    }
    std::fs::write(&config, text).unwrap();
    config
}

fn submit(config: &Path, eval: &Path, out: &str, extra: &[&str]) -> Vec<String> {
    let mut args = vec![
        "submit".to_string(),
        "--config".into(),
        config.to_str().unwrap().into(),
        "--prompts-dir".into(),
        eval.to_str().unwrap().into(),
        "--out".into(),
        out.into(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// For every pair: the leaderboard file names each identifier of the prompt
/// file once, in the challenge form, with the echo of its prompt.
fn assert_leaderboard_form(out: &Path, eval: &Path) {
    for pair in Pair::all() {
        let prompts = entries(
            &eval.join(eaiw::data::prompt_file::file_name(pair)),
            "llm_prompt",
        );
        let written = entries(
            &out.join(format!("{}_outputs.json", pair.file_stem())),
            "llm_output",
        );
        let want: Vec<(String, String)> = prompts
            .iter()
            .map(|(id, p)| {
                (
                    InstanceId::parse(pair.env, id).to_string(),
                    reply_to(pair, p),
                )
            })
            .collect();
        assert_eq!(written, want, "{pair}");
        if pair.env == Env::VirtualHome {
            assert!(
                written.iter().all(|(id, _)| id.starts_with("scene_")),
                "{pair}"
            );
        }
    }
}

#[test]
fn submit_writes_both_forms_the_official_evaluator_and_eval_accept() {
    let server = server();
    let work = Work::new(&server, 4);
    let (eval, total) = synthetic_set(&work);
    let config = submission_config(&work, &eval);

    let stdout = work.ok(&strs(&submit(&config, &eval, "lb", &[])));
    assert!(
        stdout.contains(&format!(
            "virtualhome goal_interpretation: {} of {} answered (scene 1 {DEV}/{DEV}, scene 2 1/1",
            DEV + 6,
            DEV + 6
        )) && stdout.contains("6 without ground truth"),
        "{stdout}"
    );
    assert_eq!(
        server.requests(),
        total,
        "one request per identifier: the seed pair's replies come from the response cache"
    );
    let lb = work.path().join("lb");
    assert_leaderboard_form(&lb, &eval);
    let mut zip =
        zip::ZipArchive::new(std::fs::File::open(lb.join("submission.zip")).unwrap()).unwrap();
    assert_eq!(zip.len(), 8);
    for pair in Pair::all() {
        let name = format!("{}_outputs.json", pair.file_stem());
        let mut text = String::new();
        zip.by_name(&name)
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        assert_eq!(
            text,
            std::fs::read_to_string(lb.join(&name)).unwrap(),
            "{name}"
        );
    }

    work.ok(&strs(&submit(&config, &eval, "pkg", &["--package-form"])));
    assert_eq!(
        server.requests(),
        total,
        "the package form is written from the cache"
    );
    let pkg = work.path().join("pkg");
    assert!(!pkg.join("submission.zip").exists());
    for pair in Pair::all() {
        let written = entries(
            &pkg.join(format!("{}_outputs.json", pair.file_stem())),
            "llm_output",
        );
        let dev = entries(
            &eval.join(eaiw::data::prompt_file::file_name(pair)),
            "llm_prompt",
        );
        let want: Vec<String> = dev
            .iter()
            .filter(|(id, _)| !id.starts_with("scene_") || id.starts_with("scene_1_"))
            .map(|(id, _)| InstanceId::parse(pair.env, id).package_form(pair.task))
            .collect();
        let got: Vec<String> = written.into_iter().map(|(id, _)| id).collect();
        assert_eq!(got, want, "{pair}: the dev instances, package form");
    }

    // `eaiw eval` reads both forms: the same dev instances scored, the
    // relabelled ones skipped.
    for dir in [&lb, &pkg] {
        let file = dir.join("virtualhome_goal_interpretation_outputs.json");
        let v = work.json(&vh_goal(
            &["eval"],
            &["--outputs", file.to_str().unwrap(), "--json"],
        ));
        assert_eq!(v["scored"], DEV, "{}", file.display());
        let skipped = v["skipped"].as_array().unwrap().len();
        assert_eq!(skipped, if dir == &lb { 6 } else { 0 });
    }

    // The official evaluator accepts all 8 package-form files: its own
    // `eai-eval` for VirtualHome goal interpretation, subgoal decomposition
    // and action sequencing; the other five through
    // tools/official-eval/evaluate_results.py, the same official entry point
    // with the stand-ins this machine needs (iGibson's, from ../shared, and
    // the Fast Downward of target/fd for transition modeling).
    let eai = common::require_eai_eval();
    let stand_ins = common::require_shared("parity/behavior/tools");
    let fd = common::require_tm_fd();
    if let (Some(eai), Some(_), Some(_)) = (eai, stand_ins, fd) {
        let harness =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/official-eval/evaluate_results.py");
        for pair in Pair::all() {
            let r = work.path().join(format!("R-{}", pair.file_stem()));
            let d = r.join(pair.env.name()).join(pair.task.name());
            std::fs::create_dir_all(&d).unwrap();
            std::fs::copy(
                pkg.join(format!("{}_outputs.json", pair.file_stem())),
                d.join("mock-model_outputs.json"),
            )
            .unwrap();
            let own = pair.env == Env::VirtualHome && pair.task != Task::TransitionModeling;
            let mut cmd = if own {
                let mut c = std::process::Command::new(&eai);
                c.args(["--mode", "evaluate_results"]);
                c
            } else {
                let mut c = std::process::Command::new(eai.with_file_name("python"));
                c.arg(&harness);
                c
            };
            let out_dir = work.path().join(format!("O-{}", pair.file_stem()));
            let o = cmd
                .args([
                    "--dataset",
                    pair.env.name(),
                    "--eval-type",
                    pair.task.name(),
                ])
                .arg("--llm-response-path")
                .arg(&r)
                .arg("--output-dir")
                .arg(&out_dir)
                .env("PYTHONHASHSEED", "0")
                .env("EAIW_SHARED_DIR", common::shared_root())
                .current_dir(work.path())
                .output()
                .unwrap();
            let log = String::from_utf8_lossy(&o.stderr).into_owned()
                + &String::from_utf8_lossy(&o.stdout);
            assert!(
                o.status.success(),
                "{pair}: the official evaluator refused the file:\n{log}"
            );
            assert!(!log.contains("Traceback"), "{pair}:\n{log}");
            let summaries = files_below(&out_dir)
                .into_iter()
                .filter(|p| p.to_string_lossy().contains("summary"))
                .count();
            assert!(
                summaries > 0,
                "{pair}: no summary written under {}:\n{log}",
                out_dir.display()
            );
        }
    }
}

/// Every file below `dir`.
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(files_below(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Records with a reply in every session of the store.
fn replies(sessions: &Path) -> usize {
    let Ok(dirs) = std::fs::read_dir(sessions) else {
        return 0;
    };
    dirs.flatten()
        .map(|d| cli_common::records_with_reply(&d.path().join("records.jsonl")))
        .sum()
}

#[test]
fn submit_killed_with_sigkill_resumes_losing_nothing_and_asking_nothing_twice() {
    let server = server();
    let work = Work::new(&server, 2);
    let (eval, total) = synthetic_set(&work);
    let config = submission_config(&work, &eval);
    let seeded = server.requests();
    server.set_latency(Duration::from_millis(150));
    let sessions = work.path().join("sessions");
    let base = replies(&sessions);

    let args = submit(&config, &eval, "lb", &["--no-cache"]);
    let mut child = work.spawn(&strs(&args));
    wait_for("the submission's progress", 180, || {
        replies(&sessions) >= base + 12
    });
    kill9(&mut child);
    let done = replies(&sessions) - base;
    assert!(done < total, "killed midway: {done} of {total}");
    assert!(!work.path().join("lb/submission.zip").exists());
    cli_common::settle(&server);

    let before = server.requests();
    let in_flight_lost = before - seeded - done;
    work.ok(&strs(&args));
    assert_eq!(
        server.requests() - before,
        total - done,
        "the rerun asks only for the identifiers without a reply ({in_flight_lost} were in flight at the kill)"
    );
    assert_leaderboard_form(&work.path().join("lb"), &eval);
}

#[test]
fn our_templates_on_prompt_only_instances_go_through_recovery_and_never_vanish() {
    let server = server();
    let work = Work::new(&server, 4);
    let (eval, _) = synthetic_set(&work);
    let file = eval.join("virtualhome_goal_interpretation_prompts.json");
    let url = server.base_url();
    let out_dir = work.path().join("ours-out");
    // From the repository, where the library templates are.
    let out = work
        .cmd(&vh_goal(
            &["batch"],
            &[
                "--template",
                "relevance_rules",
                "--prompts",
                file.to_str().unwrap(),
                "--base-url",
                &url,
                "--model",
                "mock-model",
                "--session",
                "ours",
                "--out",
                out_dir.to_str().unwrap(),
            ],
        ))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let records: Vec<Value> =
        std::fs::read_to_string(work.path().join("sessions/ours/records.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
    assert_eq!(
        records.len(),
        DEV + 6,
        "every instance of the file has a record"
    );
    assert!(out.status.success(), "{stderr}");
    // Each prompt-only instance's request is our template rendered from the
    // variables read back from its prompt: the same request as the one for
    // the dev instance whose prompt it carries, rendered from package data.
    let relabelled: Vec<(String, String)> = records
        .iter()
        .map(|r| r["identifier"].as_str().unwrap().to_string())
        .filter(|id| !id.starts_with("scene_1_"))
        .map(|id| {
            let file_id = id.splitn(3, '_').nth(2).unwrap().to_string();
            (id, file_id)
        })
        .collect();
    assert_eq!(relabelled.len(), 6, "the relabelled instances");
    let ids: Vec<&str> = relabelled.iter().map(|(_, f)| f.as_str()).collect();
    let dev_out = work.path().join("ours-dev-out");
    let ids = ids.join(",");
    succeed(
        work.cmd(&vh_goal(
            &["batch"],
            &[
                "--template",
                "relevance_rules",
                "--ids",
                &ids,
                "--base-url",
                &url,
                "--model",
                "mock-model",
                "--session",
                "ours-dev",
                "--out",
                dev_out.to_str().unwrap(),
            ],
        ))
        .current_dir(env!("CARGO_MANIFEST_DIR")),
    );
    let dev: std::collections::HashMap<String, String> =
        std::fs::read_to_string(work.path().join("sessions/ours-dev/records.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str::<Value>(l).unwrap())
            .map(|r| {
                let id = r["identifier"].as_str().unwrap();
                let file_id = id.splitn(3, '_').nth(2).unwrap_or(id).to_string();
                (file_id, r["reply"]["text"].as_str().unwrap().to_string())
            })
            .collect();
    for (id, file_id) in &relabelled {
        let r = records
            .iter()
            .find(|r| r["identifier"] == id.as_str())
            .unwrap();
        assert_eq!(
            r["reply"]["text"].as_str(),
            dev.get(file_id).map(String::as_str),
            "{id}: the recovered render equals the package-data render of {file_id}"
        );
    }
}

#[test]
fn a_batch_from_another_prompt_file_is_another_session_and_the_same_file_resumes() {
    let server = server();
    let work = Work::new(&server, 4);
    let (eval, _) = synthetic_set(&work);
    let a = eval.join("virtualhome_goal_interpretation_prompts.json");
    // The same identifiers, two prompt-only instances' prompts swapped.
    let mut list: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(&a).unwrap()).unwrap();
    let only: Vec<usize> = (0..list.len())
        .filter(|&i| {
            let id = list[i]["identifier"].as_str().unwrap();
            id.starts_with("scene_") && !id.starts_with("scene_1_")
        })
        .take(2)
        .collect();
    let first = list[only[0]]["llm_prompt"].clone();
    list[only[0]]["llm_prompt"] = list[only[1]]["llm_prompt"].clone();
    list[only[1]]["llm_prompt"] = first;
    let b = work.path().join("other_prompts.json");
    std::fs::write(&b, serde_json::to_string(&list).unwrap()).unwrap();
    let batch = |file: &Path| {
        work.ok(&official(
            "batch",
            "mock",
            &["--prompts", file.to_str().unwrap(), "--out", "out"],
        ));
    };
    let sessions = || {
        let mut names: Vec<String> = std::fs::read_dir(work.path().join("sessions"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("batch-"))
            .collect();
        names.sort();
        names
    };
    batch(&a);
    assert_eq!(sessions().len(), 1, "{:?}", sessions());
    batch(&b);
    assert_eq!(
        sessions().len(),
        2,
        "another prompt file, same identifiers: another session {:?}",
        sessions()
    );
    let requests = server.requests();
    batch(&a);
    assert_eq!(
        sessions().len(),
        2,
        "the first file again resumes its session"
    );
    assert_eq!(server.requests(), requests, "and asks for nothing");
}
