//! `eaiw templates list`, `eaiw templates check [PATH...]` and `eaiw
//! templates variants NAME`: the library, every template rendered against
//! every instance of its pair, and the variants of a family.

use super::{Failure, TemplatesCommand};
use crate::data::{EaiData, Pair};
use crate::run::vars::variables;
use crate::template::Library;
use crate::template::library::{DEFAULT_DIR, template_files};
use std::io::Write;
use std::path::{Path, PathBuf};

pub fn run(cmd: &TemplatesCommand, out: &mut impl Write) -> Result<(), Failure> {
    match cmd {
        TemplatesCommand::List => list(out),
        TemplatesCommand::Check { paths } => check(paths, out),
        TemplatesCommand::Variants {
            name,
            env,
            task,
            json,
        } => variants(name, *env, *task, *json, out),
    }
}

fn variants(
    name: &str,
    env: Option<crate::data::Env>,
    task: Option<crate::data::Task>,
    json: bool,
    out: &mut impl Write,
) -> Result<(), Failure> {
    let lib = Library::scan(Path::new(DEFAULT_DIR));
    let found: Vec<_> = lib
        .templates
        .iter()
        .filter(|t| t.meta.name == name)
        .filter(|t| env.is_none_or(|e| t.meta.pair.env == e))
        .filter(|t| task.is_none_or(|k| t.meta.pair.task == k))
        .collect();
    let family = match found.as_slice() {
        [one] => *one,
        [] => {
            return Err(Failure::input(format!(
                "no template `{name}` in {DEFAULT_DIR}/ (`eaiw templates list` shows them)"
            )));
        }
        many => {
            let pairs: Vec<String> = many.iter().map(|t| t.meta.pair.to_string()).collect();
            return Err(Failure::input(format!(
                "`{name}` is a template of {}; say which with --env and --task",
                pairs.join(" and ")
            )));
        }
    };
    let all = family.variants();
    let blocks_of = |t: &crate::template::Template| {
        t.variant.as_ref().map(|v| v.on.clone()).unwrap_or_default()
    };
    if json {
        let rows: Vec<serde_json::Value> = all
            .iter()
            .map(|t| serde_json::json!({"name": t.meta.name, "blocks": blocks_of(t)}))
            .collect();
        let v = serde_json::json!({
            "family": name,
            "pair": family.meta.pair.to_string(),
            "file": family.file,
            "blocks": family.variant.as_ref().map(|v| v.blocks.clone()).unwrap_or_default(),
            "variants": rows,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} ({}): {} variant(s)",
        family.file,
        family.meta.pair,
        all.len()
    )?;
    for t in &all {
        let on = blocks_of(t);
        writeln!(
            out,
            "  {:<40} {}",
            t.meta.name,
            if on.is_empty() {
                "(no blocks)".to_string()
            } else {
                on.join(", ")
            }
        )?;
    }
    Ok(())
}

fn list(out: &mut impl Write) -> Result<(), Failure> {
    let lib = Library::scan(Path::new(DEFAULT_DIR));
    writeln!(
        out,
        "{:<28} {:<38} {:<10} description",
        "name", "pair", "parent"
    )?;
    for pair in Pair::all() {
        writeln!(
            out,
            "{:<28} {:<38} {:<10} the organizers' prompt, verbatim from the package",
            "official",
            pair.to_string(),
            "-"
        )?;
        for t in lib.for_pair(pair) {
            let family = t.variant.as_ref().map_or(String::new(), |v| {
                format!(
                    " [family: {} variants, `eaiw templates variants {}`]",
                    1 << v.blocks.len(),
                    v.family
                )
            });
            writeln!(
                out,
                "{:<28} {:<38} {:<10} {}{family}",
                t.meta.name,
                pair.to_string(),
                t.meta.parent.as_deref().unwrap_or("-"),
                t.meta.description
            )?;
        }
    }
    for e in &lib.errors {
        writeln!(out, "broken: {e}")?;
    }
    Ok(())
}

fn check(paths: &[PathBuf], out: &mut impl Write) -> Result<(), Failure> {
    let files: Vec<PathBuf> = if paths.is_empty() {
        template_files(Path::new(DEFAULT_DIR))
    } else {
        paths
            .iter()
            .flat_map(|p| {
                if p.is_dir() {
                    template_files(p)
                } else {
                    vec![p.clone()]
                }
            })
            .collect()
    };
    let lib = Library::from_files(&files);
    let mut problems: Vec<String> = lib.errors.iter().map(ToString::to_string).collect();
    let data = EaiData::fetch_and_open()?;
    for pair in Pair::all() {
        // A family is checked in every variant.
        let templates: Vec<_> = lib.for_pair(pair).flat_map(|t| t.variants()).collect();
        if templates.is_empty() {
            continue;
        }
        let set = data.pair(pair)?;
        let vars = variables(&data, pair)?;
        let mut rendered = vec![0usize; templates.len()];
        for inst in set.iter() {
            let v = vars.compute(inst)?;
            for (k, t) in templates.iter().enumerate() {
                match t.render(&inst.id.to_string(), &v) {
                    Ok(_) => rendered[k] += 1,
                    Err(e) => problems.push(e.to_string()),
                }
            }
        }
        for (k, t) in templates.iter().enumerate() {
            let variant = match &t.variant {
                Some(_) => format!(" as {}", t.meta.name),
                None => String::new(),
            };
            writeln!(
                out,
                "ok  {}{variant} ({pair}): rendered {}/{} instances",
                t.file,
                rendered[k],
                set.len()
            )?;
        }
    }
    for p in &problems {
        eprintln!("error: {p}");
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(Failure::input(format!(
            "{} template problem(s); see above",
            problems.len()
        )))
    }
}
