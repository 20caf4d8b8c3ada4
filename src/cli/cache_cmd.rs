//! `eaiw cache stats` and `eaiw cache clear`: the LLM response cache
//! (`$EAIW_LLM_CACHE`, else `<cache dir>/eaiw/llm-cache.sqlite3`).

use super::Failure;
use crate::llm::cache::{Cache, default_cache_file};
use std::io::Write;
use std::path::PathBuf;

fn cache_file() -> Result<PathBuf, Failure> {
    default_cache_file().ok_or_else(|| {
        Failure::other(format!(
            "no cache folder on this system; set {} to a file path",
            crate::llm::cache::CACHE_FILE_ENV
        ))
    })
}

pub fn stats(json: bool, out: &mut impl Write) -> Result<(), Failure> {
    let file = cache_file()?;
    if !file.exists() {
        if json {
            let empty = serde_json::json!({"file": file, "entries": 0, "bytes": 0, "by_model": [],
                                           "oldest_unix": null, "newest_unix": null});
            writeln!(out, "{empty}")?;
        } else {
            writeln!(
                out,
                "No response cache yet ({} does not exist).",
                file.display()
            )?;
        }
        return Ok(());
    }
    let s = Cache::open(&file)
        .and_then(|c| c.stats())
        .map_err(|e| Failure::other(e.to_string()))?;
    if json {
        writeln!(
            out,
            "{}",
            serde_json::to_string(&s).expect("stats serialise")
        )?;
        return Ok(());
    }
    writeln!(out, "{}", s.file.display())?;
    writeln!(
        out,
        "{} cached replies, {:.1} MiB",
        s.entries,
        s.bytes as f64 / (1024.0 * 1024.0)
    )?;
    for (base_url, model, n) in &s.by_model {
        writeln!(out, "  {n:>7}  {model}  ({base_url})")?;
    }
    Ok(())
}

pub fn clear(out: &mut impl Write) -> Result<(), Failure> {
    let file = cache_file()?;
    if !file.exists() {
        writeln!(out, "Nothing to clear: {} does not exist.", file.display())?;
        return Ok(());
    }
    let n = Cache::open(&file)
        .and_then(|c| c.clear())
        .map_err(|e| Failure::other(e.to_string()))?;
    writeln!(out, "Cleared {n} cached replies from {}.", file.display())?;
    Ok(())
}
