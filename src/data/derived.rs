//! A disk cache for values derived from the wheel that are costly to compute
//! (VirtualHome name → id maps built from 1 MB scene graphs, say): JSON files
//! under `<cache>/derived/<kind>/<key>.json` next to the wheel. The wheel is
//! pinned by hash, so a value never goes stale; `kind` carries a version the
//! producing code bumps when its output changes. Writes are atomic; a file
//! that does not parse is recomputed and replaced, never trusted.

use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// The cache directory of derived values beside a wheel at `wheel`.
pub struct Derived {
    root: Option<PathBuf>,
}

impl Derived {
    /// A cache beside the wheel file; `None` disables it (tests, read-only dirs).
    pub fn beside(wheel: Option<&Path>) -> Self {
        Derived {
            root: wheel.and_then(Path::parent).map(|d| d.join("derived")),
        }
    }

    /// The cached value of `kind`/`key`, else `compute()`'s, which is stored.
    /// Failing to store is not an error: the value is still returned.
    pub fn get_or<T, E>(
        &self,
        kind: &str,
        key: &str,
        compute: impl FnOnce() -> Result<T, E>,
    ) -> Result<T, E>
    where
        T: Serialize + DeserializeOwned,
    {
        let Some(path) = self.path(kind, key) else {
            return compute();
        };
        if let Some(v) = std::fs::read(&path)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
        {
            return Ok(v);
        }
        let v = compute()?;
        if let Ok(bytes) = serde_json::to_vec(&v) {
            // A cache that cannot be written (read-only or full disk) only
            // costs the recomputation next time.
            let _ = path
                .parent()
                .map(std::fs::create_dir_all)
                .transpose()
                .and_then(|_| crate::atomic::write(&path, &bytes));
        }
        Ok(v)
    }

    fn path(&self, kind: &str, key: &str) -> Option<PathBuf> {
        let safe = |s: &str| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
                && !s.starts_with('.')
        };
        if !safe(kind) || !safe(key) {
            return None;
        }
        self.root
            .as_ref()
            .map(|r| r.join(kind).join(format!("{key}.json")))
    }
}

#[cfg(test)]
mod tests {
    use super::Derived;

    #[test]
    fn computes_once_then_reads_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let wheel = dir.path().join("x.whl");
        let d = Derived::beside(Some(&wheel));
        let v: Vec<i64> = d.get_or("k-v1", "a", || Ok::<_, ()>(vec![1, 2])).unwrap();
        assert_eq!(v, vec![1, 2]);
        let again: Vec<i64> = d.get_or("k-v1", "a", || Err(())).unwrap();
        assert_eq!(again, vec![1, 2]);
    }

    #[test]
    fn a_corrupt_file_is_recomputed_and_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let d = Derived::beside(Some(&dir.path().join("x.whl")));
        let file = dir.path().join("derived/k-v1/a.json");
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, "[1, 2").unwrap();
        let v: Vec<i64> = d.get_or("k-v1", "a", || Ok::<_, ()>(vec![3])).unwrap();
        assert_eq!(v, vec![3]);
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "[3]");
    }

    #[test]
    fn unsafe_keys_bypass_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let d = Derived::beside(Some(&dir.path().join("x.whl")));
        let v: i64 = d.get_or("k", "../escape", || Ok::<_, ()>(7)).unwrap();
        assert_eq!(v, 7);
        assert!(!dir.path().join("escape.json").exists());
    }
}
