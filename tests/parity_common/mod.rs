//! Shared helpers of the parity tests: corpus variants and files, metric
//! comparison, `eaiw eval` reports against expected summaries, and the
//! transition-modeling planner.
#![allow(dead_code)]

use eaiw::pddl::fast_downward::FastDownward;
use serde_json::Value;
use std::path::{Path, PathBuf};

// Corpus paths: `common::require_shared` (`tests/common/mod.rs`).

/// The variants of a corpus: the folders in `dir`, sorted.
pub fn variants(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.is_dir())
        .collect();
    v.sort();
    v
}

/// The single file under `dir` whose name ends with `suffix` (recursively).
pub fn find_file(dir: &Path, suffix: &str) -> Option<PathBuf> {
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).ok()?.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.to_string_lossy().ends_with(suffix) {
                return Some(p);
            }
        }
    }
    None
}

/// Every number of `want` equals `got` at the same path within 1e-9.
pub fn compare(want: &Value, got: &Value, path: &str, diffs: &mut Vec<String>) {
    match (want, got) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in a {
                match b.get(k) {
                    Some(w) => compare(v, w, &format!("{path}.{k}"), diffs),
                    None => diffs.push(format!("{path}.{k} missing")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                diffs.push(format!("{path}.{k} extra"));
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if (x - y).abs() > 1e-9 {
                diffs.push(format!("{path}: official {x} ours {y}"));
            }
        }
        (a, b) if a == b => {}
        (a, b) => diffs.push(format!("{path}: official {a} ours {b}")),
    }
}

/// The numbers of a JSON object as `(dotted.path, value)`, in its order;
/// a leaf that is not a number fails the test.
pub fn flatten(v: &Value) -> Vec<(String, f64)> {
    eaiw::session::compare::leaves(v)
        .into_iter()
        .map(|(path, leaf)| {
            let x = leaf
                .as_f64()
                .unwrap_or_else(|| panic!("{path}: not a number: {leaf}"));
            (path, x)
        })
        .collect()
}

/// Fails listing every difference, if there is any.
pub fn assert_no_diffs(diffs: &[String]) {
    assert!(
        diffs.is_empty(),
        "{} differences:\n{}",
        diffs.len(),
        diffs.join("\n")
    );
}

/// A JSON file, read; a failure names the file.
pub fn read_json(p: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The report of `eaiw eval` on `outputs` (see [`eval_report`]), whose
/// metrics equal the summary `tests/expected/<expected_name>`.
pub fn assert_eval_matches(env: &str, task: &str, outputs: &Path, expected_name: &str) -> Value {
    let report = eval_report(env, task, outputs);
    let mut diffs = Vec::new();
    compare(
        &expected(expected_name),
        &report["metrics"],
        "peer",
        &mut diffs,
    );
    assert!(diffs.is_empty(), "{diffs:?}");
    report
}

/// The transition-modeling planner: Fast Downward `new` (0.5.2) with `old`
/// (0.4.2), its verdicts cached under `target/planner-cache`.
pub fn planner(new: PathBuf, old: PathBuf) -> FastDownward {
    let cache = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/planner-cache");
    FastDownward::new(new, Some(old), Some(cache))
}

/// `tests/expected/<name>`, read.
pub fn expected(name: &str) -> Value {
    read_json(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/expected")
            .join(name),
    )
}

/// The report of `eaiw eval --env ENV --task TASK --json --outputs FILE`,
/// run through the binary (which must succeed).
pub fn eval_report(env: &str, task: &str, outputs: &Path) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_eaiw"))
        .args(["eval", "--env", env, "--task", task, "--json", "--outputs"])
        .arg(outputs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}
