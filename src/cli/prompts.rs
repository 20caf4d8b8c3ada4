//! `eaiw prompts`: a template rendered for instances, in the official
//! prompt-file shape `[{"identifier", "llm_prompt"}]`, identifiers in the
//! package form the official evaluator expects for the pair (`27_2`,
//! `scene_1_27_2` for VirtualHome subgoal decomposition, BEHAVIOR demo names).
//! `official` gives the package's user prompt alone, as its prompt files do; a
//! template with a system part gives system, blank line, user.

use super::{Failure, PromptsArgs};
use crate::data::{EaiData, Instance, Pair};
use crate::template::official::{official_prompt, organizers_template};
use crate::template::{Library, Variables, library::DEFAULT_DIR};
use std::io::Write;
use std::path::Path;

pub fn run(args: &PromptsArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    let data = EaiData::fetch_and_open()?;
    let set = data.pair(pair)?;
    let lib = Library::scan(Path::new(DEFAULT_DIR));
    if args.template != "official"
        && let Some(e) = lib.errors.iter().find(|e| {
            Path::new(&e.at.file)
                .file_stem()
                .is_some_and(|s| s == args.template.as_str())
        })
    {
        return Err(Failure::input(e.to_string()));
    }
    let vars = Variables::new(&data, pair)?;
    let instances: Vec<&Instance> = if args.ids.is_empty() {
        set.iter().collect()
    } else {
        args.ids
            .iter()
            .map(|id| set.find(id))
            .collect::<Result<_, _>>()?
    };
    let organizers_cache;
    let mut entries = Vec::with_capacity(instances.len());
    if args.template == "official" {
        organizers_cache =
            organizers_template(&data, pair).map_err(|e| Failure::other(e.to_string()))?;
        for inst in instances {
            let p = official_prompt(organizers_cache.as_ref(), inst, || vars.compute(inst))
                .map_err(Failure::other)?;
            // The package's prompt files hold the user prompt alone; so does ours.
            entries.push(entry(inst, pair, &p.user));
        }
    } else {
        let t = lib.find(pair, &args.template).ok_or_else(|| {
            let names: Vec<&str> = lib.for_pair(pair).map(|t| t.meta.name.as_str()).collect();
            Failure::input(format!(
                "no template `{}` for {pair} in {DEFAULT_DIR}/; have: official{}{}",
                args.template,
                if names.is_empty() { "" } else { ", " },
                names.join(", ")
            ))
        })?;
        for inst in instances {
            let v = vars.compute(inst)?;
            let p = t
                .render(&inst.id.to_string(), &v)
                .map_err(|e| Failure::other(e.to_string()))?;
            entries.push(entry(inst, pair, &p.joined()));
        }
    }
    let json = serde_json::to_string_pretty(&entries).map_err(|e| Failure::other(e.to_string()))?;
    match &args.out {
        Some(path) => std::fs::write(path, json + "\n")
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
