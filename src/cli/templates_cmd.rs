//! `eaiw templates list` and `eaiw templates check [PATH...]`: the library, and
//! every template rendered against every instance of its pair.

use super::{Failure, TemplatesCommand};
use crate::data::{EaiData, Pair};
use crate::template::library::{DEFAULT_DIR, template_files};
use crate::template::{Library, Variables};
use std::io::Write;
use std::path::{Path, PathBuf};

pub fn run(cmd: &TemplatesCommand, out: &mut impl Write) -> Result<(), Failure> {
    match cmd {
        TemplatesCommand::List => list(out),
        TemplatesCommand::Check { paths } => check(paths, out),
    }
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
            writeln!(
                out,
                "{:<28} {:<38} {:<10} {}",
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
        let templates: Vec<_> = lib.for_pair(pair).collect();
        if templates.is_empty() {
            continue;
        }
        let set = data.pair(pair)?;
        let vars = Variables::new(&data, pair)?;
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
            writeln!(
                out,
                "ok  {} ({pair}): rendered {}/{} instances",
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
