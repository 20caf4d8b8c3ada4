//! Sweeps: the stopping rule's false-stop rate by seeded simulation, and a
//! 4 variants × 2 settings sweep on VirtualHome goal interpretation through
//! the real binary and the loopback server, whose replies depend on the
//! prompt so that one variant is better, one worse: the sweep finds the
//! better one, stops the worse ones early, estimates the prompt tokens the
//! server counts, exports the winner, and resumes after `kill -9`.

mod cli_common;
mod common;
use cli_common::{cmd_in as eaiw, json_in, kill9, ok_in, spawn_in, vh_goal, wait_for};
use eaiw::data::{EaiData, Env, Pair, Task};
use eaiw::llm::mock_server::{Behavior, MockServer};
use eaiw::run::vars::variables;
use eaiw::sweep::sequential::{Design, Rule, Verdict};
use eaiw::task::outputs::OutputEntry;
use eaiw::task::scorer::Scorer;
use serde_json::{Value, json};
use std::path::Path;
use std::time::Duration;

use common::Rng;

const PAIR: Pair = Pair {
    env: Env::VirtualHome,
    task: Task::GoalInterpretation,
};

/// The fraction of simulated arms stopped as worse: `n` instances, each
/// discordant with chance `broken` (baseline pass, arm fail) or `fixed`.
fn stop_rate(design: &Design, n: usize, broken: f64, fixed: f64, sims: usize, seed: u64) -> f64 {
    let mut rng = Rng(seed);
    let mut stops = 0;
    for _ in 0..sims {
        let (mut b, mut c, mut at) = (0u64, 0u64, 0usize);
        for (k, &upto) in design.looks.iter().enumerate() {
            while at < upto.min(n) {
                if rng.chance(broken) {
                    b += 1;
                } else if rng.chance(fixed / (1.0 - broken)) {
                    c += 1;
                }
                at += 1;
            }
            if let Some(s) = design.decide(k + 1, b, c) {
                if s.verdict == Verdict::Worse {
                    stops += 1;
                }
                break;
            }
        }
    }
    stops as f64 / sims as f64
}

#[test]
fn the_false_stop_rate_is_at_most_alpha_by_simulation() {
    let sims = 20_000;
    let alpha = 0.05;
    // Three binomial standard errors of a rate of alpha over `sims` runs.
    let margin = 3.0 * (alpha * (1.0 - alpha) / sims as f64).sqrt();
    for rule in [Rule::Bonferroni, Rule::Pocock, Rule::OBrienFleming] {
        let design = Design::batches(alpha, rule, 200, 20, false);
        // Arms exactly as good as the baseline: every worse-stop is false.
        for (d, seed) in [(0.1, 1), (0.3, 2), (0.6, 3)] {
            let rate = stop_rate(&design, 200, d / 2.0, d / 2.0, sims, seed);
            println!(
                "{rule:?}, discordance {d}: false-stop rate {rate:.4} (level {alpha}, margin {margin:.4})"
            );
            assert!(rate <= alpha + margin, "{rule:?} d={d}: {rate}");
        }
        // A clearly worse arm is stopped almost always.
        let power = stop_rate(&design, 200, 0.25, 0.05, 2_000, 4);
        println!("{rule:?}: stops a worse arm (25 % broken, 5 % fixed) in {power:.3} of runs");
        assert!(power > 0.95, "{rule:?}: {power}");
    }
}

/// A reply with every goal of the instance, in the names the scorer maps.
fn gold_reply(data: &EaiData, inst: &eaiw::data::Instance) -> String {
    let script = inst.data.vh_script().unwrap();
    let scene = data.vh_scene_json(&script.file_id).unwrap();
    let names = eaiw::task::vh_names::name_to_id(&scene).unwrap();
    let name = |id: u32| {
        names
            .iter()
            .find(|(_, i)| *i == i64::from(id))
            .map(|(n, _)| n.clone())
    };
    let nodes: Vec<Value> = script
        .goal
        .nodes
        .iter()
        .map(|g| json!({"name": name(g.id).unwrap_or(g.class_name.clone()), "state": g.state}))
        .collect();
    let edges: Vec<Value> = script
        .goal
        .edges
        .iter()
        .map(|g| json!({"from_name": name(g.from_id), "relation": g.relation_type, "to_name": name(g.to_id)}))
        .collect();
    let actions: Vec<Value> = script
        .goal
        .actions
        .iter()
        .map(|a| json!({"action": a.split('|').next().unwrap_or(a)}))
        .collect();
    json!({"node goals": nodes, "edge goals": edges, "action goals": actions}).to_string()
}

/// A well-formed reply with a goal no instance's gold has.
const WRONG: &str = r#"{"node goals": [{"name": "character", "state": "SITTING"}, {"name": "character", "state": "LYING"}], "edge goals": [], "action goals": []}"#;

const FAMILY: &str = "---\nname: fam\ndescription: the sweep test's family\nblocks: bad, good\ndialect: markers\nmarkers: task_name, instruction\n---\nTranslate the task into goals.\n<!-- block bad -->\nSAY-NOTHING\n<!-- end bad -->\n<!-- block good -->\nUSE-GOLD\n<!-- end good -->\nTask: <task_name>\nDescription: <instruction>\nEND\n";

/// The loopback server's rules and the instances: variant `fam+good` gets
/// every gold reply, `fam+bad+good` three in four, the baseline `fam` half,
/// `fam+bad` none (its prompts are echoed: format errors).
fn setup(data: &EaiData, server: &MockServer, n: usize) -> Vec<String> {
    let set = data.pair(PAIR).unwrap();
    let vars = variables(data, PAIR).unwrap();
    let scorer = Scorer::new(data, None);
    let mut chosen = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for inst in set.iter() {
        if chosen.len() == n {
            break;
        }
        let v = vars.compute(inst).unwrap();
        let text = format!(
            "Task: {}\nDescription: {}\nEND",
            v.get("task_name").unwrap(),
            v.get("instruction").unwrap()
        );
        let reply = gold_reply(data, inst);
        let entry = OutputEntry {
            identifier: inst.id.package_form(PAIR.task),
            llm_output: Some(reply.clone()),
        };
        let report = scorer.score(PAIR, &[entry]).unwrap();
        if report.instances.first().is_some_and(|r| r.success) && seen.insert(text.clone()) {
            chosen.push((inst.id.to_string(), text, reply));
        }
    }
    assert_eq!(chosen.len(), n, "instances whose gold reply scores");
    for (i, (_, text, _)) in chosen.iter().enumerate() {
        if i % 4 == 0 {
            server.when_prompt_contains(
                &format!("SAY-NOTHING\nUSE-GOLD\n{text}"),
                Behavior::Reply(WRONG.into()),
            );
        }
    }
    for (i, (_, text, reply)) in chosen.iter().enumerate() {
        server.when_prompt_contains(&format!("USE-GOLD\n{text}"), Behavior::Reply(reply.clone()));
        if i % 2 == 0 {
            server.when_prompt_contains(&format!("goals.\n{text}"), Behavior::Reply(reply.clone()));
        }
    }
    chosen.into_iter().map(|(id, _, _)| id).collect()
}

/// A working directory with the family, a provider `mock` and the spec.
fn workdir(server: &MockServer, ids: &[String], name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("templates/virtualhome/goal_interpretation");
    std::fs::create_dir_all(&t).unwrap();
    std::fs::write(t.join("fam.md"), FAMILY).unwrap();
    std::fs::write(
        dir.path().join("eaiw.toml"),
        cli_common::provider_toml(
            "mock",
            server,
            "price_input = 1.0\nprice_output = 2.0\nconcurrency = 4\nmax_retries = 1\nretry_base_ms = 5\n",
        ),
    )
    .unwrap();
    let ids: Vec<String> = ids.iter().map(|i| format!("\"{i}\"")).collect();
    std::fs::write(
        dir.path().join("sweep.toml"),
        format!(
            "name = \"{name}\"\nenv = \"virtualhome\"\ntask = \"goal_interpretation\"\ntemplate = \"fam\"\nids = [{}]\nbatch = 10\nalpha = 0.05\nrule = \"pocock\"\ntokenizer = \"words\"\noutput_tokens = 100\n[[setting]]\nname = \"t0\"\ntemperature = 0.0\n[[setting]]\nname = \"t1\"\ntemperature = 1.0\n",
            ids.join(", ")
        ),
    )
    .unwrap();
    dir
}

/// A sweep's `estimate_check`: (estimated, reported) prompt tokens.
fn estimated_and_reported(check: &Value) -> (f64, f64) {
    (
        check["estimated_prompt_tokens"].as_f64().unwrap(),
        check["reported_prompt_tokens"].as_f64().unwrap(),
    )
}

/// `eaiw sweep --config CONFIG --provider mock --yes`, then `rest`.
fn confirmed<'a>(config: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["sweep", "--config", config, "--provider", "mock", "--yes"];
    a.extend_from_slice(rest);
    a
}

fn sweep_json(dir: &Path) -> Value {
    json_in(dir, &confirmed("sweep.toml", &["--json"]))
}

#[test]
fn a_sweep_finds_the_better_arm_stops_worse_ones_and_estimates_what_it_sends() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let server = MockServer::start();
    let ids = setup(&data, &server, 40);
    let dir = workdir(&server, &ids, "acc");

    // Without --yes and nothing on stdin, nothing is sent.
    let out = eaiw(
        dir.path(),
        &["sweep", "--config", "sweep.toml", "--provider", "mock"],
    )
    .output()
    .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("requests: 320 at most") && text.contains("cached: 0 (0.0 %)"),
        "{text}"
    );
    assert!(text.contains("not confirmed"), "{text}");
    assert_eq!(server.requests(), 0);

    // The same grid from flags: 4 variants × 1 setting × 4 instances.
    let out = eaiw(
        dir.path(),
        &[
            "sweep",
            "--name",
            "byflags",
            "--env",
            "virtualhome",
            "--task",
            "goal_interpretation",
            "--template",
            "fam",
            "--setting",
            "t0:temperature=0",
            "--limit",
            "4",
            "--batch",
            "2",
            "--provider",
            "mock",
        ],
    )
    .output()
    .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("4 arm(s) = 4 variant(s) × 1 setting(s)")
            && text.contains("requests: 16 at most"),
        "{text}"
    );

    let v = sweep_json(dir.path());
    let s = &v["summary"];
    let arms = s["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 8);
    let arm = |name: &str| arms.iter().find(|a| a["arm"] == name).unwrap();
    assert_eq!(s["baseline"], "fam@t0");
    assert_eq!(
        s["winner"], "fam+good@t0",
        "the better variant (tied across settings: the mock ignores them)"
    );
    assert_eq!(arm("fam+good@t0")["rate"], 1.0);
    assert_eq!(arm("fam@t0")["rate"], 0.5);
    // The worse variant stops before the last of the 4 looks, in both settings.
    for a in ["fam+bad@t0", "fam+bad@t1"] {
        let stop = &arm(a)["stopped"];
        assert_eq!(stop["verdict"], "worse", "{a}");
        assert!(stop["look"].as_u64().unwrap() < 4, "{a}: {stop}");
        assert!(arm(a)["scored"].as_u64().unwrap() < 40);
    }
    assert_eq!(arm("fam@t1")["stopped"], Value::Null);
    let mixed = arm("fam+bad+good@t0");
    assert_eq!(
        (
            mixed["rate"].as_f64(),
            mixed["broken"].as_array().unwrap().len()
        ),
        (Some(0.75), 10)
    );
    assert!(arm("fam+good@t0")["fixed"].as_array().unwrap().len() == 20);
    // Requests sent = the mock's count; fewer than the grid's 320.
    let sent = s["requests_sent"].as_u64().unwrap();
    assert_eq!(sent as usize, server.requests());
    assert!(sent < 320, "{sent}");
    // The estimate (words, the loopback server's count) against what it reported.
    let check = &v["estimate_check"];
    let (est, got) = estimated_and_reported(check);
    println!(
        "prompt tokens: estimated {est}, reported {got} over {} requests",
        check["requests"]
    );
    assert_eq!(check["requests"].as_u64().unwrap(), sent);
    assert!((est - got).abs() <= 0.10 * got, "{est} vs {got}");
    assert!(v["estimate"]["prompt_tokens"].as_f64().unwrap() >= got);

    // The grid with a third setting under another name and the `chars/4`
    // rule: what the first sweep asked is cached, and the provider's counts
    // of those prompts scale the rule's estimate of the new setting's.
    let spec = std::fs::read_to_string(dir.path().join("sweep.toml")).unwrap();
    std::fs::write(
        dir.path().join("chars.toml"),
        spec.replace("name = \"acc\"", "name = \"acc4\"")
            .replace("tokenizer = \"words\"", "tokenizer = \"chars/4\"")
            + "[[setting]]\nname = \"t2\"\ntemperature = 0.5\n",
    )
    .unwrap();
    let c = json_in(dir.path(), &confirmed("chars.toml", &["--json"]));
    assert_eq!(c["estimate"]["cached"].as_u64().unwrap(), sent);
    let scale = c["estimate"]["scale"][0].as_f64().unwrap();
    let check = &c["estimate_check"];
    let (est4, got4) = estimated_and_reported(check);
    println!(
        "chars/4 scaled ×{scale:.3}: estimated {est4}, reported {got4} over {} requests (unscaled {:.0})",
        check["requests"],
        est4 / scale
    );
    assert!(check["requests"].as_u64().unwrap() > 0);
    assert!((est4 - got4).abs() <= 0.10 * got4, "{est4} vs {got4}");
    let sent = server.requests() as u64;

    // Another spec under a sweep's name is refused, nothing sent.
    std::fs::write(
        dir.path().join("changed.toml"),
        spec.replace("alpha = 0.05", "alpha = 0.1"),
    )
    .unwrap();
    let out = eaiw(dir.path(), &confirmed("changed.toml", &[]))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("with another spec"));

    // A rerun of a finished sweep sends nothing and reads the same.
    let again = sweep_json(dir.path());
    assert_eq!(again["summary"]["winner"], s["winner"]);
    assert_eq!(server.requests() as u64, sent);

    // The winner's session exports a batch config pinning the variant's own text.
    let winner = arm("fam+good@t0")["session"].as_str().unwrap().to_string();
    ok_in(dir.path(), &["export", &winner, "--out", "best.toml"]);
    let pinned = std::fs::read_to_string(
        dir.path()
            .join("best.templates/virtualhome/goal_interpretation/fam+good.md"),
    )
    .unwrap();
    assert!(
        pinned.contains("name: fam+good\n")
            && pinned.contains("USE-GOLD")
            && !pinned.contains("SAY-NOTHING")
    );
    assert!(!pinned.contains("blocks:"));
    // The batch config runs the winner again: the same requests, all answered from the cache.
    let before = server.requests();
    ok_in(dir.path(), &["batch", "--config", "best.toml"]);
    assert_eq!(server.requests(), before);
    let outputs: Value = serde_json::from_str(
        &std::fs::read_to_string(
            dir.path()
                .join("runs")
                .join(&winner)
                .join("virtualhome_goal_interpretation_outputs.json"),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(outputs.as_array().unwrap().len(), 40);
    // Every arm is a session the ablation table and compare read.
    ok_in(
        dir.path(),
        &[
            "sessions",
            "compare",
            arm("fam@t0")["session"].as_str().unwrap(),
            &winner,
        ],
    );
    let listed = json_in(dir.path(), &vh_goal(&["sessions", "list"], &["--json"]));
    assert!(
        listed.to_string().matches("\"acc.fam").count() >= 8,
        "{listed}"
    );
    let out = eaiw(dir.path(), &["sweep", "--summary", "--name", "acc"])
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    println!("{table}");
    assert!(
        table.contains("stopped worse at look") && table.contains("best arm: fam+good@t0"),
        "{table}"
    );
    tui_shows_the_sweep(dir.path());
}

/// The TUI's tab 8 on the store the sweep wrote: the arms, the winner, an
/// arm selected with the detail pane's keys, drawn as bars.
fn tui_shows_the_sweep(dir: &Path) {
    use eaiw::tui::app::{App, Focus};
    use eaiw::tui::{AppEvent, draw, handle};
    use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
    let library = eaiw::template::Library::scan(&dir.join("templates"));
    let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
    let data = std::sync::Arc::new(EaiData::fetch_and_open().expect("EAI data"));
    let mut app = App::new(data, pair, None, None, library).unwrap();
    app.store = Some(eaiw::session::Store::new(dir.join("sessions")));
    let press =
        |app: &mut App, code| handle(app, AppEvent::Key(KeyEvent::new(code, KeyModifiers::NONE)));
    press(&mut app, KeyCode::Char('8'));
    let text = app.detail_text();
    assert!(
        text.contains("sweep acc:")
            && text.contains("winner fam+good@t0")
            && text.contains("> fam@t0"),
        "{text}"
    );
    app.focus = Focus::Detail;
    press(&mut app, KeyCode::Down);
    assert_eq!(
        app.sweep_arm, 1,
        "Down in the detail pane selects the next arm"
    );
    let second = app.sweeps[0].arms[1].arm.clone();
    assert!(
        app.detail_text().contains(&format!("> {second}")),
        "{}",
        app.detail_text()
    );
    let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(120, 30)).unwrap();
    terminal.draw(|f| draw::draw(f, &app)).unwrap();
    let screen = terminal.backend().to_string();
    assert!(
        screen.contains("8 sweeps") && screen.contains('┃'),
        "{screen}"
    );
}

#[test]
fn a_sweep_killed_with_sigkill_resumes_to_the_same_result() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let server = MockServer::start();
    let ids = setup(&data, &server, 40);
    let dir = workdir(&server, &ids, "killed");
    server.set_latency(Duration::from_millis(30));
    let mut child = spawn_in(dir.path(), &confirmed("sweep.toml", &["--json"]));
    // Kill it in the middle of the second look.
    let state = dir.path().join("sessions/.sweeps/killed.json");
    wait_for("the sweep's progress", 120, || {
        let looks = std::fs::read_to_string(&state)
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .map(|v| v["looks_done"].as_u64().unwrap_or(0));
        looks >= Some(1) && server.requests() >= 90
    });
    kill9(&mut child);
    let at_kill = server.requests();
    server.set_latency(Duration::ZERO);
    let v = sweep_json(dir.path());
    let s = &v["summary"];
    assert_eq!(s["winner"], "fam+good@t0");
    assert_eq!(s["looks_done"], s["looks"]);
    let arms = s["arms"].as_array().unwrap();
    let bad = arms.iter().find(|a| a["arm"] == "fam+bad@t0").unwrap();
    assert_eq!(bad["stopped"]["verdict"], "worse");
    // Nothing answered before the kill was asked again: the second run sent
    // at most the uninterrupted total minus what the first one had answered,
    // plus the requests in flight at the kill (concurrency 4).
    let total: u64 = arms.iter().map(|a| a["scored"].as_u64().unwrap()).sum();
    println!(
        "killed after {at_kill} requests; {} in all for {total} answered instances",
        server.requests()
    );
    assert!(
        server.requests() as u64 <= total + 4,
        "{} > {total} + 4 (killed at {at_kill})",
        server.requests()
    );
}

#[test]
fn the_example_family_lists_its_variants_and_each_renders() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let v = json_in(
        repo,
        &["templates", "variants", "relevance_family", "--json"],
    );
    let names: Vec<&str> = v["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 8);
    assert_eq!(names[0], "relevance_family");
    assert_eq!(names[7], "relevance_family+example+patching+pruning");
    let prompt = |name: &str| {
        let v = json_in(
            repo,
            &vh_goal(&["prompts"], &["--template", name, "--ids", "scene_1_27_2"]),
        );
        v[0]["llm_prompt"].as_str().unwrap().to_string()
    };
    let base = prompt("relevance_family");
    let full = prompt("relevance_family+example+patching+pruning");
    assert!(!base.contains("Worked example") && full.contains("Worked example"));
    assert!(!base.contains("<!--") && !full.contains("<!--"));
    assert!(full.len() > base.len());
}
