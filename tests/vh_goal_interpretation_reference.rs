//! VirtualHome goal interpretation has no pre-generated prompts in the package,
//! so this test makes some: it runs the organizers' own generator (from the
//! pinned wheel, unpacked under the target dir, in a venv with numpy, with
//! PYTHONHASHSEED=0) and compares its prompts with our `official` rendering.
//! Python sets of strings (relation → objects, property lists) iterate in
//! hash order, so the comparison sorts the items of `[...]` lists and
//! `{'...'}` sets and compares lines as a multiset; the byte-exact count is
//! printed.

use eaiw::data::{EaiData, Env, Pair, Task, cache_dir, wheel_path};
use eaiw::run::vars::variables;
use eaiw::template::official::organizers_template;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

const GENERATE: &str = r#"
import sys, types
root = sys.argv[1] + "/virtualhome_eval"
sys.path.insert(0, sys.argv[1])
from virtualhome_eval.evaluation.goal_interpretation.scripts.generate_prompts import generate_prompts
args = types.SimpleNamespace(resource_dir=root + "/resources", output_dir=sys.argv[2],
    dataset_dir=root + "/dataset", evaluation_dir=root + "/evaluation", scene_id=1)
generate_prompts(args)
"#;

const UNPACK: &str = r#"
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    z.extractall(sys.argv[2], [m for m in z.namelist() if m.startswith("virtualhome_eval/")])
"#;

fn sort_items(line: &str, open: char, close: char) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(i) = rest.find(open) {
        let Some(j) = rest[i + 1..].find([open, close]).map(|j| i + 1 + j) else {
            break;
        };
        out.push_str(&rest[..=i]);
        if rest[j..].starts_with(close) && (open == '[' || rest[i + 1..j].starts_with('\'')) {
            let mut items: Vec<&str> = rest[i + 1..j].split(", ").collect();
            items.sort_unstable();
            out.push_str(&items.join(", "));
            rest = &rest[j..];
        } else {
            rest = &rest[i + 1..];
        }
    }
    out.push_str(rest);
    out
}

fn normalized(text: &str) -> Vec<String> {
    let mut lines: Vec<String> = text
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| sort_items(&sort_items(l, '[', ']'), '{', '}'))
        .collect();
    lines.sort();
    lines
}

fn run(cmd: &mut Command) -> Result<(), String> {
    let out = cmd.output().map_err(|e| e.to_string())?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

/// The organizers' prompts, generated once per target dir.
fn reference(wheel: &Path) -> Result<PathBuf, String> {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("vh-gi-reference");
    let out = dir.join("out").join("helm_prompt.json");
    if out.exists() {
        return Ok(out);
    }
    let venv = dir.join("venv");
    let python = venv.join("bin").join("python");
    if !python.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
        run(Command::new(&python).args(["-m", "pip", "install", "-q", "numpy<3"]))?;
    }
    let pkg = dir.join("pkg");
    if !pkg.join("unpacked.ok").exists() {
        run(Command::new(&python)
            .args(["-c", UNPACK])
            .arg(wheel)
            .arg(&pkg))?;
        std::fs::write(pkg.join("unpacked.ok"), "").map_err(|e| e.to_string())?;
    }
    std::fs::create_dir_all(dir.join("out")).map_err(|e| e.to_string())?;
    run(Command::new(&python)
        .env("PYTHONHASHSEED", "0")
        .args(["-c", GENERATE])
        .arg(&pkg)
        .arg(dir.join("out")))?;
    Ok(out)
}

#[test]
fn official_goal_interpretation_prompts_match_the_organizers_generator() {
    let data = EaiData::fetch_and_open().expect("EAI data");
    let wheel = wheel_path(&cache_dir().unwrap());
    let path = match reference(&wheel) {
        Ok(p) => p,
        Err(e) => {
            return common::missing(
                &format!("the organizers' generator ({e})"),
                "python3 with venv, and numpy from PyPI once",
            )
            .unwrap_or(());
        }
    };
    #[derive(serde::Deserialize)]
    struct Entry {
        identifier: String,
        llm_prompt: String,
    }
    let theirs: Vec<Entry> =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let pair = Pair::new(Env::VirtualHome, Task::GoalInterpretation);
    let organizers = organizers_template(&data, pair).unwrap().unwrap();
    let vars = variables(&data, pair).unwrap();
    let set = data.pair(pair).unwrap();
    assert_eq!(theirs.len(), set.len());
    let (mut exact, mut up_to_order) = (0, 0);
    let mut differ = Vec::new();
    for t in &theirs {
        let inst = set.find(&t.identifier).unwrap();
        let ours = organizers
            .render(&t.identifier, &vars.compute(inst).unwrap())
            .unwrap();
        exact += usize::from(ours == t.llm_prompt);
        if normalized(&ours) == normalized(&t.llm_prompt) {
            up_to_order += 1;
        } else {
            differ.push(t.identifier.clone());
        }
    }
    println!(
        "virtualhome goal_interpretation: byte-exact {exact}/{n}, equal up to set order {up_to_order}/{n}",
        n = theirs.len()
    );
    assert!(differ.is_empty(), "differ beyond set order: {differ:?}");
}
