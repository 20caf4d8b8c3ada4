//! The Fast Downward adapter: runs the planner as the official evaluator does
//! (`fast-downward.py --alias lama-first --sas-file …`, success iff the output
//! says `Solution found!` within the time limit), as a subprocess only (Fast
//! Downward is GPL; it is never linked or vendored).
//!
//! Where it is ([`locate`]): `$EAIW_FAST_DOWNWARD` (the `fast-downward.py`
//! driver or its directory) when set, else the pinned up-fast-downward 0.5.2
//! in the eaiw cache (`<cache>/fd/0.5.2`, installed by `eaiw data fetch` or
//! [`FastDownward::provision`] on first use; see [`super::install`]). Version
//! skew: FD ≥ 24.06 rejects one BEHAVIOR problem (`cleaning_floors`, an object
//! declared only in `:init`) that the official results count as solvable; the
//! older driver (`$EAIW_FAST_DOWNWARD_FALLBACK`, else the cached
//! up-fast-downward 0.4.2, FD 23.06) is then asked, as the parity corpus did. Verdicts are cached on disk by a
//! hash of (planner, domain, problem); calls run in parallel up to the cores.
//! [`FastDownward::search`] returns the plan itself under a chosen search
//! ([`Search`]), with every exit code mapped to a typed [`FdError`].

use super::install::{FALLBACK, InstallError, PRIMARY, RELEASES, Release};
use super::shortcut;
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

pub const FD_ENV: &str = "EAIW_FAST_DOWNWARD";
pub const FD_FALLBACK_ENV: &str = "EAIW_FAST_DOWNWARD_FALLBACK";
pub const PYTHON_ENV: &str = "EAIW_PYTHON";

#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    #[error(
        "Fast Downward not found: run `eaiw data fetch` (installs up-fast-downward {} and {} into the eaiw cache), or set {FD_ENV} to a `fast-downward.py`; transition modeling's planner success rate needs it",
        PRIMARY.version, FALLBACK.version
    )]
    Missing,
    #[error("{FD_ENV}={0}: no fast-downward.py there")]
    BadPath(String),
    #[error("installing Fast Downward into the eaiw cache: {0}")]
    Install(#[from] InstallError),
    #[error("{0}")]
    NoCache(String),
}

/// Why a driver is the one used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Named by `$EAIW_FAST_DOWNWARD` / `$EAIW_FAST_DOWNWARD_FALLBACK`.
    Env,
    /// A pinned release installed in the eaiw cache.
    Cache,
}

/// The drivers [`locate`] picked, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    pub driver: PathBuf,
    pub driver_source: Source,
    pub fallback: Option<(PathBuf, Source)>,
}

/// Finds the planner: `$EAIW_FAST_DOWNWARD` when set, else 0.5.2 installed
/// under `cache` (the eaiw cache directory, when one is known); the fallback
/// is `$EAIW_FAST_DOWNWARD_FALLBACK` when set, else 0.4.2 under `cache`.
pub fn locate(cache: Option<&Path>) -> Result<Located, PlannerError> {
    locate_in(
        std::env::var_os(FD_ENV).filter(|v| !v.is_empty()),
        std::env::var_os(FD_FALLBACK_ENV).filter(|v| !v.is_empty()),
        cache,
    )
}

fn locate_in(
    env: Option<std::ffi::OsString>,
    fallback_env: Option<std::ffi::OsString>,
    cache: Option<&Path>,
) -> Result<Located, PlannerError> {
    let cached = |r: &Release| cache.and_then(|c| r.installed(c));
    let (driver, driver_source) = match env {
        Some(raw) => (
            driver_at(Path::new(&raw))
                .ok_or_else(|| PlannerError::BadPath(raw.to_string_lossy().into_owned()))?,
            Source::Env,
        ),
        None => (
            cached(&PRIMARY).ok_or(PlannerError::Missing)?,
            Source::Cache,
        ),
    };
    let fallback = match fallback_env.and_then(|p| driver_at(Path::new(&p))) {
        Some(p) => Some((p, Source::Env)),
        None => cached(&FALLBACK).map(|p| (p, Source::Cache)),
    };
    Ok(Located {
        driver,
        driver_source,
        fallback,
    })
}

/// The Python interpreter that runs the drivers and pip (`$EAIW_PYTHON`, else `python3`).
pub fn python() -> String {
    std::env::var(PYTHON_ENV).unwrap_or_else(|_| "python3".to_string())
}

/// A planner verdict.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "verdict", content = "detail")]
pub enum Verdict {
    Solved,
    /// No plan: FD's exit code and the last lines of its output.
    Failed(String),
    TimedOut,
}

impl Verdict {
    pub fn solved(&self) -> bool {
        matches!(self, Verdict::Solved)
    }
}

/// A located Fast Downward with its cache.
#[derive(Debug, Clone)]
pub struct FastDownward {
    driver: PathBuf,
    fallback: Option<PathBuf>,
    python: PathBuf,
    cache: Option<PathBuf>,
    /// Whether verdicts [`shortcut`] proves skip the planner.
    shortcuts: bool,
}

/// One (domain, problem) to plan, with candidate plans the shortcut may
/// validate instead of running the planner (the dataset's gold plan).
#[derive(Debug, Clone, Default)]
pub struct PlanJob {
    pub domain: String,
    pub problem: String,
    pub candidates: Vec<Vec<String>>,
}

fn driver_at(p: &Path) -> Option<PathBuf> {
    if p.is_file() {
        return Some(p.to_path_buf());
    }
    [
        p.join("fast-downward.py"),
        p.join("up_fast_downward/downward/fast-downward.py"),
    ]
    .into_iter()
    .find(|c| c.is_file())
}

impl FastDownward {
    /// From the environment or `cache` (see [`locate`]); verdicts are kept
    /// under `cache/planner`.
    pub fn from_env(cache: Option<&Path>) -> Result<Self, PlannerError> {
        let found = locate(cache)?;
        let verdicts = cache.map(|d| d.join("planner"));
        Ok(Self::new(
            found.driver,
            found.fallback.map(|f| f.0),
            verdicts,
        ))
    }

    /// Like [`from_env`](Self::from_env), but when no planner is found the
    /// pinned releases are installed into the eaiw cache first (`report` is
    /// told before each; pip shows its progress on stderr).
    pub fn provision(
        cache: Option<&Path>,
        report: impl FnMut(&Release),
    ) -> Result<Self, PlannerError> {
        match (Self::from_env(cache), cache) {
            (Err(PlannerError::Missing), Some(root)) => {
                install_pinned(root, report)?;
                Self::from_env(cache)
            }
            (Err(PlannerError::Missing), None) => Err(PlannerError::NoCache(
                "no eaiw cache directory to install Fast Downward into".into(),
            )),
            (other, _) => other,
        }
    }

    pub fn new(driver: PathBuf, fallback: Option<PathBuf>, cache: Option<PathBuf>) -> Self {
        let python = std::env::var_os(PYTHON_ENV)
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("python3"));
        FastDownward {
            driver,
            fallback,
            python,
            cache,
            shortcuts: true,
        }
    }

    /// The same planner with every verdict from Fast Downward itself, none
    /// proved by [`shortcut`].
    pub fn without_shortcuts(self) -> Self {
        FastDownward {
            shortcuts: false,
            ..self
        }
    }

    /// The same planner without its verdict cache (for timing).
    pub fn new_uncached(other: &FastDownward) -> Self {
        FastDownward {
            cache: None,
            ..other.clone()
        }
    }

    fn key(&self, domain: &str, problem: &str, timeout: Duration) -> String {
        let mut h = Sha256::new();
        for part in [
            self.driver.to_string_lossy().as_ref(),
            &self
                .fallback
                .as_ref()
                .map(|p| p.to_string_lossy().into_owned())
                .unwrap_or_default(),
            &timeout.as_secs().to_string(),
            domain,
            problem,
        ] {
            h.update(part.as_bytes());
            h.update([0]);
        }
        crate::digest::hex(&h.finalize())
    }

    /// Plans one (domain, problem), from the cache when it was planned before.
    pub fn plan(&self, domain: &str, problem: &str, timeout: Duration) -> Verdict {
        self.plan_job(
            &PlanJob {
                domain: domain.into(),
                problem: problem.into(),
                candidates: Vec::new(),
            },
            timeout,
        )
    }

    /// Plans one job: from the cache when it was planned before, else from a
    /// [`shortcut`] proof when one applies (cached apart), else by running
    /// Fast Downward.
    pub fn plan_job(&self, job: &PlanJob, timeout: Duration) -> Verdict {
        let (domain, problem) = (job.domain.as_str(), job.problem.as_str());
        let key = self.key(domain, problem, timeout);
        let cached = self.cache_file(&key);
        if let Some(v) = read_kept(cached.as_deref()) {
            return v;
        }
        if self.shortcuts {
            // Proofs are kept apart from the planner's verdicts, so that
            // `without_shortcuts` never reads one.
            let proved = self.cache_file(&format!("proof-{key}"));
            if let Some(v) = read_kept(proved.as_deref()) {
                return v;
            }
            let candidates: Vec<&[String]> = job.candidates.iter().map(Vec::as_slice).collect();
            let verdict = match shortcut::prove(domain, problem, &candidates) {
                Some(shortcut::Proof::Plan(_)) => Some(Verdict::Solved),
                Some(shortcut::Proof::NoPlan(why)) => Some(Verdict::Failed(format!(
                    "no plan exists (proved without the planner): {why}"
                ))),
                None => None,
            };
            if let Some(v) = verdict {
                if let Some(path) = proved {
                    keep(&path, &v);
                }
                return v;
            }
        }
        let (mut verdict, mut ran) = self.run(&self.driver, domain, problem, timeout);
        if let (Verdict::Failed(out), Some(old)) = (&verdict, &self.fallback)
            && (out.contains("Undefined object") || out.contains("translate exit code: 31"))
        {
            (verdict, ran) = self.run(old, domain, problem, timeout);
        }
        // Only what the planner decided is kept: not a time-out, and not a
        // failure to start it (a missing driver, a full disk), which would
        // otherwise stay a failure after the cause is fixed.
        if let (Some(path), true, false) = (cached, ran, matches!(verdict, Verdict::TimedOut)) {
            keep(&path, &verdict);
        }
        verdict
    }

    /// Plans many jobs, at most one per core at a time; results in job order.
    pub fn plan_all(&self, jobs: &[PlanJob], timeout: Duration) -> Vec<Verdict> {
        crate::par::map(jobs, |job| self.plan_job(job, timeout))
    }

    /// One driver run: the verdict, and whether the planner itself decided it
    /// (its driver reports each component's `exit code:`).
    fn run(
        &self,
        driver: &Path,
        domain: &str,
        problem: &str,
        timeout: Duration,
    ) -> (Verdict, bool) {
        let args = ["--alias", "lama-first", "--sas-file", "output.sas"];
        let out = match self.exec(driver, &args, &[], domain, problem, timeout) {
            Ok(o) => o,
            Err(e) => return (Verdict::Failed(e), false),
        };
        let ran = out.text.contains(" exit code: ");
        let verdict = match out.code {
            None => Verdict::TimedOut,
            Some(_) if out.elapsed > timeout => Verdict::TimedOut,
            Some(_) if out.text.contains("Solution found!") => Verdict::Solved,
            Some(code) => Verdict::Failed(format!("exit {code:?}: {}", tail(&out.text, 6))),
        };
        (verdict, ran)
    }

    /// Runs the driver on (domain, problem) in a fresh directory; `code` is
    /// `None` when it was killed at the time limit.
    fn exec(
        &self,
        driver: &Path,
        args: &[&str],
        after: &[&str],
        domain: &str,
        problem: &str,
        timeout: Duration,
    ) -> Result<Exec, String> {
        let dir =
            tempfile::tempdir().map_err(|e| format!("cannot create a temporary directory: {e}"))?;
        let (dom, prob) = (
            dir.path().join("domain.pddl"),
            dir.path().join("problem.pddl"),
        );
        std::fs::write(&dom, domain)
            .and_then(|_| std::fs::write(&prob, problem))
            .map_err(|e| {
                format!(
                    "cannot write the PDDL files to {}: {e}",
                    dir.path().display()
                )
            })?;
        let start = Instant::now();
        let mut cmd = Command::new(&self.python);
        cmd.arg(driver)
            .args(args)
            .arg(&dom)
            .arg(&prob)
            .args(after)
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        // Its own process group, so a time-out ends the translator and the
        // search process too, not only the Python driver.
        #[cfg(unix)]
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        let mut child = cmd
            .spawn()
            .map_err(|e| format!("cannot run {}: {e}", self.python.display()))?;
        let (mut out, mut err) = (child.stdout.take(), child.stderr.take());
        let reader = std::thread::spawn(move || {
            let mut text = String::new();
            if let Some(o) = out.as_mut() {
                let _ = o.read_to_string(&mut text);
            }
            if let Some(e) = err.as_mut() {
                let _ = e.read_to_string(&mut text);
            }
            text
        });
        let code = loop {
            match child.try_wait() {
                Ok(Some(s)) => break Some(s.code().unwrap_or(-1)),
                Ok(None) if start.elapsed() > timeout => {
                    kill_group(&mut child);
                    let _ = child.wait();
                    break None;
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(_) => break None,
            }
        };
        let text = reader.join().unwrap_or_default();
        Ok(Exec {
            code,
            text,
            plan: std::fs::read_to_string(dir.path().join("sas_plan")).ok(),
            elapsed: start.elapsed(),
        })
    }

    /// Searches for a plan with `search`; the outcome is cached like verdicts
    /// (a time-out is not).
    pub fn search(
        &self,
        domain: &str,
        problem: &str,
        search: Search,
        timeout: Duration,
    ) -> Result<FdPlan, FdError> {
        let key = self.key(domain, problem, timeout);
        let cached = self.cache_file(&format!("search-{}-{key}", search.name()));
        if let Some(v) = read_kept::<Result<FdPlan, FdError>>(cached.as_deref()) {
            return v;
        }
        let limit = format!("{}s", timeout.as_secs().max(1));
        let mut args = vec![
            "--overall-time-limit",
            limit.as_str(),
            "--plan-file",
            "sas_plan",
        ];
        let (before, after) = search.args();
        args.extend(before);
        // A little grace beyond FD's own limit, so FD reports its time-out itself.
        let out = self
            .exec(
                &self.driver,
                &args,
                &after,
                domain,
                problem,
                timeout + Duration::from_secs(5),
            )
            .map_err(FdError::Run)?;
        let result = outcome(&out, timeout);
        if let Some(path) = cached
            && !matches!(
                result,
                Err(FdError::OutOfTime { .. }) | Err(FdError::Run(_))
            )
        {
            keep(&path, &result);
        }
        result
    }

    /// The cache file `NAME.json`, when there is a cache.
    fn cache_file(&self, name: &str) -> Option<PathBuf> {
        self.cache.as_ref().map(|d| d.join(format!("{name}.json")))
    }
}

/// What a cache file holds, when it is there and reads as a `T`.
fn read_kept<T: serde::de::DeserializeOwned>(path: Option<&Path>) -> Option<T> {
    let text = std::fs::read_to_string(path?).ok()?;
    serde_json::from_str(&text).ok()
}

/// Keeps `value` in a cache file (atomically; a cache that cannot be
/// written only costs the next run time).
fn keep(path: &Path, value: &impl serde::Serialize) {
    if let Some(dir) = path.parent()
        && std::fs::create_dir_all(dir).is_ok()
    {
        let text = serde_json::to_string(value).unwrap_or_default();
        let _ = crate::atomic::write(path, text.as_bytes());
    }
}

/// Installs every pinned release missing under `root` (the eaiw cache;
/// `report` is told before each install); returns their drivers.
pub fn install_pinned(
    root: &Path,
    mut report: impl FnMut(&Release),
) -> Result<Vec<PathBuf>, PlannerError> {
    let python = python();
    RELEASES
        .iter()
        .map(|r| {
            if r.installed(root).is_none() {
                report(r);
            }
            Ok(r.install(root, &python)?)
        })
        .collect()
}

/// Kills the child's whole process group (the child leads it).
fn kill_group(child: &mut std::process::Child) {
    #[cfg(unix)]
    if let Ok(pid) = i32::try_from(child.id()) {
        // SAFETY: kill(2) on the process group this adapter created for the child.
        unsafe {
            libc::kill(-pid, libc::SIGKILL);
        }
    }
    let _ = child.kill();
}

struct Exec {
    code: Option<i32>,
    text: String,
    plan: Option<String>,
    elapsed: Duration,
}

fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().rev().take(n).collect();
    lines.into_iter().rev().collect::<Vec<_>>().join("\n")
}

/// The lines of FD's output that explain an input error (its `Error:` /
/// `Undefined …` lines with their `->` context and `Got:` culprit), else its
/// last lines.
fn explanation(text: &str) -> String {
    let keys = [
        "error",
        "undefined",
        "unsupported",
        "could not",
        "not supported",
        "mismatch",
    ];
    let picked: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|t| {
            let l = t.to_lowercase();
            // FD's parser writes the context (`->Parsing element #1 in init
            // block`) and the culprit (`Got: on_top`) on lines of their own.
            (keys.iter().any(|k| l.contains(k))
                && !l.starts_with("translator")
                && !l.contains("exit code"))
                || t.starts_with("->")
                || t.starts_with("Got:")
        })
        .take(8)
        .collect();
    if picked.is_empty() {
        tail(text, 8)
    } else {
        picked.join("\n")
    }
}

fn outcome(out: &Exec, timeout: Duration) -> Result<FdPlan, FdError> {
    let seconds = out.elapsed.as_secs_f64();
    let Some(code) = out.code else {
        return Err(FdError::OutOfTime {
            seconds: timeout.as_secs_f64(),
        });
    };
    if let (0..=2, Some(plan)) = (code, &out.plan) {
        let steps: Vec<String> = plan
            .lines()
            .map(str::trim)
            .filter(|l| l.starts_with('('))
            .map(str::to_string)
            .collect();
        return Ok(FdPlan { steps, seconds });
    }
    let message = explanation(&out.text);
    Err(match code {
        10..=12 => FdError::Unsolvable { code, message },
        20..=24 => {
            if code == 22 || code == 20 {
                FdError::OutOfMemory { code, message }
            } else {
                FdError::OutOfTime { seconds }
            }
        }
        34 | 37 => FdError::Unsupported { code, message },
        30..=37 => FdError::InputError { code, message },
        _ => FdError::Crashed { code, message },
    })
}

/// A search configuration of Fast Downward. Unit costs: the EAI domains
/// declare no action costs. `astar(lmcut())` is not offered: it refuses
/// domains that compile to axioms (exit 34), which every EAI domain does
/// (negative preconditions under quantifiers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Search {
    /// Optimal A* with the admissible h^max heuristic.
    #[default]
    AstarHmax,
    /// Optimal A* without a heuristic (uniform cost): slow on large problems.
    AstarBlind,
    /// The LAMA first-iteration alias: fast, not optimal.
    LamaFirst,
}

impl Search {
    pub const ALL: [Search; 3] = [Search::AstarHmax, Search::AstarBlind, Search::LamaFirst];

    pub fn name(self) -> &'static str {
        match self {
            Search::AstarHmax => "astar-hmax",
            Search::AstarBlind => "astar-blind",
            Search::LamaFirst => "lama-first",
        }
    }

    pub fn parse(name: &str) -> Option<Search> {
        Search::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Driver options (before the input files) and search options (after them).
    fn args(self) -> (Vec<&'static str>, Vec<&'static str>) {
        match self {
            Search::AstarHmax => (vec![], vec!["--search", "astar(hmax())"]),
            Search::AstarBlind => (vec![], vec!["--search", "astar(blind())"]),
            Search::LamaFirst => (vec!["--alias", "lama-first"], vec![]),
        }
    }
}

/// A plan Fast Downward found: one `(action args…)` line per step.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FdPlan {
    pub steps: Vec<String>,
    /// Wall-clock time of the run that found it.
    pub seconds: f64,
}

/// Why Fast Downward gave no plan, by its exit code (`driver/returncodes.py`).
#[derive(Debug, Clone, PartialEq, thiserror::Error, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "error")]
pub enum FdError {
    #[error("Fast Downward proved the problem unsolvable (exit {code}): {message}")]
    Unsolvable { code: i32, message: String },
    #[error("Fast Downward ran out of time ({seconds:.0} s); try lama-first or a longer limit")]
    OutOfTime { seconds: f64 },
    #[error("Fast Downward ran out of memory (exit {code}): {message}")]
    OutOfMemory { code: i32, message: String },
    #[error("Fast Downward rejected the input (exit {code}): {message}")]
    InputError { code: i32, message: String },
    #[error("this search does not support the domain (exit {code}): {message}")]
    Unsupported { code: i32, message: String },
    #[error("Fast Downward failed (exit {code}): {message}")]
    Crashed { code: i32, message: String },
    #[error("{0}")]
    Run(String),
}

/// Stores a cache entry; a cache that cannot be written only costs a rerun.
#[cfg(test)]
mod tests {
    use super::*;

    /// A fake installed release under `root`.
    fn fake_install(root: &Path, r: &Release) -> PathBuf {
        let driver = r
            .dir(root)
            .join("up_fast_downward/downward/fast-downward.py");
        std::fs::create_dir_all(driver.parent().unwrap()).unwrap();
        std::fs::write(&driver, "").unwrap();
        driver
    }

    #[test]
    fn the_environment_overrides_the_cache_and_the_cache_needs_no_setup() {
        let root = tempfile::tempdir().unwrap();
        assert!(matches!(
            locate_in(None, None, Some(root.path())),
            Err(PlannerError::Missing)
        ));
        let primary = fake_install(root.path(), &PRIMARY);
        let found = locate_in(None, None, Some(root.path())).unwrap();
        assert_eq!(
            (found.driver, found.driver_source),
            (primary, Source::Cache)
        );
        assert_eq!(found.fallback, None);
        let fallback = fake_install(root.path(), &FALLBACK);
        let own = root.path().join("own-fd.py");
        std::fs::write(&own, "").unwrap();
        let found = locate_in(Some(own.clone().into()), None, Some(root.path())).unwrap();
        assert_eq!(
            (found.driver, found.driver_source),
            (own.clone(), Source::Env)
        );
        assert_eq!(found.fallback, Some((fallback, Source::Cache)));
        let found = locate_in(None, Some(own.clone().into()), Some(root.path())).unwrap();
        assert_eq!(found.fallback, Some((own, Source::Env)));
        assert!(matches!(
            locate_in(Some("/nonexistent/fd".into()), None, Some(root.path())),
            Err(PlannerError::BadPath(_))
        ));
    }

    #[test]
    fn a_missing_planner_says_how_to_get_one() {
        let msg = PlannerError::Missing.to_string();
        assert!(msg.contains("eaiw data fetch"), "{msg}");
        assert!(msg.contains(FD_ENV), "{msg}");
    }

    fn exec(code: Option<i32>, text: &str, plan: Option<&str>) -> Exec {
        Exec {
            code,
            text: text.into(),
            plan: plan.map(str::to_string),
            elapsed: Duration::from_millis(1500),
        }
    }

    #[test]
    fn exit_codes_become_typed_outcomes() {
        let t = Duration::from_secs(30);
        let ok = outcome(
            &exec(
                Some(0),
                "Solution found!",
                Some("(walk tv_1)\n(grab cup_2)\n; cost = 2 (unit cost)\n"),
            ),
            t,
        )
        .unwrap();
        assert_eq!(ok.steps, vec!["(walk tv_1)", "(grab cup_2)"]);
        assert!(matches!(
            outcome(
                &exec(Some(12), "Search stopped without finding a solution.", None),
                t
            ),
            Err(FdError::Unsolvable { code: 12, .. })
        ));
        assert!(matches!(
            outcome(&exec(None, "", None), t),
            Err(FdError::OutOfTime { .. })
        ));
        assert!(matches!(
            outcome(&exec(Some(23), "", None), t),
            Err(FdError::OutOfTime { .. })
        ));
        assert!(matches!(
            outcome(&exec(Some(22), "", None), t),
            Err(FdError::OutOfMemory { .. })
        ));
        assert!(matches!(
            outcome(&exec(Some(34), "", None), t),
            Err(FdError::Unsupported { .. })
        ));
        let text = "Parsing...\nParsing task\n\t->Parsing element #1 in init block\nUndefined predicate\nGot: on_top\ntranslate exit code: 31\n\nDriver aborting after translate";
        match outcome(&exec(Some(31), text, None), t) {
            Err(FdError::InputError { code: 31, message }) => assert_eq!(
                message,
                "->Parsing element #1 in init block\nUndefined predicate\nGot: on_top"
            ),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn search_names_round_trip() {
        for s in Search::ALL {
            assert_eq!(Search::parse(s.name()), Some(s));
        }
        assert_eq!(Search::parse("astar-lmcut"), None);
    }
}
