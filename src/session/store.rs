//! The store on disk: `<dir>/<name>/meta.json` (atomic replace) and
//! `<dir>/<name>/records.jsonl` (append-only, one record a line, each written
//! with one `write_all` as it arrives). Loading tolerates a truncated last
//! line (a crash mid-write) and names the file and line of anything else
//! corrupt; reopening a session for a resume first cuts such a partial line.

use super::error::SessionError;
use super::lock::SessionLock;
use super::meta::SessionMeta;
use super::record::SessionRecord;
use crate::task::outputs::OutputEntry;
use std::collections::{HashMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Overrides the sessions directory (default `sessions/` in the current directory).
pub const SESSIONS_ENV: &str = "EAIW_SESSIONS";

const META: &str = "meta.json";
const RECORDS: &str = "records.jsonl";
/// Where archived sessions go (a dot name: never listed, never a session name).
pub const ARCHIVE: &str = ".archive";

/// A directory of sessions.
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
}

/// A loaded session.
#[derive(Debug, Clone)]
pub struct Session {
    pub meta: SessionMeta,
    /// Every record in file order (a resumed or rerun instance may appear more than once).
    pub records: Vec<SessionRecord>,
    /// The 1-based line of a truncated last record that was dropped (crash mid-write).
    pub truncated_line: Option<usize>,
}

impl Session {
    /// The latest record of each instance, in the order instances first appear.
    pub fn latest(&self) -> Vec<&SessionRecord> {
        let mut order: Vec<&str> = Vec::new();
        let mut last: HashMap<&str, &SessionRecord> = HashMap::new();
        for r in &self.records {
            if last.insert(r.identifier.as_str(), r).is_none() {
                order.push(r.identifier.as_str());
            }
        }
        order.into_iter().map(|id| last[id]).collect()
    }

    /// Instances that have a reply: a resume does not ask for them again.
    pub fn done(&self) -> HashSet<String> {
        self.records
            .iter()
            .filter(|r| r.has_reply())
            .map(|r| r.identifier.clone())
            .collect()
    }

    /// The latest reply of each instance as an outputs-file entry (package-form
    /// identifiers), instances without a reply left out, in the order of the
    /// planned instance set (then arrival order), so an interrupted and an
    /// uninterrupted run give the same file.
    pub fn outputs(&self) -> Vec<OutputEntry> {
        let rank: HashMap<&str, usize> = self
            .meta
            .instances
            .iter()
            .enumerate()
            .map(|(i, id)| (id.as_str(), i))
            .collect();
        let mut latest = self.latest();
        latest.sort_by_key(|r| {
            rank.get(r.identifier.as_str())
                .copied()
                .unwrap_or(usize::MAX)
        });
        latest
            .into_iter()
            .filter_map(|r| {
                r.scored_output().map(|text| OutputEntry {
                    identifier: r.output_id.clone(),
                    llm_output: Some(text.to_string()),
                })
            })
            .collect()
    }
}

/// Appends records to a session and replaces its metadata.
#[derive(Debug)]
pub struct SessionWriter {
    dir: PathBuf,
    meta: SessionMeta,
    records: File,
    /// Held while this writer lives: a second process is refused.
    _lock: SessionLock,
}

impl SessionWriter {
    pub fn name(&self) -> &str {
        &self.meta.name
    }

    /// The session's directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn meta(&self) -> &SessionMeta {
        &self.meta
    }

    /// Appends one record as one line.
    pub fn append(&mut self, record: &SessionRecord) -> Result<(), SessionError> {
        let path = self.dir.join(RECORDS);
        let mut line = serde_json::to_string(record).map_err(|e| SessionError::CorruptMeta {
            path: path.clone(),
            message: format!("cannot serialize a record: {e}"),
        })?;
        line.push('\n');
        self.records
            .write_all(line.as_bytes())
            .map_err(SessionError::io(path))
    }

    /// Changes the metadata and writes it atomically (stamping `updated_ms`).
    pub fn update_meta(&mut self, f: impl FnOnce(&mut SessionMeta)) -> Result<(), SessionError> {
        f(&mut self.meta);
        self.meta.updated_ms = crate::clock::now_ms();
        write_meta(&self.dir, &self.meta)
    }
}

fn write_meta(dir: &Path, meta: &SessionMeta) -> Result<(), SessionError> {
    let path = dir.join(META);
    let text = serde_json::to_string_pretty(meta).map_err(|e| SessionError::CorruptMeta {
        path: path.clone(),
        message: format!("cannot serialize: {e}"),
    })?;
    crate::atomic::write(&path, (text + "\n").as_bytes()).map_err(SessionError::io(path))
}

/// The store-wide folder of annotation flags (not a session name).
pub const FLAGS_DIR: &str = "flags";

/// Checks a session name: letters, digits, `-`, `_`, `.`, not starting with
/// `.`, and not the flags folder.
pub fn check_name(name: &str) -> Result<(), SessionError> {
    let ok = !name.is_empty()
        && !name.starts_with('.')
        && name != FLAGS_DIR
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(SessionError::BadName(name.to_string()))
    }
}

/// `text` as a part of a session name: every character `check_name` would
/// refuse (or that could start a hidden name) becomes `-`. Templates, outputs
/// files and prompt files name sessions through it.
pub fn name_part(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

impl Store {
    pub fn new(dir: impl Into<PathBuf>) -> Store {
        Store { dir: dir.into() }
    }

    /// `$EAIW_SESSIONS`, else `sessions` (relative to the current directory).
    pub fn default_dir() -> PathBuf {
        match std::env::var_os(SESSIONS_ENV) {
            Some(p) if !p.is_empty() => PathBuf::from(p),
            _ => PathBuf::from("sessions"),
        }
    }

    /// The store at `dir`, or the default one.
    pub fn at(dir: Option<&Path>) -> Store {
        Store::new(dir.map_or_else(Store::default_dir, Path::to_path_buf))
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The directory of session `name`.
    pub fn session_dir(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    pub fn exists(&self, name: &str) -> bool {
        self.session_dir(name).join(META).is_file()
    }

    /// Whether a live process is writing session `name` (holds its lock).
    pub fn held(&self, name: &str) -> bool {
        super::lock::held(&self.session_dir(name))
    }

    /// Creates session `meta.name` (an error if it exists) and opens it for appending.
    pub fn create(&self, meta: SessionMeta) -> Result<SessionWriter, SessionError> {
        check_name(&meta.name)?;
        std::fs::create_dir_all(&self.dir).map_err(SessionError::io(&self.dir))?;
        let dir = self.session_dir(&meta.name);
        if let Err(e) = std::fs::create_dir(&dir) {
            return Err(if e.kind() == std::io::ErrorKind::AlreadyExists {
                SessionError::Exists {
                    name: meta.name.clone(),
                    dir: self.dir.clone(),
                }
            } else {
                SessionError::Io {
                    path: dir,
                    source: e,
                }
            });
        }
        let lock = SessionLock::acquire(&dir, &meta.name)?;
        let records = open_append(&dir.join(RECORDS))?;
        write_meta(&dir, &meta)?;
        Ok(SessionWriter {
            dir,
            meta,
            records,
            _lock: lock,
        })
    }

    /// Opens an existing session to add records (a resume): takes its lock
    /// (refused while another live process holds it), loads it, cuts a
    /// truncated last line so the next record starts on a line of its own.
    pub fn reopen(&self, name: &str) -> Result<(SessionWriter, Session), SessionError> {
        let (dir, lock) = self.take(name)?;
        let session = self.load(name)?;
        let path = dir.join(RECORDS);
        let bytes = std::fs::read(&path).map_err(SessionError::io(&path))?;
        let keep = if session.truncated_line.is_some() {
            bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1)
        } else {
            bytes.len()
        };
        if keep < bytes.len() {
            let f = OpenOptions::new()
                .write(true)
                .open(&path)
                .map_err(SessionError::io(&path))?;
            f.set_len(keep as u64).map_err(SessionError::io(&path))?;
        }
        let mut records = open_append(&path)?;
        if keep > 0 && bytes[keep - 1] != b'\n' {
            // A complete last record whose newline was never written.
            records.write_all(b"\n").map_err(SessionError::io(&path))?;
        }
        Ok((
            SessionWriter {
                dir,
                meta: session.meta.clone(),
                records,
                _lock: lock,
            },
            session,
        ))
    }

    /// Loads session `name`.
    pub fn load(&self, name: &str) -> Result<Session, SessionError> {
        check_name(name)?;
        let dir = self.session_dir(name);
        let meta_path = dir.join(META);
        if !meta_path.is_file() {
            return Err(SessionError::NotFound {
                name: name.to_string(),
                dir: self.dir.clone(),
            });
        }
        let meta = read_meta(&meta_path)?;
        let path = dir.join(RECORDS);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(SessionError::Io { path, source: e }),
        };
        let (records, truncated_line) = parse_records(&bytes, &path)?;
        Ok(Session {
            meta,
            records,
            truncated_line,
        })
    }

    /// Replaces the metadata of an existing session (atomically), e.g. after
    /// its summary was recomputed for new flags.
    pub fn save_meta(&self, meta: &SessionMeta) -> Result<(), SessionError> {
        check_name(&meta.name)?;
        write_meta(&self.session_dir(&meta.name), meta)
    }

    /// Moves session `name` under `<store>/.archive/` (one rename, so it is
    /// either here or there), out of listings; refused while a live process
    /// writes it. Returns where it went (`name-2`, … when that name is taken).
    pub fn archive(&self, name: &str) -> Result<PathBuf, SessionError> {
        let (dir, lock) = self.take(name)?;
        let archive = self.dir.join(ARCHIVE);
        std::fs::create_dir_all(&archive).map_err(SessionError::io(&archive))?;
        let to = (1..)
            .map(|n| match n {
                1 => archive.join(name),
                n => archive.join(format!("{name}-{n}")),
            })
            .find(|p| !p.exists())
            .expect("an unused name");
        std::fs::rename(&dir, &to).map_err(SessionError::io(&dir))?;
        drop(lock);
        let _ = std::fs::remove_file(to.join(super::lock::LOCK));
        Ok(to)
    }

    /// Deletes session `name` and its records; refused while a live process
    /// writes it. The directory is first renamed aside, so a failure part-way
    /// never leaves a half session that lists.
    pub fn delete(&self, name: &str) -> Result<(), SessionError> {
        let (dir, lock) = self.take(name)?;
        let aside = self.dir.join(format!(".deleting-{name}"));
        std::fs::rename(&dir, &aside).map_err(SessionError::io(&dir))?;
        drop(lock);
        std::fs::remove_dir_all(&aside).map_err(SessionError::io(&aside))
    }

    /// Session `name`'s directory with its lock held (an error when it does
    /// not exist or a live process writes it).
    fn take(&self, name: &str) -> Result<(PathBuf, SessionLock), SessionError> {
        check_name(name)?;
        let dir = self.session_dir(name);
        if !dir.join(META).is_file() {
            return Err(SessionError::NotFound {
                name: name.to_string(),
                dir: self.dir.clone(),
            });
        }
        let lock = SessionLock::acquire(&dir, name)?;
        Ok((dir, lock))
    }

    /// The metadata of every session, oldest first; an unreadable one is its error.
    pub fn list(&self) -> Result<Vec<Result<SessionMeta, SessionError>>, SessionError> {
        let entries = match std::fs::read_dir(&self.dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => {
                return Err(SessionError::Io {
                    path: self.dir.clone(),
                    source: e,
                });
            }
        };
        let mut out: Vec<Result<SessionMeta, SessionError>> = entries
            .flatten()
            // Dot names are never sessions: the archive, a delete under way.
            .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
            .map(|e| e.path().join(META))
            .filter(|p| p.is_file())
            .map(|p| read_meta(&p))
            .collect();
        out.sort_by_key(|m| match m {
            Ok(m) => (0, m.created_ms, m.name.clone()),
            Err(e) => (1, 0, e.to_string()),
        });
        Ok(out)
    }
}

fn open_append(path: &Path) -> Result<File, SessionError> {
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(SessionError::io(path))
}

/// Reads `meta.json`. A session is named by its directory: a copied
/// directory whose file still says the old name gets the directory's name.
fn read_meta(path: &Path) -> Result<SessionMeta, SessionError> {
    let text = std::fs::read_to_string(path).map_err(SessionError::io(path))?;
    let mut meta: SessionMeta =
        serde_json::from_str(&text).map_err(|e| SessionError::CorruptMeta {
            path: path.to_path_buf(),
            message: format!("line {}, column {}: {e}", e.line(), e.column()),
        })?;
    if let Some(dir) = path
        .parent()
        .and_then(Path::file_name)
        .and_then(|n| n.to_str())
    {
        meta.name = dir.to_string();
    }
    Ok(meta)
}

/// Parses `records.jsonl`: every complete line must be a record; a last line
/// without its newline that does not parse is a crash mid-write, dropped and
/// reported by line number.
fn parse_records(
    bytes: &[u8],
    path: &Path,
) -> Result<(Vec<SessionRecord>, Option<usize>), SessionError> {
    let mut records = Vec::new();
    let complete = bytes.last().is_none_or(|&b| b == b'\n');
    let lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    // `split` yields an empty piece after a final newline.
    let n = if complete {
        lines.len() - 1
    } else {
        lines.len()
    };
    for (i, line) in lines.iter().take(n).enumerate() {
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let last_partial = !complete && i + 1 == n;
        let parsed = std::str::from_utf8(line)
            .map_err(|e| e.to_string())
            .and_then(|s| serde_json::from_str::<SessionRecord>(s).map_err(|e| e.to_string()));
        match parsed {
            Ok(r) => records.push(r),
            Err(_) if last_partial => return Ok((records, Some(i + 1))),
            Err(message) => {
                return Err(SessionError::Corrupt {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message,
                });
            }
        }
    }
    Ok((records, None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{Env, Pair, Task};
    use crate::session::meta::{Source, TemplateInfo};

    fn meta(name: &str) -> SessionMeta {
        SessionMeta::new(
            name,
            Pair::new(Env::VirtualHome, Task::GoalInterpretation),
            Source::Run,
            TemplateInfo::imported(),
        )
    }

    fn record(id: &str) -> SessionRecord {
        SessionRecord::failed(id.into(), id.into(), "x".into(), 1)
    }

    fn store_with(lines: &[&str]) -> (tempfile::TempDir, Store) {
        let dir = tempfile::tempdir().unwrap();
        let store = Store::new(dir.path());
        let mut w = store.create(meta("s")).unwrap();
        for id in lines {
            w.append(&record(id)).unwrap();
        }
        (dir, store)
    }

    fn records_file(store: &Store) -> PathBuf {
        store.session_dir("s").join(RECORDS)
    }

    #[test]
    fn a_truncated_last_line_is_dropped_and_reported_then_cut_on_reopen() {
        let (_d, store) = store_with(&["a", "b"]);
        let path = records_file(&store);
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{\"identifier\":\"c\",\"outp");
        std::fs::write(&path, &text).unwrap();
        let s = store.load("s").unwrap();
        assert_eq!(s.records.len(), 2);
        assert_eq!(s.truncated_line, Some(3));
        let (mut w, _) = store.reopen("s").unwrap();
        w.append(&record("c")).unwrap();
        let s = store.load("s").unwrap();
        let ids: Vec<_> = s.records.iter().map(|r| r.identifier.as_str()).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        assert_eq!(s.truncated_line, None);
    }

    #[test]
    fn a_complete_last_record_without_its_newline_is_kept() {
        let (_d, store) = store_with(&["a"]);
        let path = records_file(&store);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.trim_end()).unwrap();
        assert_eq!(store.load("s").unwrap().records.len(), 1);
        let (mut w, _) = store.reopen("s").unwrap();
        w.append(&record("b")).unwrap();
        assert_eq!(store.load("s").unwrap().records.len(), 2);
    }

    #[test]
    fn corruption_before_the_last_line_names_file_and_line() {
        let (_d, store) = store_with(&["a", "b", "c"]);
        let path = records_file(&store);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines: Vec<&str> = text.lines().collect();
        lines[1] = "{not json";
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let e = store.load("s").unwrap_err().to_string();
        assert!(e.contains("records.jsonl:2:"), "{e}");
        // A complete (newline-terminated) bad last line is corruption too, not a crash.
        std::fs::write(&path, text.clone() + "garbage\n").unwrap();
        let e = store.load("s").unwrap_err().to_string();
        assert!(e.contains("records.jsonl:4:"), "{e}");
    }

    #[test]
    fn names_are_checked_and_existing_sessions_are_not_overwritten() {
        let (_d, store) = store_with(&[]);
        assert!(matches!(
            store.create(meta("s")),
            Err(SessionError::Exists { .. })
        ));
        assert!(matches!(
            store.create(meta("../x")),
            Err(SessionError::BadName(_))
        ));
        assert!(matches!(
            store.load("nope"),
            Err(SessionError::NotFound { .. })
        ));
        let listed = store.list().unwrap();
        assert_eq!(listed.len(), 1);
        assert_eq!(listed[0].as_ref().unwrap().name, "s");
    }

    #[test]
    fn a_copied_session_directory_is_named_by_the_directory() {
        let (_d, store) = store_with(&[]);
        let from = store.session_dir("s");
        let to = store.session_dir("copy");
        std::fs::create_dir_all(&to).unwrap();
        for f in [META, RECORDS] {
            std::fs::copy(from.join(f), to.join(f)).unwrap();
        }
        let names: Vec<String> = store
            .list()
            .unwrap()
            .into_iter()
            .map(|m| m.unwrap().name)
            .collect();
        assert!(
            names.contains(&"copy".to_string()) && names.contains(&"s".to_string()),
            "{names:?}"
        );
        assert_eq!(store.load("copy").unwrap().meta.name, "copy");
    }

    #[test]
    fn a_writer_locks_its_session_until_dropped() {
        let (_d, store) = store_with(&[]);
        let (w, _) = store.reopen("s").unwrap();
        assert!(store.held("s"));
        let e = store.reopen("s").unwrap_err().to_string();
        assert!(e.contains("is being written by pid"), "{e}");
        drop(w);
        assert!(!store.held("s"));
        assert!(store.reopen("s").is_ok());
    }
}
