//! The shape of the code, checked: no module of `src/` imports a module that
//! imports it back (docs/ARCHITECTURE.md, "Layers"), and the layers import
//! only downwards. Imports are read from the source text (`crate::…` and
//! `super::…` paths, `use` lists included); a module and its own ancestors
//! or descendants do not count as a cycle (a parent re-exports its children).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every module of `src/` (`a::b`) with its source text.
fn modules() -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(root).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if matches!(
                    parts.last().map(String::as_str),
                    Some("mod" | "lib" | "main")
                ) {
                    parts.pop();
                }
                out.insert(parts.join("::"), std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    walk(&root, &root, &mut out);
    out
}

/// The longest prefix of `path` (`a::b::Item`) that names a module.
fn resolve(mods: &BTreeMap<String, String>, path: &[&str]) -> Option<String> {
    (1..=path.len())
        .rev()
        .map(|n| path[..n].join("::"))
        .find(|m| mods.contains_key(m))
}

/// The paths a `use` list or path expression names, from the text after
/// `crate::` / `super::` (braces expanded one level at a time).
fn paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let head: String = text
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
        .collect();
    let prefix: Vec<String> = head
        .split("::")
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    let rest = &text[head.len()..];
    if let Some(inner) = rest.strip_prefix('{') {
        let mut depth = 1;
        let mut end = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                end = i;
                break;
            }
        }
        let mut part_start = 0;
        let mut depth = 0;
        let body = &inner[..end];
        let mut items = Vec::new();
        for (i, c) in body.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&body[part_start..i]);
                    part_start = i + 1;
                }
                _ => {}
            }
        }
        items.push(&body[part_start..]);
        for item in items {
            for mut p in paths(item.trim()) {
                let mut full = prefix.clone();
                full.append(&mut p);
                out.push(full);
            }
        }
    } else if !prefix.is_empty() {
        out.push(prefix);
    }
    out
}

/// Module → the modules it imports.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules();
    let mut edges = BTreeMap::new();
    for (name, text) in &mods {
        let code: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let mut deps = BTreeSet::new();
        for (marker, base) in [
            ("crate::", Vec::<String>::new()),
            (
                "super::",
                name.rsplit_once("::")
                    .map(|(p, _)| p.split("::").map(str::to_string).collect())
                    .unwrap_or_default(),
            ),
        ] {
            for (i, _) in code.match_indices(marker) {
                // `a::crate::` / `super::super::`: the path's head is elsewhere.
                if code[..i].ends_with("::") {
                    continue;
                }
                for p in paths(&code[i + marker.len()..]) {
                    let mut full = base.clone();
                    full.extend(p);
                    let refs: Vec<&str> = full.iter().map(String::as_str).collect();
                    if let Some(m) = resolve(&mods, &refs) {
                        deps.insert(m);
                    }
                }
            }
        }
        deps.retain(|d: &String| {
            d != name
                && !d.starts_with(&format!("{name}::"))
                && !name.starts_with(&format!("{d}::"))
        });
        edges.insert(name.clone(), deps);
    }
    edges
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let edges = imports();
    assert!(
        edges.len() > 100,
        "read only {} modules: is src/ there?",
        edges.len()
    );
    let mut cycles = Vec::new();
    for (a, deps) in &edges {
        for b in deps {
            if a < b && edges.get(b).is_some_and(|d| d.contains(a)) {
                cycles.push(format!("{a} <-> {b}"));
            }
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// The layers, bottom first: a module may import modules of its own
/// top-level module and of the layers below, never of its own layer's other
/// modules or of a layer above (docs/ARCHITECTURE.md).
const LAYERS: &[&[&str]] = &[
    &["atomic", "digest", "clock", "par", "py", "sexp"],
    &["data", "llm", "pddl"],
    &["postprocess"],
    &["sim"],
    &["task"],
    &["scaffold"],
    &["template"],
    &["session"],
    &["run"],
    &["sweep"],
    &["tui"],
    &["cli"],
];

#[test]
fn layers_import_only_downwards() {
    let top = |m: &str| m.split("::").next().unwrap().to_string();
    let layer = |t: &str| {
        LAYERS
            .iter()
            .position(|l| l.contains(&t))
            .unwrap_or_else(|| panic!("module `{t}` is in no layer of tests/structure.rs"))
    };
    let mut against = BTreeSet::new();
    for (a, deps) in imports() {
        let ta = top(&a);
        if ta.is_empty() || ta == "main" {
            continue;
        }
        for b in deps {
            let tb = top(&b);
            if tb.is_empty() || tb == ta {
                continue;
            }
            if layer(&tb) >= layer(&ta) {
                against.insert(format!("{ta} -> {tb} ({a} imports {b})"));
            }
        }
    }
    assert!(
        against.is_empty(),
        "imports against the layering:\n{}",
        against.into_iter().collect::<Vec<_>>().join("\n")
    );
}

/// Pairs of top-level modules kept apart although the layering would allow
/// the import: the first knows nothing of the second.
const APART: &[(&str, &str, &str)] = &[
    (
        "template",
        "sim",
        "templates read BDDL and names through `data`, never the simulator",
    ),
    (
        "template::vars",
        "scaffold",
        "the scaffold's drafts reach the variables from the run layer (`run::vars`) through `template::vars::Drafts`",
    ),
];

#[test]
fn modules_kept_apart_do_not_import_each_other() {
    let mut against = BTreeSet::new();
    for (a, deps) in imports() {
        for (from, to, why) in APART {
            let under = |m: &str, top: &str| m == top || m.starts_with(&format!("{top}::"));
            if under(&a, from) {
                for b in deps.iter().filter(|b| under(b, to)) {
                    against.insert(format!("{a} imports {b}: {why}"));
                }
            }
        }
    }
    assert!(
        against.is_empty(),
        "{}",
        against.into_iter().collect::<Vec<_>>().join("\n")
    );
}
