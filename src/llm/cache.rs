//! The response cache: one SQLite file (WAL mode, busy timeout), safe for
//! several writers and processes. A reply is stored under the SHA-256 of the
//! canonical JSON (sorted keys) of the provider's cache material: base URL,
//! model, every request parameter and the full messages. The API key is never
//! part of it; errors are never stored.

use super::error::LlmError;
use super::reply::Reply;
use rusqlite::{Connection, OptionalExtension, params};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// Overrides the cache file's location.
pub const CACHE_FILE_ENV: &str = "EAIW_LLM_CACHE";

/// `$EAIW_LLM_CACHE`, else `<cache dir>/eaiw/llm-cache.sqlite3`.
pub fn default_cache_file() -> Option<PathBuf> {
    match std::env::var_os(CACHE_FILE_ENV) {
        Some(p) if !p.is_empty() => Some(PathBuf::from(p)),
        _ => dirs::cache_dir().map(|d| d.join("eaiw").join("llm-cache.sqlite3")),
    }
}

/// How a run uses the cache (`--no-cache` is [`CacheMode::Off`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CacheMode {
    /// Answer from the cache when possible; store new replies.
    #[default]
    ReadWrite,
    /// Always ask the provider; store (replace) the replies.
    Refresh,
    /// Neither read nor write.
    Off,
}

/// What `eaiw cache stats` shows.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CacheStats {
    pub file: PathBuf,
    pub entries: u64,
    /// Size of the database and its WAL on disk.
    pub bytes: u64,
    /// `(base_url, model, entries)`, most entries first.
    pub by_model: Vec<(String, String, u64)>,
    pub oldest_unix: Option<i64>,
    pub newest_unix: Option<i64>,
}

/// An open cache file.
#[derive(Debug)]
pub struct Cache {
    file: PathBuf,
    conn: Mutex<Connection>,
}

impl Cache {
    /// Opens (creating it and its folder if needed) the cache at `file`.
    pub fn open(file: impl AsRef<Path>) -> Result<Cache, LlmError> {
        let file = file.as_ref().to_path_buf();
        let err = |m: String| LlmError::Cache {
            file: file.clone(),
            message: m,
        };
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| err(format!("cannot create its folder: {e}")))?;
        }
        let conn = Connection::open(&file).map_err(|e| err(e.to_string()))?;
        conn.busy_timeout(Duration::from_secs(30))
            .map_err(|e| err(e.to_string()))?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(|e| err(e.to_string()))?;
        conn.pragma_update(None, "synchronous", "NORMAL")
            .map_err(|e| err(e.to_string()))?;
        conn.execute_batch(
            "CREATE TABLE IF NOT EXISTS replies (
                 key TEXT PRIMARY KEY,
                 created_unix INTEGER NOT NULL,
                 base_url TEXT NOT NULL,
                 model TEXT NOT NULL,
                 request TEXT NOT NULL,
                 reply TEXT NOT NULL
             );",
        )
        .map_err(|e| err(e.to_string()))?;
        Ok(Cache {
            file,
            conn: Mutex::new(conn),
        })
    }

    /// Opens the default cache file ([`default_cache_file`]).
    pub fn open_default() -> Result<Cache, LlmError> {
        let file = default_cache_file().ok_or_else(|| LlmError::Cache {
            file: PathBuf::from("llm-cache.sqlite3"),
            message: format!("no cache folder on this system; set {CACHE_FILE_ENV}"),
        })?;
        Cache::open(file)
    }

    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The cache key of some cache material: hex SHA-256 of its canonical JSON.
    pub fn key(material: &Value) -> String {
        crate::digest::sha256_hex(canonical_json(material).as_bytes())
    }

    fn error(&self, e: impl std::fmt::Display) -> LlmError {
        LlmError::Cache {
            file: self.file.clone(),
            message: e.to_string(),
        }
    }

    /// The stored reply for `key`, marked `cached` with no attempts.
    pub fn get(&self, key: &str) -> Result<Option<Reply>, LlmError> {
        let conn = self.conn.lock().expect("cache lock");
        let stored: Option<String> = conn
            .query_row("SELECT reply FROM replies WHERE key = ?1", [key], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| self.error(e))?;
        drop(conn);
        let Some(stored) = stored else {
            return Ok(None);
        };
        let mut reply: Reply = serde_json::from_str(&stored)
            .map_err(|e| self.error(format!("entry {key} is unreadable ({e})")))?;
        reply.cached = true;
        reply.attempts = 0;
        Ok(Some(reply))
    }

    /// Stores `reply` under `key` (replacing an older one); `material` is kept
    /// beside it so an entry can be inspected.
    pub fn put(&self, key: &str, material: &Value, reply: &Reply) -> Result<(), LlmError> {
        let mut stored = reply.clone();
        stored.cached = false;
        let reply_json = serde_json::to_string(&stored).map_err(|e| self.error(e))?;
        let field = |p: &str| {
            material
                .pointer(p)
                .and_then(Value::as_str)
                .unwrap_or("")
                .to_string()
        };
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs() as i64);
        let conn = self.conn.lock().expect("cache lock");
        conn.execute(
            "INSERT OR REPLACE INTO replies (key, created_unix, base_url, model, request, reply)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
            params![
                key,
                now,
                field("/base_url"),
                field("/body/model"),
                canonical_json(material),
                reply_json
            ],
        )
        .map_err(|e| self.error(e))?;
        Ok(())
    }

    /// Deletes every entry and shrinks the file; returns how many there were.
    pub fn clear(&self) -> Result<u64, LlmError> {
        let conn = self.conn.lock().expect("cache lock");
        let n = conn
            .execute("DELETE FROM replies", [])
            .map_err(|e| self.error(e))?;
        conn.execute_batch("VACUUM; PRAGMA wal_checkpoint(TRUNCATE);")
            .map_err(|e| self.error(e))?;
        Ok(n as u64)
    }

    pub fn stats(&self) -> Result<CacheStats, LlmError> {
        let conn = self.conn.lock().expect("cache lock");
        let (entries, oldest, newest): (i64, Option<i64>, Option<i64>) = conn
            .query_row(
                "SELECT COUNT(*), MIN(created_unix), MAX(created_unix) FROM replies",
                [],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .map_err(|e| self.error(e))?;
        let mut stmt = conn
            .prepare(
                "SELECT base_url, model, COUNT(*) AS n FROM replies
                 GROUP BY base_url, model ORDER BY n DESC, base_url, model",
            )
            .map_err(|e| self.error(e))?;
        let by_model = stmt
            .query_map([], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get::<_, i64>(2)? as u64))
            })
            .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
            .map_err(|e| self.error(e))?;
        let size = |p: PathBuf| std::fs::metadata(p).map_or(0, |m| m.len());
        let mut wal = self.file.clone().into_os_string();
        wal.push("-wal");
        Ok(CacheStats {
            file: self.file.clone(),
            entries: entries as u64,
            bytes: size(self.file.clone()) + size(PathBuf::from(wal)),
            by_model,
            oldest_unix: oldest,
            newest_unix: newest,
        })
    }
}

/// JSON with object keys sorted at every level, no whitespace: the same
/// request always gives the same text, whatever order its fields were built in.
pub fn canonical_json(v: &Value) -> String {
    fn sorted(v: &Value) -> Value {
        match v {
            Value::Object(m) => {
                let mut keys: Vec<&String> = m.keys().collect();
                keys.sort();
                Value::Object(
                    keys.into_iter()
                        .map(|k| (k.clone(), sorted(&m[k])))
                        .collect(),
                )
            }
            Value::Array(a) => Value::Array(a.iter().map(sorted).collect()),
            other => other.clone(),
        }
    }
    sorted(v).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::llm::reply::Usage;
    use serde_json::json;

    fn reply(text: &str) -> Reply {
        Reply {
            text: text.into(),
            reasoning: Some("r".into()),
            usage: Usage {
                prompt_tokens: Some(3),
                completion_tokens: Some(4),
                reasoning_tokens: None,
                total_tokens: Some(7),
            },
            cost_usd: Some(0.5),
            latency: Duration::from_millis(1234),
            cached: false,
            raw_body: "{}".into(),
            finish_reason: Some("stop".into()),
            model: Some("m".into()),
            attempts: 2,
        }
    }

    #[test]
    fn key_is_order_independent_and_content_sensitive() {
        let a = json!({"base_url": "u", "body": {"model": "m", "temperature": 1.0}});
        let b = json!({"body": {"temperature": 1.0, "model": "m"}, "base_url": "u"});
        let c = json!({"body": {"temperature": 0.9, "model": "m"}, "base_url": "u"});
        assert_eq!(Cache::key(&a), Cache::key(&b));
        assert_ne!(Cache::key(&a), Cache::key(&c));
        assert_eq!(Cache::key(&a).len(), 64);
    }

    #[test]
    fn round_trip_stats_clear() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Cache::open(dir.path().join("sub/c.sqlite3")).unwrap();
        let m = json!({"base_url": "http://x/v1", "body": {"model": "m"}});
        let k = Cache::key(&m);
        assert_eq!(cache.get(&k).unwrap(), None);
        cache.put(&k, &m, &reply("one")).unwrap();
        let got = cache.get(&k).unwrap().unwrap();
        assert!(got.cached);
        assert_eq!(got.attempts, 0);
        assert_eq!(got.text, "one");
        assert_eq!(got.latency, Duration::from_millis(1234));
        let s = cache.stats().unwrap();
        assert_eq!(s.entries, 1);
        assert_eq!(s.by_model, vec![("http://x/v1".into(), "m".into(), 1)]);
        assert_eq!(cache.clear().unwrap(), 1);
        assert_eq!(cache.get(&k).unwrap(), None);
    }

    #[test]
    fn concurrent_writers_on_one_file() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("c.sqlite3");
        std::thread::scope(|s| {
            for t in 0..4 {
                let file = &file;
                s.spawn(move || {
                    // Each thread has its own connection, as separate processes would.
                    let cache = Cache::open(file).unwrap();
                    for i in 0..50 {
                        let m = json!({"t": t, "i": i});
                        cache.put(&Cache::key(&m), &m, &reply("x")).unwrap();
                    }
                });
            }
        });
        assert_eq!(Cache::open(&file).unwrap().stats().unwrap().entries, 200);
    }
}
