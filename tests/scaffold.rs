//! The PDDL scaffold on the real dev instances: every draft parses and
//! passes the name checks; Fast Downward plans a few drafts and the
//! VirtualHome plans score in our simulator. The all-problems measurement
//! is `#[ignore]`d (minutes): `cargo test --test scaffold -- --ignored --nocapture`
//! (`EAIW_SCAFFOLD_SEARCH=astar-hmax,lama-first` picks the searches,
//! `EAIW_SCAFFOLD_EVERY=N` plans every N-th instance only, `EAIW_SCAFFOLD_LIMIT`
//! is the per-problem limit in seconds, default 30; `EAIW_SCAFFOLD_ENVS=behavior`
//! measures one environment).

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::pddl::ast::{Domain, Problem};
use eaiw::pddl::check::{check_domain, check_problem};
use eaiw::pddl::fast_downward::{FastDownward, Search};
use eaiw::scaffold::{Drafter, Filter, Finish, finish};
use eaiw::sim::behavior::InitRules;
use eaiw::task::bh_action_sequencing::{score as bh_score, summarize as bh_summarize};
use eaiw::task::bh_scene;
use eaiw::task::vh_action_sequencing::{AsInstance, score, summarize};
use std::path::PathBuf;
use std::time::{Duration, Instant};

mod common;
mod data_common;

/// Fast Downward 24.06 (`None`: absent, a skip outside strict mode).
fn fd(cache: bool) -> Option<FastDownward> {
    let p = common::require_fd("0.5.2")?;
    let cache =
        cache.then(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/planner-cache"));
    Some(FastDownward::new(p, None, cache))
}

#[test]
fn every_draft_parses_and_passes_the_checks() {
    let data = EaiData::fetch_and_open().unwrap();
    for env in [Env::VirtualHome, Env::Behavior] {
        let set = data.pair(Pair::new(env, Task::ActionSequencing)).unwrap();
        let drafter = Drafter::new(&data, env).unwrap();
        let mut problems = Vec::new();
        for inst in set.iter() {
            let d = drafter
                .draft(inst)
                .unwrap_or_else(|e| panic!("{}: {e}", inst.id));
            let dom = Domain::parse(&d.domain).unwrap();
            let prob = Problem::parse(&d.problem)
                .unwrap_or_else(|e| panic!("{}: {e}\n{}", inst.id, d.problem));
            let diags: Vec<String> = check_domain(&dom)
                .into_iter()
                .chain(check_problem(&dom, &prob))
                .map(|x| x.to_string())
                .collect();
            assert!(diags.is_empty(), "{} {}: {diags:#?}", env, inst.id);
            problems.push((inst.id.to_string(), d.notes.len()));
        }
        let noted = problems.iter().filter(|(_, n)| *n > 0).count();
        println!("{env}: {} drafts, {noted} with notes", problems.len());
        assert_eq!(problems.len(), set.len());
    }
}

/// The gold program of every instance, written as a plan in the draft's names,
/// goes through the LLM-PDDL path and scores exactly as the gold program
/// itself does in the simulator (the conversion loses nothing); how many gold
/// programs the draft domain accepts measures how close the draft is.
#[test]
fn gold_programs_through_the_llm_pddl_path_score_like_the_gold() {
    let data = EaiData::fetch_and_open().unwrap();
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
        .unwrap();
    let drafter = Drafter::new(&data, Env::VirtualHome).unwrap();
    let (mut via, mut direct, mut spaced, mut valid, mut unconverted) =
        (Vec::new(), Vec::new(), Vec::new(), 0, 0);
    let mut rejected = std::collections::HashMap::new();
    for inst in set.iter() {
        let script = inst.data.vh_script().unwrap();
        let draft = drafter.draft(inst).unwrap();
        let plan = data_common::pddl_plan(&script.program);
        let reply = serde_json::json!({"action_plan": plan}).to_string();
        let r = finish(
            &draft,
            &reply,
            Finish::LlmPddl,
            &[],
            None,
            Duration::from_secs(1),
        );
        valid += r.validation.as_ref().is_some_and(|v| v.valid()) as usize;
        let lost = r.converted.iter().filter(|c| c.eai.is_none()).count();
        unconverted += (lost > 0) as usize;
        let scene = data_common::scene_of(&data, inst);
        let prepared = AsInstance::new(inst, &scene).unwrap();
        // The duplicated first step avoids the official verbatim-copy shortcut
        // (`gt_dup_first` in the parity corpus).
        let dup = |out: &str| {
            let first = out[1..].split("], ").next().unwrap_or("").to_string();
            format!("{{{first}], {}", &out[1..])
        };
        // The gold program as the official corpus writes it (`[]` for no
        // arguments, which the official parser drops) and as the scaffold does (`[ ]`).
        let gold_text = |empty: &str| {
            let steps: Vec<String> = script
                .program
                .iter()
                .map(|s| {
                    let args = data_common::reply_args(s);
                    let args = if args.is_empty() {
                        empty.to_string()
                    } else {
                        format!("[{}]", args.join(", "))
                    };
                    format!("\"{}\": {args}", s.action)
                })
                .collect();
            format!("{{{}}}", steps.join(", "))
        };
        if lost == 0 {
            assert_eq!(r.output, gold_text("[ ]"), "{}", inst.id);
        }
        if let Some(v) = &r.validation
            && let Some(i) = v.failed_at
        {
            let name = v.steps[i]
                .step
                .split_whitespace()
                .next()
                .unwrap_or("")
                .trim_start_matches('(')
                .to_string();
            *rejected.entry(name).or_insert(0usize) += 1;
        }
        via.push((lost, score(&prepared, &dup(&r.output))));
        direct.push(score(&prepared, &dup(&gold_text("[]"))));
        spaced.push(score(&prepared, &dup(&gold_text("[ ]"))));
    }
    let mut rejected: Vec<_> = rejected.into_iter().collect();
    rejected.sort_by_key(|r| std::cmp::Reverse(r.1));
    let via_results: Vec<_> = via.iter().map(|(_, r)| r.clone()).collect();
    let (a, b, c) = (
        summarize(&via_results),
        summarize(&direct),
        summarize(&spaced),
    );
    let sr = |m: &eaiw::task::vh_action_sequencing::Metrics| {
        m.get("goal_evaluation.task_success_rate").unwrap()
    };
    println!(
        "gold programs: {} instances, {valid} valid in the draft domain (first rejected step by action: {:?}), {unconverted} with a step outside the relevant objects; task SR via the scaffold {:.2} %, gold as the official corpus writes it {:.2} %, gold with `[ ]` {:.2} %",
        set.len(),
        &rejected[..rejected.len().min(8)],
        sr(&a),
        sr(&b),
        sr(&c)
    );
    assert_eq!(sr(&b), 86.8852, "the official gt_dup_first task SR");
    let differ: Vec<&str> = via
        .iter()
        .zip(&spaced)
        .filter(|((lost, x), y)| {
            *lost == 0 && (x.goals.all_success != y.goals.all_success || x.verdict != y.verdict)
        })
        .map(|((_, x), _)| x.id.as_str())
        .collect();
    assert!(differ.is_empty(), "{differ:?}");
}

#[test]
fn fast_downward_plans_drafts_and_the_virtualhome_plan_scores() {
    let Some(planner) = fd(true) else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let set = data
        .pair(Pair::new(Env::VirtualHome, Task::ActionSequencing))
        .unwrap();
    let drafter = Drafter::new(&data, Env::VirtualHome).unwrap();
    // The first scored instance with state, relation and action goals.
    let (inst, scene) = set
        .iter()
        .map(|i| (i, data_common::scene_of(&data, i)))
        .find(|(i, sc)| {
            let g = &i.data.vh_script().unwrap().goal;
            !g.nodes.is_empty()
                && g.edges.len() == 1
                && !g.actions.is_empty()
                && AsInstance::new(i, sc).unwrap().gold_test_passed
        })
        .unwrap();
    let draft = drafter.draft(inst).unwrap();
    let r = finish(
        &draft,
        "{}",
        Finish::FastDownward(Search::AstarHmax),
        &[],
        Some(&planner),
        Duration::from_secs(60),
    );
    let plan = r.planner.as_ref().unwrap().result.as_ref().expect("a plan");
    assert!(!plan.steps.is_empty());
    assert!(
        r.validation.as_ref().unwrap().valid(),
        "{:#?}",
        r.validation
    );
    let scored = score(&AsInstance::new(inst, &scene).unwrap(), &r.output);
    println!(
        "{} plan: {:?}\noutput: {}\nverdict {:?}",
        inst.id, plan.steps, r.output, scored.verdict
    );
    assert!(scored.goals.all_success, "{:#?}", scored);

    let set = data
        .pair(Pair::new(Env::Behavior, Task::ActionSequencing))
        .unwrap();
    let drafter = Drafter::new(&data, Env::Behavior).unwrap();
    let inst = set.iter().next().unwrap();
    let r = drafter
        .finish(
            inst,
            "{}",
            Finish::FastDownward(Search::LamaFirst),
            &Filter::defaults(Env::Behavior),
            Some(&planner),
            Duration::from_secs(60),
        )
        .unwrap();
    assert!(
        r.validation.as_ref().unwrap().valid(),
        "{}: {:#?}",
        inst.id,
        r.planner
    );
    let out: serde_json::Value = serde_json::from_str(&r.output).unwrap();
    let actions = out.as_array().unwrap();
    assert!(!actions.is_empty());
    assert!(
        actions
            .iter()
            .all(|a| a["action"].is_string() && a["object"].is_string())
    );
    assert!(actions.iter().all(|a| a["action"] != "NAVIGATE_TO"));
    assert!(
        r.filtered[0]
            .removed
            .iter()
            .all(|s| s.starts_with("NAVIGATE_TO"))
    );
    println!("{}: {}", inst.id, r.output);
    // The converted plan passes the official format checks and runs in the
    // symbolic BEHAVIOR simulator.
    let scene = bh_scene::scene(&data, &inst.id.to_string(), InitRules::default()).unwrap();
    let sim = bh_score(&scene, &inst.id.to_string(), Some(&r.output));
    assert_eq!(sim.format_error(), None, "{sim:#?}");
    println!("simulated: {:?}", sim.error_type);

    // A corrected problem with a typo: Fast Downward's own message comes back typed.
    let bad = serde_json::json!({"corrected_problem": r.corrected_problem.replacen("(ontop ", "(on_top ", 1)}).to_string();
    let r = drafter
        .finish(
            inst,
            &bad,
            Finish::FastDownward(Search::AstarHmax),
            &[],
            Some(&planner),
            Duration::from_secs(60),
        )
        .unwrap();
    match &r.planner.as_ref().unwrap().result {
        Err(e @ eaiw::pddl::fast_downward::FdError::InputError { message, .. }) => {
            assert!(message.contains("on_top"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.contains("predicate `on_top` is not declared")),
        "{:?}",
        r.diagnostics
    );
}

/// Plans every draft of `env` with `search`; prints counts and times and, for
/// VirtualHome, the official metrics of the converted plans in our simulator.
fn measure(data: &EaiData, env: Env, search: Search, timeout: Duration) {
    let planner = FastDownward::new_uncached(&fd(false).expect("target/fd/0.5.2"));
    let set = data.pair(Pair::new(env, Task::ActionSequencing)).unwrap();
    let drafter = Drafter::new(data, env).unwrap();
    // EAIW_SCAFFOLD_EVERY=N plans every N-th instance only (a quicker sample).
    let every: usize = std::env::var("EAIW_SCAFFOLD_EVERY")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let drafts: Vec<_> = set
        .iter()
        .step_by(every.max(1))
        .map(|i| (i, drafter.draft(i).unwrap()))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some((inst, draft)) = drafts.get(i) else {
                        break;
                    };
                    let t = Instant::now();
                    let r = finish(
                        draft,
                        "{}",
                        Finish::FastDownward(search),
                        &Filter::defaults(env),
                        Some(&planner),
                        timeout,
                    );
                    results
                        .lock()
                        .unwrap()
                        .push((i, *inst, r, t.elapsed().as_secs_f64()));
                }
            });
        }
    });
    let wall = start.elapsed().as_secs_f64();
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let (mut solved, mut unsolvable, mut timeout_n, mut other, mut valid) = (0, 0, 0, 0, 0);
    let mut times: Vec<f64> = Vec::new();
    for (_, inst, r, secs) in &results {
        times.push(*secs);
        match &r.planner.as_ref().unwrap().result {
            Ok(_) => {
                solved += 1;
                valid += r.validation.as_ref().is_some_and(|v| v.valid()) as usize;
            }
            Err(eaiw::pddl::fast_downward::FdError::Unsolvable { .. }) => unsolvable += 1,
            Err(eaiw::pddl::fast_downward::FdError::OutOfTime { .. }) => timeout_n += 1,
            Err(e) => {
                other += 1;
                println!("  {}: {e}", inst.id);
            }
        }
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let sum: f64 = times.iter().sum();
    println!(
        "{env} {}: {} problems, solved {solved} (plan valid on the draft {valid}), unsolvable {unsolvable}, timeout {timeout_n} (limit {} s), other {other}; time per problem median {:.2} s, max {:.2} s, total {sum:.0} s (wall {wall:.0} s, 2 workers)",
        search.name(),
        results.len(),
        timeout.as_secs(),
        times[times.len() / 2],
        times.last().unwrap(),
    );
    if env == Env::Behavior {
        let scored: Vec<_> = results
            .iter()
            .map(|(_, inst, r, _)| {
                let scene =
                    bh_scene::scene(data, &inst.id.to_string(), InitRules::default()).unwrap();
                bh_score(&scene, &inst.id.to_string(), Some(&r.output))
            })
            .collect();
        let format_errors = scored.iter().filter(|r| r.format_error().is_some()).count();
        let m = bh_summarize(&scored.iter().collect::<Vec<_>>());
        println!(
            "  BEHAVIOR symbolic simulator (drop_navigation): {} demos, format errors {format_errors}, task SR {}, exec SR {}",
            scored.len(),
            m["goal_evaluation"]["task_success_rate"],
            m["trajectory_evaluation"]["execution_success_rate"],
        );
    }
    if env == Env::VirtualHome {
        for filters in [vec![], vec![Filter::DropPlugin]] {
            let mut scored = Vec::new();
            for (_, inst, r, _) in &results {
                let scene = data_common::scene_of(data, inst);
                let out = if filters.is_empty() {
                    r.output.clone()
                } else {
                    let draft = drafter.draft(inst).unwrap();
                    let reply = serde_json::json!({"action_plan": r.plan}).to_string();
                    finish(&draft, &reply, Finish::LlmPddl, &filters, None, timeout).output
                };
                scored.push(score(&AsInstance::new(inst, &scene).unwrap(), &out));
            }
            let m = summarize(&scored);
            let rate = |key: &str| m.get(key).unwrap_or(f64::NAN);
            println!(
                "  simulator, filters {:?}: {} scored, task SR {:.1} %, exec SR {:.1} %, hallucination {:.1} %, missing step {:.1} %, affordance {:.1} %, wrong order {:.1} %",
                filters.iter().map(|f| f.name()).collect::<Vec<_>>(),
                scored.iter().filter(|r| r.scored()).count(),
                rate("goal_evaluation.task_success_rate"),
                rate("trajectory_evaluation.execution_success_rate"),
                rate("trajectory_evaluation.grammar_error.hallucination"),
                rate("trajectory_evaluation.runtime_error.missing_step"),
                rate("trajectory_evaluation.runtime_error.affordance_error"),
                rate("trajectory_evaluation.runtime_error.wrong_order"),
            );
        }
    }
}

#[test]
#[ignore = "minutes: Fast Downward on every VirtualHome and BEHAVIOR dev draft"]
fn fast_downward_on_every_dev_problem() {
    if fd(false).is_none() {
        return;
    }
    let data = EaiData::fetch_and_open().unwrap();
    let searches: Vec<Search> = std::env::var("EAIW_SCAFFOLD_SEARCH")
        .ok()
        .map(|s| s.split(',').filter_map(Search::parse).collect())
        .unwrap_or_else(|| vec![Search::AstarHmax, Search::LamaFirst]);
    let limit: u64 = std::env::var("EAIW_SCAFFOLD_LIMIT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    let envs: Vec<Env> = std::env::var("EAIW_SCAFFOLD_ENVS")
        .ok()
        .map(|s| s.split(',').filter_map(|e| e.parse().ok()).collect())
        .unwrap_or_else(|| vec![Env::VirtualHome, Env::Behavior]);
    for env in envs {
        for s in &searches {
            measure(&data, env, *s, Duration::from_secs(limit));
        }
    }
}
