//! The real `eaiw` binary on transition modeling's planner path: verdicts
//! proved by the shortcut equal Fast Downward's own, and a relative
//! `EAIW_DATA` still finds the planner installed under it.

mod common;

use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// A fresh eaiw cache under `dir` holding the verified wheel and the two
/// Fast Downward releases (links), and nothing derived.
fn fresh_cache(dir: &Path, fd: &[(&str, &Path)]) {
    let real = eaiw::data::cache_dir().unwrap();
    std::fs::create_dir_all(dir.join("fd")).unwrap();
    for e in std::fs::read_dir(&real).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".whl") || name.ends_with(".verified") {
            std::os::unix::fs::symlink(e.path(), dir.join(&name)).unwrap();
        }
    }
    for (version, root) in fd {
        std::os::unix::fs::symlink(root, dir.join("fd").join(version)).unwrap();
    }
}

#[test]
fn shortcut_verdicts_equal_fast_downward_verdicts_from_a_relative_cache() {
    let Some((new, old)) = common::require_tm_fd() else {
        return;
    };
    let Some(peer) =
        common::require_shared("peer-outputs/v2/virtualhome_transition_modeling_outputs.json")
    else {
        return;
    };
    eaiw::data::EaiData::fetch_and_open().expect("fetch the EAI package");
    let release_root = |driver: &Path| driver.ancestors().nth(3).unwrap().to_path_buf();
    let fd = [("0.5.2", release_root(&new)), ("0.4.2", release_root(&old))];
    let fd: Vec<(&str, &Path)> = fd.iter().map(|(v, p)| (*v, p.as_path())).collect();
    let all: Vec<Value> = serde_json::from_slice(&std::fs::read(&peer).unwrap()).unwrap();
    let work = tempfile::tempdir().unwrap();
    let outputs = work.path().join("outputs.json");
    std::fs::write(&outputs, Value::from(all[..12].to_vec()).to_string()).unwrap();
    let eval = |cache: &str, extra: &[&str]| -> Value {
        let o = Command::new(env!("CARGO_BIN_EXE_eaiw"))
            .current_dir(work.path())
            .env("EAIW_DATA", cache)
            .env_remove("EAIW_FAST_DOWNWARD")
            .env_remove("EAIW_FAST_DOWNWARD_FALLBACK")
            .args([
                "eval",
                "--env",
                "virtualhome",
                "--task",
                "transition_modeling",
            ])
            .args(["--outputs", "outputs.json", "--json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let run = |cache: &str, extra: &[&str]| -> Value {
        fresh_cache(&work.path().join(cache), &fd);
        eval(cache, extra)
    };
    let run_again = |cache: &str| eval(cache, &[]);
    let proved = run("with-shortcuts", &[]);
    let planned = run("planner-only", &["--no-shortcuts"]);
    assert_eq!(proved["scored"], 12);
    assert_eq!(proved["metrics"], planned["metrics"]);
    let verdicts = |v: &Value| -> Vec<(Value, Value)> {
        v["instances"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| (i["identifier"].clone(), i["success"].clone()))
            .collect()
    };
    assert_eq!(verdicts(&proved), verdicts(&planned));
    assert!(
        verdicts(&planned).iter().any(|(_, s)| s == true),
        "Fast Downward solved some: it ran from the relative cache"
    );
    // The planner's verdicts and the proofs are kept apart in the cache.
    let kept = |cache: &str, proofs: bool| {
        std::fs::read_dir(work.path().join(cache).join("planner"))
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter(|e| e.file_name().to_string_lossy().starts_with("proof-") == proofs)
                    .count()
            })
            .unwrap_or(0)
    };
    assert!(kept("planner-only", false) > kept("with-shortcuts", false));
    assert_eq!(kept("planner-only", true), 0);
    assert!(kept("with-shortcuts", true) > 0);
    // A second run answers from the cache: the same report.
    assert_eq!(
        run_again("with-shortcuts")["instances"],
        proved["instances"]
    );
}
