//! `eaiw show`: one instance's inputs and ground truth, readable or as JSON.

use super::{Failure, ShowArgs};
use crate::data::describe::{render, render_prompt};
use crate::data::{EaiData, Instance, Pair, VhScene};
use serde_json::{Value, json};
use std::io::Write;

pub fn run(args: &ShowArgs, out: &mut impl Write) -> Result<(), Failure> {
    let pair = Pair::new(args.pair.env, args.pair.task);
    let data = EaiData::open_cached()?;
    let set = data.pair(pair)?;
    let inst = set.find(&args.id)?;
    let scene = match inst.data.vh_script() {
        Some(s) => Some(data.vh_scene(&s.file_id)?),
        None => None,
    };
    if args.json {
        let doc = to_json(pair, inst, scene.as_ref());
        serde_json::to_writer_pretty(&mut *out, &doc)?;
        writeln!(out)?;
        return Ok(());
    }
    let mut text = String::new();
    render(&mut text, pair, inst, scene.as_ref());
    if args.prompt {
        render_prompt(&mut text, inst);
    }
    out.write_all(text.as_bytes())?;
    Ok(())
}

fn to_json(pair: Pair, inst: &Instance, scene: Option<&VhScene>) -> Value {
    let mut doc = json!({
        "env": pair.env,
        "task": pair.task,
        "identifier": inst.id.to_string(),
        "package_identifier": inst.id.package_form(pair.task),
        "task_name": inst.task_name,
        "instruction": inst.instruction,
        "official_prompt": inst.official_prompt,
        "data": inst.data,
    });
    if let Some(scene) = scene {
        let ids = scene.relevant_ids();
        let objects: Vec<_> = ids
            .iter()
            .filter_map(|&id| scene.initial.node(id))
            .collect();
        let relations: Vec<_> = scene.initial_edges_among(&ids).collect();
        doc["relevant_objects"] = json!(objects);
        doc["initial_relations"] = json!(relations);
    }
    doc
}
