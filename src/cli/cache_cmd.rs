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
    match Cache::open(&file).and_then(|c| c.clear()) {
        Ok(n) => writeln!(out, "Cleared {n} cached replies from {}.", file.display())?,
        Err(e) => {
            // A file SQLite cannot read as a cache holds nothing usable:
            // remove it with its journal files (a fresh one is made on use).
            for f in [file.clone(), sibling(&file, "-wal"), sibling(&file, "-shm")] {
                match std::fs::remove_file(&f) {
                    Ok(()) => {}
                    Err(r) if r.kind() == std::io::ErrorKind::NotFound => {}
                    Err(r) => {
                        return Err(Failure::other(format!(
                            "{e}; removing {} failed too: {r}",
                            f.display()
                        )));
                    }
                }
            }
            writeln!(
                out,
                "The cache file could not be read ({e}); removed {} and its -wal/-shm files.",
                file.display()
            )?;
        }
    }
    Ok(())
}

/// `file` with `suffix` appended to its name (SQLite's `-wal` / `-shm`).
fn sibling(file: &std::path::Path, suffix: &str) -> PathBuf {
    let mut name = file.as_os_str().to_os_string();
    name.push(suffix);
    PathBuf::from(name)
}
