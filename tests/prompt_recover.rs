//! Templates over any instance (`template::recover`), every dev instance of
//! every pair, both prompt versions: the package's prompts (VirtualHome goal
//! interpretation: the organizers' template from the package, filled by us)
//! and the challenge starter kit's files, read from
//! `../shared/starter-kit/llm_prompts/` (never copied into the repository).
//!
//! Per prompt: parse → render the same version is byte-exact; parse → each of
//! our templates equals rendering it from package data, byte-exact or up to
//! Python set order (counted), or says that a variable is unavailable for a
//! prompt-only instance (counted). The counts are printed and asserted.
//! `EAIW_RECOVER_PAIR=virtualhome_action_sequencing` limits the run while debugging
//! (the whole test computes every pair's variables twice: 852 s in a debug
//! build on the shared 2-core machine, most of it VirtualHome).

mod common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::run::vars::variables;
use eaiw::template::official::organizers_template;
use eaiw::template::recover::order::same_up_to_set_order;
use eaiw::template::recover::{self, PACKAGE, RecoverError, Recoverer};
use eaiw::template::{ErrorKind, Library, Prompt, Vars};
use std::collections::HashMap;

/// Measured with eai-eval 1.0.5 and the starter kit's files: per pair,
/// version and template, [byte-exact, equal up to set order, a variable
/// unavailable, differing]. Exceptions:
/// - up to set order: the VirtualHome action-sequencing and subgoal prompts
///   print hash-seeded sets (changed nodes without ids, edges, property lists)
///   whose package order a prompt cannot give; BEHAVIOR transition modeling's
///   action names are a set too;
/// - unavailable: the `pddl_scaffold` templates need the scene graph or BDDL
///   problem, which no prompt holds;
/// - differing: the prompt was generated from other data than the package
///   holds (BEHAVIOR subgoal decomposition: an older BDDL goal in 3 package
///   prompts and 7 starter-kit ones; BEHAVIOR action sequencing: one
///   starter-kit prompt from an older goal; BEHAVIOR transition modeling:
///   other gold plans, 26 package prompts and 3 starter-kit ones). The
///   recovered values are the prompt's; the round trip is byte-exact for all.
const MEASURED: &[(&str, &str, &str, [usize; 4])] = &[
    (
        "virtualhome_goal_interpretation",
        "package",
        "persistent_actions.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_goal_interpretation",
        "package",
        "relevance_rules.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_goal_interpretation",
        "package",
        "relevance_family.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_goal_interpretation",
        "starter kit",
        "persistent_actions.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_goal_interpretation",
        "starter kit",
        "relevance_rules.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_goal_interpretation",
        "starter kit",
        "relevance_family.md",
        [342, 0, 0, 0],
    ),
    (
        "virtualhome_subgoal_decomposition",
        "package",
        "arity_actions.md",
        [265, 73, 0, 0],
    ),
    (
        "virtualhome_subgoal_decomposition",
        "starter kit",
        "arity_actions.md",
        [278, 60, 0, 0],
    ),
    (
        "virtualhome_action_sequencing",
        "package",
        "direct_actions.md",
        [0, 342, 0, 0],
    ),
    (
        "virtualhome_action_sequencing",
        "package",
        "pddl_scaffold.md",
        [0, 0, 342, 0],
    ),
    (
        "virtualhome_action_sequencing",
        "starter kit",
        "direct_actions.md",
        [1, 341, 0, 0],
    ),
    (
        "virtualhome_action_sequencing",
        "starter kit",
        "pddl_scaffold.md",
        [0, 0, 342, 0],
    ),
    (
        "virtualhome_transition_modeling",
        "package",
        "inversion_gold.md",
        [296, 0, 0, 0],
    ),
    (
        "behavior_goal_interpretation",
        "package",
        "predicate_table.md",
        [100, 0, 0, 0],
    ),
    (
        "behavior_goal_interpretation",
        "starter kit",
        "predicate_table.md",
        [100, 0, 0, 0],
    ),
    (
        "behavior_subgoal_decomposition",
        "package",
        "recipes.md",
        [97, 0, 0, 3],
    ),
    (
        "behavior_subgoal_decomposition",
        "starter kit",
        "recipes.md",
        [93, 0, 0, 7],
    ),
    (
        "behavior_action_sequencing",
        "package",
        "direct_actions.md",
        [100, 0, 0, 0],
    ),
    (
        "behavior_action_sequencing",
        "package",
        "pddl_scaffold.md",
        [0, 0, 100, 0],
    ),
    (
        "behavior_action_sequencing",
        "starter kit",
        "direct_actions.md",
        [99, 0, 0, 1],
    ),
    (
        "behavior_action_sequencing",
        "starter kit",
        "pddl_scaffold.md",
        [0, 0, 100, 0],
    ),
    (
        "behavior_transition_modeling",
        "package",
        "inversion_gold.md",
        [22, 52, 0, 26],
    ),
    (
        "behavior_transition_modeling",
        "starter kit",
        "inversion_gold.md",
        [2, 95, 0, 3],
    ),
];

/// Per template: (byte-exact, up to set order, unavailable, differing).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
struct Counts {
    exact: usize,
    up_to_order: usize,
    unavailable: usize,
    differing: usize,
}

/// Our variables of every dev instance of `pair`, and the package's prompts.
fn package_side(data: &EaiData, pair: Pair) -> (HashMap<String, Vars>, Vec<(String, String)>) {
    let organizers = organizers_template(data, pair).unwrap().unwrap();
    let vars = variables(data, pair).unwrap();
    let mut all = HashMap::new();
    let mut corpus = Vec::new();
    for i in data.pair(pair).unwrap().iter() {
        let id = i.id.to_string();
        let v = vars.compute(i).unwrap();
        let prompt = match &i.official_prompt {
            Some(p) => Prompt {
                system: p.system.clone(),
                user: p.user.clone(),
            }
            .joined(),
            None => organizers.render(&id, &v).unwrap(),
        };
        corpus.push((id.clone(), prompt));
        all.insert(id, v);
    }
    (all, corpus)
}

fn starter_kit(pair: Pair) -> Option<Vec<(String, String)>> {
    let file = common::require_shared(&format!(
        "starter-kit/llm_prompts/{}_prompts.json",
        pair.file_stem()
    ))?;
    let entries: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    Some(
        entries
            .iter()
            .map(|e| {
                (
                    e["identifier"].as_str().unwrap().to_string(),
                    e["llm_prompt"].as_str().unwrap().to_string(),
                )
            })
            .collect(),
    )
}

/// Prompts read by each version, and the counts per template.
type Checked = (Vec<(String, usize)>, Vec<(String, Counts)>);

/// Round trips of one version's prompts.
fn check(
    data: &EaiData,
    package: &HashMap<String, Vars>,
    r: &Recoverer,
    lib: &Library,
    corpus: &[(String, String)],
) -> Checked {
    let pair = r.pair();
    let set = data.pair(pair).unwrap();
    let templates: Vec<_> = lib.for_pair(pair).collect();
    let mut by_version: Vec<(String, usize)> = Vec::new();
    let mut counts = vec![Counts::default(); templates.len()];
    for (id, prompt) in corpus {
        let rec = r.recover(id, prompt).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            &r.render(&rec).unwrap(),
            prompt,
            "{pair} {id}: the round trip in version {} is not byte-exact",
            rec.version
        );
        match by_version.iter_mut().find(|(v, _)| *v == rec.version) {
            Some((_, n)) => *n += 1,
            None => by_version.push((rec.version.clone(), 1)),
        }
        let recovered = r.vars(id, &rec).unwrap_or_else(|e| panic!("{e}"));
        let inst = set
            .get(id)
            .unwrap_or_else(|| panic!("{pair} {id}: not a dev instance"));
        let package = &package[&inst.id.to_string()];
        for (t, c) in templates.iter().zip(counts.iter_mut()) {
            let ours = t.render(id, package).unwrap().joined();
            match t.render(id, &recovered) {
                Ok(p) if p.joined() == ours => c.exact += 1,
                Ok(p) if same_up_to_set_order(&p.joined(), &ours) => c.up_to_order += 1,
                Err(e) if matches!(*e.kind, ErrorKind::UnavailableVariable { .. }) => {
                    c.unavailable += 1
                }
                Ok(_) => {
                    println!(
                        "  {} {id}: differs (the prompt's data is not the package's)",
                        t.file
                    );
                    c.differing += 1
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    let per_template = templates
        .iter()
        .map(|t| t.file.rsplit('/').next().unwrap_or(&t.file).to_string())
        .zip(counts)
        .collect();
    (by_version, per_template)
}

#[test]
fn every_dev_prompt_of_both_versions_round_trips() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let lib = Library::scan(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("templates"));
    let only = std::env::var("EAIW_RECOVER_PAIR").ok();
    let mut compared = 0;
    let mut mismatches = Vec::new();
    let mut checked = 0;
    for pair in Pair::all().filter(|p| only.as_ref().is_none_or(|o| *o == p.file_stem())) {
        let mut r = Recoverer::new(&data, pair).unwrap_or_else(|e| panic!("{e}"));
        let (package, corpus) = package_side(&data, pair);
        let mut versions = vec![(PACKAGE.to_string(), corpus)];
        if pair != Pair::new(Env::VirtualHome, Task::TransitionModeling) {
            let Some(kit) = starter_kit(pair) else { return };
            r.learn("starter kit", &kit)
                .unwrap_or_else(|e| panic!("{e}"));
            versions.push(("starter kit".to_string(), kit));
        }
        for f in r.frames() {
            println!(
                "{pair} version {}: learned from {}/{} located prompts",
                f.version, f.agreed, f.located
            );
        }
        for (name, corpus) in &versions {
            let (by_version, per_template) = check(&data, &package, &r, &lib, corpus);
            compared += corpus.len();
            println!(
                "{pair} {name} prompts: {} round trips byte-exact, read as {by_version:?}",
                corpus.len()
            );
            for (t, c) in &per_template {
                println!("  {t}: {c:?}");
                let got = [c.exact, c.up_to_order, c.unavailable, c.differing];
                let want = MEASURED
                    .iter()
                    .find(|m| {
                        (m.0, m.1, m.2) == (pair.file_stem().as_str(), name.as_str(), t.as_str())
                    })
                    .map(|m| m.3);
                if want != Some(got) {
                    mismatches.push(format!(
                        "(\"{}\", \"{name}\", \"{t}\", {got:?}) where the table says {want:?}",
                        pair.file_stem()
                    ));
                }
                checked += 1;
            }
        }
    }
    common::assert_compared(compared, "prompts");
    assert!(
        mismatches.is_empty(),
        "counts changed:\n{}",
        mismatches.join("\n")
    );
    if only.is_none() {
        assert_eq!(
            checked,
            MEASURED.len(),
            "every row of the table was checked"
        );
    }
}

/// A prompt of `pair`'s package version, its identifier, and the recoverer.
fn one_prompt(data: &EaiData, pair: Pair) -> (Recoverer, String, String) {
    let r = Recoverer::new(data, pair).unwrap();
    let (_, corpus) = package_side(data, pair);
    let (id, prompt) = corpus.into_iter().next().unwrap();
    (r, id, prompt)
}

fn unparseable(r: &Recoverer, id: &str, prompt: &str) -> RecoverError {
    let e = r.recover(id, prompt).unwrap_err();
    let text = e.to_string();
    assert!(text.contains(id), "{text}");
    assert!(e.part().is_some(), "{text}");
    e
}

#[test]
fn broken_prompts_name_the_identifier_and_the_part() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    for pair in [
        Pair::new(Env::Behavior, Task::GoalInterpretation),
        Pair::new(Env::VirtualHome, Task::TransitionModeling),
    ] {
        let (r, id, prompt) = one_prompt(&data, pair);
        let rec = r.recover(&id, &prompt).unwrap();
        let names: Vec<&str> = rec.values.iter().map(|(n, _)| n.as_str()).collect();
        let last = format!("`{}`", names.last().unwrap());
        // Truncated: the end of the prompt is gone.
        let cut = &prompt[..prompt.len() / 2];
        let e = unparseable(&r, &id, cut);
        println!("{pair} truncated: {e}");
        // Garbage.
        let e = unparseable(&r, &id, "Hello, how are you?");
        assert_eq!(
            e.part(),
            Some(format!("the fixed text before `{}`", names[0]).as_str()),
            "{e}"
        );
        // A block removed: the first variable's value and the text after it.
        let first = &rec.values[0].1;
        let start = prompt.find(first.as_str()).unwrap();
        let after = prompt[start + first.len()..]
            .find(&rec.values[1].1)
            .unwrap();
        let removed = format!(
            "{}{}",
            &prompt[..start],
            &prompt[start + first.len() + after..]
        );
        let e = unparseable(&r, &id, &removed);
        println!("{pair} block removed: {e}");
        assert_ne!(e.part(), Some(last.as_str()), "{e}");
    }
}

#[test]
fn variables_reads_any_version_the_registry_learned() {
    let pair = Pair::new(Env::Behavior, Task::GoalInterpretation);
    let data = EaiData::fetch_and_open().expect("EAI data");
    let (_, corpus) = package_side(&data, pair);
    let (id, prompt) = &corpus[0];
    let v = recover::variables(pair, id, prompt).unwrap();
    let inst = data.pair(pair).unwrap();
    let inst = inst.get(id).unwrap();
    assert_eq!(v.get("task_name"), Some(inst.task_name.as_str()));
    assert_eq!(v.get("instruction"), Some(inst.instruction.as_str()));
    let Some(kit) = starter_kit(pair) else { return };
    // A prompt of another version is refused until a file of it is learned.
    let odd = Pair::new(Env::Behavior, Task::ActionSequencing);
    let Some(as_kit) = starter_kit(odd) else {
        return;
    };
    let (as_id, as_prompt) = &as_kit[0];
    let e = recover::variables(odd, as_id, as_prompt).unwrap_err();
    assert!(e.to_string().contains(as_id.as_str()), "{e}");
    recover::learn_prompts(odd, "starter kit", &as_kit).unwrap();
    let v = recover::variables(odd, as_id, as_prompt).unwrap();
    assert!(v.get("obj_list").is_some_and(|o| !o.is_empty()));
    assert!(v.unavailable("bddl_goal").is_some());
    let (kit_id, kit_prompt) = &kit[0];
    recover::learn_prompts(pair, "starter kit", &kit).unwrap();
    assert!(recover::variables(pair, kit_id, kit_prompt).is_ok());
}
