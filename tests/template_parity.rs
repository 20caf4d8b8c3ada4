//! The organizers' templates (read from the fetched package), filled with our
//! variables, against the package's pre-generated prompts for every dev
//! instance. Byte-exact where the organizers' output is deterministic; where
//! their generator iterates hash-seeded Python sets (relevant objects, changed
//! edges, property lists, BEHAVIOR action names) the comparison is also made
//! up to that order: every line with its `[...]` lists sorted, lines as a
//! multiset. The counts are printed; see `templates/README.md` for the list of
//! exceptions and why.
//!
//! The same pass checks that every variable of each pair's catalog is
//! computed, and renders every template of the repository's `templates/`
//! library for every instance of its pair (the variables are the expensive part).

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::run::vars::variables;
use eaiw::template::official::organizers_template;
use eaiw::template::{Library, catalog};

fn normalized(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let mut out = String::new();
            let mut rest = l;
            while let Some(open) = rest.find('[') {
                let Some(close) = rest[open..].find(']').map(|c| open + c) else {
                    break;
                };
                out.push_str(&rest[..=open]);
                let mut items: Vec<&str> = rest[open + 1..close].split(", ").collect();
                items.sort_unstable();
                out.push_str(&items.join(", "));
                out.push(']');
                rest = &rest[close + 1..];
            }
            out.push_str(rest);
            out
        })
        .collect();
    lines.sort();
    lines
}

/// `a` minus `b` as multisets of sorted lines, or `None` when `b` is not inside `a`.
fn minus(a: &[String], b: &[String]) -> Option<Vec<String>> {
    let mut rest = a.to_vec();
    for l in b {
        let i = rest.iter().position(|x| x == l)?;
        rest.remove(i);
    }
    Some(rest)
}

/// Per variable: (byte-exact, equal up to set order, compared).
type PerVariable = Vec<(String, usize, usize, usize)>;

struct Counts {
    per_variable: PerVariable,
    exact: usize,
    up_to_order: usize,
    /// Instances whose variable lines all occur in the package prompt, the
    /// rest of which is the same fixed text for every instance of the pair.
    variables_match: usize,
    total: usize,
    first_diff: Option<(String, String, String)>,
    /// Every instance whose prompt differs beyond set order.
    differing: Vec<String>,
}

fn compare(data: &EaiData, pair: Pair, lib: &Library, rendered: &mut Vec<String>) -> Counts {
    let organizers = organizers_template(data, pair).expect("template compiles");
    let set = data.pair(pair).expect("pair loads");
    let vars = variables(data, pair).expect("shared files load");
    let ours_lib: Vec<_> = lib.for_pair(pair).collect();
    let mut ok = vec![0usize; ours_lib.len()];
    let mut c = Counts {
        exact: 0,
        up_to_order: 0,
        variables_match: 0,
        per_variable: Vec::new(),
        total: 0,
        first_diff: None,
        differing: Vec::new(),
    };
    let mut fixed_texts: Vec<(Vec<String>, usize)> = Vec::new();
    for inst in set.iter() {
        let v = vars.compute(inst).expect("variables compute");
        for spec in catalog(pair) {
            assert!(
                v.get(spec.name).is_some(),
                "{pair} {}: the catalog's `{}` is not computed",
                inst.id,
                spec.name
            );
        }
        for (k, t) in ours_lib.iter().enumerate() {
            t.render(&inst.id.to_string(), &v)
                .unwrap_or_else(|e| panic!("{}: {e}", t.file));
            ok[k] += 1;
        }
        let Some(organizers) = organizers.as_ref() else {
            continue;
        };
        let ours = organizers
            .render(&inst.id.to_string(), &v)
            .expect("renders");
        let Some(official) = &inst.official_prompt else {
            continue;
        };
        c.total += 1;
        // Their values, read out of their prompt, against ours, variable by
        // variable (a byte-exact prompt needs no reading back: every value is exact).
        let values: Vec<(String, String)> = if ours == official.user {
            organizers
                .variables()
                .iter()
                .map(|n| (n.to_string(), v.get(n).unwrap_or_default().to_string()))
                .collect()
        } else {
            organizers
                .extract_after_preamble(&official.user)
                .unwrap_or_default()
        };
        for (name, theirs) in values {
            let ours = v.get(&name).unwrap_or_default();
            let row = match c.per_variable.iter_mut().find(|r| r.0 == name) {
                Some(r) => r,
                None => {
                    c.per_variable.push((name.clone(), 0, 0, 0));
                    c.per_variable.last_mut().expect("just pushed")
                }
            };
            row.3 += 1;
            if ours == theirs {
                row.1 += 1;
            }
            if normalized(ours) == normalized(&theirs) {
                row.2 += 1;
            }
        }
        let var_text: String = organizers
            .variables()
            .iter()
            .filter_map(|n| v.get(n))
            .map(|t| format!("{t}\n"))
            .collect();
        if let Some(rest) = minus(&normalized(&official.user), &normalized(&var_text)) {
            match fixed_texts.iter_mut().find(|(t, _)| *t == rest) {
                Some((_, n)) => *n += 1,
                None => fixed_texts.push((rest, 1)),
            }
        }
        if ours == official.user {
            c.exact += 1;
            c.up_to_order += 1;
        } else if normalized(&ours) == normalized(&official.user) {
            c.up_to_order += 1;
        } else {
            c.differing.push(inst.id.to_string());
            if let Ok(dir) = std::env::var("EAIW_PARITY_DUMP") {
                let stem = format!("{dir}/{}_{}", pair.file_stem(), inst.id);
                std::fs::write(format!("{stem}.ours"), &ours).expect("dump");
                std::fs::write(format!("{stem}.theirs"), &official.user).expect("dump");
            }
            let a = normalized(&ours);
            let b = normalized(&official.user);
            let only_ours = a
                .iter()
                .find(|l| !b.contains(l))
                .cloned()
                .unwrap_or_default();
            let only_theirs = b
                .iter()
                .find(|l| !a.contains(l))
                .cloned()
                .unwrap_or_default();
            c.first_diff
                .get_or_insert((inst.id.to_string(), only_ours, only_theirs));
        }
    }
    c.variables_match = fixed_texts.iter().map(|(_, n)| *n).max().unwrap_or(0);
    for (k, t) in ours_lib.iter().enumerate() {
        rendered.push(format!("{}: {}/{}", t.file, ok[k], set.len()));
    }
    c
}

#[test]
fn organizers_templates_filled_with_our_variables_reproduce_the_package_prompts() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let lib = Library::scan(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("templates"));
    assert!(lib.errors.is_empty(), "broken templates: {:?}", lib.errors);
    let mut rendered = Vec::new();
    let mut failures = Vec::new();
    // EAIW_PARITY_PAIR=virtualhome_action_sequencing limits the run while debugging.
    let only = std::env::var("EAIW_PARITY_PAIR").ok();
    for pair in Pair::all().filter(|p| only.as_ref().is_none_or(|o| *o == p.file_stem())) {
        let c = compare(&data, pair, &lib, &mut rendered);
        if c.total == 0 {
            println!("{pair}: nothing to compare (no package prompts)");
            continue;
        }
        println!(
            "{pair}: byte-exact {}/{}, equal up to set order {}/{}, variables equal up to set order {}/{}",
            c.exact, c.total, c.up_to_order, c.total, c.variables_match, c.total
        );
        for (name, exact, up_to_order, n) in &c.per_variable {
            println!("  {name}: byte-exact {exact}/{n}, up to set order {up_to_order}/{n}");
        }
        if !c.differing.is_empty() {
            println!("  differing: {}", c.differing.join(", "));
        }
        if let Some((id, ours, theirs)) = &c.first_diff {
            println!("  first difference at {id}:\n    ours:   {ours}\n    theirs: {theirs}");
        }
        // Measured with eai-eval 1.0.5: three BEHAVIOR subgoal prompts were
        // generated from an older BDDL goal (templates/README.md, exception 5).
        let known_stale = if pair == Pair::new(Env::Behavior, Task::SubgoalDecomposition) {
            3
        } else {
            0
        };
        if c.variables_match.max(c.up_to_order) + known_stale < c.total {
            failures.push(pair.to_string());
        }
        if pair == Pair::new(Env::Behavior, Task::TransitionModeling) {
            // Measured with eai-eval 1.0.5; the rest differ in their data version.
            assert!(
                c.up_to_order >= 74,
                "behavior transition_modeling fell below 74/100"
            );
        }
    }
    // The only pair without pre-generated prompts has nothing to compare here.
    assert!(
        only.is_some()
            || data
                .pair(Pair::new(Env::VirtualHome, Task::GoalInterpretation))
                .unwrap()
                .iter()
                .all(|i| i.official_prompt.is_none())
    );
    for r in &rendered {
        println!("rendered {r}");
    }
    if only.is_none() {
        assert_eq!(
            rendered.len(),
            lib.templates.len(),
            "every template belongs to a pair"
        );
    }
    // Documented exception (templates/README.md): the package's BEHAVIOR
    // transition-modeling prompts were generated from other data versions
    // (problems without `same_obj` facts, other gold plans in 26 demos).
    failures.retain(|p| p != "behavior transition_modeling");
    assert!(
        failures.is_empty(),
        "differences beyond set order: {failures:?}"
    );
}

/// The template layer lists the scaffold's variables but computes them only
/// with the run layer's drafter: alone it marks them unavailable, saying
/// where they come from.
#[test]
fn scaffold_variables_come_from_the_run_layers_drafter() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    for env in [Env::VirtualHome, Env::Behavior] {
        let pair = Pair::new(env, Task::ActionSequencing);
        let set = data.pair(pair).unwrap();
        let inst = set.iter().next().expect("an instance");
        let alone = eaiw::template::Variables::new(&data, pair)
            .unwrap()
            .compute(inst)
            .unwrap();
        let drafted = variables(&data, pair).unwrap().compute(inst).unwrap();
        for name in ["scaffold_domain", "scaffold_problem", "scaffold_notes"] {
            assert_eq!(alone.get(name), None, "{pair} {name}");
            assert!(
                alone
                    .unavailable(name)
                    .is_some_and(|w| w.contains("run::vars")),
                "{pair} {name}"
            );
            assert!(drafted.get(name).is_some(), "{pair} {name}");
        }
        assert!(
            drafted.get("scaffold_problem").unwrap().contains("(define"),
            "{pair}"
        );
    }
}
