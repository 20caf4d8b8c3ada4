//! BEHAVIOR object names: the synset of a BDDL instance name, and the BDDL →
//! iGibson name mapping. iGibson builds that mapping when it loads a scene;
//! the package keeps it only as the object list of each action-sequencing
//! prompt, in BDDL scope order. Shared by the simulator's scene builder, the
//! organizers' prompt variables and the scaffold's drafts.

use super::bddl::Problem;

/// `_`-split synset of a BDDL instance name (`jar.n.01_1` → `jar.n.01`).
pub fn synset_of(bddl: &str) -> String {
    let parts: Vec<&str> = bddl.split('_').collect();
    parts[..parts.len().saturating_sub(1)].join("_")
}

/// The `{'name': ..., 'category': ...}` lines after the prompt's last
/// "interactable objects:" header (the one-shot example has its own list).
pub fn prompt_object_names(prompt: &str) -> Vec<String> {
    let tail = prompt
        .rfind("interactable objects:")
        .map_or("", |i| &prompt[i..]);
    tail.lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("{'name': '")?;
            let end = rest.find('\'')?;
            rest[end..]
                .starts_with("', 'category': '")
                .then(|| rest[..end].to_string())
        })
        .collect()
}

/// The BDDL → iGibson name mapping in BDDL scope order (the agent has no
/// iGibson name): the scope zipped with the prompt's object list. `Err` holds
/// (listed, scope) counts when they differ.
pub fn name_mapping(
    problem: &Problem,
    as_prompt: &str,
) -> Result<Vec<(String, String)>, (usize, usize)> {
    let listed = prompt_object_names(as_prompt);
    let scope: Vec<&str> = problem
        .scope()
        .filter(|o| synset_of(o) != "agent.n.01")
        .collect();
    if listed.len() != scope.len() {
        return Err((listed.len(), scope.len()));
    }
    Ok(scope.iter().map(|s| s.to_string()).zip(listed).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synsets_and_the_last_listed_objects() {
        assert_eq!(synset_of("jar.n.01_1"), "jar.n.01");
        assert_eq!(synset_of("floor"), "");
        let prompt = "interactable objects:\n{'name': 'x_0', 'category': 'x.n.01'}\n\
            ...\ninteractable objects:\n  {'name': 'jar_0', 'category': 'jar.n.01'}\nnot an object\n";
        assert_eq!(prompt_object_names(prompt), ["jar_0"]);
        let problem = Problem::parse(
            "(define (problem p) (:objects jar.n.01_1 - jar.n.01 agent.n.01_1 - agent.n.01))",
        )
        .unwrap();
        assert_eq!(
            name_mapping(&problem, prompt),
            Ok(vec![("jar.n.01_1".to_string(), "jar_0".to_string())])
        );
        assert_eq!(name_mapping(&problem, ""), Err((0, 1)));
    }
}
