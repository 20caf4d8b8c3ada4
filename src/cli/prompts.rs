//! `eaiw prompts`: a template rendered for instances, in the official
//! prompt-file shape `[{"identifier", "llm_prompt"}]`, identifiers in the
//! package form the official evaluator expects for the pair (`27_2`,
//! `scene_1_27_2` for VirtualHome subgoal decomposition, BEHAVIOR demo names).
//! `official` gives the package's user prompt alone, as its prompt files do; a
//! template with a system part gives system, blank line, user.

use super::{Failure, PromptsArgs};
use crate::data::{EaiData, Instance, Pair};
use crate::run::vars::variables;
use crate::template::select::{Choice, OFFICIAL};
use crate::template::{Library, library::DEFAULT_DIR};
use std::io::Write;
use std::path::Path;

pub fn run(args: &PromptsArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    let data = EaiData::fetch_and_open()?;
    let set = data.pair(pair)?;
    let lib = Library::scan(Path::new(DEFAULT_DIR));
    let choice = Choice::resolve(&data, &lib, pair, &args.template).map_err(|e| {
        if args.template == OFFICIAL {
            Failure::other(e)
        } else {
            Failure::input(e)
        }
    })?;
    let vars = variables(&data, pair)?;
    let instances: Vec<&Instance> = if args.ids.is_empty() {
        set.iter().collect()
    } else {
        args.ids
            .iter()
            .map(|id| set.find(id))
            .collect::<Result<_, _>>()?
    };
    let mut entries = Vec::with_capacity(instances.len());
    for inst in instances {
        let p = choice.render(&vars, inst).map_err(Failure::other)?;
        // The package's prompt files hold the user prompt alone; so does `official`.
        let text = if choice.is_official() {
            p.user
        } else {
            p.joined()
        };
        entries.push(entry(inst, pair, &text));
    }
    let json = serde_json::to_string_pretty(&entries).map_err(|e| Failure::other(e.to_string()))?;
    match &args.out {
        Some(path) => crate::atomic::write(path, (json + "\n").as_bytes())
            .map_err(|e| Failure::other(format!("writing {}: {e}", path.display())))?,
        None => writeln!(out, "{json}")?,
    }
    Ok(())
}

fn entry(inst: &Instance, pair: Pair, prompt: &str) -> serde_json::Value {
    serde_json::json!({
        "identifier": inst.id.package_form(pair.task),
        "llm_prompt": prompt,
    })
}
