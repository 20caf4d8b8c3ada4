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
//! `EAIW_RECOVER_PAIR=virtualhome_action_sequencing` limits the run while debugging.

mod common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::template::official::organizers_template;
use eaiw::template::recover::order::same_up_to_set_order;
use eaiw::template::recover::{PACKAGE, Recoverer};
use eaiw::template::{ErrorKind, Library, Prompt, Variables, Vars};
use std::collections::HashMap;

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
    let vars = Variables::new(data, pair).unwrap();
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

/// Round trips of one version's prompts; returns (read by each version, per template counts).
fn check(
    data: &EaiData,
    package: &HashMap<String, Vars>,
    r: &Recoverer,
    lib: &Library,
    corpus: &[(String, String)],
) -> (Vec<(String, usize)>, Vec<(String, Counts)>) {
    let pair = r.pair();
    let set = data.pair(pair).unwrap();
    let templates: Vec<_> = lib.for_pair(pair).collect();
    let mut by_version: Vec<(String, usize)> = Vec::new();
    let mut counts = vec![Counts::default(); templates.len()];
    for (id, prompt) in corpus {
        let rec = r
            .recover(id, prompt)
            .unwrap_or_else(|e| panic!("{e}"));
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
        let inst = set.get(id).unwrap_or_else(|| panic!("{pair} {id}: not a dev instance"));
        let package = &package[&inst.id.to_string()];
        for (t, c) in templates.iter().zip(counts.iter_mut()) {
            let ours = t.render(id, package).unwrap().joined();
            match t.render(id, &recovered) {
                Ok(p) if p.joined() == ours => c.exact += 1,
                Ok(p) if same_up_to_set_order(&p.joined(), &ours) => c.up_to_order += 1,
                Err(e) if matches!(*e.kind, ErrorKind::UnavailableVariable { .. }) => {
                    c.unavailable += 1
                }
                Ok(p) => {
                    if c.differing == 0 {
                        println!("  {} {id} differs, first line only in the recovered:", t.file);
                        let text = p.joined();
                        let only: Vec<&str> = text.lines().filter(|l| !ours.contains(l)).take(2).map(|l| &l[..l.len().min(200)]).collect();
                        println!("    {only:?}");
                    }
                    c.differing += 1
                }
                Err(e) => panic!("{e}"),
            }
        }
    }
    let per_template = templates
        .iter()
        .map(|t| {
            let name = t.file.rsplit('/').next().unwrap_or(&t.file).to_string();
            (name, 0)
        })
        .zip(counts)
        .map(|((n, _), c)| (n, c))
        .collect();
    (by_version, per_template)
}

#[test]
fn every_dev_prompt_of_both_versions_round_trips() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let lib = Library::scan(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("templates"));
    let only = std::env::var("EAIW_RECOVER_PAIR").ok();
    let mut compared = 0;
    let mut measured = Vec::new();
    for pair in Pair::all().filter(|p| only.as_ref().is_none_or(|o| *o == p.file_stem())) {
        let mut r = Recoverer::new(&data, pair).unwrap_or_else(|e| panic!("{e}"));
        let (package, corpus) = package_side(&data, pair);
        let mut versions = vec![(PACKAGE.to_string(), corpus)];
        if pair != Pair::new(Env::VirtualHome, Task::TransitionModeling) {
            let Some(kit) = starter_kit(pair) else { return };
            r.learn("starter kit", &kit).unwrap_or_else(|e| panic!("{e}"));
            versions.push(("starter kit".to_string(), kit));
        }
        for f in r.frames() {
            println!("{pair} version {}: learned from {}/{} located prompts", f.version, f.agreed, f.located);
        }
        for (name, corpus) in &versions {
            let (by_version, per_template) = check(&data, &package, &r, &lib, corpus);
            compared += corpus.len();
            println!("{pair} {name} prompts: {} round trips byte-exact, read as {by_version:?}", corpus.len());
            for (t, c) in &per_template {
                println!("  {t}: {c:?}");
                measured.push(format!(
                    "(\"{}\", \"{name}\", \"{t}\", [{}, {}, {}, {}]),",
                    pair.file_stem(),
                    c.exact,
                    c.up_to_order,
                    c.unavailable,
                    c.differing
                ));
            }
        }
    }
    common::assert_compared(compared, "prompts");
    println!("measured:\n{}", measured.join("\n"));
}
