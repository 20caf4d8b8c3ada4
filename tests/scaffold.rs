//! The PDDL scaffold on the real dev instances: every draft parses and
//! passes the name checks; Fast Downward plans a few drafts and the
//! VirtualHome plans score in our simulator. The all-problems measurement
//! is `#[ignore]`d (minutes): `cargo test --release --test scaffold -- --ignored --nocapture`.

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::pddl::ast::{Domain, Problem};
use eaiw::pddl::check::{check_domain, check_problem};
use eaiw::pddl::fast_downward::{FastDownward, Search};
use eaiw::scaffold::{Drafter, Filter, Finish, finish};
use eaiw::task::vh_action_sequencing::{AsInstance, score};
use std::path::PathBuf;
use std::time::Duration;

fn fd(cache: bool) -> Option<FastDownward> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/fd/0.5.2/up_fast_downward/downward/fast-downward.py");
    let cache = cache.then(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/planner-cache"));
    p.exists().then(|| FastDownward::new(p, None, cache))
}

#[test]
fn every_draft_parses_and_passes_the_checks() {
    let data = EaiData::fetch_and_open().unwrap();
    for env in [Env::VirtualHome, Env::Behavior] {
        let set = data.pair(Pair::new(env, Task::ActionSequencing)).unwrap();
        let drafter = Drafter::new(&data, env).unwrap();
        let mut problems = Vec::new();
        for inst in set.iter() {
            let d = drafter.draft(inst).unwrap_or_else(|e| panic!("{}: {e}", inst.id));
            let dom = Domain::parse(&d.domain).unwrap();
            let prob = Problem::parse(&d.problem).unwrap_or_else(|e| panic!("{}: {e}\n{}", inst.id, d.problem));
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

#[test]
fn fast_downward_plans_drafts_and_the_virtualhome_plan_scores() {
    let Some(planner) = fd(true) else {
        println!("skipped: target/fd/0.5.2 absent (.ci/run installs up-fast-downward there)");
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let set = data.pair(Pair::new(Env::VirtualHome, Task::ActionSequencing)).unwrap();
    let drafter = Drafter::new(&data, Env::VirtualHome).unwrap();
    let inst = set.find("27_2").unwrap();
    let draft = drafter.draft(inst).unwrap();
    let r = finish(&draft, "{}", Finish::FastDownward(Search::AstarHmax), &[], Some(&planner), Duration::from_secs(60));
    let plan = r.planner.as_ref().unwrap().result.as_ref().expect("a plan");
    assert!(!plan.steps.is_empty());
    assert!(r.validation.as_ref().unwrap().valid(), "{:#?}", r.validation);
    let scene = data.vh_scene("27_2").unwrap();
    let scored = score(&AsInstance::new(inst, &scene).unwrap(), &r.output);
    println!("27_2 plan: {:?}\noutput: {}\nverdict {:?}", plan.steps, r.output, scored.verdict);
    assert!(scored.goals.all_success, "{:#?}", scored);

    let set = data.pair(Pair::new(Env::Behavior, Task::ActionSequencing)).unwrap();
    let drafter = Drafter::new(&data, Env::Behavior).unwrap();
    let inst = set.iter().next().unwrap();
    let draft = drafter.draft(inst).unwrap();
    let r = finish(
        &draft,
        "{}",
        Finish::FastDownward(Search::LamaFirst),
        &Filter::defaults(Env::Behavior),
        Some(&planner),
        Duration::from_secs(60),
    );
    assert!(r.validation.as_ref().unwrap().valid(), "{}: {:#?}", inst.id, r.planner);
    let out: serde_json::Value = serde_json::from_str(&r.output).unwrap();
    let actions = out.as_array().unwrap();
    assert!(!actions.is_empty());
    assert!(actions.iter().all(|a| a["action"].is_string() && a["object"].is_string()));
    assert!(actions.iter().all(|a| a["action"] != "NAVIGATE_TO"));
    assert!(r.filtered[0].removed.iter().all(|s| s.starts_with("NAVIGATE_TO")));
    println!("{}: {}", inst.id, r.output);
}
