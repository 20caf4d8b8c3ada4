//! The writer's lock of a session: `<session dir>/lock` holds the pid, host
//! and start time of the one process that appends to it, so a second `batch`
//! on the same session is refused with who holds it. The file is removed
//! when the writer is dropped; a lock whose process is gone (same host, pid
//! not alive) is stale and taken over.

use super::error::SessionError;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file's name inside a session directory.
pub const LOCK: &str = "lock";

/// Who holds a session.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    pub pid: u32,
    pub host: String,
    pub started_ms: u64,
}

impl Holder {
    fn me() -> Holder {
        Holder {
            pid: std::process::id(),
            host: host_name(),
            started_ms: crate::clock::now_ms(),
        }
    }

    /// Whether the holding process may still run: always, for another host
    /// (its pid cannot be checked from here).
    pub fn alive(&self) -> bool {
        self.host != host_name() || pid_alive(self.pid)
    }
}

/// A held lock; dropping it removes the file.
#[derive(Debug)]
pub struct SessionLock {
    path: PathBuf,
}

impl SessionLock {
    /// Takes the lock of the session in `dir` (named `name` in errors),
    /// replacing a stale one.
    pub fn acquire(dir: &Path, name: &str) -> Result<SessionLock, SessionError> {
        let path = dir.join(LOCK);
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let text = serde_json::to_string(&Holder::me()).unwrap_or_default();
                    f.write_all(text.as_bytes())
                        .map_err(SessionError::io(&path))?;
                    return Ok(SessionLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    if let Some(h) = holder(dir).filter(Holder::alive) {
                        return Err(SessionError::Locked {
                            name: name.to_string(),
                            pid: h.pid,
                            host: h.host,
                            since: crate::clock::format_utc(h.started_ms),
                            lock: path,
                        });
                    }
                    std::fs::remove_file(&path).map_err(SessionError::io(&path))?;
                }
                Err(e) => return Err(SessionError::Io { path, source: e }),
            }
        }
        Err(SessionError::Io {
            path,
            source: std::io::Error::other("another process took the lock at the same moment"),
        })
    }
}

impl Drop for SessionLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The holder written in `dir`'s lock file, if there is one and it reads.
/// A lock file that does not read (a writer killed between creating and
/// writing it) counts as no holder.
pub fn holder(dir: &Path) -> Option<Holder> {
    let text = std::fs::read_to_string(dir.join(LOCK)).ok()?;
    serde_json::from_str(&text).ok()
}

/// Whether a live process holds the session in `dir`.
pub fn held(dir: &Path) -> bool {
    holder(dir).is_some_and(|h| h.alive())
}

#[cfg(unix)]
fn pid_alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // Signal 0 checks existence only; EPERM means it exists under another user.
    // SAFETY: kill with signal 0 sends nothing and touches no memory.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(not(unix))]
fn pid_alive(_pid: u32) -> bool {
    true
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_with_the_holder_and_a_stale_lock_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let lock = SessionLock::acquire(dir.path(), "s").unwrap();
        let e = SessionLock::acquire(dir.path(), "s")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("pid {}", std::process::id())) && e.contains(&host_name()),
            "{e}"
        );
        assert!(held(dir.path()));
        drop(lock);
        assert!(!dir.path().join(LOCK).exists() && !held(dir.path()));
        // A lock left by a process that is gone (pid beyond pid_max) is stale.
        let dead = Holder {
            pid: 4_194_304 + 7,
            host: host_name(),
            started_ms: 0,
        };
        std::fs::write(dir.path().join(LOCK), serde_json::to_string(&dead).unwrap()).unwrap();
        assert!(!held(dir.path()));
        let _again = SessionLock::acquire(dir.path(), "s").unwrap();
        assert_eq!(holder(dir.path()).unwrap().pid, std::process::id());
    }
}
