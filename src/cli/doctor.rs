//! `eaiw doctor`: what is installed and found — the data wheel and its
//! verification, the derived caches, Fast Downward (each candidate, the one
//! used and why), the official evaluator's venv, tmux and Python — with
//! versions and paths; `--json` prints the same as one object.

use super::Failure;
use crate::data::{self, Package};
use crate::pddl::fast_downward::{self, FD_ENV, FD_FALLBACK_ENV, Source};
use crate::pddl::install::RELEASES;
use serde::Serialize;
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The environment variable naming the official evaluator's `eai-eval`.
const EAI_EVAL_ENV: &str = "EAIW_EAI_EVAL";
/// Where `.ci/run` builds the official evaluator's venv (relative to the repository).
const EAI_EVAL_VENV: &str = "target/eai-eval/venv/bin/eai-eval";

/// One thing doctor looked for.
#[derive(Debug, Serialize)]
struct Finding {
    what: String,
    found: bool,
    path: Option<PathBuf>,
    version: Option<String>,
    note: String,
}

impl Finding {
    fn new(what: impl Into<String>, path: Option<PathBuf>) -> Self {
        Finding {
            what: what.into(),
            found: false,
            path,
            version: None,
            note: String::new(),
        }
    }
}

pub fn run(json: bool, out: &mut impl Write) -> Result<(), Failure> {
    let dir = data::cache_dir()?;
    let mut found = vec![wheel(&dir)];
    found.extend(derived(&dir));
    found.extend(planner());
    found.push(official_evaluator());
    found.push(tool("tmux", "tmux", &["-V"]));
    let python = fast_downward::python();
    found.push(tool("python3", &python, &["--version"]));
    found.push(tool("pip", &python, &["-m", "pip", "--version"]));
    if json {
        let report = json!({"cache_dir": dir, "findings": found});
        serde_json::to_writer_pretty(&mut *out, &report)?;
        writeln!(out)?;
        return Ok(());
    }
    writeln!(out, "eaiw cache: {}", dir.display())?;
    for f in &found {
        let mark = if f.found { "ok     " } else { "missing" };
        let version = f
            .version
            .as_deref()
            .map(|v| format!(" {v}"))
            .unwrap_or_default();
        let path = f
            .path
            .as_ref()
            .map(|p| format!(" {}", p.display()))
            .unwrap_or_default();
        writeln!(out, "{mark} {}{version}{path}", f.what)?;
        if !f.note.is_empty() {
            writeln!(out, "        {}", f.note)?;
        }
    }
    Ok(())
}

fn wheel(dir: &Path) -> Finding {
    let path = data::wheel_path(dir);
    let mut f = Finding::new("eai-eval wheel", Some(path.clone()));
    f.version = Some(data::EAI_EVAL_VERSION.to_string());
    if !path.exists() {
        f.note = "not fetched: run `eaiw data fetch`".into();
        return f;
    }
    match Package::open_in(dir) {
        Ok(_) => {
            f.found = true;
            f.note = format!("sha256 verified ({})", data::WHEEL_SHA256);
        }
        Err(e) => f.note = e.to_string(),
    }
    f
}

/// Each kind of derived cache under `<cache>/derived/`, and the planner's verdicts.
fn derived(dir: &Path) -> Vec<Finding> {
    let mut kinds: Vec<PathBuf> = std::fs::read_dir(dir.join("derived"))
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default();
    kinds.sort();
    kinds.push(dir.join("planner"));
    kinds
        .into_iter()
        .map(|p| {
            let (files, bytes) = usage(&p);
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            let what = if p.ends_with("planner") {
                "planner verdict cache".to_string()
            } else {
                format!("derived cache {name}")
            };
            let mut f = Finding::new(what, Some(p.clone()));
            f.found = files > 0;
            f.note = format!("{files} files, {:.1} MB", bytes as f64 / 1e6);
            f
        })
        .collect()
}

/// Files and bytes directly in `dir`.
fn usage(dir: &Path) -> (usize, u64) {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .filter_map(|e| e.metadata().ok())
                .filter(|m| m.is_file())
                .fold((0, 0), |(n, b), m| (n + 1, b + m.len()))
        })
        .unwrap_or((0, 0))
}

fn planner() -> Vec<Finding> {
    let mut found = Vec::new();
    for (var, role) in [(FD_ENV, "planner"), (FD_FALLBACK_ENV, "fallback")] {
        if let Some(v) = std::env::var_os(var).filter(|v| !v.is_empty()) {
            let mut f = Finding::new(format!("${var} ({role})"), Some(PathBuf::from(&v)));
            f.found = Path::new(&v).exists();
            f.note = if f.found {
                "set: overrides the cached release".into()
            } else {
                "set, but nothing is there".into()
            };
            found.push(f);
        }
    }
    if let Ok(root) = data::cache_dir() {
        for r in RELEASES {
            let mut f = Finding::new(
                format!("up-fast-downward (Fast Downward {})", r.fast_downward),
                Some(r.installed(&root).unwrap_or_else(|| r.dir(&root))),
            );
            f.found = r.installed(&root).is_some();
            f.version = Some(r.version.to_string());
            f.note = if f.found {
                "installed in the eaiw cache".into()
            } else {
                "not installed: `eaiw data fetch` installs it".into()
            };
            found.push(f);
        }
    }
    let why = |s: Source, var: &str| match s {
        Source::Env => format!("named by ${var}"),
        Source::Cache => format!("the cached pinned release (${var} unset)"),
    };
    match fast_downward::locate(crate::data::cache_dir().ok().as_deref()) {
        Ok(l) => {
            let mut f = Finding::new("Fast Downward used", Some(l.driver.clone()));
            f.found = true;
            f.version = driver_version(&l.driver);
            f.note = why(l.driver_source, FD_ENV);
            found.push(f);
            let mut f = Finding::new("Fast Downward fallback used", None);
            if let Some((p, s)) = l.fallback {
                f.found = true;
                f.version = driver_version(&p);
                f.path = Some(p);
                f.note = why(s, FD_FALLBACK_ENV);
            } else {
                f.note =
                    "none: the one BEHAVIOR problem FD ≥ 24.06 rejects counts as a planner failure"
                        .into();
            }
            found.push(f);
        }
        Err(e) => {
            let mut f = Finding::new("Fast Downward used", None);
            f.note = e.to_string();
            found.push(f);
        }
    }
    found
}

/// `fast-downward.py --version`'s first line (`Fast Downward 24.06+`).
fn driver_version(driver: &Path) -> Option<String> {
    first_line(
        &fast_downward::python(),
        &[driver.as_os_str().to_str()?, "--version"],
    )
}

fn official_evaluator() -> Finding {
    let (path, source) = match std::env::var_os(EAI_EVAL_ENV).filter(|v| !v.is_empty()) {
        Some(p) => (PathBuf::from(p), format!("${EAI_EVAL_ENV}")),
        None => (
            PathBuf::from(EAI_EVAL_VENV),
            "the venv `.ci/run` builds".to_string(),
        ),
    };
    let mut f = Finding::new("official evaluator (eai-eval)", Some(path.clone()));
    f.found = path.is_file();
    if f.found {
        let python = path.with_file_name("python");
        f.version = first_line(
            &python.to_string_lossy(),
            &[
                "-c",
                "import importlib.metadata as m; print(m.version('eai-eval'))",
            ],
        );
        f.note = source;
    } else {
        f.note =
            format!("not found ({source}); only the benchmarks against the official code need it");
    }
    f
}

fn tool(what: &str, program: &str, args: &[&str]) -> Finding {
    let mut f = Finding::new(what, which(program));
    f.version = first_line(program, args);
    f.found = f.version.is_some();
    f
}

/// The first non-empty line a command prints (stdout, else stderr), if it runs.
fn first_line(program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    [out.stdout, out.stderr]
        .iter()
        .flat_map(|b| {
            String::from_utf8_lossy(b)
                .lines()
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .map(|l| l.trim().to_string())
        .find(|l| !l.is_empty())
}

/// Where `program` is: itself when it names a path, else the first match on `$PATH`.
fn which(program: &str) -> Option<PathBuf> {
    let p = Path::new(program);
    if p.components().count() > 1 {
        return p.is_file().then(|| p.to_path_buf());
    }
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|d| d.join(program))
        .find(|c| c.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tool_that_is_not_there_is_reported_missing() {
        let f = tool("nothing", "/nonexistent/tool", &["--version"]);
        assert!(!f.found);
        assert_eq!((f.path, f.version), (None, None));
    }

    #[test]
    fn derived_caches_are_counted_per_kind() {
        let dir = tempfile::tempdir().unwrap();
        let kind = dir.path().join("derived/vh-names-v1");
        std::fs::create_dir_all(&kind).unwrap();
        std::fs::write(kind.join("a.json"), "[1]").unwrap();
        std::fs::write(kind.join("b.json"), "[22]").unwrap();
        let found = derived(dir.path());
        assert_eq!(found.len(), 2, "the kind and the planner cache");
        assert!(found[0].found && found[0].what.contains("vh-names-v1"));
        assert_eq!(found[0].note, "2 files, 0.0 MB");
        assert!(!found[1].found, "no planner verdicts yet");
    }
}
