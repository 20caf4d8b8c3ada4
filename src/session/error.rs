//! Errors of the session store; each names the file (and line) and what to do.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:{line}: corrupt session record ({message}); fix or delete that line, or delete the session", path.display())]
    Corrupt {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{}: corrupt session file ({message}); fix it or delete the session directory", path.display())]
    CorruptMeta { path: PathBuf, message: String },
    #[error("{}: corrupt flags file ({message}); fix it, or delete this file to drop the flags of this pair (no session is touched; `eaiw sessions flag` writes it again)", path.display())]
    CorruptFlags { path: PathBuf, message: String },
    #[error("no session `{name}` in {}; `eaiw sessions list` shows the saved ones", dir.display())]
    NotFound { name: String, dir: PathBuf },
    #[error("session `{name}` already exists in {}; choose another --session name or delete it", dir.display())]
    Exists { name: String, dir: PathBuf },
    #[error(
        "`{0}` is not a session name: use letters, digits, `-`, `_` and `.` (not first; not `flags`)"
    )]
    BadName(String),
    #[error("{}: {message}", path.display())]
    Config { path: PathBuf, message: String },
    #[error(
        "session `{name}` is being written by pid {pid} on {host} since {since}; wait for it to end, or, if that process is gone, delete {}",
        lock.display()
    )]
    Locked {
        name: String,
        pid: u32,
        host: String,
        since: String,
        lock: PathBuf,
    },
}

impl SessionError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SessionError {
        let path = path.into();
        move |source| SessionError::Io { path, source }
    }
}
