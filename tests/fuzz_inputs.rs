//! Property tests over every reader of outside input (issue 19, item 6): the
//! outputs file, the replies of all 8 pairs through the official scorers,
//! templates, PDDL / BDDL, session files, provider config and HTTP bodies.
//! The property: no panic, no abort, and each case returns within bounds.
//!
//! Inputs are real texts, mutated: the replies of `../shared/parity/**/input`
//! and `../shared/peer-outputs/v2` (read here, never copied into the repo; a
//! missing `../shared` fails the test under `CI`, elsewhere the repository's
//! own templates and PDDL assets are the only seeds), with insertions of
//! random text, deletions, duplications and nesting bombs.
//!
//! The default run is bounded (a few hundred cases per reader). The long run
//! is `EAIW_FUZZ_SECS=N cargo test --test fuzz_inputs -- --ignored`, which
//! keeps drawing cases for N seconds per reader and prints what it covered.

mod common;

use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::task::outputs::{OutputEntry, parse_outputs};
use eaiw::task::scorer::Scorer;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The slowest any single case may take (a debug build on a loaded machine).
const CASE_BOUND: Duration = Duration::from_secs(5);

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shared corpus (its parity variants and peer outputs seed the
/// fuzzing); missing, a failure in strict mode, else seeding from the
/// repository's files only.
fn shared() -> Option<PathBuf> {
    common::require_shared("parity")?;
    common::require_shared("peer-outputs/v2")?;
    Some(common::shared_root())
}

fn files_under(dir: &Path, keep: &dyn Fn(&Path) -> bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_under(&p, keep, out);
        } else if keep(&p) {
            out.push(p);
        }
    }
}

fn pair_named(env: &str, task: &str) -> Option<Pair> {
    let env = Env::ALL.into_iter().find(|e| e.name() == env)?;
    let task = Task::ALL.into_iter().find(|t| t.name() == task)?;
    Some(Pair::new(env, task))
}

/// Seed texts: the corpus outputs files by pair, and their raw file texts.
struct Seeds {
    replies: HashMap<Pair, Vec<OutputEntry>>,
    files: Vec<String>,
    pddl: Vec<String>,
    templates: Vec<(PathBuf, String)>,
}

fn seeds() -> &'static Seeds {
    static SEEDS: OnceLock<Seeds> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut replies: HashMap<Pair, Vec<OutputEntry>> = HashMap::new();
        let mut files = Vec::new();
        if let Some(shared) = shared() {
            let mut found = Vec::new();
            let outputs = |p: &Path| p.to_string_lossy().ends_with("_outputs.json");
            files_under(&shared.join("parity"), &outputs, &mut found);
            files_under(&shared.join("peer-outputs/v2"), &outputs, &mut found);
            for f in found {
                let rel = f.strip_prefix(&shared).expect("under shared");
                let parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                let pair = match parts[0].as_str() {
                    "parity" => pair_named(&parts[1], &parts[2]),
                    _ => {
                        let stem = parts[2].trim_end_matches("_outputs.json");
                        Task::ALL.into_iter().find_map(|t| {
                            let env = stem.strip_suffix(&format!("_{}", t.name()))?;
                            pair_named(env, t.name())
                        })
                    }
                };
                let text = std::fs::read_to_string(&f).expect("readable seed");
                if let (Some(pair), Ok(entries)) = (pair, parse_outputs(&text, "seed")) {
                    replies.entry(pair).or_default().extend(entries);
                }
                files.push(text);
            }
            assert!(
                Pair::all().all(|p| replies.get(&p).is_some_and(|r| !r.is_empty())),
                "every pair has seed replies in ../shared"
            );
        }
        let mut pddl = Vec::new();
        let mut found = Vec::new();
        files_under(
            &repo().join("assets/pddl"),
            &|p| p.extension().is_some_and(|e| e == "pddl"),
            &mut found,
        );
        for f in found {
            pddl.push(std::fs::read_to_string(f).expect("asset"));
        }
        for entries in replies.values() {
            pddl.extend(
                entries
                    .iter()
                    .filter_map(|e| e.llm_output.clone())
                    .filter(|r| r.contains('('))
                    .take(20),
            );
        }
        let mut found = Vec::new();
        files_under(
            &repo().join("templates"),
            &|p| p.extension().is_some_and(|e| e == "md"),
            &mut found,
        );
        let templates = found
            .into_iter()
            .map(|f| {
                let text = std::fs::read_to_string(&f).expect("template");
                (f, text)
            })
            .collect();
        Seeds {
            replies,
            files,
            pddl,
            templates,
        }
    })
}

/// One change to a seed text.
#[derive(Debug, Clone)]
enum Edit {
    Insert(usize, String),
    Delete(usize, usize),
    Duplicate(usize, usize, usize),
    Nest(usize, &'static str, &'static str, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let bomb = prop::sample::select(vec![
        ("[", "]"),
        ("(", ")"),
        ("{", "}"),
        ("(not ", ")"),
        ("not ", ""),
        ("-", ""),
        ("{\"a\": ", "}"),
        ("<think>", ""),
        (" and ON(a.1)", ""),
        ("\"", ""),
    ]);
    prop_oneof![
        (any::<usize>(), any::<String>()).prop_map(|(at, s)| Edit::Insert(at, s)),
        (
            any::<usize>(),
            prop::sample::select(vec![
                "[",
                "]",
                "(",
                ")",
                "{",
                "}",
                "\"",
                "'",
                ",",
                ":",
                "\\",
                "\n",
                " then ",
                " or ",
                " and ",
                "(:action x :parameters (",
                ":effect",
                ":precondition",
                "```json",
                "}}",
                "\u{0}",
            ])
        )
            .prop_map(|(at, s)| Edit::Insert(at, s.to_string())),
        (any::<usize>(), 0usize..64).prop_map(|(at, n)| Edit::Delete(at, n)),
        (any::<usize>(), 0usize..64, 1usize..50).prop_map(|(at, n, k)| Edit::Duplicate(at, n, k)),
        (any::<usize>(), bomb, 1usize..6_000).prop_map(|(at, (o, c), n)| Edit::Nest(at, o, c, n)),
        any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn boundary(s: &str, at: usize) -> usize {
    let mut i = if s.is_empty() { 0 } else { at % (s.len() + 1) };
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match e {
            Edit::Insert(at, t) => {
                let i = boundary(&s, *at);
                s.insert_str(i, t);
            }
            Edit::Delete(at, n) => {
                let i = boundary(&s, *at);
                let j = boundary(&s, i + n);
                s.replace_range(i..j.max(i), "");
            }
            Edit::Duplicate(at, n, k) => {
                let i = boundary(&s, *at);
                let j = boundary(&s, i + n).max(i);
                let piece = s[i..j].repeat(*k);
                s.insert_str(j, &piece);
            }
            Edit::Nest(at, open, close, n) => {
                let i = boundary(&s, *at);
                let tail = s.split_off(i);
                s = format!("{s}{}{tail}{}", open.repeat(*n), close.repeat(*n));
            }
            Edit::Truncate(at) => {
                let i = boundary(&s, *at);
                s.truncate(i);
            }
        }
    }
    s
}

/// A seed index and the edits to make to it.
fn mutation() -> impl Strategy<Value = (usize, Vec<Edit>)> {
    (any::<usize>(), prop::collection::vec(edit(), 0..4))
}

/// `cases` cases by default; with `EAIW_FUZZ_SECS` set (the long run), as
/// many as fit in that many seconds.
fn run<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let secs: Option<u64> = std::env::var("EAIW_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok());
    let deadline = secs.map(|s| Instant::now() + Duration::from_secs(s));
    let mut total = 0u64;
    loop {
        let mut runner = TestRunner::new(Config {
            cases: if deadline.is_some() { 1_000 } else { cases },
            failure_persistence: None,
            ..Config::default()
        });
        let timed = |v: S::Value| {
            let started = Instant::now();
            check(v)?;
            prop_assert!(
                started.elapsed() < CASE_BOUND,
                "{name}: one case took {:?}",
                started.elapsed()
            );
            Ok(())
        };
        if let Err(e) = runner.run(&strategy, timed) {
            panic!("{name}: {e}");
        }
        total += u64::from(runner.config().cases);
        if deadline.is_none_or(|d| Instant::now() >= d) {
            break;
        }
    }
    if secs.is_some() {
        eprintln!("fuzz_inputs: {name}: {total} cases, no failure");
    }
}

fn pick<T>(items: &[T], i: usize) -> Option<&T> {
    (!items.is_empty()).then(|| &items[i % items.len()])
}

fn data() -> &'static EaiData {
    static DATA: OnceLock<EaiData> = OnceLock::new();
    DATA.get_or_init(|| EaiData::fetch_and_open().expect("EAI data"))
}

/// The pairs' official scorers on mutated corpus replies.
fn scorers(cases: u32) {
    let seeds = seeds();
    let scorer = Scorer::new(data(), None);
    for pair in Pair::all() {
        let Some(entries) = seeds.replies.get(&pair) else {
            continue;
        };
        // The simulated pairs load a scene per reply, BEHAVIOR subgoal
        // decomposition scores all 100 demos per call: fewer cases.
        let n = match (pair.env, pair.task) {
            (_, Task::GoalInterpretation | Task::TransitionModeling) => cases,
            (Env::Behavior, Task::SubgoalDecomposition) => cases / 12,
            _ => cases / 4,
        };
        run(&format!("{pair:?}"), n, mutation(), |(i, edits)| {
            let seed = pick(entries, i).expect("seeds");
            let reply = seed.llm_output.as_deref().map(|r| apply(r, &edits));
            let entry = OutputEntry {
                identifier: seed.identifier.clone(),
                llm_output: reply,
            };
            scorer
                .score(pair, &[entry])
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            Ok(())
        });
    }
}

/// Readers that need no EAI data, on mutated seeds of their own kind.
fn readers(cases: u32) {
    let seeds = seeds();
    let all_replies: Vec<String> = seeds
        .replies
        .values()
        .flatten()
        .filter_map(|e| e.llm_output.clone())
        .collect();
    let texts = |extra: &[String]| -> Vec<String> {
        let mut v = all_replies.clone();
        v.extend_from_slice(extra);
        if v.is_empty() {
            v.push(String::new());
        }
        v
    };
    let files = texts(&seeds.files);
    run("outputs file", cases, mutation(), |(i, edits)| {
        let _ = parse_outputs(&apply(pick(&files, i).expect("seed"), &edits), "f.json");
        Ok(())
    });
    let pddl = texts(&seeds.pddl);
    run("PDDL / BDDL", cases, mutation(), |(i, edits)| {
        let text = apply(pick(&pddl, i).expect("seed"), &edits);
        let _ = eaiw::sexp::parse_all(&text);
        if let Ok(d) = eaiw::pddl::ast::Domain::parse(&text) {
            let _ = d.to_string();
        }
        if let Ok(p) = eaiw::pddl::ast::Problem::parse(&text) {
            let _ = p.to_string();
        }
        let _ = eaiw::data::bddl::Problem::parse(&text);
        let _ = eaiw::pddl::actions::extract_actions(&text);
        let _ = eaiw::task::logic_score::logic_match(&text, "(and (open ?o) (not (closed ?o)))");
        Ok(())
    });
    let replies = texts(&[]);
    run("literals, TL, lenient", cases, mutation(), |(i, edits)| {
        let text = apply(pick(&replies, i).expect("seed"), &edits);
        let _ = eaiw::py::literal::eval_literal(&text);
        let names = ["ON".to_string(), "open".to_string()];
        let acts = ["TOUCH".to_string()];
        let vocab = eaiw::task::vh_tl::TlVocab {
            predicates: &names,
            actions: &acts,
        };
        if let Ok(t) = eaiw::task::vh_tl::parse_tl(&text, &vocab) {
            let _ = t.primitives();
        }
        let _ = eaiw::task::lenient::repair_json(&text);
        let _ = eaiw::scaffold::reply::parse_reply(&text);
        Ok(())
    });
    let templates = seeds.templates.clone();
    assert!(!templates.is_empty(), "templates/ has templates");
    run("templates", cases, mutation(), |(i, edits)| {
        let (path, text) = pick(&templates, i).expect("seed");
        if let Ok(t) = eaiw::template::Template::parse(path, &apply(text, &edits)) {
            let _ = t.variables();
        }
        Ok(())
    });
    let config = "[providers.local]\nbase_url = \"http://127.0.0.1:8000/v1\"\nmodel = \"m\"\nconcurrency = 4\ntimeout_secs = 60\n[providers.local.price]\nprompt_per_mtok = 1.0\n[defaults]\nprovider = \"local\"\n".to_string();
    run("provider config", cases, mutation(), |(_, edits)| {
        let _ = eaiw::llm::Config::parse(&apply(&config, &edits), Path::new("eaiw.toml"));
        Ok(())
    });
    let body = serde_json::json!({
        "id": "c", "object": "chat.completion", "model": "m",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": "hi", "reasoning_content": "r"}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 3, "completion_tokens": 2, "total_tokens": 5, "completion_tokens_details": {"reasoning_tokens": 1}},
        "error": null
    })
    .to_string();
    run("HTTP body", cases, mutation(), |(_, edits)| {
        let _ = eaiw::llm::reply::parse_body(&apply(&body, &edits));
        Ok(())
    });
}

/// Session files as a crash or a careless edit leaves them.
fn sessions(cases: u32) {
    use eaiw::session::store::Store;
    use eaiw::session::{SessionMeta, SessionRecord, Source, TemplateInfo};
    let dir = tempfile::tempdir().unwrap();
    let store = Store::new(dir.path());
    let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
    let mut w = store
        .create(SessionMeta::new(
            "seed",
            pair,
            Source::Run,
            TemplateInfo::imported(),
        ))
        .unwrap();
    for i in 0..3 {
        w.append(&SessionRecord {
            identifier: format!("scene_1_{i}"),
            output_id: format!("{i}"),
            prompt_sha256: Some("ab".repeat(32)),
            reply: None,
            error: Some("render: x".into()),
            score: None,
            score_error: None,
            started_ms: Some(1),
            finished_ms: 2,
            scaffold: None,
            postprocess: None,
        })
        .unwrap();
    }
    let seed_dir = store.session_dir("seed");
    let meta = std::fs::read_to_string(seed_dir.join("meta.json")).unwrap();
    let records = std::fs::read_to_string(seed_dir.join("records.jsonl")).unwrap();
    let target = store.session_dir("fuzz");
    std::fs::create_dir_all(&target).unwrap();
    run(
        "session files",
        cases,
        (mutation(), mutation()),
        |((_, m), (_, r))| {
            std::fs::write(target.join("meta.json"), apply(&meta, &m)).unwrap();
            std::fs::write(target.join("records.jsonl"), apply(&records, &r)).unwrap();
            let _ = store.load("fuzz");
            let _ = store.list();
            Ok(())
        },
    );
}

#[test]
fn scorers_survive_mutated_replies() {
    scorers(96);
}

#[test]
fn readers_survive_mutated_inputs() {
    readers(256);
}

#[test]
fn session_store_survives_mutated_files() {
    sessions(128);
}

/// The long run: `EAIW_FUZZ_SECS` seconds per reader.
#[test]
#[ignore = "long-running fuzz: set EAIW_FUZZ_SECS"]
fn fuzz_for_a_while() {
    assert!(
        std::env::var("EAIW_FUZZ_SECS").is_ok(),
        "set EAIW_FUZZ_SECS to the seconds per reader"
    );
    readers(256);
    sessions(128);
    scorers(96);
}
